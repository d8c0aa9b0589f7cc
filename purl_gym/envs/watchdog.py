"""The physics-failure watchdog: when the simulated world is no longer valid.

A failure terminates the episode (``info["physics_failure"]``) with a reason string: a state
value that is not finite or has exploded (:func:`state_failure`), then the robot's own
(:meth:`~purl_gym.robots.protocol.Robot.failure`: PURL-II's chassis tipped over or off the
floor) and the task's (the cube through the floor or out of the world).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["state_failure"]


def state_failure(raw: np.ndarray) -> str | None:
    """``"state_not_finite"`` or ``"state_exploded"`` when ``raw`` shows it, else ``None``.

    ``raw`` is the observation before noise and clipping, which holds every robot (and cube)
    state value, so one pass checks them all.
    """
    square = float(raw @ raw)  # NaN or inf in any entry, or a huge one, shows here
    if not math.isfinite(square) or square > 1e6:
        if not np.all(np.isfinite(raw)):
            return "state_not_finite"
        if np.max(np.abs(raw)) > 1e3:
            return "state_exploded"
    return None
