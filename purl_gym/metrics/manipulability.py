"""Classical Jacobian measures, for contrast with the endogenous ones.

Yoshikawa's manipulability ``w = sqrt(det J J^T)`` and the condition number of ``J`` (the ratio
of its extreme singular values), for any Jacobian and for PURL-II's arm and whole body. For a
mobile manipulator the Jacobian is eq. (3) of the measures paper, ``J = [dk/dq G(q), dk/dx]``:
it is singular whenever the task space has more dimensions than the platform has controls plus
the arm has joints, and for the wheeled jack at every state, which is why the endogenous
measures exist.
"""

from __future__ import annotations

import functools

import numpy as np

from purl_gym.kinematics import (
    arm_jacobian,
    as_array,
    platform_jacobian,
    whole_body_jacobian,
)
from purl_gym.parameters import RobotParameters, get_parameters

__all__ = [
    "JACOBIAN_COLUMNS",
    "JACOBIAN_ROWS",
    "arm_manipulability",
    "condition_number",
    "inverse_condition_number",
    "manipulability",
    "max_arm_manipulability",
    "mobile_jacobian",
    "whole_body_manipulability",
]

JACOBIAN_ROWS = ("position", "pose")
JACOBIAN_COLUMNS = ("command", "pose-rate")


def _jacobian(jacobian: object) -> np.ndarray:
    j = np.asarray(jacobian, dtype=float)
    if j.ndim < 2 or 0 in j.shape[-2:]:
        raise ValueError(f"jacobian must have shape (..., r, n), got shape {j.shape}")
    if not np.all(np.isfinite(j)):
        raise ValueError("jacobian must be finite")
    return j


def manipulability(jacobian: object) -> np.ndarray:
    """Yoshikawa's manipulability ``sqrt(det J J^T)`` of ``J`` of shape ``(..., r, n)``.

    It is the product of the singular values, 0 when ``rank J < r`` (in particular whenever
    ``r > n``).
    """
    j = _jacobian(jacobian)
    if j.shape[-2] > j.shape[-1]:
        return np.zeros(j.shape[:-2])
    return np.prod(np.linalg.svd(j, compute_uv=False), axis=-1)


def inverse_condition_number(jacobian: object) -> np.ndarray:
    """``sigma_min / sigma_max`` of ``J`` in [0, 1]: 1 isotropic, 0 singular.

    This is ``sqrt(lambda_min / lambda_max)`` of ``J J^T``, the classical counterpart of the
    endogenous ``kappa`` (eq. 35). Rows beyond the rank (``r > n``) count as zero singular
    values.
    """
    j = _jacobian(jacobian)
    sv = np.linalg.svd(j, compute_uv=False)
    smallest = np.zeros(j.shape[:-2]) if j.shape[-2] > j.shape[-1] else sv[..., -1]
    return smallest / np.maximum(sv[..., 0], np.finfo(float).tiny)


def condition_number(jacobian: object) -> np.ndarray:
    """The 2-norm condition number ``sigma_max / sigma_min`` of ``J`` (inf when singular)."""
    inv = inverse_condition_number(jacobian)
    return np.where(inv > 0, 1 / np.maximum(inv, np.finfo(float).tiny), np.inf)


def _rows(jac: np.ndarray, rows: str) -> np.ndarray:
    if rows not in JACOBIAN_ROWS:
        raise ValueError(f"rows must be one of {JACOBIAN_ROWS}, got {rows!r}")
    return jac[..., :3, :] if rows == "position" else jac


def arm_manipulability(
    q_t: object, params: RobotParameters | str = "purl2", rows: str = "position"
) -> np.ndarray:
    """Manipulability of PURL-II's arm alone at joints ``q_t`` (shape ``(..., 5)``).

    ``rows="position"`` uses the 3x5 translational Jacobian of the tool point,
    ``rows="pose"`` the full 6x5 geometric Jacobian (0: five joints cannot span six dimensions).
    """
    return manipulability(_rows(arm_jacobian(q_t, params), rows))


def mobile_jacobian(
    q_m: object,
    q_t: object,
    params: RobotParameters | str = "purl2",
    rows: str = "position",
    columns: str = "command",
) -> np.ndarray:
    """PURL-II's whole-body Jacobian of the tool point.

    Parameters
    ----------
    q_m, q_t
        Platform pose ``(x, y, z, theta)`` and arm joints ``q1..q5``.
    params
        Parameter set.
    rows
        ``"position"`` (3 rows) or ``"pose"`` (6 rows, ``(v; omega)``).
    columns
        ``"command"``: eq. (3) of the measures paper, ``[dk/dq G(q), dk/dx]``, with columns the
        nominal controls ``(nu, omega, nu_z, qdot_1..qdot_5)`` (the platform's non-holonomic
        constraint built in); ``"pose-rate"``: the 9 columns ``(xdot, ydot, zdot, thetadot,
        qdot_1..qdot_5)``, which treat the platform as holonomic.
    """
    if columns not in JACOBIAN_COLUMNS:
        raise ValueError(f"columns must be one of {JACOBIAN_COLUMNS}, got {columns!r}")
    jac = whole_body_jacobian(q_m, q_t, params)
    if columns == "command":
        g = platform_jacobian(as_array(q_m, 4, "q_m")[..., 3])  # (x,y,z,theta) per (nu,nu_z,omega)
        platform = jac[..., :4] @ g[..., [0, 2, 1]]  # reorder to (nu, omega, nu_z)
        jac = np.concatenate([platform, jac[..., 4:]], axis=-1)
    return _rows(jac, rows)


def whole_body_manipulability(
    q_m: object,
    q_t: object,
    params: RobotParameters | str = "purl2",
    rows: str = "position",
    columns: str = "command",
) -> np.ndarray:
    """Manipulability ``sqrt(det J J^T)`` of :func:`mobile_jacobian`."""
    return manipulability(mobile_jacobian(q_m, q_t, params, rows, columns))


@functools.cache
def _max_arm_manipulability(params: RobotParameters) -> float:
    from scipy.optimize import minimize

    lower, upper = params.arm_limits
    grid = np.stack(np.meshgrid(*(np.linspace(lower[i], upper[i], 25) for i in (1, 2, 3)),
                                indexing="ij"), axis=-1).reshape(-1, 3)

    def joints(q234: np.ndarray) -> np.ndarray:
        q = np.zeros((*q234.shape[:-1], 5))
        q[..., 1:4] = q234
        return q

    values = arm_manipulability(joints(grid), params)
    best = grid[np.argmax(values)]
    res = minimize(lambda q: -float(arm_manipulability(joints(q), params)), best,
                   bounds=list(zip(lower[1:4], upper[1:4], strict=True)), method="L-BFGS-B")
    return max(float(values.max()), -float(res.fun))


def max_arm_manipulability(params: RobotParameters | str = "purl2") -> float:
    """The largest position manipulability of the arm within its joint limits (m^3).

    Found by a 25^3 grid over ``(q2, q3, q4)`` refined with L-BFGS-B (the waist and the roll
    do not change it); cached per parameter set. It is the scale of the ``manipulability``
    reward term.
    """
    return _max_arm_manipulability(get_parameters(params))
