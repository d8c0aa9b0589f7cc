"""Reach: bring the tool point to a 3-D goal point (the paper's simulations, Figs. 10-12)."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from purl_gym import kinematics
from purl_gym.parameters import RobotParameters
from purl_gym.robots.state import RobotState
from purl_gym.scenarios import Scenario
from purl_gym.tasks.base import Episode, Task, goal_distance, sample_platform

__all__ = ["ReachTask", "comfortable_arm_ranges", "sample_arm"]


def comfortable_arm_ranges(params: RobotParameters) -> tuple[np.ndarray, np.ndarray]:
    """Joint ranges random starts and goals are drawn from: inside the limits, elbow bent.

    ``q1`` +-120 deg, ``q2`` 0..90 deg, ``q3`` 30..130 deg, ``q4`` -60..60 deg, ``q5`` 0 (the
    roll does not move the tool point); each intersected with the joint limits.
    """
    lo, hi = params.arm_limits
    want_lo = np.radians([-120.0, 0.0, 30.0, -60.0, 0.0])
    want_hi = np.radians([120.0, 90.0, 130.0, 60.0, 0.0])
    return np.maximum(lo, want_lo), np.minimum(hi, want_hi)


def sample_arm(rng: np.random.Generator, params: RobotParameters) -> np.ndarray:
    """One arm configuration drawn uniformly from :func:`comfortable_arm_ranges`."""
    lo, hi = comfortable_arm_ranges(params)
    return rng.uniform(lo, hi)


class ReachTask(Task):
    """Bring the tool point to ``desired_goal = (x, y, z)``; success within 0.05 m.

    Random episodes: the platform starts within 1 m of the origin with any heading and lift
    height and an arm configuration from :func:`comfortable_arm_ranges`; the goal is the tool
    point of a second whole-body configuration drawn the same way, whose platform lies 0.5 to
    2 m from the start, so every goal is reachable by construction. Goals lower than 0.3 m,
    or over the chassis and lower than 0.5 m, are redrawn.
    """

    name = "reach"
    goal_fields = ("tool x", "tool y", "tool z")
    scenario_task = "reach"

    def sample_episode(self, rng: np.random.Generator) -> Episode:
        p = self.params
        start = sample_platform(rng, p)
        arm = sample_arm(rng, p)
        while True:
            dist = rng.uniform(0.5, 2.0)
            phi = rng.uniform(-math.pi, math.pi)
            pose = sample_platform(rng, p, (start[0] + dist * math.cos(phi),
                                            start[1] + dist * math.sin(phi)), 0.0)
            q = sample_arm(rng, p)
            local = kinematics.arm_position(q, p)
            goal = kinematics.ee_position(pose, q, p)
            over_chassis = math.hypot(local[0], local[1]) < max(p.platform_size) / 2 + 0.05
            if goal[2] >= 0.3 and not (over_chassis and goal[2] < 0.5):
                break
        return Episode(platform_pose=start, arm_position=arm,
                       gripper_opening=p.finger_travel, goal=goal)

    def episode_of(self, scenario: Scenario) -> Episode:
        pose = scenario.start_pose()
        return Episode(platform_pose=pose, arm_position=np.asarray(scenario.arm_start, float),
                       gripper_opening=self.params.finger_travel, goal=scenario.goal_array.copy(),
                       scenario=scenario.name)

    def achieved_goal(self, robot_state: RobotState) -> np.ndarray:
        return robot_state.ee_position

    def evaluate(self, achieved_goal, desired_goal, info):
        distance = goal_distance(achieved_goal, desired_goal)
        return {"success": distance < self.distance_threshold, "distance": distance}

    object_fields: ClassVar[dict[str, int]] = {}
