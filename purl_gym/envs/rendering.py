"""Rendering: where the camera of a frame looks, and the real-time pace of the GUI."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.sim import Camera

__all__ = ["CAMERAS", "CameraRig", "RealTimePacer"]

CAMERAS = ("fixed", "follow")
_CAMERA_ARGUMENTS = {"distance", "yaw", "pitch", "target", "follow", "fov"}


class CameraRig:
    """Where the camera of ``render`` looks.

    Parameters
    ----------
    camera
        ``"fixed"`` (frames the start and the goal of each episode), ``"follow"`` (looks at
        the platform wherever it goes) or a dict of :class:`~purl_gym.sim.Camera` arguments.
    width, height
        Frame size (pixels).
    """

    def __init__(self, camera: str | Mapping[str, Any], width: int, height: int) -> None:
        if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
            raise ValueError(f"render_width and render_height must be positive ints, got "
                             f"{width!r}, {height!r}")
        if isinstance(camera, Mapping):
            unknown = set(camera) - _CAMERA_ARGUMENTS
            if unknown:
                raise ValueError(f"unknown camera arguments {sorted(unknown)}; allowed: "
                                 f"{sorted(_CAMERA_ARGUMENTS)}")
            self.mode = "custom"
            self.camera = Camera(**camera, width=width, height=height)
        elif camera in CAMERAS:
            self.mode = camera
            self.camera = Camera(width=width, height=height, follow=camera == "follow")
        else:
            raise ValueError(f"camera must be one of {CAMERAS} or a dict of Camera arguments, "
                             f"got {camera!r}")
        self.framed = False

    def aim(self, platform_xy: Sequence[float], start_xy: Sequence[float],
            goal_xy: Sequence[float]) -> Camera:
        """Update the camera for a frame and return it (``framed = False`` re-frames it)."""
        cam = self.camera
        if cam.follow:
            cam.target = np.array([platform_xy[0], platform_xy[1], 0.6])
            if self.mode == "follow":
                cam.distance, cam.pitch = 2.6, -25.0
        elif self.mode == "fixed" and not self.framed:
            start = np.asarray(start_xy, dtype=float)
            goal = np.asarray(goal_xy, dtype=float)
            cam.target = np.array([*(start + goal) / 2, 0.5])
            cam.distance = 2.2 + 0.9 * float(np.linalg.norm(goal - start))
            self.framed = True
        return cam


class RealTimePacer:
    """Sleeps so that frames of the GUI (``render_mode="human"``) come at most every ``period`` s."""

    def __init__(self, period: float) -> None:
        self.period = period
        self._next: float | None = None

    def wait(self) -> None:
        """Block until the next frame is due."""
        now = time.perf_counter()
        due = now if self._next is None else self._next
        if due > now:
            time.sleep(due - now)
        self._next = max(now, due) + self.period
