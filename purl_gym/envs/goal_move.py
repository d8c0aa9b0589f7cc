"""The ``goal-move`` disturbance: mid-episode the goal moves to another reachable one.

Reach and Navigate: a goal drawn as the task draws its goals for an episode's start (a drawn
episode moved to start where this one started: their goals are reachable by construction
wherever the start is).

Carry and PickAndPlace: the target moves to another placement the task's own sampler draws
(:meth:`~purl_gym.tasks.base.ObjectTask.draw_target`: 1-3 m, PickAndPlace 1-2.5 m, from the
platform's start, a stand top 0.4-0.95 m high, reachable by the analytic IK) at least 0.8 m
from the old target, from where the cube started and from where it is; its stand and marker
move with it. A draw whose stand would come within :data:`CLEARANCE` of the robot or the cube
is drawn again (up to :data:`TRIES` draws). The move is skipped (``skipped``, the goal
unchanged) when the cube already rests on the target's stand, or when no draw clears.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from purl_gym.tasks.base import CUBE_SIZE, TABLE_DEPTH, TABLE_SIZE, support_under

__all__ = ["CLEARANCE", "TRIES", "move_goal"]

CLEARANCE = 0.05
"""Least distance of a moved target's stand from the robot and the cube (m)."""
TRIES = 20
"""Draws of a moved target before the move is skipped."""


def _set_goal(env: Any, goal: np.ndarray) -> None:
    """Give the task the goal ``goal`` (its marker and stand moved there) and the env's
    ``desired_goal`` with it."""
    env.task.move_goal(goal)
    env._desired = np.clip(goal, env._goal_low, env._goal_high).astype(np.float32)


def _rests_on_target(cube: np.ndarray, goal: np.ndarray) -> bool:
    """Whether the cube lies on the target's stand (over its top, not above the target)."""
    reach = TABLE_SIZE / 2 + CUBE_SIZE / 2
    return abs(cube[0] - goal[0]) <= reach and abs(cube[1] - goal[1]) <= reach \
        and cube[2] <= goal[2] + 0.01


def _move_target(env: Any, rng: np.random.Generator) -> dict[str, Any]:
    """Carry's and PickAndPlace's move (module docstring)."""
    task, episode = env.task, env._episode
    old = task.goal.copy()
    cube = np.asarray(task._object_state[0], float)
    record = {"skipped": True, "goal": [float(v) for v in old]}
    if _rests_on_target(cube, old):
        return record
    avoid = [old, cube]
    if episode.object_pose is not None:
        avoid.append(np.asarray(episode.object_pose[0], float))
    size = (TABLE_SIZE, TABLE_SIZE, TABLE_DEPTH)
    for _ in range(TRIES):
        target = task.draw_target(rng, episode.platform_pose, avoid)
        x, y, top = support_under(target)
        column = (x, y, top - TABLE_DEPTH / 2)
        if min(task.sim.box_clearance(size, column, body) for body in
               (env.robot.body, task.object)) >= CLEARANCE:
            _set_goal(env, target)
            return {"skipped": False, "goal": [float(v) for v in target]}
    return record


def move_goal(env: Any, rng: np.random.Generator) -> dict[str, Any]:
    """Move the goal of ``env`` (a :class:`~purl_gym.envs.PurlEnv` between steps), drawing
    from ``rng``; returns the size: the new ``goal`` (and ``skipped`` in the object tasks)."""
    if env.task.has_object:
        return _move_target(env, rng)
    drawn = env.task.sample_episode(rng)
    goal = np.asarray(drawn.goal, float)
    goal[:2] += env._episode.platform_pose[:2] - drawn.platform_pose[:2]
    _set_goal(env, goal)
    return {"goal": [float(v) for v in goal]}
