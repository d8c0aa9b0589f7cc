"""The state a policy step works from, read from the public observation."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from purl_gym.envs import split_observation

__all__ = ["Measured", "measure"]


@dataclass(frozen=True)
class Measured:
    """The state a policy step works from, read from one (unbatched) observation.

    Attributes
    ----------
    pose
        Platform ``(x, y, z, theta)``: yaw-axis position, lift height, heading.
    arm
        ``q1..q5`` (rad).
    speed, yaw_rate
        Forward speed ``nu`` (m/s) and yaw rate ``omega`` (rad/s) of the platform.
    gripper
        Finger opening (m).
    ee
        Tool point in the world (m).
    goal
        ``desired_goal``.
    cube, cube_yaw, cube_offset
        Cube centre, its yaw about the vertical (rad) and cube minus tool point (m); ``None``
        in tasks without the cube.
    lift_rate
        Lift speed (m/s), positive upwards.
    """

    pose: np.ndarray
    arm: np.ndarray
    speed: float
    yaw_rate: float
    gripper: float
    ee: np.ndarray
    goal: np.ndarray
    cube: np.ndarray | None = None
    cube_yaw: float | None = None
    cube_offset: np.ndarray | None = None
    lift_rate: float = 0.0

    @property
    def elevation(self) -> float:
        """Approach elevation ``psi = q2 - q3 - q4`` (rad)."""
        return float(self.arm[1] - self.arm[2] - self.arm[3])


def measure(observation: Mapping[str, np.ndarray], task: str) -> Measured:
    """Read a :class:`Measured` state from one observation dict of ``task``.

    Parameters
    ----------
    observation
        The env's dict observation (``observation``, ``desired_goal``), unbatched.
    task
        The task name (``reach``, ``navigate``, ``carry``, ``pick_and_place``).

    Returns
    -------
    Measured
        The platform, arm, gripper and (where the task has one) cube state.

    Raises
    ------
    ValueError
        On an unknown task, a missing key or an observation of the wrong size.
    """
    try:
        goal = np.asarray(observation["desired_goal"], dtype=float)
        f = split_observation(observation["observation"], task)
    except KeyError as exc:
        raise ValueError(f"the observation must be the env's dict with 'observation' and "
                         f"'desired_goal', missing {exc.args[0]!r}") from None
    c, s = (float(v) for v in f["heading_cos_sin"])
    (x, y), z = (float(v) for v in f["platform_position"]), float(f["lift_height"][0])
    kw: dict[str, Any] = {}
    if "object_position" in f:
        qx, qy, qz, qw = (float(v) for v in f["object_orientation"])
        kw = {"cube": f["object_position"].astype(float),
              "cube_yaw": math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)),
              "cube_offset": f["object_relative_position"].astype(float)}
    return Measured(pose=np.array([x, y, z, math.atan2(s, c)]),
                    arm=f["arm_position"].astype(float), speed=float(f["platform_velocity"][0]),
                    yaw_rate=float(f["platform_velocity"][2]),
                    lift_rate=float(f["platform_velocity"][1]),
                    gripper=float(f["gripper_opening"][0]),
                    ee=f["ee_position"].astype(float), goal=goal, **kw)
