"""Task postures beside a table: the tool reaching sideways, pointing down, fingers square to
the cube."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from purl_gym.kinematics import arm_inverse_kinematics, arm_position
from purl_gym.parameters import RobotParameters
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["finger_roll", "side_posture", "task_posture"]


def side_posture(tool: Sequence[float], side: int, params: RobotParameters, reach: float,
                 roll: float = 0.0, low: float | None = None, elevation: float = TUNING.top_down
                 ) -> tuple[float, np.ndarray] | None:
    """Lift height and arm that put the tool point at ``tool``'s height, ``reach`` m to the
    platform's left (``side = 1``) or right (``-1``), with the approach elevation
    ``elevation`` (default: pointing down); ``None`` if out of limits.

    The lift puts the wrist centre level with the shoulder, halfway between ``tool``'s height
    and the lowest tool height ``low`` the posture will be lowered to (default: ``tool``'s),
    where its range allows; the reach is shortened so that the arm stays within
    :attr:`PlannerTuning.stretch` of its stretched length over that height range.
    """
    p = params
    low = tool[2] if low is None else low
    up, out = -p.d5 * math.sin(elevation), p.d5 * math.cos(elevation)  # tool -> wrist centre
    lift = float(np.clip(0.5 * (low + tool[2]) + up - p.d1, *p.lift_range))
    rise = max(abs(z + up - p.d1 - lift) for z in (low, tool[2]))  # wrist to shoulder height
    longest = (TUNING.stretch * (p.a2 + p.a3)) ** 2 - rise**2
    if longest <= 0:
        return None
    rho = min(reach, math.sqrt(longest) + out)
    try:
        arm = arm_inverse_kinematics((0.0, side * rho, tool[2] - lift), p, elevation, roll)
    except ValueError:
        return None
    lo, hi = p.arm_limits
    if np.any(arm < lo) or np.any(arm > hi):
        return None
    return lift, arm


def task_posture(height: float, side: int, params: RobotParameters, reach: float, roll: float,
                 low: float | None, elevations: Sequence[float]
                 ) -> tuple[float, np.ndarray, float] | None:
    """Lift, arm and approach elevation of the :func:`side_posture` for a tool point at
    ``height`` with the first of ``elevations`` whose tool reaches ``reach`` from the yaw axis,
    else the last; ``None`` where the arm cannot take it.

    A side posture reads the tool point's height alone, and the roll ``q5`` moves neither the
    tool point nor the other joints: a table move builds the same postures at every step
    while its goal stands, so their ``q1..q4`` and lift are computed once (a pure function of
    the other arguments, memoised) and the roll, checked against its limits, completes the
    arm (a fresh array).
    """
    lo, hi = params.arm_limits
    if not lo[4] <= roll <= hi[4]:
        return None
    found = _task_posture(float(height), int(side), params, float(reach),
                          None if low is None else float(low), tuple(map(float, elevations)))
    return None if found is None else (found[0], np.array([*found[1], roll]), found[2])


@functools.lru_cache(maxsize=1024)
def _task_posture(height: float, side: int, params: RobotParameters, reach: float,
                  low: float | None, elevations: tuple[float, ...]
                  ) -> tuple[float, tuple[float, ...], float] | None:
    """:func:`task_posture` with hashable arguments and ``q1..q4`` for a result, at the
    middle of the roll's range."""
    lo, hi = params.arm_limits
    roll = 0.5 * (lo[4] + hi[4])
    for elevation in elevations:
        posture = side_posture((0.0, 0.0, height), side, params, reach, roll, low, elevation)
        if posture is not None and \
                math.hypot(*arm_position(posture[1], params)[:2]) >= reach - 1e-6:
            break
    return None if posture is None else (posture[0], tuple(posture[1][:4]), elevation)


def finger_roll(beta: float, yaw: float) -> float:
    """Roll ``q5`` that closes the fingers on two faces of a cube of yaw ``yaw`` (rad), for a
    top-down tool whose arm points at world angle ``beta = theta + q1``.

    The fingers slide along the tool's x axis, at world angle ``beta - q5 + pi/2`` (docs/papers/purl2.md §2.3
    with ``psi = -pi/2``); the faces' normals lie at ``yaw + k pi/2``.
    """
    quarter = math.pi / 2
    return float((beta + quarter - yaw + quarter / 2) % quarter - quarter / 2)
