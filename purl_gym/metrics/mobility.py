"""PURL-II platform mobility, eq. (28), and the mobility-derived planner weights, eq. (30).

``docs/papers/purl2.md`` §4.3 and §5.
"""

from __future__ import annotations

import numpy as np

from purl_gym.kinematics import as_array
from purl_gym.parameters import RobotParameters, get_parameters

__all__ = ["mobility_weights", "normalized_mobility", "platform_mobility"]


def platform_mobility(
    omega: np.ndarray | float, params: RobotParameters | str = "purl2"
) -> np.ndarray:
    """Forward speed reachable with a unit wheel input at yaw rate ``omega``, eq. (28).

    ``nu(omega) = r sqrt(1/2 - omega^2 l^2 / r^2)`` for a wheel-rate input of unit 2-norm,
    ``qdot_l^2 + qdot_r^2 = 1``. Yaw rates beyond ``r / (sqrt(2) l)`` are infeasible for a
    unit input and give 0.
    """
    p = get_parameters(params)
    omega = as_array(omega, None, "omega")
    r, l = p.wheel_radius, p.half_track
    return r * np.sqrt(np.maximum(0.5 - (omega * l / r) ** 2, 0.0))  # (28)


def normalized_mobility(
    omega: np.ndarray | float, params: RobotParameters | str = "purl2"
) -> np.ndarray:
    """Dimensionless mobility ``nu(omega) / nu_max`` in [0, 1], ``nu_max = r / sqrt(2)``."""
    p = get_parameters(params)
    return platform_mobility(omega, p) * np.sqrt(2.0) / p.wheel_radius


def mobility_weights(
    platform_pose: np.ndarray,
    goal: np.ndarray,
    ee_height: float,
    omega: float = 0.0,
    params: RobotParameters | str = "purl2",
    k1: float = 1.0,
    eps: float = 0.1,
    eps_z: float = 1e-2,
    distance: str = "distance",
) -> np.ndarray:
    """Mobile weights ``W_m = diag(w_x, w_y, w_z, w_theta)`` of eq. (30) as read in docs/papers/purl2.md §4.3.

    ``w_x = 1 / (max(0, nu_hat cos(phi) cos(alpha)) + e)``,
    ``w_y = 1 / (max(0, nu_hat sin(phi) sin(alpha)) + e)``,
    ``w_z = k1 / ((z_d - z_EE)^2 + eps_z)``, ``w_theta = 1``,
    with ``phi`` the platform heading, ``alpha`` the world bearing of the goal seen from the
    platform, ``nu_hat`` the normalised mobility at yaw rate ``omega`` and ``e`` the
    platform-goal distance floored at ``eps`` (``distance="distance"``) or ``eps`` itself
    (``distance="epsilon"``).

    Parameters
    ----------
    platform_pose
        ``(x, y, z, theta)`` of the platform where planning starts.
    goal
        Goal point ``(x_d, y_d, z_d)``.
    ee_height
        Current end-effector height ``z_EE``.

    Returns
    -------
    numpy.ndarray
        The diagonal ``(w_x, w_y, w_z, w_theta)``, shape ``(4,)``.
    """
    pose = as_array(platform_pose, 4, "platform_pose")
    goal = as_array(goal, 3, "goal")
    if distance not in ("distance", "epsilon"):
        raise ValueError(f"distance must be 'distance' or 'epsilon', got {distance!r}")
    if eps <= 0 or eps_z <= 0 or k1 <= 0:
        raise ValueError("k1, eps and eps_z must be positive")
    phi = pose[3]
    alpha = np.arctan2(goal[1] - pose[1], goal[0] - pose[0])
    nu_hat = float(normalized_mobility(omega, params))
    e = max(float(np.hypot(goal[0] - pose[0], goal[1] - pose[1])), eps) if distance == "distance" \
        else eps
    w_x = 1.0 / (max(0.0, nu_hat * np.cos(phi) * np.cos(alpha)) + e)  # (30)
    w_y = 1.0 / (max(0.0, nu_hat * np.sin(phi) * np.sin(alpha)) + e)
    w_z = k1 / ((goal[2] - float(ee_height)) ** 2 + eps_z)
    return np.array([w_x, w_y, w_z, 1.0])
