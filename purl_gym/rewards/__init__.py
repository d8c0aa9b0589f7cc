"""Pluggable reward terms.

An environment's reward is a weighted sum of :class:`RewardTerm` objects. Each term has two
halves:

* :meth:`RewardTerm.measure` runs inside ``step`` on the current :class:`RobotState` and
  returns the raw quantities the term needs (stored in ``info`` under their keys);
* :meth:`RewardTerm.reward` maps ``(achieved_goal, desired_goal, info, evaluation)`` to a
  reward and is vectorised, so ``compute_reward`` can relabel goals in batches as
  stable-baselines3's ``HerReplayBuffer`` does. ``evaluation`` is the task's single
  ``evaluate()`` result (``success``, ``distance``, ...), the one place success is decided.

Terms are configured through the environments' ``reward_terms`` keyword: a sequence of
term objects, or of ``(name, weight)`` pairs resolved through :data:`REWARD_TERMS`.

* :mod:`purl_gym.rewards.terms`: the :class:`RewardTerm` base, :func:`as_values`,
  :func:`info_values` and the generic terms;
* :mod:`purl_gym.rewards.measure_terms`: the terms built on the performance measures of
  :mod:`purl_gym.metrics`;
* :mod:`purl_gym.rewards.task_terms`: the terms of single tasks (Navigate, PickAndPlace);
* :mod:`purl_gym.rewards.registry`: :data:`REWARD_TERMS`, :func:`register_reward_term` and
  :func:`make_reward_terms`.
"""

from purl_gym.rewards.measure_terms import (
    AgilityTerm,
    ConditionNumberTerm,
    DistortionTerm,
    ManipulabilityTerm,
    MobilityTerm,
)
from purl_gym.rewards.registry import REWARD_TERMS, make_reward_terms, register_reward_term
from purl_gym.rewards.task_terms import HeadingError, ObjectReach
from purl_gym.rewards.terms import (
    ActionCost,
    Collision,
    GoalDistance,
    RewardTerm,
    Success,
    as_values,
    info_values,
)

__all__ = [
    "REWARD_TERMS",
    "ActionCost",
    "AgilityTerm",
    "Collision",
    "ConditionNumberTerm",
    "DistortionTerm",
    "GoalDistance",
    "HeadingError",
    "ManipulabilityTerm",
    "MobilityTerm",
    "ObjectReach",
    "RewardTerm",
    "Success",
    "as_values",
    "info_values",
    "make_reward_terms",
    "register_reward_term",
]
