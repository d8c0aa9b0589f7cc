"""Analytic kinematics of PURL-II (``docs/papers/purl2.md`` §1-§3).

Conventions
-----------
* Platform pose ``q_m = (x, y, z, theta)``: yaw-axis position, lift height (height of the
  platform frame {1}), heading counter-clockwise from the world X axis.
* Arm configuration ``q_t = (q1, ..., q5)``: waist, shoulder elevation, elbow flexion
  (forearm elevation ``q2 - q3``), wrist flexion (approach elevation ``psi = q2 - q3 - q4``)
  and roll.
* Wheel rates ``(qdot_r, qdot_l)``; the right wheel is on the body -y side, so
  ``thetadot = r (qdot_r - qdot_l) / (2 l)`` (docs/papers/purl2.md §0).
* Jacobian rows are ``(v; omega)``.

Every function broadcasts over leading batch dimensions: ``q_t`` may have shape ``(5,)`` or
``(..., 5)``, and the results gain the same leading shape. Inputs are validated: a wrong
trailing dimension, a value that is not a real number, NaN, infinite or beyond
:data:`~purl_gym.parameters.COORDINATE_LIMIT` raises :class:`ValueError`.
"""

from __future__ import annotations

import math

import numpy as np

from purl_gym.parameters import COORDINATE_LIMIT, RobotParameters, get_parameters
from purl_gym.validation import real_array

__all__ = [
    "arm_forward_kinematics",
    "arm_inverse_kinematics",
    "arm_jacobian",
    "arm_position",
    "as_array",
    "ee_pose",
    "ee_position",
    "planar_arm_inverse_kinematics",
    "platform_jacobian",
    "platform_jacobian_pinv",
    "rotation_z",
    "twist_to_wheel_rates",
    "wheel_jacobian",
    "wheel_jacobian_pinv",
    "wheel_rate_jacobian",
    "wheel_rates_to_twist",
    "whole_body_jacobian",
    "wrap_angle",
]

