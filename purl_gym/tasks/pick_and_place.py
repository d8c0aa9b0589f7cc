"""PickAndPlace: the cube starts on a table (or the floor, where the geometry reaches it); grasp
it, carry it, place it on a second table at the target, released and at rest."""

from __future__ import annotations

import math
from functools import cache

import numpy as np

from purl_gym.parameters import RobotParameters
from purl_gym.robots.state import RobotState
from purl_gym.sim import quaternion_from_euler
from purl_gym.tasks.base import (
    CUBE_SIZE,
    TABLE_SIZE,
    ContactSummary,
    Episode,
    ObjectTask,
    placement_reachable,
    sample_platform,
    support_under,
)
from purl_gym.tasks.reach import sample_arm

__all__ = ["PickAndPlaceTask", "floor_reachable"]


@cache
def floor_reachable(params: RobotParameters) -> bool:
    """Whether the geometry can grasp a cube lying on the floor (``purl2``: no; its lift stops at
    0.6 m; ``paper-sim``: yes)."""
    return placement_reachable((0.0, 0.0, CUBE_SIZE / 2), None, params)


class PickAndPlaceTask(ObjectTask):
    """Pick the cube up and place it at ``desired_goal`` (its centre on the second table).

    Random episodes: the platform starts within 1 m of the origin with any heading and lift
    height, the arm in a random configuration, the gripper open. The cube lies with a random
    yaw on a 0.24 m square table whose top is 0.45 to 0.8 m high (within 0.07 m of the top's
    centre), 1.2 to 2.5 m from the start. With the ``purl2`` geometry the lift (0.6 to 1.3 m)
    cannot bring the tool to the floor, so the cube always starts on a table; with a geometry
    that reaches the floor (``paper-sim``) it starts on the floor in half the episodes. The
    target is the centre of a cube resting on a second table 1 to 2.5 m from the start and at
    least 0.8 m from the first, top 0.4 to 0.95 m high. Both are reachable (analytic IK).
    """

    name = "pick_and_place"
    table_count = 2
    dense_terms = (("goal_distance", 1.0), ("object_reach", 0.5), ("success", 1.0))
    target_distance = (1.0, 2.5)

    def sample_episode(self, rng: np.random.Generator) -> Episode:
        p = self.params
        start = sample_platform(rng, p)
        arm = sample_arm(rng, p)
        on_floor = floor_reachable(p) and rng.uniform() < 0.5
        spread = TABLE_SIZE / 2 - CUBE_SIZE / 2 - 0.03
        for _ in range(1000):
            d, phi = rng.uniform(1.2, 2.5), rng.uniform(-math.pi, math.pi)
            centre = np.array([start[0] + d * math.cos(phi), start[1] + d * math.sin(phi)])
            if on_floor:
                obj = np.array([*centre, CUBE_SIZE / 2])
                pick_support = None
            else:
                top = rng.uniform(0.45, 0.8)
                obj = np.array([*(centre + rng.uniform(-spread, spread, 2)), top + CUBE_SIZE / 2])
                pick_support = (float(centre[0]), float(centre[1]), top)
            if placement_reachable(obj, pick_support, p):
                break
        else:
            raise RuntimeError("no reachable object position found in 1000 draws")
        yaw = rng.uniform(-math.pi, math.pi)
        target = self.draw_target(rng, start, avoid=[obj])
        orn = np.array(quaternion_from_euler((0.0, 0.0, yaw)))
        # 0.5 mm above the top: the cube drops onto it instead of starting in contact.
        pos = obj + np.array([0.0, 0.0, 0.0005])
        return Episode(platform_pose=start, arm_position=arm, gripper_opening=2 * p.finger_travel,
                       goal=target, object_pose=(pos, orn),
                       supports=[pick_support, support_under(target)])

    def measure(self, robot_state: RobotState, contacts: ContactSummary) -> dict[str, float]:
        out = super().measure(robot_state, contacts)
        pos, ee = self._object_state[0], robot_state.ee_position
        out["ee_object_distance"] = math.sqrt(sum((pos[i] - ee[i]) ** 2 for i in range(3)))
        return out
