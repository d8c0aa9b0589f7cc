"""The ``cube-drop`` disturbance: during transport the cube leaves the gripper and lands where
it can be picked again.

**In transport** (read from the state after the last step, as the event happens before its
step's action): the cube is held (both fingers touch it, ``info["object_grasped"]``), lifted
(its bottom :data:`LIFTED` above the top it was picked from: the pick table's, or the floor's),
moving (at :data:`MOVING` or faster) and between the places: its centre :data:`PICK_GAP` from
the pick place and :data:`TARGET_GAP` from the target, horizontally.

**Where it lands**, flat, with a seeded yaw in PickAndPlace and its own yaw in Carry, 0.5 mm
above the top (as a random episode places a cube):

* PickAndPlace: on the pick table (on the floor, where it started there), at a seeded spot
  within 7 cm of the table's centre (the spread of the task's starts); a spot the analytic IK
  (:func:`~purl_gym.tasks.base.placement_reachable`) cannot reach is replaced by the cube's
  start.
* Carry (no pick table): on a stand placed under where it left the hand, its top at a seeded
  height in the task's stand heights (0.4-0.95 m) and at least :data:`MIN_FALL` below the
  cube. The stand is centred under the cube or, where that comes within
  :data:`STAND_CLEARANCE` of the robot (a hand held close to the platform), at the nearest
  place that clears, moved away from the platform in steps of 1 cm up to :data:`MAX_SHIFT`;
  the cube lands under the hand while that stays 3 cm inside the top's edges
  (:data:`STAND_SHIFT`), else 3 cm inside the edge nearest the hand. The stand keeps clear of
  the target's stand and the cube on it is reachable (the analytic IK, with the stand).

The landed cube clears the robot by :data:`CUBE_CLEARANCE`. Where these cannot all hold at a
step, the drop waits for a later one.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from purl_gym.sim import quaternion_from_euler, rotation_matrix
from purl_gym.tasks.base import CUBE_SIZE, PARKED, TABLE_DEPTH, TABLE_SIZE, placement_reachable

__all__ = ["CUBE_CLEARANCE", "LIFTED", "MAX_SHIFT", "MIN_FALL", "MOVING", "PICK_GAP", "STAND_CLEARANCE",
           "STAND_SHIFT", "TARGET_GAP", "build_stand", "drop_cube", "in_transport"]

LIFTED = 0.03
"""Height of the cube's bottom above the top it was picked from that counts as lifted (m)."""
MOVING = 0.05
"""Cube speed that counts as moving (m/s)."""
PICK_GAP = 0.3
"""Horizontal distance of the cube's centre from the pick place's centre in transport (m)."""
TARGET_GAP = 0.4
"""Horizontal distance of the cube's centre from the target in transport (m)."""
MIN_FALL = 0.05
"""Least height of Carry's cube bottom above the stand it lands on (m)."""
STAND_SHIFT = TABLE_SIZE / 2 - CUBE_SIZE / 2 - 0.03
"""How far a cube's centre may lie off the centre of the top it rests on with the cube 3 cm
inside the top's edges (m): how far Carry's stand moves off centre under the cube before the
cube moves with it, and how far from the pick table's centre PickAndPlace's cube lands."""
MAX_SHIFT = 0.5
"""How far Carry's stand may move away from under the hand to clear the robot (m)."""
STAND_CLEARANCE = 0.02
"""Least distance of Carry's stand from the robot (m)."""
CUBE_CLEARANCE = 0.01
"""Least distance of the landed cube from the robot (m)."""
_ABOVE = 0.0005
"""The landed cube starts this far above the top and settles onto it (m)."""


def build_stand(sim: Any) -> int:
    """Carry's stand for a dropped cube: a static box as the tables, parked below the floor."""
    return sim.create_box((TABLE_SIZE, TABLE_SIZE, TABLE_DEPTH), PARKED,
                          color=(0.62, 0.47, 0.32, 1.0), lateral_friction=1.0)


def pick_place(env: Any) -> tuple[float, float, float] | None:
    """``(x, y, top)`` of where PickAndPlace's cube was picked (its table, or the floor at its
    start); ``None`` in Carry, whose cube starts in the hand."""
    episode = env._episode
    if env.task.name != "pick_and_place":
        return None
    if episode.supports[0] is not None:
        return episode.supports[0]
    x, y = episode.object_pose[0][:2]
    return (float(x), float(y), 0.0)


