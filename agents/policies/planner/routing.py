"""Where a table move may drive: clear straight lines, turns on the spot, detours, and the
straight legs through a route."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym.parameters import RobotParameters
from purl_gym.tasks.base import CUBE_SIZE
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.tables import Table, chassis_half_width, route_clear
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Leg", "Ways", "nearest_heading", "straight_legs"]

Leg = tuple[np.ndarray, np.ndarray, float, bool]
"""A straight leg: ``(from, to, heading, reverse)``."""


class Ways:
    """Where a table move may drive: the tables as zones, and corridor tests.

    The chassis sweeps a corridor of its half width (plus :attr:`PlannerTuning.clearance`)
    along a straight drive and a disc of its half diagonal in a turn on the spot. The arm,
    reaching out sideways, sweeps one of the arm's reach (``sweep``), which matters only for
    tables whose top lies above the tool and the cube (``high``); the tables the arm is already
    above at the start (the pick table after the grasp, ``above``) count as low while it keeps
    its posture, until the platform is out of their reach.

    Parameters
    ----------
    params
        The robot parameters.
    tables
        Known tables; the first is the one the tool works over, the others are obstacles.
    tool
        The move's tool-point goal (m).
    reach
        Sideways reach of the tool from the yaw axis (m).
    spread
        How far the first table's centre may lie from where ``tables`` puts it (m, per axis).
    m
        The measured state where the move starts.
    """

    def __init__(self, params: RobotParameters, tables: Sequence[Table], tool: np.ndarray,
                 reach: float, spread: float, m: Measured) -> None:
        p, clearance = params, TUNING.clearance
        self.tables = list(tables)
        self.chassis = chassis_half_width(p) + clearance
        self.diagonal = math.hypot(p.platform_size[0] / 2, chassis_half_width(p)) + clearance
        self.sweep = max(reach + CUBE_SIZE, chassis_half_width(p)) + clearance
        self.turn_width = max(self.sweep, self.diagonal)
        own, *others = self.tables
        self.zones = [own._replace(half=own.half + spread), *others]
        lowest = min(tool[2], m.ee[2]) - CUBE_SIZE / 2 - clearance
        held = m.ee[2] - CUBE_SIZE / 2 - clearance
        self.above = [t for t in others if lowest <= t.top < held
                      and not route_clear(m.pose, m.pose, [t], self.sweep)]
        self.low = [t for t in others if t.top < lowest or t in self.above] + self.zones[:1]
        self.high = [t for t in others if t not in self.low]
        self._lines: dict[tuple[float, ...], bool] = {}
        self._turns: dict[tuple[float, ...], bool] = {}
        self._from: dict[tuple[float, float], list[np.floating]] = {}

    def line(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight drive ``a -> b`` is clear (each drive tested once: the
        detours of every task posture share their waypoints and their start)."""
        key = (float(a[0]), float(a[1]), float(b[0]), float(b[1]))
        if key not in self._lines:
            self._lines[key] = (route_clear(a, b, self.low, self.chassis)
                                and route_clear(a, b, self.high, self.sweep))
        return self._lines[key]

    def turn(self, at: np.ndarray) -> bool:
        """Whether a turn on the spot at ``at`` is clear (each point tested once)."""
        key = (float(at[0]), float(at[1]))
        if key not in self._turns:
            self._turns[key] = (route_clear(at, at, self.low, self.diagonal)
                                and route_clear(at, at, self.high, self.turn_width))
        return self._turns[key]

    @functools.cached_property
    def waypoints(self) -> list[np.ndarray]:
        """The detours' waypoints: eight points on a circle round each table, far enough out
        for a turn on the spot."""
        points = []
        for tx, ty, half, _ in self.tables:
            radius = half * math.sqrt(2) + self.turn_width
            points += [np.array([tx + radius * math.cos(k * math.pi / 4),
                                 ty + radius * math.sin(k * math.pi / 4)]) for k in range(8)]
        return points

    def route(self, start: np.ndarray, end: np.ndarray) -> list[np.ndarray] | None:
        """The straight line ``start -> end`` if it is clear, else the shortest clear detour
        through one of the :attr:`waypoints` (the first of equally short ones), else
        ``None``."""
        if self.line(start, end):
            return [end]
        key = (float(start[0]), float(start[1]))
        if key not in self._from:  # the routes to every staging pose share their start
            self._from[key] = [np.linalg.norm(w - start) for w in self.waypoints]
        totals = [float(first + np.linalg.norm(end - w))
                  for first, w in zip(self._from[key], self.waypoints, strict=True)]
        for i in sorted(range(len(totals)), key=totals.__getitem__):  # stable: ties keep order
            w = self.waypoints[i]
            if self.turn(w) and self.line(start, w) and self.line(w, end):
                return [w, end]
        return None


def straight_legs(pose: np.ndarray, route: Sequence[np.ndarray]) -> list[Leg]:
    """Straight legs through ``route`` from ``pose``: ``(from, to, heading, reverse)`` each.

    A leg whose end lies behind the heading the platform has at its start is driven backwards
    (heading opposite to its bearing), so no turn on the spot exceeds a quarter turn.
    """
    legs, at, heading = [], np.asarray(pose[:2], float), float(pose[3])
    for point in route:
        if math.dist(at, point) > 0.1:
            bearing = math.atan2(point[1] - at[1], point[0] - at[0])
            reverse = abs(float(wrap_angle(bearing - heading))) > math.pi / 2
            heading = nearest_heading(bearing + math.pi if reverse else bearing, heading)
            legs.append((at, np.asarray(point, float), heading, reverse))
        at = np.asarray(point, float)
    return legs


def nearest_heading(theta: float, reference: float) -> float:
    """``theta`` shifted by whole turns to lie within half a turn of ``reference``."""
    return float(reference + wrap_angle(theta - reference))
