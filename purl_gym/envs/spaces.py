"""The observation layout of the environments: fields, meaning, bounds and spaces.

``observation`` is the robot's fields (PURL-II's 28 entries,
:mod:`purl_gym.robots.observation`) followed by the task's
(:attr:`~purl_gym.tasks.base.Task.object_fields`); goals are the task's goal vector. The
layout of the ``Purl*`` ids is public: :data:`OBSERVATION_FIELDS`, :func:`split_observation`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from gymnasium import spaces

from purl_gym.robots.observation import (
    ROBOT_FIELD_DESCRIPTIONS,
    ROBOT_OBSERVATION_FIELDS,
)
from purl_gym.robots.protocol import Robot
from purl_gym.tasks import TASKS
from purl_gym.tasks.base import Task

__all__ = ["FIELD_DESCRIPTIONS", "OBSERVATION_FIELDS", "ROBOT_OBSERVATION_FIELDS",
           "field_slices", "goal_bounds", "observation_bounds", "observation_fields",
           "observation_slices", "observation_space", "split_observation"]

OBSERVATION_FIELDS: dict[str, dict[str, int]] = {
    name: {**ROBOT_OBSERVATION_FIELDS, **task.object_fields} for name, task in TASKS.items()
}
"""Ordered layout of ``observation`` per task name (``reach``, ``carry``, ``pick_and_place``,
``navigate``) with PURL-II: field name -> number of entries."""

FIELD_DESCRIPTIONS: dict[str, str] = {
    **ROBOT_FIELD_DESCRIPTIONS,
    **{k: v for task in TASKS.values() for k, v in task.field_descriptions.items()},
}
"""Meaning and unit of every observation field."""

_Z_BOUNDS = (-5.0, 10.0)  # heights in position fields, as in the goals
_HEIGHT_FIELDS = ("ee_position", "object_position")


def observation_fields(robot: Robot | type[Robot], task: Task | type[Task]) -> dict[str, int]:
    """The ``observation`` layout of ``robot`` with ``task``: field name -> number of entries."""
    return {**robot.observation_fields, **task.object_fields}


def field_slices(fields: Mapping[str, int]) -> dict[str, slice]:
    """Slices of each field of the layout ``fields`` in the ``observation`` vector."""
    out, start = {}, 0
    for name, size in fields.items():
        out[name] = slice(start, start + size)
        start += size
    return out


def observation_slices(task: str) -> dict[str, slice]:
    """Slices of each field in the ``observation`` vector of the ``Purl*`` ids of ``task``."""
    try:
        fields = OBSERVATION_FIELDS[task]
    except KeyError:
        raise ValueError(f"unknown task {task!r}; expected one of {tuple(OBSERVATION_FIELDS)}") from None
    return field_slices(fields)


def split_observation(observation: np.ndarray | Mapping[str, np.ndarray], task: str
                      ) -> dict[str, np.ndarray]:
    """Split an ``observation`` vector (or the env's dict) into its named fields.

    Works on a batch too: fields are taken from the last axis.

    >>> fields = split_observation(obs, "carry")   # doctest: +SKIP
    >>> x, y = fields["platform_position"]; q = fields["arm_position"]
    """
    if isinstance(observation, Mapping):
        observation = observation["observation"]
    obs = np.asarray(observation)
    slices = observation_slices(task)
    size = sum(OBSERVATION_FIELDS[task].values())
    if obs.shape[-1] != size:
        raise ValueError(f"a {task} observation has {size} entries, got shape {obs.shape}")
    return {name: obs[..., s] for name, s in slices.items()}


def observation_bounds(robot: Robot | type[Robot], task: Task | type[Task]
                       ) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of ``observation`` (float32)."""
    bounds = {**robot.field_bounds, **task.field_bounds}
    low, high = [], []
    for name, size in observation_fields(robot, task).items():
        lo, hi = bounds[name]
        lows, highs = [lo] * size, [hi] * size
        if name in _HEIGHT_FIELDS:
            lows[2], highs[2] = _Z_BOUNDS
        low += lows
        high += highs
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


def goal_bounds(task: type[Task] | Task) -> tuple[np.ndarray, np.ndarray]:
    """Bounds of the task's goal vectors (float32)."""
    low, high = task.goal_bounds
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


def observation_space(robot: Robot | type[Robot], task: Task | type[Task]) -> spaces.Dict:
    """The goal-conditioned ``Dict(observation, achieved_goal, desired_goal)`` space of
    ``robot`` with ``task``."""
    low, high = observation_bounds(robot, task)
    g_low, g_high = goal_bounds(task)
    return spaces.Dict({
        "observation": spaces.Box(low, high, dtype=np.float32),
        "achieved_goal": spaces.Box(g_low, g_high, dtype=np.float32),
        "desired_goal": spaces.Box(g_low, g_high, dtype=np.float32),
    })
