"""The physics-failure watchdog: when the simulated world is no longer valid.

A failure terminates the episode (``info["physics_failure"]``) with a reason string; the
task adds its own (the cube through the floor or out of the world).
"""

from __future__ import annotations

import math

import numpy as np

from purl_gym.robots.state import RobotState

__all__ = ["TIPPED", "robot_failure"]

TIPPED = math.cos(math.radians(45.0))
"""Chassis up-axis z below this: tipped over."""


def robot_failure(raw: np.ndarray, state: RobotState, wheeled: bool) -> str | None:
    """Why the robot's state is invalid, or ``None``.

    ``raw`` is the observation before noise and clipping, which holds every robot (and cube)
    state value, so one pass checks them all; ``wheeled`` adds the floating chassis's checks.
    """
    square = float(raw @ raw)  # NaN or inf in any entry, or a huge one, shows here
    if not math.isfinite(square) or square > 1e6:
        if not np.all(np.isfinite(raw)):
            return "state_not_finite"
        if np.max(np.abs(raw)) > 1e3:
            return "state_exploded"
    if wheeled:
        if state.base_height < -0.05:
            return "robot_below_floor"
        if state.base_height > 0.5:
            return "robot_left_floor"
        if state.base_up < TIPPED:
            return "robot_tipped_over"
    return None