ParamsLike = RobotParameters | str


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to ``[-pi, pi)``: a float for a float (the per-step path), else an array."""
    if isinstance(angle, float):
        return (angle + math.pi) % (2.0 * math.pi) - math.pi
    return (np.asarray(angle, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


def as_array(value: object, size: int | None, name: str) -> np.ndarray:
    """Convert ``value`` to a finite real float array whose last axis has ``size`` entries,
    every entry within :data:`~purl_gym.parameters.COORDINATE_LIMIT` (where float64 still
    resolves the robot's scale). ``size=None`` accepts any shape (scalars included).

    Raises
    ------
    ValueError
        If the trailing dimension is wrong or any entry is NaN, infinite or beyond the limit
        (:class:`~purl_gym.validation.InputTypeError`, a ``ValueError`` too, for entries that
        are not real numbers).
    """
    return real_array(value, name, size, COORDINATE_LIMIT,
                      "the coordinate limit, where float64 resolves the robot's scale")


def _matrix(shape: tuple[int, ...], rows: int, cols: int,
            entries: dict[tuple[int, int], np.ndarray | float]) -> np.ndarray:
    """A ``(*shape, rows, cols)`` array of zeros with the given entries filled in.

    Slice assignment into one preallocated array keeps single-configuration calls cheap;
    ``np.stack`` of many small arrays costs microseconds each.
    """
    out = np.zeros((*shape, rows, cols))
    for (i, j), value in entries.items():
        out[..., i, j] = value
    return out


def rotation_z(theta: np.ndarray | float) -> np.ndarray:
    """Rotation matrix about +z, shape ``(..., 3, 3)``."""
    theta = as_array(theta, None, "theta")
    c, s = np.cos(theta), np.sin(theta)
    return _matrix(theta.shape, 3, 3, {(0, 0): c, (0, 1): -s, (1, 0): s, (1, 1): c, (2, 2): 1.0})


# --------------------------------------------------------------------------- platform
def platform_jacobian(theta: np.ndarray | float) -> np.ndarray:
    """Pose-rate Jacobian ``J_p`` of eq. (2), ``(xdot, ydot, zdot, thetadot) = J_p (nu, nu_z, omega)``.

    Returns shape ``(..., 4, 3)``.
    """
    theta = as_array(theta, None, "theta")
    return _matrix(theta.shape, 4, 3, {(0, 0): np.cos(theta), (1, 0): np.sin(theta),
                                       (2, 1): 1.0, (3, 2): 1.0})


def platform_jacobian_pinv(theta: np.ndarray | float) -> np.ndarray:
    """Pseudo-inverse of eq. (4), ``(J^T J)^-1 J^T = J^T`` since J_p has orthonormal columns.

    Returns shape ``(..., 3, 4)``.
    """
    return np.swapaxes(platform_jacobian(theta), -1, -2)


def wheel_jacobian(theta: np.ndarray | float, params: ParamsLike = "purl2") -> np.ndarray:
    """Wheel Jacobian of eq. (10): ``(xdot, ydot, zdot, thetadot) = J (qdot_r, qdot_l, qdot_z)``.

    Returns shape ``(..., 4, 3)``.
    """
    p = get_parameters(params)
    theta = as_array(theta, None, "theta")
    r, l = p.wheel_radius, p.half_track
    c, s, k = r / 2 * np.cos(theta), r / 2 * np.sin(theta), r / (2 * l)
    return _matrix(theta.shape, 4, 3, {(0, 0): c, (0, 1): c, (1, 0): s, (1, 1): s, (2, 2): 1.0,
                                       (3, 0): k, (3, 1): -k})


def wheel_jacobian_pinv(theta: np.ndarray | float, params: ParamsLike = "purl2") -> np.ndarray:
    """Closed-form Moore-Penrose pseudo-inverse of the wheel Jacobian (10); shape ``(..., 3, 4)``."""
    p = get_parameters(params)
    theta = as_array(theta, None, "theta")
    r, l = p.wheel_radius, p.half_track
    c, s = np.cos(theta) / r, np.sin(theta) / r
    return _matrix(theta.shape, 3, 4, {(0, 0): c, (0, 1): s, (0, 3): l / r, (1, 0): c,
                                       (1, 1): s, (1, 3): -l / r, (2, 2): 1.0})


def wheel_rates_to_twist(
    qdot_r: np.ndarray | float, qdot_l: np.ndarray | float, params: ParamsLike = "purl2"
) -> tuple[np.ndarray, np.ndarray]:
    """Platform forward speed and yaw rate from wheel rates, eq. (26)."""
    p = get_parameters(params)
    qdot_r = as_array(qdot_r, None, "qdot_r")
    qdot_l = as_array(qdot_l, None, "qdot_l")
    nu = p.wheel_radius * (qdot_r + qdot_l) / 2  # (26a)
    omega = p.wheel_radius * (qdot_r - qdot_l) / (2 * p.half_track)  # (26b)
    return nu, omega


def twist_to_wheel_rates(
    nu: np.ndarray | float, omega: np.ndarray | float, params: ParamsLike = "purl2"
) -> tuple[np.ndarray, np.ndarray]:
    """Wheel rates ``(qdot_r, qdot_l)`` that realise ``(nu, omega)``, eq. (27c, d)."""
    p = get_parameters(params)
    nu = as_array(nu, None, "nu")
    omega = as_array(omega, None, "omega")
    qdot_r = (nu + omega * p.half_track) / p.wheel_radius
    qdot_l = (nu - omega * p.half_track) / p.wheel_radius
    return qdot_r, qdot_l


# --------------------------------------------------------------------------- arm
def _arm_terms(q: np.ndarray, p: RobotParameters) -> dict[str, np.ndarray]:
    q1, q2, q3, q4, q5 = np.moveaxis(q, -1, 0)
    psi3 = q2 - q3  # forearm elevation
    psi = psi3 - q4  # approach elevation
    r4, h4 = p.d5 * np.cos(psi), p.d5 * np.sin(psi)
    r3, h3 = p.a3 * np.cos(psi3) + r4, p.a3 * np.sin(psi3) + h4
    rho, h2 = p.a2 * np.cos(q2) + r3, p.a2 * np.sin(q2) + h3
    return {
        "c1": np.cos(q1), "s1": np.sin(q1), "c5": np.cos(q5), "s5": np.sin(q5),
        "cpsi": np.cos(psi), "spsi": np.sin(psi),
        "rho": rho, "h2": h2, "r3": r3, "h3": h3, "r4": r4, "h4": h4,
    }


def _arm_position(t: dict[str, np.ndarray], p: RobotParameters) -> np.ndarray:
    out = np.empty((*np.shape(t["rho"]), 3))
    out[..., 0] = t["rho"] * t["c1"]
    out[..., 1] = t["rho"] * t["s1"]
    out[..., 2] = p.d1 + t["h2"]
    return out


def arm_position(q_t: np.ndarray, params: ParamsLike = "purl2") -> np.ndarray:
    """Tool-point position in the platform frame {1}, eq. (12) corrected; shape ``(..., 3)``."""
    p = get_parameters(params)
    return _arm_position(_arm_terms(as_array(q_t, 5, "q_t"), p), p)





def arm_forward_kinematics(
    q_t: np.ndarray, params: ParamsLike = "purl2"
) -> tuple[np.ndarray, np.ndarray]:
    """Tool-frame pose in {1}: position ``(..., 3)`` and rotation ``(..., 3, 3)``; eq. (12) corrected.

    The rotation's columns are ``(s5 w - c5 l, c5 w + s5 l, u)`` with the approach axis
    ``u = (c1 cos psi, s1 cos psi, sin psi)``, the lateral axis ``l = (s1, -c1, 0)`` and
    ``w = (-c1 sin psi, -s1 sin psi, cos psi)`` (docs/papers/purl2.md §2.3).
    """
    p = get_parameters(params)
    t = _arm_terms(as_array(q_t, 5, "q_t"), p)
    c1, s1, c5, s5, cpsi, spsi = (t[k] for k in ("c1", "s1", "c5", "s5", "cpsi", "spsi"))
    w = (-c1 * spsi, -s1 * spsi, cpsi)
    lat = (s1, -c1, 0.0)
    u = (c1 * cpsi, s1 * cpsi, spsi)
    rot = np.empty((*np.shape(c1), 3, 3))
    for i in range(3):
        rot[..., i, 0] = s5 * w[i] - c5 * lat[i]
        rot[..., i, 1] = c5 * w[i] + s5 * lat[i]
        rot[..., i, 2] = u[i]
    return _arm_position(t, p), rot


def arm_jacobian(q_t: np.ndarray, params: ParamsLike = "purl2") -> np.ndarray:
    """Geometric Jacobian of the tool point in {1}, eq. (14) corrected; shape ``(..., 6, 5)``.

    Rows are ``(v; omega)``, columns ``q1..q5`` (docs/papers/purl2.md §2.4)::

        v:  (-rho s1, rho c1, 0)  (-h2 c1, -h2 s1, rho)  (h3 c1, h3 s1, -r3)  (h4 c1, h4 s1, -r4)  0
        w:  e_z                   l                      -l                   -l                   u
    """
    p = get_parameters(params)
    t = _arm_terms(as_array(q_t, 5, "q_t"), p)
    c1, s1, rho = t["c1"], t["s1"], t["rho"]
    return _matrix(np.shape(c1), 6, 5, {
        (0, 0): -rho * s1, (1, 0): rho * c1, (5, 0): 1.0,
        (0, 1): -t["h2"] * c1, (1, 1): -t["h2"] * s1, (2, 1): rho,
        (0, 2): t["h3"] * c1, (1, 2): t["h3"] * s1, (2, 2): -t["r3"],
        (0, 3): t["h4"] * c1, (1, 3): t["h4"] * s1, (2, 3): -t["r4"],
        (3, 1): s1, (4, 1): -c1, (3, 2): -s1, (4, 2): c1, (3, 3): -s1, (4, 3): c1,
        (3, 4): c1 * t["cpsi"], (4, 4): s1 * t["cpsi"], (5, 4): t["spsi"],
    })


def arm_inverse_kinematics(
    position: np.ndarray,
    params: ParamsLike = "purl2",
    approach_elevation: np.ndarray | float = 0.0,
    roll: np.ndarray | float = 0.0,
) -> np.ndarray:
    """Closed-form position IK of the arm (docs/papers/purl2.md §2.5), elbow-up branch (q3 >= 0).

    Parameters
    ----------
    position
        Tool-point position in the platform frame {1}, shape ``(..., 3)``.
    params
        Parameter set (name or :class:`~purl_gym.parameters.RobotParameters`).
    approach_elevation
        Desired approach elevation ``psi = q2 - q3 - q4`` (rad); 0 is horizontal,
        ``-pi/2`` points the tool straight down.
    roll
        Value of q5 (rad); it does not move the tool point.

    Returns
    -------
    numpy.ndarray
        ``q_t`` of shape ``(..., 5)``.

    Raises
    ------
    ValueError
        If the point is out of reach of the arm for the requested approach elevation, or the
        input is malformed. The message gives the distance and the arm's reach.
    """
    p = get_parameters(params)
    pos = as_array(position, 3, "position")
    psi = as_array(approach_elevation, None, "approach_elevation")
    q5 = as_array(roll, None, "roll")
    q1 = np.arctan2(pos[..., 1], pos[..., 0])
    q2, q3, q4, c3, wrist = planar_arm_inverse_kinematics(np.hypot(pos[..., 0], pos[..., 1]),
                                                          pos[..., 2], psi, p)
    if np.any(np.abs(c3) > 1 + 1e-12):
        dist = float(np.max(np.hypot(wrist[0], wrist[1])))
        raise ValueError(
            f"position out of reach of the arm: wrist-centre distance {dist:.4f} m from the "
            f"shoulder, reachable range [{abs(p.a2 - p.a3):.4f}, {p.a2 + p.a3:.4f}] m"
        )
    return np.stack(np.broadcast_arrays(q1, q2, q3, q4, q5), axis=-1)


def planar_arm_inverse_kinematics(
    radial: np.ndarray | float, height: np.ndarray | float, approach_elevation: np.ndarray | float,
    params: RobotParameters,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """The shoulder-elbow-wrist part of :func:`arm_inverse_kinematics` in the arm's plane.

    The tool point lies ``radial`` from the waist axis and ``height`` above frame {1}
    (broadcast against ``approach_elevation``). Returns ``(q2, q3, q4, cos q3, wrist)`` with
    ``wrist = (radial, height)`` of the wrist centre above the shoulder; the point is
    reachable where ``|cos q3| <= 1`` (outside, q2..q4 belong to the nearest reachable point).
    """
    p, psi = params, approach_elevation
    # Wrist centre: step back from the tool point along the approach axis.
    rho = radial - p.d5 * np.cos(psi)
    zz = height - p.d1 - p.d5 * np.sin(psi)
    c3 = (rho**2 + zz**2 - p.a2**2 - p.a3**2) / (2 * p.a2 * p.a3)
    q3 = np.arccos(np.clip(c3, -1.0, 1.0))
    q2 = np.arctan2(zz, rho) + np.arctan2(p.a3 * np.sin(q3), p.a2 + p.a3 * np.cos(q3))
    q4 = q2 - q3 - psi
    return q2, q3, q4, c3, (rho, zz)


# --------------------------------------------------------------------------- whole body
def ee_pose(
    q_m: np.ndarray, q_t: np.ndarray, params: ParamsLike = "purl2"
) -> tuple[np.ndarray, np.ndarray]:
    """World pose of the tool frame, eq. (16): ``p = X_m + Rz(theta) f(q_t)``, ``R = Rz(theta) R_t``."""
    q_m = as_array(q_m, 4, "q_m")
    pos_t, rot_t = arm_forward_kinematics(q_t, params)
    rz = rotation_z(q_m[..., 3])
    return q_m[..., :3] + (rz @ pos_t[..., None])[..., 0], rz @ rot_t


def ee_position(q_m: np.ndarray, q_t: np.ndarray, params: ParamsLike = "purl2") -> np.ndarray:
    """World position of the tool point, eq. (16); shape ``(..., 3)``."""
    q_m = as_array(q_m, 4, "q_m")
    f = arm_position(q_t, params)
    c, s = np.cos(q_m[..., 3]), np.sin(q_m[..., 3])
    out = np.empty((*np.broadcast_shapes(q_m.shape, (*f.shape[:-1], 4))[:-1], 3))
    out[..., 0] = q_m[..., 0] + c * f[..., 0] - s * f[..., 1]
    out[..., 1] = q_m[..., 1] + s * f[..., 0] + c * f[..., 1]
    out[..., 2] = q_m[..., 2] + f[..., 2]
    return out


def whole_body_jacobian(
    q_m: np.ndarray, q_t: np.ndarray, params: ParamsLike = "purl2"
) -> np.ndarray:
    """Pose-rate Jacobian of the tool frame, eqs. (17)-(18) corrected; shape ``(..., 6, 9)``.

    Columns ``(xdot, ydot, zdot, thetadot, qdot_1..qdot_5)``; rows ``(v; omega)``::

        J = [ I3 | e_z x (R f) | R J_v ]
            [ 0  | e_z         | R J_w ]
    """
    q_m = as_array(q_m, 4, "q_m")
    q_t = as_array(q_t, 5, "q_t")
    rz = rotation_z(q_m[..., 3])
    rf = (rz @ arm_position(q_t, params)[..., None])[..., 0]
    j_arm = arm_jacobian(q_t, params)
    batch = np.broadcast_shapes(q_m.shape[:-1], q_t.shape[:-1])
    jac = np.zeros((*batch, 6, 9))
    jac[..., 0, 0] = jac[..., 1, 1] = jac[..., 2, 2] = 1.0
    jac[..., 0, 3] = -rf[..., 1]  # e_z x (R f)
    jac[..., 1, 3] = rf[..., 0]
    jac[..., 5, 3] = 1.0
    jac[..., :3, 4:] = rz @ j_arm[..., :3, :]
    jac[..., 3:, 4:] = rz @ j_arm[..., 3:, :]
    return jac


def wheel_rate_jacobian(
    q_m: np.ndarray, q_t: np.ndarray, params: ParamsLike = "purl2"
) -> np.ndarray:
    """Wheel-rate Jacobian of the tool frame, shape ``(..., 6, 8)``.

    Columns ``(qdot_r, qdot_l, qdot_z, qdot_1..qdot_5)``: the pose columns of
    :func:`whole_body_jacobian` multiplied by the wheel Jacobian (10).
    """
    jac = whole_body_jacobian(q_m, q_t, params)
    jw = wheel_jacobian(np.asarray(q_m, float)[..., 3], params)
    return np.concatenate([jac[..., :4] @ jw, jac[..., 4:]], axis=-1)
