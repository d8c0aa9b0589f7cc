"""Lyapunov posture controller of the PURL-II platform, eqs. (31)-(36) (Aicardi et al., 1995).

``docs/papers/purl2.md`` §6. The robot pose ``(x, y, phi)`` is expressed in the frame of
the goal pose ``(x_g, y_g, theta_g)``: ``(dx, dy) = Rz(-theta_g) (x - x_g, y - y_g)`` and the
relative heading ``phi - theta_g``. Then

* ``e = sqrt(dx^2 + dy^2)``: distance error;
* ``theta = atan2(-dy, -dx)``: direction of the robot-to-goal vector in the goal frame;
* ``alpha = wrap(theta - (phi - theta_g))`` in ``[-pi, pi)``: heading to line of sight.

Open loop (31): ``edot = -nu cos(alpha)``, ``alphadot = -omega + nu sin(alpha) / e``,
``thetadot = nu sin(alpha) / e``. With ``V = lambda e^2 / 2 + (alpha^2 + h theta^2) / 2`` (32)
the law (35)

``nu = gamma e cos(alpha)``,
``omega = k alpha + gamma cos(alpha) sinc(alpha) (alpha + h theta)``

gives ``Vdot = -lambda gamma cos(alpha)^2 e^2 - k alpha^2 <= 0`` (36). Wheel saturation is
handled by scaling ``(nu, omega)`` together, which scales ``Vdot`` by the same positive factor.

:class:`PostureRegulator` is the law as a sampled controller on measured poses: it adds the
terminal region a real platform needs, because ``alpha`` and ``theta`` are undefined at
``e = 0`` and measurement noise of a millimetre makes them jump once ``e`` is that small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from purl_gym.kinematics import as_array, twist_to_wheel_rates, wrap_angle
from purl_gym.parameters import RobotParameters, get_parameters

__all__ = [
    "BRISK_GAINS",
    "FAST_GAINS",
    "RECOMMENDED_GAINS",
    "PostureCommand",
    "PostureGains",
    "PostureRegulator",
    "PostureRun",
    "closed_loop_step",
    "integrate_unicycle",
    "lyapunov",
    "lyapunov_rate",
    "posture_control",
    "posture_controller",
    "posture_errors",
    "saturate_twist",
    "simulate_posture",
]


@dataclass(frozen=True)
class PostureGains:
    """Gains of the law (35) and the weight ``lambda`` of the Lyapunov function (32).

    Near the goal ``(alpha, theta)`` obey ``s^2 + k s + gamma^2 h = 0`` and ``e`` decays at the
    rate ``gamma``. ``lambda`` does not enter the law; it only weights ``e`` in ``V``.
    """

    gamma: float = 1.0
    k: float = 3.0
    h: float = 2.0
    lam: float = 1.0

    def __post_init__(self) -> None:
        values = (self.gamma, self.k, self.h, self.lam)
        if not all(math.isfinite(v) and v > 0 for v in values):
            raise ValueError(f"gains gamma, k, h, lam must be positive and finite, got {values}")


RECOMMENDED_GAINS = PostureGains(1.0, 3.0, 2.0)
"""``(gamma, k, h) = (1, 3, 2)``: poles -1 and -2 (docs/papers/purl2.md §6)."""
FAST_GAINS = PostureGains(3.0, 6.0, 1.0)
"""``(gamma, k, h) = (3, 6, 1)``: critically damped at -3."""
BRISK_GAINS = PostureGains(3.0, 9.0, 2.0)
"""``(gamma, k, h) = (3, 9, 2)``: the recommended gains three times as fast (poles -3 and -6,
``e`` at rate 3). Unlike :data:`FAST_GAINS`, whose double pole equals the rate of ``e``, the
heading errors still settle no slower than ``e``, so the pose does not arrive before the
heading."""


def _planar(pose: object, name: str) -> np.ndarray:
    """``(x, y, phi)`` from a pose given as ``(x, y, phi)`` or ``(x, y, z, phi)``."""
    arr = as_array(pose, None, name)
    if arr.ndim == 0 or arr.shape[-1] not in (3, 4):
        raise ValueError(f"{name} must have shape (..., 3) (x, y, heading) or (..., 4) "
                         f"(x, y, z, heading), got shape {arr.shape}")
    return arr if arr.shape[-1] == 3 else arr[..., [0, 1, 3]]


def posture_errors(
    pose: np.ndarray, goal: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Polar errors ``(e, alpha, theta)`` of ``pose`` relative to the goal pose (docs/papers/purl2.md §6).

    Parameters
    ----------
    pose
        Robot pose ``(x, y, phi)`` or platform pose ``(x, y, z, phi)``; batched over leading
        dimensions.
    goal
        Goal pose ``(x_g, y_g, theta_g)`` (or ``(x_g, y_g, z_g, theta_g)``).
    """
    p, g = _planar(pose, "pose"), _planar(goal, "goal")
    c, s = np.cos(g[..., 2]), np.sin(g[..., 2])
    rx, ry = p[..., 0] - g[..., 0], p[..., 1] - g[..., 1]
    dx, dy = c * rx + s * ry, -s * rx + c * ry  # Rz(-theta_g) (p - g)
    e = np.hypot(dx, dy)
    theta = np.arctan2(-dy, -dx)
    alpha = wrap_angle(theta - (p[..., 2] - g[..., 2]))
    return e, alpha, theta


