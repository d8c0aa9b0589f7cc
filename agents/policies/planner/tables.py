"""Tables as axis-aligned squares, and whether the chassis or a corridor clears them."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from purl_gym.parameters import RobotParameters
from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Table", "chassis_half_width", "footprint_clear", "route_clear", "sampled_route_clear",
           "table_under"]


class Table(NamedTuple):
    """An axis-aligned square table (or the zone where one may stand): centre ``x, y``, half
    side and top height (m)."""

    x: float
    y: float
    half: float
    top: float


def table_under(cube: Sequence[float]) -> Table:
    """The table (or stand, of :data:`~purl_gym.tasks.base.TABLE_SIZE`) centred under a cube
    centred at ``cube`` that rests on its top."""
    return Table(cube[0], cube[1], TABLE_SIZE / 2, cube[2] - CUBE_SIZE / 2)


def chassis_half_width(params: RobotParameters) -> float:
    """Half the platform's width, the wheels (4 cm wide) included (m)."""
    return max(params.platform_size[1] / 2, params.half_track + 0.02)


def footprint_clear(pose: Sequence[float], params: RobotParameters, tables: Sequence[Table],
                    margin: float = TUNING.clearance) -> bool:
    """Whether the chassis at ``pose`` (wheels included) clears every table.

    Separating-axis test of the footprint rectangle (half length, half width including the
    wheels, plus ``margin``) against each square.

    Parameters
    ----------
    pose
        ``(x, y, theta)`` of the platform (or any sequence ending in ``theta``).
    params
        The robot parameters (the platform's size and track).
    tables
        The tables to clear.
    margin
        Margin around the footprint (m).
    """
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[-1])
    half = (params.platform_size[0] / 2 + margin, chassis_half_width(params) + margin)
    c, s = math.cos(theta), math.sin(theta)
    for tx, ty, t_half, _ in tables:
        dx, dy = tx - x, ty - y
        separated = False
        for ux, uy, r_own in ((c, s, half[0]), (-s, c, half[1])):  # the footprint's axes
            r_table = t_half * (abs(ux) + abs(uy))
            separated |= abs(dx * ux + dy * uy) > r_own + r_table
        for ux, uy in ((1.0, 0.0), (0.0, 1.0)):  # the table's axes
            r_own = half[0] * abs(c * ux + s * uy) + half[1] * abs(-s * ux + c * uy)
            separated |= abs(dx * ux + dy * uy) > r_own + t_half
        if not separated:
            return False
    return True


def route_clear(start: Sequence[float], end: Sequence[float], tables: Sequence[Table],
                half_width: float) -> bool:
    """Whether a corridor of ``half_width`` around the segment ``start -> end`` misses every
    table (checked every 2 cm along the segment).

    A pure function of its arguments, memoised: a table move built afresh at every step tests
    the same drives between its waypoints and staging points, and the same turns there, while
    the tables stand.

    Parameters
    ----------
    start, end
        The segment's ends (their first two entries, m); equal ends test a disc.
    tables
        The tables to miss.
    half_width
        Half the corridor's width (m).
    """
    return _route_clear((float(start[0]), float(start[1])), (float(end[0]), float(end[1])),
                        tuple(tables), float(half_width))


@functools.lru_cache(maxsize=4096)
def _route_clear(a: tuple[float, float], b: tuple[float, float], tables: tuple[Table, ...],
                 half_width: float) -> bool:
    """:func:`route_clear` with hashable arguments: each table that :func:`_apart` does not
    skip is decided by the segment's exact distance to it (:func:`_segment_distance`) where
    that settles what the sampled points show, else by the sampled points."""
    # the nearest sampled point lies at most half their spacing (at most 4 cm) from any point
    half_spacing = min(math.dist(a, b), 0.04) / 2
    for table in tables:
        if _apart(a, b, table, half_width):
            continue
        distance = _segment_distance(a, b, table)
        if distance > half_width + _APART_MARGIN:  # every sampled point lies farther
            continue
        if distance + half_spacing < half_width - _APART_MARGIN:  # (distances are 1-Lipschitz)
            return False
        if not sampled_route_clear(a, b, [table], half_width):
            return False
    return True


_APART_MARGIN = 1e-9
"""Extra separation (m) that :func:`_apart` and the exact distance ask for, far above the
rounding of the sampled points (which lie between the segment's ends to within a few ulp)."""


def _square_distance(point: tuple[float, float], table: Table) -> float:
    """Distance (m) from ``point`` to ``table``'s square (zero inside)."""
    return math.hypot(max(abs(point[0] - table.x) - table.half, 0.0),
                      max(abs(point[1] - table.y) - table.half, 0.0))


def _segment_distance(a: tuple[float, float], b: tuple[float, float], table: Table) -> float:
    """Distance (m) from the segment ``a -> b`` to ``table``'s square: zero where it crosses
    the square (Liang-Barsky clipping), else the least of its ends' distances to the square
    and the square's corners' distances to the segment."""
    t0, t1 = 0.0, 1.0
    for k, centre in enumerate((table.x, table.y)):
        d = b[k] - a[k]
        lo, hi = centre - table.half - a[k], centre + table.half - a[k]
        if d == 0.0:
            if not lo <= 0.0 <= hi:
                t0 = math.inf
        else:
            t0, t1 = max(t0, min(lo / d, hi / d)), min(t1, max(lo / d, hi / d))
    if t0 <= t1:
        return 0.0
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    best = min(_square_distance(a, table), _square_distance(b, table))
    for cx in (table.x - table.half, table.x + table.half):
        for cy in (table.y - table.half, table.y + table.half):
            t = 0.0 if length2 == 0.0 else min(max(((cx - a[0]) * dx + (cy - a[1]) * dy)
                                                   / length2, 0.0), 1.0)
            best = min(best, math.hypot(cx - a[0] - t * dx, cy - a[1] - t * dy))
    return best


def _apart(a: tuple[float, float], b: tuple[float, float], table: Table,
           half_width: float) -> bool:
    """Whether the segment ``a -> b`` lies more than ``half_width`` from ``table`` along one
    axis (its bounding box, grown by ``half_width``, misses the square): every point that
    :func:`sampled_route_clear` tests then lies outside the corridor, so the table is skipped
    without changing the answer."""
    gap = table.half + half_width + _APART_MARGIN
    return (min(a[0], b[0]) - table.x > gap or table.x - max(a[0], b[0]) > gap
            or min(a[1], b[1]) - table.y > gap or table.y - max(a[1], b[1]) > gap)


def sampled_route_clear(start: Sequence[float], end: Sequence[float], tables: Sequence[Table],
                        half_width: float) -> bool:
    """:func:`route_clear` by its definition, table by table: the distance of every point 2 cm
    apart along the segment to the table (the reference the tests hold
    :func:`route_clear`'s skip of far tables to)."""
    a, b = np.asarray(start, float)[:2], np.asarray(end, float)[:2]
    points = a + np.linspace(0.0, 1.0, max(2, int(np.linalg.norm(b - a) / 0.02) + 1))[:, None] * (b - a)
    for tx, ty, half, _ in tables:
        outside = np.maximum(np.abs(points - (tx, ty)) - half, 0.0)
        if np.min(np.hypot(outside[:, 0], outside[:, 1])) < half_width:
            return False
    return True
