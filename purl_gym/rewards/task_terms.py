"""Reward terms of single tasks: Navigate's heading error and PickAndPlace's reach shaping."""

from __future__ import annotations

import numpy as np

from purl_gym.rewards.terms import RewardTerm, as_values, info_values

__all__ = ["HeadingError", "ObjectReach"]


class HeadingError(RewardTerm):
    """``-|theta - theta_goal|`` (rad) for goals ``(x, y, cos theta, sin theta)`` (Navigate)."""

    name = "heading_error"

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return -as_values(evaluation["heading_error"])


class ObjectReach(RewardTerm):
    """``-d(tool point, cube)`` while the cube is not grasped, 0 once it is (shaping, m).

    Reads ``info["ee_object_distance"]`` and ``info["object_grasped"]``, both goal-independent.
    """

    name = "object_reach"
    keys = ("ee_object_distance", "object_grasped")

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        grasped = info_values(info, "object_grasped") > 0.5
        return np.where(grasped, 0.0, -info_values(info, "ee_object_distance"))