def lyapunov(
    e: np.ndarray | float, alpha: np.ndarray | float, theta: np.ndarray | float,
    gains: PostureGains = RECOMMENDED_GAINS,
) -> np.ndarray:
    """``V = lambda e^2 / 2 + (alpha^2 + h theta^2) / 2``, eq. (32)."""
    e, alpha, theta = (np.asarray(v, float) for v in (e, alpha, theta))
    return 0.5 * gains.lam * e**2 + 0.5 * (alpha**2 + gains.h * theta**2)  # (32)


def lyapunov_rate(
    e: np.ndarray | float, alpha: np.ndarray | float, gains: PostureGains = RECOMMENDED_GAINS,
    scale: np.ndarray | float = 1.0,
) -> np.ndarray:
    """Closed-loop ``Vdot = -s (lambda gamma cos(alpha)^2 e^2 + k alpha^2)``, eq. (36).

    ``scale`` is the wheel-saturation factor ``s`` applied to ``(nu, omega)``.
    """
    e, alpha = np.asarray(e, float), np.asarray(alpha, float)
    return -np.asarray(scale, float) * (gains.lam * gains.gamma * np.cos(alpha) ** 2 * e**2
                                        + gains.k * alpha**2)  # (36)


def posture_control(
    e: np.ndarray | float, alpha: np.ndarray | float, theta: np.ndarray | float,
    gains: PostureGains = RECOMMENDED_GAINS,
) -> tuple[np.ndarray, np.ndarray]:
    """The law (35): forward speed ``nu`` and yaw rate ``omega`` from the polar errors."""
    e, alpha, theta = (np.asarray(v, float) for v in (e, alpha, theta))
    ca = np.cos(alpha)
    sinc = np.sinc(alpha / np.pi)  # sin(alpha) / alpha, 1 at alpha = 0
    nu = gains.gamma * e * ca  # (35)
    omega = gains.k * alpha + gains.gamma * ca * sinc * (alpha + gains.h * theta)
    return nu, omega


