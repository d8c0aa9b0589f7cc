"""Rendering: where the camera of a frame looks, and the real-time pace of the GUI."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.sim import Camera

__all__ = ["CAMERAS", "MAX_FRAME_SIZE", "CameraRig", "RealTimePacer"]

CAMERAS = ("fixed", "follow")
MAX_FRAME_SIZE = 8192
"""Largest frame width or height (pixels): a larger frame would not fit a GPU texture."""
_CAMERA_ARGUMENTS = {"distance", "yaw", "pitch", "target", "follow", "fov"}


def _number(value: Any) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool) \
        and bool(np.isfinite(value))


def _check_camera(camera: Mapping[str, Any]) -> None:
    """Refuse a camera dict with unknown keys or values of the wrong kind, naming them."""
    unknown = set(camera) - _CAMERA_ARGUMENTS
    if unknown:
        raise ValueError(f"unknown camera arguments {sorted(map(str, unknown))}; allowed: "
                         f"{sorted(_CAMERA_ARGUMENTS)}")
    for key in ("distance", "yaw", "pitch", "fov"):
        if key in camera and not _number(camera[key]):
            raise ValueError(f"camera[{key!r}] must be a finite number, got {camera[key]!r}")
    if not (camera.get("distance", 1.0) > 0 and 0 < camera.get("fov", 50.0) < 180):
        raise ValueError(f"camera distance must be > 0 and fov in (0, 180) deg, got {camera!r}")
    target = camera.get("target", (0.0, 0.0, 0.0))
    if isinstance(target, str | bytes) or not (np.ndim(target) == 1 and len(target) == 3
                                               and all(_number(v) for v in target)):
        raise ValueError(f"camera['target'] must be 3 finite numbers, got {target!r}")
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
        if not all(isinstance(v, int) and not isinstance(v, bool) and 0 < v <= MAX_FRAME_SIZE
                   for v in (width, height)):
            raise ValueError(f"render_width and render_height must be ints in [1, {MAX_FRAME_SIZE}], "
                             f"got {width!r}, {height!r}")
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
