"""The MK mobile robot of the measures paper (section 4.1, eqs. 39-41).

A differential-drive robot actuated with respect to its swinging cylindrical body. State
``z = (x, y, phi1, phi2, alpha, eta1, eta2, eta3)``: the axle midpoint, the wheel angles
(relative to the body), the body swing angle and three velocity coordinates; controls
``u = (u1, u2)``, the wheel torques. ``docs/papers/measures.md`` §6::

    x' = eta123 cos(theta),  y' = eta123 sin(theta),   theta = R/(2d) (phi2 - phi1)
    phi1' = (2/R) eta1,  phi2' = (2/R) eta2,  alpha' = eta3 / R          (39)
    M(alpha) eta' + C(alpha, eta) = B u,   B = (2 d^2 / R) [I2; 0]        (40), (41)

Outputs: the position of the task point on the body (compliance, eq. 39)::

    k = (x + L sin(alpha) cos(theta), y + L sin(alpha) sin(theta), R - L cos(alpha)),  L = l + r_c

or its velocity ``k' = (dk/dz) F(z)`` (admittance, eq. 25), which does not depend on ``u``.

The friction coefficients ``k1, k2`` of (41) are not printed in the paper: they are parameters
with default 0.

:func:`make_system` builds it, or the wheeled jack or the kinematic PURL-II of
:mod:`purl_gym.metrics.systems`, by name; :func:`mk_measures` gives its endogenous measures at
band-limited torques. The paper's motion-pattern problem over those torques (Tables 1-4) is
:mod:`purl_gym.metrics.motion_patterns`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import EndogenousMeasures, endogenous_measures
from purl_gym.metrics.systems import ControlAffineSystem, KinematicPurl2, WheeledJack
from purl_gym.validation import real_number

__all__ = [
    "MAX_HORIZON",
    "MK_OUTPUTS",
    "SYSTEM_KINDS",
    "MKParameters",
    "MKRobot",
    "make_system",
    "mk_measures",
    "mk_steps",
]

MK_OUTPUTS = ("compliance", "admittance")


MAX_HORIZON = 100.0
"""Longest horizon T (s) of the MK robot's measures: a measure integrates the Gramian over T in
steps of 0.0125 s beyond T = 7 (:func:`mk_steps`), so its cost grows with T; the paper's tables
use T <= 22 s."""

_LENGTH = (0.0, 10.0, True, "a length of a wheeled robot, m")
_MASS = (0.0, 1000.0, True, "a mass, kg")
_MK_LIMITS: dict[str, tuple[float, float, bool, str]] = {
    "R": _LENGTH, "d": _LENGTH, "ell": _LENGTH, "r_c": _LENGTH, "l_c": _LENGTH,
    "m_o": _MASS, "m_k": _MASS, "m_c": _MASS,
    "g": (0.0, 100.0, False, "a gravitational acceleration, m/s^2"),
    "k1": (0.0, 1000.0, False, "a viscous friction, N m s"),
    "k2": (0.0, 1000.0, False, "a viscous friction, N m s"),
    "pitch_inertia_factor": (0.0, 10.0, False, "a dimensionless inertia factor"),
}
"""Physically meaningful ranges of :class:`MKParameters`: (low, high, low excluded, why)."""


@dataclass(frozen=True)
class MKParameters:
    """Constants of the MK robot (SI units), the paper's section 4.1 values by default."""

    R: float = 0.254
    """Wheel radius (m)."""
    d: float = 0.225
    """Half the wheel track: distance of each wheel from the axle midpoint (m)."""
    ell: float = 0.12
    """Distance of the body's centre of mass below the axle, the paper's script l (m)."""
    r_c: float = 0.035
    """Radius of the cylindrical body (m)."""
    l_c: float = 0.165
    """Length of the cylindrical body (m)."""
    m_o: float = 0.5
    """Mass of the axle (kg)."""
    m_k: float = 2.0
    """Mass of one wheel (kg)."""
    m_c: float = 7.0
    """Mass of the body (kg)."""
    g: float = 9.81
    """Gravitational acceleration (m/s^2)."""
    k1: float = 0.0
    """Viscous friction of wheel 1 (N m s); not printed in the paper."""
    k2: float = 0.0
    """Viscous friction of wheel 2 (N m s); not printed in the paper."""
    pitch_inertia_factor: float = 0.5
    """``beta`` of the body's own pitch inertia ``beta m_c r_c^2`` in ``M33``; printed 1/2."""

    def __post_init__(self) -> None:
        for name, value in dataclasses.asdict(self).items():
            low, high, open_low, why = _MK_LIMITS[name]
            real_number(value, f"MK parameter {name}", low, high, why, open_low=open_low)

    @property
    def task_point_distance(self) -> float:
        """``L = l + r_c``: distance of the task point from the axle (m)."""
        return self.ell + self.r_c

    def replace(self, **changes: float) -> MKParameters:
        """A copy with some constants changed."""
        return dataclasses.replace(self, **changes)