def saturate_twist(
    nu: np.ndarray | float, omega: np.ndarray | float,
    params: RobotParameters | str = "purl2", wheel_rate_limit: float | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Scale ``(nu, omega)`` together so that both wheel rates (27) respect the limit.

    Returns ``(nu, omega, s)`` with ``s = min(1, qdot_max / max(|qdot_r|, |qdot_l|))``: the path
    curvature is unchanged and ``Vdot`` is multiplied by ``s > 0``, so it stays negative.
    """
    p = get_parameters(params)
    limit = p.wheel_rate_limit if wheel_rate_limit is None else float(wheel_rate_limit)
    if not limit > 0:
        raise ValueError(f"wheel_rate_limit must be positive, got {limit}")
    qdot_r, qdot_l = twist_to_wheel_rates(nu, omega, p)  # (27c, d)
    ratio = np.maximum(np.abs(qdot_r), np.abs(qdot_l)) / limit
    scale = 1.0 / np.maximum(ratio, 1.0)
    return np.asarray(nu, float) * scale, np.asarray(omega, float) * scale, scale


def posture_controller(
    pose: np.ndarray, goal: np.ndarray, gains: PostureGains = RECOMMENDED_GAINS,
    params: RobotParameters | str | None = "purl2",
) -> tuple[np.ndarray, np.ndarray]:
    """Platform twist ``(nu, omega)`` that drives ``pose`` to the goal pose.

    The law (35) on the errors of :func:`posture_errors`, scaled to the wheel-rate limit of
    ``params`` (:func:`saturate_twist`); ``params=None`` leaves the twist unsaturated.

    Parameters
    ----------
    pose
        ``(x, y, phi)`` or ``(x, y, z, phi)``; batched over leading dimensions.
    goal
        ``(x_g, y_g, theta_g)`` or ``(x_g, y_g, z_g, theta_g)``.
    gains
        Gains of (35).
    params
        Parameter set whose ``wheel_rate_limit`` bounds the wheel rates, or ``None``.
    """
    nu, omega = posture_control(*posture_errors(pose, goal), gains)
    if params is None:
        return nu, omega
    nu, omega, _ = saturate_twist(nu, omega, params)
    return nu, omega


@dataclass(frozen=True)
class PostureCommand:
    """One output of :class:`PostureRegulator`.

    Attributes
    ----------
    nu, omega
        Platform twist (m/s, rad/s), within the wheel-rate limit.
    e, alpha, theta, V
        Polar errors and Lyapunov function (32) of the pose.
    heading_error
        ``wrap(theta_g - phi)`` (rad).
    mode
        ``"law"`` (eq. 35), ``"turn"`` (turning on the spot in the terminal region) or
        ``"arrived"`` (zero twist).
    """

    nu: float
    omega: float
    e: float
    alpha: float
    theta: float
    V: float
    heading_error: float
    mode: str

    @property
    def arrived(self) -> bool:
        """Whether the regulator holds the platform at the goal."""
        return self.mode == "arrived"


class PostureRegulator:
    """The law (35) as a sampled controller on measured poses, with a terminal region.

    * Outside the terminal region: (35) on the errors of :func:`posture_errors`, scaled to the
      wheel-rate limit (:func:`saturate_twist`), so ``V`` decreases as in (36).
    * Arrived: once ``e < position_tolerance`` and ``|heading error| < heading_tolerance`` the
      twist is zero; the regulator leaves that state (hysteresis) only when an error exceeds
      twice its tolerance, e.g. after a wheel slipped.
    * ``e < turn_radius`` with the heading still off: ``alpha`` and ``theta`` carry no
      information any more (they are angles of a vector shorter than the measurement noise),
      so the platform turns on the spot, ``omega = k * heading_error``. It keeps turning until
      ``e`` exceeds twice the radius (hysteresis: slip while turning must not hand it back to
      the law at the region's edge), and arrives there once the heading is within its
      tolerance and ``e < 2 * position_tolerance``.

    Parameters
    ----------
    gains
        Gains of (35).
    params
        Parameter set whose wheel-rate limit bounds the twist, or ``None`` (no limit).
    position_tolerance, heading_tolerance
        Arrival tolerances (m, rad); ``0`` disables arrival (the plain law).
    turn_radius
        Radius of the turn-on-the-spot region (m), at most ``position_tolerance``.
    bidirectional
        Drive backwards while the goal lies behind: the law in the reverse frame (see
        :meth:`__call__`) takes over when ``cos(alpha) < -1/2`` in the current direction, so a
        platform that overshot its goal backs up instead of turning round (the law itself
        makes ``alpha -> 0``, i.e. faces the goal).
    compound_limits
        Where a call's ``speed_limit`` and ``turn_limit`` both bind, apply each to the twist
        the other left, so that their scales multiply (the staged planner's regulator, kept
        so that its pinned actions and published results stand); ``False`` scales the twist
        once, by the tighter limit, so that one of them is met exactly.

    Raises
    ------
    ValueError
        On negative tolerances or a ``turn_radius`` outside ``[0, position_tolerance]``.
    """

    def __init__(self, gains: PostureGains = RECOMMENDED_GAINS,
                 params: RobotParameters | str | None = "purl2", position_tolerance: float = 0.0,
                 heading_tolerance: float = 0.0, turn_radius: float = 0.0,
                 bidirectional: bool = False, compound_limits: bool = True) -> None:
        values = (position_tolerance, heading_tolerance, turn_radius)
        if not all(math.isfinite(v) and v >= 0 for v in values):
            raise ValueError(f"tolerances and turn_radius must be finite and >= 0, got {values}")
        if turn_radius > position_tolerance:
            raise ValueError(f"turn_radius {turn_radius} must not exceed position_tolerance "
                             f"{position_tolerance}")
        self.gains = gains
        self.params = None if params is None else get_parameters(params)
        self.position_tolerance, self.heading_tolerance = position_tolerance, heading_tolerance
        self.turn_radius = turn_radius
        self.bidirectional, self.compound_limits = bidirectional, compound_limits
        self.arrived = self.turning = self.backwards = False

    def reset(self, backwards: bool = False) -> None:
        """Forget the arrived and turning states and the direction (a new goal); with
        ``backwards`` a bidirectional regulator starts in the reverse frame (a platform
        already backing up keeps backing up until the goal lies in front)."""
        self.arrived = self.turning = False
        self.backwards = backwards

    def __call__(self, pose: np.ndarray, goal: np.ndarray,
                 speed_limit: float | None = None, reverse: bool = False,
                 turn_limit: float | None = None) -> PostureCommand:
        """The command for one measured ``pose`` ``(x, y, [z,] phi)`` and goal pose.

        ``speed_limit`` (m/s) and ``turn_limit`` (rad/s) scale ``(nu, omega)`` together so that
        ``|nu|`` and ``|omega|`` stay below them, like the wheel-rate limit: the path curvature
        is kept and ``Vdot`` stays negative.
        ``reverse`` drives the platform backwards: the law acts on the pose and the goal with
        both headings turned by pi (the rear becomes the front), and ``nu`` changes sign; a
        goal straight behind is then reached on a straight line instead of by turning round.
        """
        pose, goal = _planar(pose, "pose").astype(float), _planar(goal, "goal").astype(float)
        half_turn = np.array([0.0, 0.0, math.pi])  # the rear becomes the front
        if self.bidirectional:
            e, alpha, _ = posture_errors(pose + self.backwards * half_turn,
                                         goal + self.backwards * half_turn)
            if e > self.turn_radius and math.cos(float(alpha)) < -0.5:
                self.backwards = not self.backwards
            reverse = reverse != self.backwards
        if reverse:
            pose, goal = pose + half_turn, goal + half_turn
        e, alpha, theta = (float(v) for v in posture_errors(pose, goal))
        phi, goal_heading = float(pose[2]), float(goal[2])
        heading_error = float(wrap_angle(goal_heading - phi))
        v = float(lyapunov(e, alpha, theta, self.gains))
        tol_e, tol_h = self.position_tolerance, self.heading_tolerance
        self.turning = e < self.turn_radius * (2 if self.turning else 1)
        if self.arrived:
            self.arrived = e < 2 * tol_e and abs(heading_error) < 2 * tol_h
        elif tol_e > 0 and e < tol_e * (2 if self.turning else 1) and abs(heading_error) < tol_h:
            self.arrived = True
        if self.arrived:
            return PostureCommand(0.0, 0.0, e, alpha, theta, v, heading_error, "arrived")
        if self.turning:
            nu, omega, mode = 0.0, self.gains.k * heading_error, "turn"
        else:
            nu, omega = posture_control(e, alpha, theta, self.gains)  # (35)
            mode = "law"
        if self.params is not None:
            nu, omega, _ = saturate_twist(nu, omega, self.params)
        scales = [max(limit, 0.0) / abs(value) for value, limit in
                  ((nu, speed_limit), (omega, turn_limit)) if limit is not None and abs(value) > limit]
        scale = math.prod(scales) if self.compound_limits else min(scales, default=1.0)
        nu, omega = nu * scale, omega * scale  # one scale for both: the curvature is kept
        if reverse:
            nu = -nu
        return PostureCommand(float(nu), float(omega), e, alpha, theta, v, heading_error, mode)


def integrate_unicycle(
    pose: np.ndarray, nu: float, omega: float, dt: float
) -> np.ndarray:
    """Exact pose after ``dt`` at constant ``(nu, omega)`` (eqs. 1-2, zero-order hold).

    ``pose`` is ``(x, y, phi)`` or ``(x, y, z, phi)``; the lift height is left unchanged.
    """
    out = np.array(pose, dtype=float)
    i_phi = out.shape[-1] - 1
    phi = out[i_phi]
    if abs(omega * dt) > 1e-9:
        out[0] += nu / omega * (math.sin(phi + omega * dt) - math.sin(phi))
        out[1] -= nu / omega * (math.cos(phi + omega * dt) - math.cos(phi))
    else:  # straight line (second-order accurate in omega dt)
        mid = phi + 0.5 * omega * dt
        out[0] += nu * dt * math.cos(mid)
        out[1] += nu * dt * math.sin(mid)
    out[i_phi] = phi + omega * dt
    return out


def closed_loop_step(
    pose: np.ndarray, goal: np.ndarray, dt: float, gains: PostureGains = RECOMMENDED_GAINS,
    params: RobotParameters | str | None = "purl2",
) -> np.ndarray:
    """Pose ``(x, y, phi)`` after ``dt`` of the continuous-time closed loop (1)-(2) with (35).

    One classical Runge-Kutta step, the controller evaluated at every stage (the continuous
    closed loop of the paper's analysis; a sampled controller would instead hold the twist, see
    :func:`integrate_unicycle`).
    """
    goal = _planar(goal, "goal")

    def rate(p: np.ndarray) -> np.ndarray:
        nu, omega = posture_controller(p, goal, gains, params)
        return np.array([nu * math.cos(p[2]), nu * math.sin(p[2]), omega])

    p0 = _planar(pose, "pose").astype(float)
    k1 = rate(p0)
    k2 = rate(p0 + 0.5 * dt * k1)
    k3 = rate(p0 + 0.5 * dt * k2)
    k4 = rate(p0 + dt * k3)
    return p0 + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


@dataclass(frozen=True)
class PostureRun:
    """Trajectory of a posture-controller drive, one row per control step.

    Attributes
    ----------
    time
        Sample times (s), shape ``(k,)``.
    pose
        ``(x, y, phi)`` at each sample, shape ``(k, 3)``.
    e, alpha, theta, V
        Polar errors and Lyapunov function (32) at each sample.
    nu, omega
        Commanded (saturated) twist at each sample but the last (``k - 1`` rows).
    scale
        Wheel-saturation factor of each command.
    converged
        Whether ``V`` fell below ``v_tol`` within ``duration``.
    settle_time
        First time from which on ``e < 1 mm`` and ``|alpha|, |theta| < 0.01 rad`` (``nan`` if never).
    """

    time: np.ndarray
    pose: np.ndarray
    e: np.ndarray
    alpha: np.ndarray
    theta: np.ndarray
    V: np.ndarray
    nu: np.ndarray
    omega: np.ndarray
    scale: np.ndarray
    converged: bool
    settle_time: float

    @property
    def max_v_increase(self) -> float:
        """Largest step-to-step increase of ``V`` (<= 0 when ``V`` never increased)."""
        return float(np.max(np.diff(self.V))) if len(self.V) > 1 else 0.0


def simulate_posture(
    start: np.ndarray, goal: np.ndarray, gains: PostureGains = RECOMMENDED_GAINS,
    params: RobotParameters | str | None = "purl2", dt: float = 0.01, duration: float = 30.0,
    v_tol: float = 1e-12, sampled: bool = False,
) -> PostureRun:
    """Drive the kinematic platform from ``start`` to the goal pose with :func:`posture_controller`.

    ``sampled=False`` integrates the continuous closed loop (:func:`closed_loop_step`);
    ``sampled=True`` holds each twist for ``dt`` (a digital controller at ``1 / dt``) and
    integrates exactly (:func:`integrate_unicycle`). The drive stops when ``V < v_tol``
    (``e < sqrt(2 v_tol / lambda)``) or after ``duration``.

    Raises
    ------
    ValueError
        On malformed poses or non-positive ``dt``, ``duration``, ``v_tol``.
    """
    if not (dt > 0 and duration > 0 and v_tol > 0):
        raise ValueError(f"dt, duration and v_tol must be positive, got {dt}, {duration}, {v_tol}")
    pose = _planar(start, "start").astype(float).copy()
    goal3 = _planar(goal, "goal")
    if pose.shape != (3,) or goal3.shape != (3,):
        raise ValueError("simulate_posture takes one start pose and one goal pose")
    rows, commands = [], []
    steps = math.ceil(duration / dt)
    converged = False
    for _ in range(steps + 1):
        e, alpha, theta = (float(v) for v in posture_errors(pose, goal3))
        v = float(lyapunov(e, alpha, theta, gains))
        rows.append((*pose, e, alpha, theta, v))
        if v < v_tol:
            converged = True
            break
        if len(rows) > steps:
            break
        nu, omega = posture_control(e, alpha, theta, gains)
        scale = 1.0
        if params is not None:
            nu, omega, scale = saturate_twist(nu, omega, params)
        nu, omega, scale = float(nu), float(omega), float(scale)
        commands.append((nu, omega, scale))
        pose = (integrate_unicycle(pose, nu, omega, dt) if sampled
                else closed_loop_step(pose, goal3, dt, gains, params))
    data = np.array(rows)
    cmd = np.array(commands).reshape(-1, 3)
    time = dt * np.arange(len(data))
    settled = (data[:, 3] < 1e-3) & (np.abs(data[:, 4]) < 1e-2) & (np.abs(data[:, 5]) < 1e-2)
    unsettled = np.flatnonzero(~settled)
    if not settled[-1]:
        settle_time = math.nan
    else:
        settle_time = float(time[unsettled[-1] + 1]) if len(unsettled) else 0.0
    return PostureRun(time=time, pose=data[:, :3], e=data[:, 3], alpha=data[:, 4],
                      theta=data[:, 5], V=data[:, 6], nu=cmd[:, 0], omega=cmd[:, 1],
                      scale=cmd[:, 2], converged=converged, settle_time=settle_time)
