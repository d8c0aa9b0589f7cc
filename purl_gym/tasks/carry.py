"""Carry: the paper's experiments. The cube starts in the gripper; place it, released and at rest,
at a target point on a stand."""

from __future__ import annotations

import numpy as np

from purl_gym.scenarios import Scenario
from purl_gym.tasks.base import CUBE_SIZE, Episode, ObjectTask, sample_platform, support_under

__all__ = ["CARRY_ARM_RANGES", "CarryTask"]

CARRY_ARM_RANGES = (np.radians([-30.0, 40.0, 70.0, -20.0, 0.0]),
                    np.radians([30.0, 70.0, 110.0, 20.0, 0.0]))
"""Arm joint ranges of random Carry starts: around the experiments' (18, 60, 90, 0, 0) deg."""


class CarryTask(ObjectTask):
    """Carry the held cube to ``desired_goal`` (the cube centre on a stand) and let it go there.

    Random episodes: the platform starts within 1 m of the origin with any heading and lift
    height, the arm in a carrying posture (:data:`CARRY_ARM_RANGES`), the cube grasped; the
    target is the centre of a cube resting on a 0.24 m square stand whose top is 0.4 to
    0.95 m high, 1 to 3 m from the start, reachable (checked with the analytic IK).
    """

    name = "carry"
    table_count = 1
    scenario_task = "carry"
    target_distance = (1.0, 3.0)

    def sample_episode(self, rng: np.random.Generator) -> Episode:
        p = self.params
        lo, hi = (np.clip(v, *p.arm_limits) for v in CARRY_ARM_RANGES)
        start = sample_platform(rng, p)
        arm = rng.uniform(lo, hi)
        target = self.draw_target(rng, start)
        return Episode(platform_pose=start, arm_position=arm, gripper_opening=CUBE_SIZE,
                       goal=target, object_in_gripper=True, supports=[support_under(target)])

    def episode_of(self, scenario: Scenario) -> Episode:
        pose = scenario.start_pose()
        target = scenario.goal_array.copy()
        return Episode(platform_pose=pose, arm_position=np.asarray(scenario.arm_start, float),
                       gripper_opening=CUBE_SIZE, goal=target, object_in_gripper=True,
                       supports=[support_under(target)], scenario=scenario.name)
