"""Rendering: where the camera of a frame looks, and the real-time pace of the GUI."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.sim import Camera
from purl_gym.validation import whole_number

__all__ = ["CAMERAS", "MAX_FRAME_SIZE", "CameraRig", "RealTimePacer"]

CAMERAS = ("fixed", "follow")
MAX_FRAME_SIZE = 8192
"""Largest frame width or height (pixels): a larger frame would not fit a GPU texture."""
_CAMERA_ARGUMENTS = {"distance", "yaw", "pitch", "target", "follow", "fov"}


def _check_camera(camera: Mapping[str, Any]) -> None:
    """Refuse a camera dict with unknown keys or a ``follow`` that is no flag, naming them
    (:class:`~purl_gym.sim.Camera` checks the numbers)."""
    unknown = set(camera) - _CAMERA_ARGUMENTS
    if unknown:
        raise ValueError(f"unknown camera arguments {sorted(map(str, unknown))}; allowed: "
                         f"{sorted(_CAMERA_ARGUMENTS)}")
    if not isinstance(camera.get("follow", False), bool):
        raise ValueError(f"camera['follow'] must be True or False, got {camera['follow']!r}")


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
        for name, value in (("render_width", width), ("render_height", height)):
            whole_number(value, name, 1, MAX_FRAME_SIZE, "pixels; a GPU texture's largest side")
        if isinstance(camera, Mapping):
            _check_camera(camera)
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
