"""Navigate: platform posture stabilisation to ``(x, y, theta)``, the Lyapunov controller's job."""

from __future__ import annotations

import math

import numpy as np

from purl_gym.robots.state import RobotState
from purl_gym.sim import quaternion_from_euler
from purl_gym.tasks.base import PARKED, Episode, Task, is_single_pair, sample_platform

__all__ = ["NavigateTask", "heading_error"]

STOW_ARM = np.radians([0.0, 60.0, 120.0, 30.0, 0.0])
"""Arm posture of Navigate episodes: folded over the platform, tool pointing down."""


def heading_error(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """Absolute heading error (rad, in [0, pi]) from goals ``(x, y, cos theta, sin theta)``."""
    a = np.asarray(achieved_goal, dtype=float)
    d = np.asarray(desired_goal, dtype=float)
    ca, sa, cd, sd = a[..., 2], a[..., 3], d[..., 2], d[..., 3]
    return np.abs(np.arctan2(sa * cd - ca * sd, ca * cd + sa * sd))


class NavigateTask(Task):
    """Drive the platform to the posture ``(x, y, theta)``.

    ``desired_goal = (x, y, cos theta, sin theta)``; ``achieved_goal`` is the same of the
    platform. ``distance`` is the position error (m), ``heading_error`` the absolute heading
    error (rad); success when ``distance < 0.05 m`` and ``heading_error < 0.1 rad``.

    Random episodes: the platform starts within 1 m of the origin with any heading, the lift
    low and the arm stowed (:data:`STOW_ARM`); the goal posture lies 0.5 to 2.5 m away with
    any heading. The Dense reward is ``-distance - 0.5 heading_error``.
    """

    name = "navigate"
    goal_size = 4
    goal_fields = ("platform x", "platform y", "cos heading", "sin heading")
    goal_bounds = ((-50.0, -50.0, -1.0, -1.0), (50.0, 50.0, 1.0, 1.0))
    heading_threshold = 0.1
    dense_terms = (("goal_distance", 1.0), ("heading_error", 0.5))

    def _make_marker(self) -> int:
        # A flat arrow: a bar along the goal heading with a knob at its tip.
        return self.sim.create_visual_box((0.2, 0.03, 0.005), PARKED, frame_offset=(0.2, 0, 0),
                                          color=(0.1, 0.8, 0.1, 0.7))

    def sample_episode(self, rng: np.random.Generator) -> Episode:
        p = self.params
        start = sample_platform(rng, p, lift=p.lift_range[0])
        dist, bearing = rng.uniform(0.5, 2.5), rng.uniform(-math.pi, math.pi)
        heading = rng.uniform(-math.pi, math.pi)
        goal = np.array([start[0] + dist * math.cos(bearing), start[1] + dist * math.sin(bearing),
                         math.cos(heading), math.sin(heading)])
        return Episode(platform_pose=start, arm_position=self.stow_arm(),
                       gripper_opening=0.0, goal=goal)

    def stow_arm(self) -> np.ndarray:
        lo, hi = self.params.arm_limits
        return np.clip(STOW_ARM, lo, hi)

    def start(self, episode: Episode) -> None:
        self.move_goal(episode.goal)

    def move_goal(self, goal: np.ndarray) -> None:
        """The new goal pose and its arrow."""
        self.goal = np.asarray(goal, dtype=float).copy()
        theta = math.atan2(self.goal[3], self.goal[2])
        self.sim.set_pose(self.marker, (self.goal[0], self.goal[1], 0.006),
                          quaternion_from_euler((0, 0, theta)))

    def achieved_goal(self, robot_state: RobotState) -> np.ndarray:
        x, y, _, theta = robot_state.platform_pose
        return np.array([x, y, math.cos(theta), math.sin(theta)])

    def evaluate(self, achieved_goal, desired_goal, info):
        if is_single_pair(achieved_goal, desired_goal):  # one pair: the same arithmetic in floats
            ax, ay, ca, sa = achieved_goal.tolist()
            bx, by, cd, sd = desired_goal.tolist()
            dx, dy = ax - bx, ay - by
            distance = math.sqrt(dx * dx + dy * dy)
            err = abs(float(np.arctan2(sa * cd - ca * sd, ca * cd + sa * sd)))
        else:
            a = np.asarray(achieved_goal, dtype=float)
            d = np.asarray(desired_goal, dtype=float)
            dx, dy = a[..., 0] - d[..., 0], a[..., 1] - d[..., 1]
            distance = np.sqrt(dx * dx + dy * dy)
            err = heading_error(a, d)
        return {"success": (distance < self.distance_threshold) & (err < self.heading_threshold),
                "distance": distance, "heading_error": err}