def _solve_inertia_columns(a, b, e, f, r1, r2, r3) -> tuple:
    """Solve ``[[a, b, e], [b, a, e], [e, e, f]] v = r`` in closed form (floats or arrays).

    The matrix of (40) decouples into ``v1 - v2`` and the 2x2 system of ``(v1 + v2, v3)``.
    """
    diff = (r1 - r2) / (a - b)
    det = (a + b) * f - 2 * e * e
    pair = r1 + r2
    total = (f * pair - 2 * e * r3) / det
    return (total + diff) / 2, (total - diff) / 2, ((a + b) * r3 - e * pair) / det


class MKRobot(ControlAffineSystem):
    """The MK robot's dynamics (39)-(41) as a control-affine system with outputs.

    Parameters
    ----------
    output
        ``"compliance"`` (task-point position, eq. 39) or ``"admittance"`` (its velocity).
    params
        :class:`MKParameters`; the paper's values with ``k1 = k2 = 0`` by default.
    """

    name = "mk"
    state_names = ("x", "y", "phi1", "phi2", "alpha", "eta1", "eta2", "eta3")
    input_names = ("u1", "u2")
    output_names = ("k1", "k2", "k3")
    platform_inputs = (0, 1)

    def __init__(self, output: str = "compliance", params: MKParameters | None = None) -> None:
        if output not in MK_OUTPUTS:
            raise ValueError(f"MK output must be one of {MK_OUTPUTS}, got {output!r}")
        self.output_kind = output
        self.params = MKParameters() if params is None else params
        if not isinstance(self.params, MKParameters):
            raise ValueError(f"params must be MKParameters, got {type(self.params).__name__}")

    # ------------------------------------------------------------------ eqs. (40), (41)
    def _inertia(self, s: np.ndarray, c: np.ndarray) -> dict[str, np.ndarray]:
        """Entries ``a = M11 = M22``, ``b = M12``, ``e = M13 = M23``, ``f = M33`` and d/dalpha."""
        p = self.params
        d2, mv = p.d**2, p.m_c + p.m_o + 4 * p.m_k
        ic = p.m_c * (p.ell**2 * s**2 + p.l_c**2 / 3 + p.r_c**2 / 2)
        dic = 2 * p.m_c * p.ell**2 * s * c
        return {
            "a": (p.m_c + 4 / 3 * p.m_o + 8 * p.m_k) * d2 + p.m_k * p.R**2 + ic,
            "b": (p.m_c + 2 / 3 * p.m_o) * d2 - p.m_k * p.R**2 - ic,
            "e": (mv + p.m_c * p.ell * c / p.R) * d2,
            "f": (mv + 2 * p.m_c * p.ell * c / p.R
                  + p.m_c * (p.ell**2 + p.pitch_inertia_factor * p.r_c**2) / p.R**2) * d2,
            "da": dic,
            "db": -dic,
            "de": -p.m_c * p.ell * s / p.R * d2,
            "df": -2 * p.m_c * p.ell * s / p.R * d2,
        }

    @staticmethod
    def _solve_inertia(m: dict[str, np.ndarray], r: np.ndarray) -> np.ndarray:
        """Solve ``M v = r`` column by column for ``r`` of shape ``(..., 3, k)``, in closed form
        (:func:`_solve_inertia_columns`)."""
        a, b, e, f = (m[k][..., None] for k in "abef")
        v = np.empty(np.broadcast_shapes(r.shape, (*a.shape[:-1], 3, 1)))
        v[..., 0, :], v[..., 1, :], v[..., 2, :] = _solve_inertia_columns(
            a, b, e, f, r[..., 0, :], r[..., 1, :], r[..., 2, :])
        return v

    def inertia_matrix(self, alpha: np.ndarray | float) -> np.ndarray:
        """``M(alpha)`` of eq. (40), shape ``(..., 3, 3)``."""
        alpha = np.asarray(alpha, dtype=float)
        m = self._inertia(np.sin(alpha), np.cos(alpha))
        a, b, e, f = m["a"], m["b"], m["e"], m["f"]
        return np.stack([np.stack([a, b, e], -1), np.stack([b, a, e], -1),
                         np.stack([e, e, f], -1)], -2)

    def _generalized_forces(self, s, c, e1, e2, e3) -> tuple:
        """``C(alpha, eta)`` of eq. (41) entry by entry, for floats or arrays alike.

        ``C1 = -P (2 e2 + e3) w - Q e3 w - S e3^2 + kap1 e1``, ``C2`` symmetric,
        ``C3 = -P (R + l cos alpha) / R w^2 - S e3^2 + m_c l g d^2 / R sin alpha``, with
        ``w = e2 - e1``, ``P = m_c l sin alpha``, ``Q = 2 m_c l^2 / R sin alpha cos alpha`` and
        ``S = m_c l d^2 / R^2 sin alpha``.
        """
        p = self.params
        mcl, d2, r2 = p.m_c * p.ell, p.d**2, p.R**2
        w = e2 - e1
        pw = mcl * s * w
        qe3 = 2 * mcl * p.ell / p.R * s * c * e3
        se3 = mcl * d2 / r2 * s * e3
        return (-pw * (2 * e2 + e3) - qe3 * w - se3 * e3 + 4 * d2 * p.k1 / r2 * e1,
                pw * (2 * e1 + e3) + qe3 * w - se3 * e3 + 4 * d2 * p.k2 / r2 * e2,
                -pw * (p.R + p.ell * c) / p.R * w - se3 * e3 + mcl * p.g * d2 / p.R * s)

    def _forces(self, s: np.ndarray, c: np.ndarray, eta: np.ndarray) -> dict[str, np.ndarray]:
        """``C(alpha, eta)`` of eq. (41) with its derivatives d/dalpha and d/deta."""
        p = self.params
        e1, e2, e3 = eta[..., 0], eta[..., 1], eta[..., 2]
        w = e2 - e1
        mcl, d2, r2 = p.m_c * p.ell, p.d**2, p.R**2
        # P, Q, S of _generalized_forces and their d/dalpha
        big_p, dp = mcl * s, mcl * c
        big_q, dq = 2 * mcl * p.ell / p.R * s * c, 2 * mcl * p.ell / p.R * (c * c - s * s)
        big_s, ds = mcl * d2 / r2 * s, mcl * d2 / r2 * c
        kap1, kap2 = 4 * d2 * p.k1 / r2, 4 * d2 * p.k2 / r2
        lever = (p.R + p.ell * c) / p.R  # C3's factor (R + l cos alpha) / R
        grav = mcl * p.g * d2 / p.R
        shape = w.shape
        forces, d_alpha, d_eta = np.empty((*shape, 3)), np.empty((*shape, 3)), np.empty((*shape, 3, 3))
        pw, qe3, se3 = big_p * w, big_q * e3, big_s * e3
        forces[..., 0], forces[..., 1], forces[..., 2] = self._generalized_forces(s, c, e1, e2, e3)
        d_alpha[..., 0] = -dp * (2 * e2 + e3) * w - dq * e3 * w - ds * e3**2
        d_alpha[..., 1] = dp * (2 * e1 + e3) * w + dq * e3 * w - ds * e3**2
        d_alpha[..., 2] = (-dp * lever + big_p * p.ell * s / p.R) * w**2 - ds * e3**2 + grav * c
        d_eta[..., 0, 0] = big_p * (2 * e2 + e3) + qe3 + kap1
        d_eta[..., 0, 1] = -big_p * (2 * w + 2 * e2 + e3) - qe3
        d_eta[..., 0, 2] = -(big_p + big_q) * w - 2 * se3
        d_eta[..., 1, 0] = big_p * (2 * w - 2 * e1 - e3) - qe3
        d_eta[..., 1, 1] = big_p * (2 * e1 + e3) + qe3 + kap2
        d_eta[..., 1, 2] = (big_p + big_q) * w - 2 * se3
        d_eta[..., 2, 0] = 2 * pw * lever
        d_eta[..., 2, 1] = -2 * pw * lever
        d_eta[..., 2, 2] = -2 * se3
        return {"C": forces, "dC_dalpha": d_alpha, "dC_deta": d_eta}

    def heading(self, z: np.ndarray) -> np.ndarray:
        """``theta = R / (2 d) (phi2 - phi1)``, shape ``(...)``."""
        z = self.check_state(z)
        return self.params.R / (2 * self.params.d) * (z[..., 3] - z[..., 2])

    # ------------------------------------------------------------------ the system
    def linearize(
        self, z: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        p = self.params
        z, u = np.asarray(z, dtype=float), np.asarray(u, dtype=float)
        batch = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
        theta = p.R / (2 * p.d) * (z[..., 3] - z[..., 2])
        ct, st = np.cos(theta), np.sin(theta)
        s, c = np.sin(z[..., 4]), np.cos(z[..., 4])
        eta = z[..., 5:]
        eta123 = eta.sum(-1)
        m = self._inertia(s, c)
        forces = self._forces(s, c, eta)
        b0 = 2 * p.d**2 / p.R
        torque = np.zeros((*batch, 3))
        torque[..., :2] = b0 * u
        # (40): M eta' = B u - C; and its derivatives -M^-1 (dM/dalpha eta' + dC/dalpha), ...
        eta_dot = self._solve_inertia(m, (torque - forces["C"])[..., None])[..., 0]
        n1, n2, n3 = eta_dot[..., 0], eta_dot[..., 1], eta_dot[..., 2]
        rhs = np.zeros((*batch, 3, 6))  # [-(dM/dalpha eta' + dC/dalpha), -dC/deta, B]
        de_n3 = m["de"] * n3
        rhs[..., 0, 0] = m["da"] * n1 + m["db"] * n2 + de_n3
        rhs[..., 1, 0] = m["db"] * n1 + m["da"] * n2 + de_n3
        rhs[..., 2, 0] = m["de"] * (n1 + n2) + m["df"] * n3
        rhs[..., :, 0] += forces["dC_dalpha"]
        rhs[..., :, 1:4] = forces["dC_deta"]
        rhs[..., :, :4] *= -1
        rhs[..., 0, 4] = rhs[..., 1, 5] = b0
        sens = self._solve_inertia(m, rhs)  # M^-1 [d/dalpha, d/deta, B]
        field = np.zeros((*batch, 8))
        field[..., 0] = eta123 * ct  # (39)
        field[..., 1] = eta123 * st
        field[..., 2:4] = 2 / p.R * eta[..., :2]
        field[..., 4] = eta[..., 2] / p.R
        field[..., 5:] = eta_dot
        a = np.zeros((*batch, 8, 8))
        dth = p.R / (2 * p.d)
        a[..., 0, 2], a[..., 0, 3] = eta123 * st * dth, -eta123 * st * dth
        a[..., 1, 2], a[..., 1, 3] = -eta123 * ct * dth, eta123 * ct * dth
        a[..., 0, 5:] = ct[..., None]
        a[..., 1, 5:] = st[..., None]
        a[..., 2, 5] = a[..., 3, 6] = 2 / p.R
        a[..., 4, 7] = 1 / p.R
        a[..., 5:, 4:] = sens[..., :4]
        g = np.zeros((*batch, 8, 2))
        g[..., 5:, :] = sens[..., 4:]
        return field, a, g

    def field(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The vector field of (39)-(40) alone, without the derivatives :meth:`linearize` adds:
        what the trajectory pass of the Runge-Kutta integrator calls at every stage."""
        p = self.params
        one = z.ndim == 1 and u.ndim == 1
        if one:  # one configuration: Python floats, several times faster than numpy scalars
            _, _, phi1, phi2, alpha, e1, e2, e3 = z.tolist()
            u1, u2 = u.tolist()
            sin, cos = math.sin, math.cos
        else:
            phi1, phi2, alpha, e1, e2, e3 = (z[..., i] for i in range(2, 8))
            u1, u2 = u[..., 0], u[..., 1]
            sin, cos = np.sin, np.cos
        theta = p.R / (2 * p.d) * (phi2 - phi1)
        s, c = sin(alpha), cos(alpha)
        m = self._inertia(s, c)
        c1, c2, c3 = self._generalized_forces(s, c, e1, e2, e3)
        b0 = 2 * p.d**2 / p.R
        eta123 = e1 + e2 + e3
        values = (eta123 * cos(theta), eta123 * sin(theta), 2 / p.R * e1, 2 / p.R * e2, e3 / p.R,
                  *_solve_inertia_columns(m["a"], m["b"], m["e"], m["f"], b0 * u1 - c1,
                                          b0 * u2 - c2, -c3))
        if one:
            return np.array(values)
        out = np.empty(np.broadcast_shapes(z.shape, (*u.shape[:-1], 8)))
        for i, value in enumerate(values):
            out[..., i] = value
        return out

    def drift(self, z: np.ndarray) -> np.ndarray:
        return self.linearize(self.check_state(z), np.zeros(2))[0]

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self.linearize(self.check_state(z), np.zeros(2))[2]

    def vector_field(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self.field(self.check_state(z), self.check_input(u))

    def state_jacobian(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        return self.linearize(self.check_state(z), self.check_input(u))[1]

    def output(self, z: np.ndarray) -> np.ndarray:
        p = self.params
        z = self.check_state(z)
        theta = self.heading(z)
        ct, st = np.cos(theta), np.sin(theta)
        s, c = np.sin(z[..., 4]), np.cos(z[..., 4])
        big_l = p.task_point_distance
        if self.output_kind == "compliance":  # (39)
            return np.stack([z[..., 0] + big_l * s * ct, z[..., 1] + big_l * s * st,
                             p.R - big_l * c], -1)
        eta = z[..., 5:]
        yaw_rate, swing_rate = (eta[..., 1] - eta[..., 0]) / p.d, eta[..., 2] / p.R
        along = eta.sum(-1) + big_l * c * swing_rate
        across = big_l * s * yaw_rate
        return np.stack([along * ct - across * st, along * st + across * ct,
                         big_l * s * swing_rate], -1)

    def output_jacobian(self, z: np.ndarray) -> np.ndarray:
        p = self.params
        z = self.check_state(z)
        theta = self.heading(z)
        ct, st = np.cos(theta), np.sin(theta)
        s, c = np.sin(z[..., 4]), np.cos(z[..., 4])
        big_l, dth = p.task_point_distance, p.R / (2 * p.d)
        jac = np.zeros((*z.shape[:-1], 3, 8))
        if self.output_kind == "compliance":
            jac[..., 0, 0] = jac[..., 1, 1] = 1.0
            d_theta = np.stack([-big_l * s * st, big_l * s * ct], -1)
            jac[..., :2, 2] = -dth * d_theta
            jac[..., :2, 3] = dth * d_theta
            jac[..., 0, 4], jac[..., 1, 4], jac[..., 2, 4] = big_l * c * ct, big_l * c * st, \
                big_l * s
            return jac
        velocity = self.output(z)
        eta = z[..., 5:]
        yaw_rate, swing_rate = (eta[..., 1] - eta[..., 0]) / p.d, eta[..., 2] / p.R
        # d k'/d theta rotates the horizontal velocity by 90 degrees.
        d_theta = np.stack([-velocity[..., 1], velocity[..., 0]], -1)
        jac[..., :2, 2] = -dth * d_theta
        jac[..., :2, 3] = dth * d_theta
        # along = eta123 + L c alpha', across = L s theta'; k'_xy = Rz(theta) (along, across)
        d_along_da, d_across_da = -big_l * s * swing_rate, big_l * c * yaw_rate
        jac[..., 0, 4] = d_along_da * ct - d_across_da * st
        jac[..., 1, 4] = d_along_da * st + d_across_da * ct
        jac[..., 2, 4] = big_l * c * swing_rate
        d_along = np.stack([np.ones_like(s), np.ones_like(s), 1 + big_l * c / p.R], -1)
        d_across = np.stack([-big_l * s / p.d, big_l * s / p.d, np.zeros_like(s)], -1)
        jac[..., 0, 5:] = d_along * ct[..., None] - d_across * st[..., None]
        jac[..., 1, 5:] = d_along * st[..., None] + d_across * ct[..., None]
        jac[..., 2, 7] = big_l * s / p.R
        return jac


SYSTEM_KINDS: dict[str, tuple[str, ...]] = {
    "wheeled-jack": ("kinematic",),
    "purl2": ("kinematic",),
    "mk": ("compliance", "admittance"),
}
"""The kinds of measure each named system supports; the first is the default."""


def make_system(name: str, kind: str | None = None, **options: object) -> ControlAffineSystem:
    """Build a system by name: ``"wheeled-jack"``, ``"purl2"`` or ``"mk"``.

    Parameters
    ----------
    name
        System name, a key of :data:`SYSTEM_KINDS`.
    kind
        ``"kinematic"`` for the wheeled jack and PURL-II; ``"compliance"`` (position output) or
        ``"admittance"`` (velocity output) for the MK robot. ``None`` picks the first.
    **options
        Passed to the system's constructor (``params``, ``output`` for PURL-II; ``params`` for
        the MK robot).

    Raises
    ------
    ValueError
        On an unknown name or a kind the system does not support.
    """
    if name not in SYSTEM_KINDS:
        raise ValueError(f"unknown system {name!r}; expected one of {', '.join(SYSTEM_KINDS)}")
    kinds = SYSTEM_KINDS[name]
    kind = kinds[0] if kind is None else kind
    if kind not in kinds:
        raise ValueError(f"system {name!r} supports kind {' or '.join(kinds)}, got {kind!r}")
    if name == "wheeled-jack":
        return WheeledJack(**options)
    if name == "purl2":
        return KinematicPurl2(**options)
    return MKRobot(output=kind, **options)


def mk_steps(horizon: float) -> int:
    """Runge-Kutta (DOP853) steps used for the MK robot: ``h = 0.05`` s up to T = 7 (2.4e-7
    relative error at T = 7), then ``h = 0.0125`` s, where the robot has sped up. Near-spin
    motions at T >= 12 need finer steps still:
    :func:`~purl_gym.metrics.motion_patterns.maximise_mobility` halves the step until its
    optimum is resolved."""
    horizon = real_number(horizon, "horizon", 0.0, MAX_HORIZON, "s; MAX_HORIZON",
                          open_low=True)
    step = 0.05 if horizon <= 7 else 0.0125
    return max(1, math.ceil(horizon / step - 1e-9))


def mk_measures(
    coefficients: object,
    kind: str = "compliance",
    horizon: float = 7.0,
    *,
    params: MKParameters | None = None,
    omega: float | None = None,
    steps: int | None = None,
) -> EndogenousMeasures:
    """Endogenous measures of the MK robot at band-limited torques (vectors, batchable).

    Parameters
    ----------
    coefficients
        Coefficient vectors ``(c10, c11, ..., c20, ...)``, shape ``(..., 2 (2k + 1))``.
    kind
        ``"compliance"`` or ``"admittance"``.
    horizon
        ``T`` (s).
    params
        Robot constants; the paper's with ``k1 = k2 = 0`` when None.
    omega
        Fundamental frequency of (42); ``2 pi / T`` when None.
    steps
        DOP853 steps; :func:`mk_steps` when None.
    """
    control = BandLimitedControl.from_vector(coefficients, 2, horizon, omega)
    return endogenous_measures(MKRobot(kind, params), control,
                               steps=mk_steps(horizon) if steps is None else steps)
