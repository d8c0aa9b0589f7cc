"""The reward-term interface and the terms every task can use.

:class:`RewardTerm` is the base class; :func:`as_values` and :func:`info_values` read the
quantities the terms' rewards are computed from, in Python floats for one goal pair and in arrays
for a batch. The generic terms read the task's ``evaluate()`` result or what the environment
measures in every step: :class:`GoalDistance`, :class:`Success`, :class:`ActionCost` and
:class:`Collision`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np

from purl_gym.robots.state import RobotState
from purl_gym.validation import real_number

__all__ = [
    "WEIGHT_LIMIT",
    "ActionCost",
    "Collision",
    "GoalDistance",
    "RewardTerm",
    "Success",
    "as_values",
    "info_values",
]

WEIGHT_LIMIT = 1e6
"""Largest magnitude of a reward-term weight. The learners keep rewards in float32 (7
significant digits): 1e6 + 1 is still exact there, 1e7 + 1 is not, so next to a term
weighted beyond this a unit term is lost in rounding."""

Info = Mapping[str, Any] | Sequence[Mapping[str, Any]] | np.ndarray


def as_values(x: Any) -> np.ndarray | float:
    """``x`` as float values: a Python float for one scalar, else a float array.

    ``step`` evaluates one goal pair per call, where numpy's per-call cost would exceed the
    arithmetic; Python floats are the same IEEE doubles, so both paths give the same numbers.
    """
    if isinstance(x, float | int):  # bool and numpy's float64 included
        return float(x)
    return np.asarray(x, dtype=float)


def info_values(info: Info, key: str) -> np.ndarray | float:
    """Read ``key`` from one ``info`` dict (a float, see :func:`as_values`) or from a batch
    (list / object array) of them (an array).

    Raises
    ------
    KeyError
        If ``key`` is missing, with a message naming the term that needs it.
    """
    try:
        if isinstance(info, Mapping):
            return as_values(info[key])
        return np.asarray([i[key] for i in np.ravel(np.asarray(info, dtype=object))], dtype=float)
    except KeyError:
        raise KeyError(f"info has no {key!r}: the reward term that reads it was not measured "
                       "in step(); pass the same reward_terms to the env that produced info") from None


class RewardTerm:
    """Base class of reward terms. Subclasses set :attr:`name` and implement :meth:`reward`.

    Parameters
    ----------
    weight
        Factor applied to :meth:`reward` in the environment's sum.
    """

    name: ClassVar[str] = "term"
    keys: ClassVar[tuple[str, ...]] = ()
    """``info`` keys this term's :meth:`measure` writes (and its :meth:`reward` reads)."""

    def __init__(self, weight: float = 1.0) -> None:
        self.weight = real_number(weight, f"reward-term weight of {self.name!r}",
                                  -WEIGHT_LIMIT, WEIGHT_LIMIT, "rewards stay resolvable in float32")

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        """Raw quantities this term needs beyond the goals, computed from the current state.

        ``info`` holds what the environment has measured so far this step (action cost,
        collision flag, ...). The default measures nothing.
        """
        return {}

    def reward(
        self,
        achieved_goal: np.ndarray,
        desired_goal: np.ndarray,
        info: Info,
        evaluation: Mapping[str, np.ndarray],
    ) -> np.ndarray:
        """Unweighted reward, one value per goal pair (shape ``achieved_goal.shape[:-1]``)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(weight={self.weight})"


class GoalDistance(RewardTerm):
    """``-d``: the negative distance to the goal, from the task's ``evaluate()``."""

    name = "goal_distance"

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return -as_values(evaluation["distance"])


class Success(RewardTerm):
    """Sparse ``-1 + success``: 0 when the task's ``evaluate()`` reports success, else -1."""

    name = "success"

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return as_values(evaluation["success"]) - 1.0


class ActionCost(RewardTerm):
    """``-||a||^2 / dim(a)``: the mean squared normalised action of the step."""

    name = "action_cost"
    keys = ("action_cost",)

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return -info_values(info, "action_cost")


class Collision(RewardTerm):
    """``-1`` in every step where the robot touches something other than the floor or object."""

    name = "collision"
    keys = ("collision",)

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return -info_values(info, "collision")

