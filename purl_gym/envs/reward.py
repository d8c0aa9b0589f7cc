"""The reward of a PURL-II environment: weighted reward terms over one success evaluation.

Every term reads the task's single vectorised :meth:`~purl_gym.tasks.base.Task.evaluate`,
so ``step``'s reward, ``info["is_success"]`` and ``compute_reward`` on relabelled goals (HER)
agree exactly.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.rewards import RewardTerm, as_values, make_reward_terms
from purl_gym.tasks.base import Task
from purl_gym.validation import real_array, within_box

__all__ = ["GoalReward"]

InfoLike = Mapping[str, Any] | Sequence[Mapping[str, Any]] | np.ndarray


def _unique_names(names: Iterable[str]) -> list[str]:
    """Reward-term names made unique with ``#2``, ``#3`` ... suffixes (the info keys)."""
    out: list[str] = []
    for name in names:
        unique, k = name, 2
        while unique in out:
            unique, k = f"{name}#{k}", k + 1
        out.append(unique)
    return out


class GoalReward:
    """The weighted sum of reward terms for a task.

    Parameters
    ----------
    task
        The task whose ``evaluate`` decides success and distance.
    terms
        :class:`~purl_gym.rewards.RewardTerm` objects or ``(name, weight)`` pairs.
    """

    def __init__(self, task: Task, terms: Sequence[RewardTerm | tuple[str, float]]) -> None:
        self.task = task
        self.terms: list[RewardTerm] = make_reward_terms(terms)
        self.names = _unique_names(term.name for term in self.terms)

    def terms_and_evaluation(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                             info: InfoLike) -> tuple[dict[str, np.ndarray | float], dict]:
        """Each term's weighted value (by its unique name) and the task's evaluation."""
        evaluation = self.task.evaluate(achieved_goal, desired_goal, info)
        values = {name: term.weight * as_values(term.reward(achieved_goal, desired_goal, info,
                                                            evaluation))
                  for name, term in zip(self.names, self.terms, strict=True)}
        return values, evaluation

    def __call__(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                 info: InfoLike) -> np.ndarray | float:
        """The total reward: a float for one goal pair, an array ``(batch,)`` for a batch.

        Raises
        ------
        ValueError
            For goals that are no real numbers, of another size than the task's goals, NaN
            or outside the goal space (:attr:`~purl_gym.tasks.base.Task.goal_bounds`).
        """
        low, high = self.task.goal_bounds
        for name, goal in (("achieved_goal", achieved_goal), ("desired_goal", desired_goal)):
            within_box(real_array(goal, name, self.task.goal_size), name, low, high,
                       "the goal space")
        try:
            values, _ = self.terms_and_evaluation(achieved_goal, desired_goal, info)
        except KeyError as exc:
            raise KeyError(f"{exc.args[0]}. compute_reward needs the info dicts that step() returned "
                           "(with stable-baselines3's HerReplayBuffer pass "
                           "replay_buffer_kwargs={'copy_info_dict': True})") from None
        total = np.asarray(sum(values.values()), dtype=float)
        return float(total) if total.ndim == 0 else total