def in_transport(env: Any) -> bool:
    """Whether the cube is held, lifted, moving and between the places (module docstring)."""
    info, (pos, *_) = env._last[1], env.task._object_state
    pick = pick_place(env)
    goal = env.task.goal
    return (info["object_grasped"] > 0.5 and info["object_speed"] >= MOVING
            and pos[2] - CUBE_SIZE / 2 >= (pick[2] if pick else 0.0) + LIFTED
            and math.hypot(pos[0] - goal[0], pos[1] - goal[1]) >= TARGET_GAP
            and (pick is None or math.hypot(pos[0] - pick[0], pos[1] - pick[1]) >= PICK_GAP))


def _on_pick_place(env: Any, draw: np.ndarray, pick: tuple[float, float, float]):
    """Where PickAndPlace's cube lands: a seeded spot of its pick place, and its yaw."""
    spot = np.array([pick[0] + STAND_SHIFT * (2 * float(draw[0]) - 1),
                     pick[1] + STAND_SHIFT * (2 * float(draw[1]) - 1), pick[2] + CUBE_SIZE / 2])
    if not placement_reachable(spot, env._episode.supports[0], env.params):
        spot = np.asarray(env._episode.object_pose[0], float) - (0.0, 0.0, _ABOVE)
    return spot, math.pi * (2 * float(draw[2]) - 1), None


def _stand_spots(pos: np.ndarray, away: np.ndarray):
    """Carry's candidate stands, nearest first: ``(x, y)`` of the stand's centre and of the
    cube on its top, the stand moving away from the platform in steps of 1 cm."""
    for shift in np.arange(0.0, MAX_SHIFT + 1e-9, 0.01):
        yield pos[:2] + shift * away, pos[:2] + max(0.0, shift - STAND_SHIFT) * away


def _on_stand(env: Any, draw: np.ndarray, pos: np.ndarray, orn: tuple[float, ...]):
    """Where Carry's cube lands: on a stand under it (module docstring), or None."""
    lo, hi = env.task.stand_heights
    hi = min(hi, pos[2] - CUBE_SIZE / 2 - MIN_FALL)
    if hi < lo:
        return None
    top = lo + (hi - lo) * float(draw[0])
    away = pos[:2] - np.asarray(env.robot.state().platform_pose[:2])
    away /= max(float(np.linalg.norm(away)), 1e-9)
    sim, size, goal = env.task.sim, (TABLE_SIZE, TABLE_SIZE, TABLE_DEPTH), env.task.goal
    for (x, y), cube in _stand_spots(pos, away):
        if max(abs(x - goal[0]), abs(y - goal[1])) < TABLE_SIZE + STAND_CLEARANCE:
            return None  # it would stand on the target's stand
        if sim.box_clearance(size, (x, y, top - TABLE_DEPTH / 2), env.robot.body) \
                < STAND_CLEARANCE:
            continue
        spot = np.array([cube[0], cube[1], top + CUBE_SIZE / 2])
        if not placement_reachable(spot, (x, y, top), env.params):
            return None
        r = rotation_matrix(orn)
        return spot, math.atan2(r[1, 0], r[0, 0]), (float(x), float(y), float(top))
    return None


def drop_cube(env: Any, draw: np.ndarray, stand: int | None) -> dict[str, Any] | None:
    """Drop the cube of ``env`` (a :class:`~purl_gym.envs.PurlEnv` between steps) if it is in
    transport and a landing place clears; returns the size (``from``, ``to``, ``fall`` and
    Carry's ``stand``), or None (not now). ``stand`` is Carry's stand body."""
    if not in_transport(env):
        return None
    task = env.task
    pos, orn = np.asarray(task._object_state[0], float), task._object_state[1]
    pick = pick_place(env)
    landing = _on_pick_place(env, draw, pick) if pick else _on_stand(env, draw, pos, orn)
    if landing is None:
        return None
    spot, yaw, support = landing
    to = spot + np.array([0.0, 0.0, _ABOVE])
    quat = quaternion_from_euler((0.0, 0.0, yaw))
    if task.sim.box_clearance((CUBE_SIZE,) * 3, to, env.robot.body, quat) < CUBE_CLEARANCE:
        return None
    size: dict[str, Any] = {"skipped": False, "from": [float(v) for v in pos],
                            "to": [float(v) for v in to], "fall": float(pos[2] - to[2])}
    if support is not None:
        task.sim.set_pose(stand, (support[0], support[1], support[2] - TABLE_DEPTH / 2))
        size["stand"] = list(support)
    task.sim.set_pose(task.object, tuple(to), quat)
    task.update()
    return size
