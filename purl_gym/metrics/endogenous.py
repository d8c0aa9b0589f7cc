"""Endogenous performance measures of control-affine systems (measures paper, sections 1-4).

For ``z' = f(z) + g(z) u``, ``y = h(z)`` and a control ``u(.)`` on ``[0, T]`` (the endogenous
configuration), linearise along the trajectory (eq. 8): ``xi' = A(t) xi + B(t) du``. Then

* the mobility matrix (state Gramian, eq. 23) ``M_T = int_0^T Phi(T,t) B R^-1 B^T Phi(T,t)^T dt``,
  the solution at ``T`` of ``W' = A W + W A^T + B R^-1 B^T``, ``W(0) = 0``;
* the dexterity matrix (output Gramian, eqs. 22, 28) ``D_T = C_T M_T C_T^T`` with
  ``C_T = dh/dz(z(T))``;
* from the eigenvalues ``lambda_i`` of ``D_T`` the measures of section 3: the agility ellipsoid
  ``{eta : eta^T D^-1 eta = 1}`` (29) with half-axes ``sqrt(lambda_i)``, the agility
  ``sqrt(det D)`` (31), the mobility (33), the condition number
  ``kappa = sqrt(lambda_min / lambda_max)`` (35) and the distortion ``tr D`` (37); their global
  versions (32, 34, 36, 38) are seeded Monte Carlo averages over a box of band-limited controls.

Controls are band-limited (eq. 42), :class:`BandLimitedControl`. Two integrators compute the
Gramian, both vectorised over batches of configurations:

* ``"dop853"`` (default) / ``"rk4"``: a fixed-step explicit Runge-Kutta method (the Butcher
  tableau of scipy's DOP853, order 8, or the classical RK4): the trajectory first, then the
  variational system along it, every step's transition and Gramian at once
  (:func:`_rk_variational`);
* ``"quadrature"``, for :class:`~purl_gym.metrics.systems.UnicycleSystem` (kinematic
  systems): the closed-form transition matrix of docs/papers/measures.md §8.5 with the trajectory and the
  Gramian by composite Gauss-Legendre quadrature. ``"auto"`` picks it where it applies.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np

from purl_gym.metrics.systems import ControlAffineSystem, UnicycleSystem

__all__ = [
    "METHODS",
    "BandLimitedControl",
    "Dexterity",
    "EndogenousMeasures",
    "GlobalMeasure",
    "dexterity",
    "endogenous_measures",
    "endpoint_jacobian",
    "global_measures",
    "measures_from_dexterity",
    "paper_box",
    "simulate",
]

METHODS = ("auto", "dop853", "rk4", "quadrature")
DEFAULT_STEP = {"dop853": 0.05, "rk4": 0.0025}
"""Default step sizes (s). On the MK robot's compliance mobility at T = 7, DOP853 at h = 0.05
agrees with a tight ``solve_ivp`` to 2.4e-7 (``purl-gym bench measures``)."""
_CHUNK_STAGES = 1 << 12
"""Stage points (batch x steps x stages) linearised at once by the Runge-Kutta Gramian pass.
A chunk's stage arrays (2 MiB of ``A(t)`` for an 8-state system) then stay in the CPU cache:
on the MK robot's batch of 256 this is 2.5x faster per configuration than chunks of 2^15."""
QUADRATURE_NODES = 8
"""Gauss-Legendre nodes per quadrature panel."""
QUADRATURE_PHASE = 0.5
"""Largest phase (rad) of the fastest oscillation of the controls and the heading within one
quadrature panel: the panel's 8-node cumulative integrals are then accurate to ~1e-12."""
RELIABLE_RATIO = 1e-12
"""Smallest ``lambda_min / lambda_max`` of D resolved in double precision; below it the small
half-axes are round-off, and the measures are flagged unreliable."""
RELIABLE_GRAMIAN = 1e20
"""Largest entry of ``M_T`` trusted: beyond it the transition matrix has grown so much that
the Gramian's small directions are lost (the MK robot spinning at T >= 12)."""


# --------------------------------------------------------------------------- controls
@dataclass(frozen=True)
class BandLimitedControl:
    """Band-limited controls, eq. (42): truncated Fourier series on ``[0, T]``.

    ``u_i(t) = c_i0 + sum_{j=1..k} (c_{i,2j-1} sin(j w t) + c_{i,2j} cos(j w t))``,
    ``w = 2 pi / T`` by default.

    Attributes
    ----------
    coefficients
        Shape ``(..., m, 2k + 1)``: a batch of configurations, ``m`` inputs, ``k`` harmonics.
    horizon
        ``T`` (s).
    omega
        Fundamental frequency ``w`` (rad/s).
    """

    coefficients: np.ndarray
    horizon: float
    omega: float

    def __post_init__(self) -> None:
        c = np.asarray(self.coefficients, dtype=float)
        if c.ndim < 2 or c.shape[-1] % 2 != 1:
            raise ValueError("coefficients must have shape (..., m, 2k+1), got shape "
                             f"{c.shape}")
        if not np.all(np.isfinite(c)):
            raise ValueError("band-limited coefficients must be finite")
        if not (math.isfinite(self.horizon) and self.horizon > 0):
            raise ValueError(f"horizon T must be positive and finite, got {self.horizon}")
        if not math.isfinite(self.omega):
            raise ValueError(f"omega must be finite, got {self.omega}")
        object.__setattr__(self, "coefficients", c)

    @classmethod
    def from_vector(
        cls,
        vector: object,
        n_inputs: int,
        horizon: float,
        omega: float | None = None,
    ) -> BandLimitedControl:
        """Controls from coefficient vectors ``(c10, c11, c12, ..., c20, c21, ...)``.

        Parameters
        ----------
        vector
            Shape ``(..., m (2k + 1))``; ``k`` follows from the length.
        n_inputs
            ``m``.
        horizon
            ``T`` (s).
        omega
            Fundamental frequency; ``2 pi / T`` when ``None``.

        Raises
        ------
        ValueError
            If the length is not a multiple ``m (2k + 1)`` or an entry is not finite.
        """
        c = np.asarray(vector, dtype=float)
        if n_inputs < 1:
            raise ValueError(f"n_inputs must be >= 1, got {n_inputs}")
        if c.ndim == 0 or c.shape[-1] % n_inputs or (c.shape[-1] // n_inputs) % 2 != 1:
            raise ValueError(f"coefficient vector of {n_inputs} inputs must have length "
                             f"{n_inputs} (2k+1), got shape {c.shape}")
        width = c.shape[-1] // n_inputs
        horizon = float(horizon)
        if not (math.isfinite(horizon) and horizon > 0):
            raise ValueError(f"horizon T must be positive and finite, got {horizon}")
        return cls(c.reshape(*c.shape[:-1], n_inputs, width), horizon,
                   2 * math.pi / horizon if omega is None else float(omega))

    @classmethod
    def constant(cls, u: object, horizon: float) -> BandLimitedControl:
        """Constant controls ``u`` (k = 0), shape ``(..., m)``."""
        u = np.asarray(u, dtype=float)
        if u.ndim == 0:
            raise ValueError("constant control must have shape (..., m)")
        return cls.from_vector(u, u.shape[-1], horizon)

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``m``."""
        return self.coefficients.shape[-2]

    @property
    def harmonics(self) -> int:
        """Number of harmonics ``k``."""
        return self.coefficients.shape[-1] // 2

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch shape of the coefficients."""
        return self.coefficients.shape[:-2]

    @property
    def vector(self) -> np.ndarray:
        """Coefficient vectors ``(c10, c11, ..., c20, ...)``, shape ``(..., m (2k + 1))``."""
        return self.coefficients.reshape(*self.batch_shape, -1)

    def basis(self, t: np.ndarray | float) -> np.ndarray:
        """``(1, sin wt, cos wt, sin 2wt, cos 2wt, ...)`` at times ``t``, shape ``(*t.shape, 2k+1)``."""
        t = np.asarray(t, dtype=float)
        j = np.arange(1, self.harmonics + 1)
        phase = self.omega * t[..., None] * j
        out = np.empty((*t.shape, 2 * self.harmonics + 1))
        out[..., 0] = 1.0
        out[..., 1::2] = np.sin(phase)
        out[..., 2::2] = np.cos(phase)
        return out

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """Control values, shape ``(..., *t.shape, m)``."""
        basis = self.basis(t)
        values = basis.reshape(-1, basis.shape[-1]) @ np.swapaxes(self.coefficients, -1, -2)
        return values.reshape(*self.batch_shape, *basis.shape[:-1], self.n_inputs)


def paper_box(n_inputs: int = 2, harmonics: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The paper's box of band-limited coefficients: ``|c_i0| <= 0.5``, ``|c_ij| <= 0.25``.

    Returns the lower and upper bounds as coefficient vectors of length ``m (2k + 1)``.
    """
    if n_inputs < 1 or harmonics < 0:
        raise ValueError(f"need n_inputs >= 1 and harmonics >= 0, got {n_inputs}, {harmonics}")
    high = np.tile(np.r_[0.5, np.full(2 * harmonics, 0.25)], n_inputs)
    return -high, high


# --------------------------------------------------------------------------- integration
@cache
def _tableau(method: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Butcher tableau ``(a, b, c)`` of a fixed-step explicit Runge-Kutta method."""
    if method == "rk4":
        a = np.zeros((4, 4))
        a[1, 0] = a[2, 1] = 0.5
        a[3, 2] = 1.0
        return a, np.array([1, 2, 2, 1]) / 6, np.array([0.0, 0.5, 0.5, 1.0])
    from scipy.integrate import DOP853

    stages = DOP853.n_stages  # the 8th-order solution of Dormand-Prince 8(5,3)
    return DOP853.A[:stages, :stages], DOP853.B, DOP853.C[:stages]


def _check_method(system: ControlAffineSystem, method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; expected one of {', '.join(METHODS)}")
    if method == "auto":
        return "quadrature" if isinstance(system, UnicycleSystem) else "dop853"
    if method == "quadrature" and not isinstance(system, UnicycleSystem):
        raise ValueError(f"method 'quadrature' needs a closed-form transition matrix, which "
                         f"the {system.name} system does not have; use 'dop853' or 'rk4'")
    return method


def _check_steps(steps: int | None) -> None:
    if steps is not None and (not isinstance(steps, int | np.integer) or steps < 1):
        raise ValueError(f"steps must be a positive integer or None, got {steps!r}")


def _prepare(
    system: ControlAffineSystem, control: BandLimitedControl, z0: object | None
) -> np.ndarray:
    if not isinstance(system, ControlAffineSystem):
        raise ValueError(f"system must be a ControlAffineSystem, got {type(system).__name__}")
    if not isinstance(control, BandLimitedControl):
        raise ValueError(f"control must be a BandLimitedControl, got {type(control).__name__}")
    if control.n_inputs != system.input_dim:
        raise ValueError(f"the {system.name} system has {system.input_dim} inputs "
                         f"{system.input_names}, the control has {control.n_inputs}")
    return system.initial_state() if z0 is None else system.check_state(z0)


def _check_weight(weight: object | None, size: int, name: str) -> np.ndarray | None:
    """A symmetric positive-definite ``size x size`` matrix, or None for the identity."""
    if weight is None:
        return None
    w = np.asarray(weight, dtype=float)
    if w.shape != (size, size) or not np.all(np.isfinite(w)) or not np.allclose(w, w.T):
        raise ValueError(f"{name} must be a finite symmetric ({size}, {size}) matrix, "
                         f"got shape {w.shape}")
    try:
        np.linalg.cholesky(w)
    except np.linalg.LinAlgError:
        raise ValueError(f"{name} must be positive definite") from None
    return w


def _rk_grid(control: BandLimitedControl, method: str,
             steps: int | None) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Tableau ``(a, b)``, step ``h``, step times ``(steps + 1,)`` and stage times
    ``(steps, s)`` of a fixed-step Runge-Kutta run over ``[0, T]``."""
    a, b, c = _tableau(method)
    if steps is None:
        steps = max(1, math.ceil(control.horizon / DEFAULT_STEP[method] - 1e-9))
    h = control.horizon / steps
    times = np.arange(steps + 1) * h
    return a, b, h, times, times[:-1, None] + c * h


def _rk_advance(
    rhs: Callable[[np.ndarray, np.ndarray], np.ndarray],
    y: np.ndarray,
    u: np.ndarray,
    ha: np.ndarray,
    hb: np.ndarray,
    history: list[np.ndarray] | None = None,
    stage_states: np.ndarray | None = None,
) -> np.ndarray:
    """Explicit Runge-Kutta steps of ``y' = rhs(y, u)``, one per row of ``u`` (``(..., k, s, m)``:
    the controls at the stages of ``k`` steps; ``ha = h a``, ``hb = h b``). Appends ``y``
    after every step to ``history`` and writes the stage states
    into ``stage_states`` (``(..., k, s, size)``) when given. Returns the final ``y``."""
    stages = len(hb)
    k = np.empty((stages, *y.shape))
    flat = k.reshape(stages, -1)  # stage sums as (1, i) @ (i, size) products: no tensordot
    for n in range(u.shape[-3]):
        for i in range(stages):
            yi = y if i == 0 else y + (ha[i, :i] @ flat[:i]).reshape(y.shape)
            if stage_states is not None:
                stage_states[..., n, i, :] = yi
            k[i] = rhs(yi, u[..., n, i, :])
        y = y + (hb @ flat).reshape(y.shape)
        if history is not None:
            history.append(y)
    return y


def _stage_map(a_i: np.ndarray, start: np.ndarray, ha: np.ndarray, hb: np.ndarray,
               forcing: np.ndarray | None = None, lyapunov: bool = False) -> np.ndarray:
    """One Runge-Kutta step of the linear matrix ODE ``Y' = A Y + F`` (``lyapunov``:
    ``Y' = A Y + (A Y)^T + F``) from ``start``, for every step of a chunk at once.

    ``a_i`` and ``forcing`` hold ``A`` and ``F`` at the stages, stage first:
    ``(s, ..., k, n, n)`` and ``(s, ..., k, n, j)``.
    """
    stages = len(hb)
    ks = flat = None
    for i in range(stages):
        yi = start if i == 0 else start + (ha[i, :i] @ flat[:i]).reshape(ks.shape[1:])
        ki = a_i[i] @ yi
        if lyapunov:
            ki = ki + np.swapaxes(ki, -1, -2)
        if forcing is not None:
            ki = ki + forcing[i]
        if ks is None:
            ks = np.empty((stages, *ki.shape))
            flat = ks.reshape(stages, -1)
        ks[i] = ki
    return start + (hb @ flat).reshape(ks.shape[1:])


def simulate(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    method: str = "dop853",
    steps: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The state trajectory under ``control`` from ``z0`` (the system's default when None).

    Returns
    -------
    times, states
        Shapes ``(steps + 1,)`` and ``(..., steps + 1, n)``.
    """
    z0 = _prepare(system, control, z0)
    if method not in DEFAULT_STEP:
        raise ValueError(f"simulate integrates with 'dop853' or 'rk4', got {method!r}")
    _check_steps(steps)
    batch = np.broadcast_shapes(z0.shape[:-1], control.batch_shape)
    y0 = np.broadcast_to(z0, (*batch, system.state_dim)).copy()
    a, b, h, times, stage_times = _rk_grid(control, method, steps)
    history = [y0]
    _rk_advance(system.field, y0, control(stage_times), h * a, h * b, history)
    return times, np.stack(history, axis=-2)


def _input_factors(
    system: ControlAffineSystem, input_weight: np.ndarray | None, platform: bool
) -> list[np.ndarray | None]:
    """Factors ``F`` with ``F F^T = R^-1`` for the full Gramian and, if asked and different,
    for the platform's Gramian (the arm's controls held at 0); None is the identity."""
    m = system.input_dim
    factors = [None if input_weight is None else np.linalg.cholesky(np.linalg.inv(input_weight))]
    if platform and len(system.platform_inputs) < m:
        idx = list(system.platform_inputs)
        if input_weight is None:
            factors.append(_selector(m, system.platform_inputs))
        else:
            factor = np.zeros((m, len(idx)))
            factor[idx, :] = np.linalg.cholesky(np.linalg.inv(input_weight[np.ix_(idx, idx)]))
            factors.append(factor)
    return factors


@cache
def _selector(m: int, columns: tuple[int, ...]) -> np.ndarray:
    """The ``(m, len(columns))`` matrix that picks ``columns`` of the identity."""
    return np.eye(m)[:, list(columns)]


def _rk_variational(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: np.ndarray,
    factors: list[np.ndarray | None],
    sensitivity: bool,
    method: str,
    steps: int | None,
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
    """The trajectory, the Gramians ``W' = A W + W A^T + B R^-1 B^T`` and, if asked, the
    sensitivity ``S' = A S + B E(t)`` to the band-limited coefficients, by Runge-Kutta.

    Two passes over chunks of steps: the trajectory alone (:meth:`ControlAffineSystem.field`,
    sequential), then ``A`` and ``B`` at all its stages in one batched
    :meth:`~ControlAffineSystem.linearize` call, the one-step transition ``P_k`` and the
    one-step Gramian ``G_k`` (and sensitivity ``H_k``) of every step at once, composed as
    ``W <- P_k W P_k^T + G_k`` (``S <- P_k S + H_k``). The exact flow satisfies the same
    composition, and ``P_k``, ``G_k``, ``H_k`` carry the method's local error, so the order is
    that of the method.
    """
    n, m = system.state_dim, system.input_dim
    a, b, h, _, stage_times = _rk_grid(control, method, steps)
    ha, hb, stages = h * a, h * b, len(b)
    u_all = control(stage_times)  # (..., steps, s, m)
    batch = np.broadcast_shapes(z0.shape[:-1], control.batch_shape)
    z = np.broadcast_to(z0, (*batch, n)).copy()
    grams = [np.zeros((*batch, n, n)) for _ in factors]
    width = 2 * control.harmonics + 1
    sens = np.zeros((*batch, n, m * width)) if sensitivity else None
    total = stage_times.shape[0]
    chunk = max(1, _CHUNK_STAGES // (stages * max(1, math.prod(batch))))
    eye = np.eye(n)
    for first in range(0, total, chunk):
        u = u_all[..., first:first + chunk, :, :]
        u = np.broadcast_to(u, (*batch, *u.shape[-3:]))
        zs = np.empty((*batch, *u.shape[-3:-1], n))
        z = _rk_advance(system.field, z, u, ha, hb, stage_states=zs)
        _, a_t, b_t = system.linearize(zs, u)  # (..., k, s, n, n), (..., k, s, n, m)
        a_i = np.moveaxis(a_t, -3, 0)  # stage first: (s, ..., k, n, n)
        p_k = _stage_map(a_i, eye, ha, hb)
        g_k = []
        for factor in factors:
            bf = b_t if factor is None else b_t @ factor
            q_i = np.moveaxis(bf @ np.swapaxes(bf, -1, -2), -3, 0)
            g_k.append(_stage_map(a_i, np.zeros_like(p_k), ha, hb, q_i, lyapunov=True))  # (23)
        if sensitivity:
            basis = control.basis(stage_times[first:first + u.shape[-3]])  # (k, s, L)
            drive = (b_t[..., :, :, None] * basis[..., None, None, :]).reshape(
                *b_t.shape[:-2], n, m * width)
            h_k = _stage_map(a_i, np.zeros((*p_k.shape[:-1], m * width)), ha, hb,
                             np.moveaxis(drive, -3, 0))
        for j in range(u.shape[-3]):
            pj = p_k[..., j, :, :]
            pt = np.swapaxes(pj, -1, -2)
            for w, g in zip(grams, g_k, strict=True):
                w[...] = pj @ w @ pt + g[..., j, :, :]
            if sensitivity:
                sens = pj @ sens + h_k[..., j, :, :]
    grams = [(w + np.swapaxes(w, -1, -2)) / 2 for w in grams]
    return z, grams, sens


@cache
def _gauss_panels(
    nodes: int, panels: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Legendre weights on [-1, 1], the cumulative integration matrix
    ``S[i, j] = int_{-1}^{x_i} l_j(s) ds`` of the Lagrange basis ``l_j`` on the nodes, the
    node times of ``panels`` panels in units of half a panel, shape ``(panels, nodes)``, and
    the square roots of the weights of all nodes, shape ``(panels * nodes,)``."""
    from numpy.polynomial import legendre

    x, w = legendre.leggauss(nodes)
    vander = legendre.legvander(x, nodes - 1)
    integrals = np.stack([legendre.legval(x, legendre.legint(np.eye(nodes)[k], lbnd=-1))
                          for k in range(nodes)], axis=-1)
    layout = 2 * np.arange(panels)[:, None] + 1 + x
    return w, integrals @ np.linalg.inv(vander), layout, np.tile(np.sqrt(w), panels)


def _quadrature_panels(control: BandLimitedControl) -> int:
    """Panels such that every panel spans at most :data:`QUADRATURE_PHASE` rad of the fastest
    oscillation: the heading rate bound ``sum_j |c_omega,j|`` plus the top harmonic."""
    rate = float(np.abs(control.coefficients[..., 1, :]).sum(-1).max())
    frequency = rate + control.harmonics * abs(control.omega)
    return max(1, math.ceil(control.horizon * frequency / QUADRATURE_PHASE - 1e-9))


def _quadrature_variational(
    system: UnicycleSystem,
    control: BandLimitedControl,
    z0: np.ndarray,
    factors: list[np.ndarray | None],
    sensitivity: bool,
    panels: int | None,
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
    """Trajectory and Gramians of a unicycle system by composite Gauss-Legendre quadrature.

    ``theta`` and the integrators are integrals of the controls, ``(x, y)`` integrals of
    ``nu (cos theta, sin theta)``; the Gramian integrand uses the closed-form
    ``Phi(T, t) B(t)`` (docs/papers/measures.md §8.5).
    """
    w, cum, layout, root_w = _gauss_panels(QUADRATURE_NODES, panels or _quadrature_panels(control))
    half = control.horizon / layout.shape[0] / 2
    t = layout * half  # (P, p)
    u = control(t)  # (..., P, p, m)

    def integrate(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cumulative integrals at the nodes and the total over [0, T] of f, (..., P, p, k)."""
        totals = (w @ f) * half
        starts = np.cumsum(totals, axis=-2) - totals
        return (cum @ f) * half + starts[..., None, :], totals.sum(axis=-2)

    batch = control.batch_shape if z0.ndim == 1 else \
        np.broadcast_shapes(z0.shape[:-1], control.batch_shape)
    slow_nodes, slow_total = integrate(u[..., 1:])  # (omega, v_1..v_p) -> (theta, s_1..s_p)
    theta = z0[..., None, None, system.theta_index] + slow_nodes[..., 0]
    heading = np.exp(1j * theta).view(float).reshape(*theta.shape, 2)  # (cos, sin)
    planar_nodes, planar_total = integrate(u[..., :1] * heading)  # nu (cos, sin) -> (x, y)
    order = system.unicycle_order
    slow_nodes = np.broadcast_to(slow_nodes, (*batch, *slow_nodes.shape[-3:]))
    slow_total = np.broadcast_to(slow_total, (*batch, slow_total.shape[-1]))
    z_nodes = z0[..., None, None, :] + np.concatenate([planar_nodes, slow_nodes], -1)[..., order]
    z_end = z0 + np.concatenate([planar_total, slow_total], -1)[..., order]
    phi_b = system.transported_input_matrix(z_end[..., None, None, :], z_nodes)  # (..., P, p, n, m)
    # (23) as a sum over the nodes: M = sum_j wq_j (Phi B F)(Phi B F)^T = G G^T
    root = root_w * math.sqrt(half)
    nodes = phi_b.reshape(*batch, -1, *phi_b.shape[-2:]) * root[:, None, None]
    grams = []
    for factor in factors:
        g = nodes if factor is None else nodes @ factor
        g = np.swapaxes(g, -2, -3).reshape(*batch, system.state_dim, -1)
        grams.append(g @ np.swapaxes(g, -1, -2))
    sens = None
    if sensitivity:
        basis = control.basis(t).reshape(-1, 2 * control.harmonics + 1)  # (N, L)
        sens = np.einsum("...jnm,jl->...nml", nodes * root[:, None, None], basis)
        sens = sens.reshape(*batch, system.state_dim, -1)
    return z_end, grams, sens


def _variational(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None,
    *,
    input_weight: object | None,
    platform: bool,
    sensitivity: bool,
    method: str,
    steps: int | None,
) -> tuple[np.ndarray, list[np.ndarray], np.ndarray | None]:
    z0 = _prepare(system, control, z0)
    method = _check_method(system, method)
    _check_steps(steps)
    r = _check_weight(input_weight, system.input_dim, "input_weight R")
    factors = _input_factors(system, r, platform)
    if method == "quadrature":
        return _quadrature_variational(system, control, z0, factors, sensitivity, steps)
    return _rk_variational(system, control, z0, factors, sensitivity, method, steps)


def endpoint_jacobian(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    method: str = "auto",
    steps: int | None = None,
) -> np.ndarray:
    """The endogenous Jacobian (eq. 7) restricted to band-limited variations of ``control``.

    ``J_c = d h(z(T)) / dc = C_T int_0^T Phi(T,t) B(t) E(t) dt``, where ``E(t)`` maps a
    coefficient variation to ``du(t)``; shape ``(..., r, m (2k + 1))``, columns in the order
    of :attr:`BandLimitedControl.vector`.
    """
    z_end, _, sens = _variational(system, control, z0, input_weight=None, platform=False,
                                  sensitivity=True, method=method, steps=steps)
    return system.output_jacobian(z_end) @ sens


# --------------------------------------------------------------------------- measures
@dataclass(frozen=True)
class Dexterity:
    """The Gramians of one configuration (or a batch).

    Attributes
    ----------
    final_state
        ``z(T)``, shape ``(..., n)``.
    mobility_matrix
        ``M_T`` of eq. (23), shape ``(..., n, n)``.
    output_jacobian
        ``C_T`` (premultiplied by ``L^T`` when a task-space weight ``Q = L L^T`` is given),
        shape ``(..., r, n)``.
    dexterity_matrix
        ``D_T = C_T M_T C_T^T`` (eq. 22; eq. 28 with a velocity output), weighted by the
        task-space metric ``Q`` as ``L^T D_T L`` with ``Q = L L^T``; shape ``(..., r, r)``.
        Symmetric up to round-off (``eigh`` reads its lower triangle).
    platform_dexterity
        The platform's own dexterity matrix: only the platform's controls vary (the arm's are
        held) and only the outputs the platform owns are kept; shape ``(..., r_p, r_p)``.
    """

    final_state: np.ndarray
    mobility_matrix: np.ndarray
    output_jacobian: np.ndarray
    dexterity_matrix: np.ndarray
    platform_dexterity: np.ndarray


def dexterity(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    input_weight: object | None = None,
    output_weight: object | None = None,
    method: str = "auto",
    steps: int | None = None,
) -> Dexterity:
    """Mobility and dexterity matrices of ``system`` at the configuration ``control``.

    Parameters
    ----------
    system
        The control-affine system.
    control
        Band-limited controls, possibly a batch.
    z0
        Initial state; the system's :meth:`~ControlAffineSystem.initial_state` when None.
    input_weight
        ``R`` of the configuration-space metric (12), an ``(m, m)`` SPD matrix; identity when
        None.
    output_weight
        ``Q`` of the task-space metric, an ``(r, r)`` SPD matrix; identity when None.
    method
        One of :data:`METHODS`.
    steps
        Runge-Kutta steps or quadrature panels; from the default step size when None.

    Raises
    ------
    ValueError
        On mismatched shapes, non-finite values, non-SPD weights or an unknown method.
    """
    q = _check_weight(output_weight, system.output_dim, "output_weight Q")
    z_end, grams, _ = _variational(system, control, z0, input_weight=input_weight,
                                   platform=True, sensitivity=False, method=method, steps=steps)
    c = system.output_jacobian(z_end)
    if q is not None:
        c = np.swapaxes(np.linalg.cholesky(q), -1, -2) @ c
    d = c @ grams[0] @ np.swapaxes(c, -1, -2)
    if len(grams) == 1 and len(system.platform_outputs) == system.output_dim:
        return Dexterity(z_end, grams[0], c, d, d)
    c_p = c[..., list(system.platform_outputs), :]
    return Dexterity(z_end, grams[0], c, d, c_p @ grams[-1] @ np.swapaxes(c_p, -1, -2))


@dataclass(frozen=True)
class EndogenousMeasures:
    """Local endogenous measures of section 3 (arrays carry the batch shape).

    The eigen-decomposition is done once; every measure is derived from it on access.

    Attributes
    ----------
    dexterity_matrix
        ``D_T``, shape ``(..., r, r)``.
    eigenvalues
        Eigenvalues of ``D_T`` in ascending order, as computed (a tiny negative one is
        round-off; the measures use them clipped at 0).
    directions
        Unit eigenvectors, the directions of the ellipsoid's half-axes, as columns.
    platform_dexterity
        The platform's own dexterity matrix (``D_T`` itself for a platform with no arm).
    mobility_matrix
        ``M_T``, or None when only ``D_T`` is known.
    """

    dexterity_matrix: np.ndarray
    eigenvalues: np.ndarray
    directions: np.ndarray
    platform_dexterity: np.ndarray
    mobility_matrix: np.ndarray | None = None

    @property
    def _lam(self) -> np.ndarray:
        return np.maximum(self.eigenvalues, 0.0)

    @property
    def axes(self) -> np.ndarray:
        """Half-axes ``sqrt(lambda_i)`` of the agility ellipsoid (29), ascending."""
        return np.sqrt(self._lam)

    @property
    def agility(self) -> np.ndarray:
        """``sqrt(det D_T)`` (31)."""
        return np.sqrt(np.prod(self._lam, axis=-1))

    @property
    def log_det(self) -> np.ndarray:
        """``log det D_T`` (``-inf`` when singular), the objective for optimisation: the values
        span tens of orders of magnitude."""
        lam = self._lam
        return np.sum(np.log(lam, out=np.full_like(lam, -np.inf), where=lam > 0), axis=-1)

    @property
    def kappa(self) -> np.ndarray:
        """Condition number ``sqrt(lambda_min / lambda_max)`` in [0, 1] (35): 1 isotropic,
        0 singular."""
        lam = self._lam
        return np.sqrt(lam[..., 0] / np.maximum(lam[..., -1], np.finfo(float).tiny))

    @property
    def condition_number(self) -> np.ndarray:
        """The paper's condition number (35), :attr:`kappa`."""
        return self.kappa

    @property
    def cond2(self) -> np.ndarray:
        """The classical 2-norm condition number ``sqrt(lambda_max / lambda_min)`` of the
        endogenous Jacobian, ``1 / kappa`` (inf when singular)."""
        kappa = self.kappa
        return np.where(kappa > 0, 1 / np.maximum(kappa, np.finfo(float).tiny), np.inf)

    @property
    def distortion(self) -> np.ndarray:
        """``tr D_T`` (37)."""
        return np.trace(self.dexterity_matrix, axis1=-2, axis2=-1)

    @property
    def mobility(self) -> np.ndarray:
        """``sqrt(det)`` of the platform's own dexterity matrix (33); the agility for a
        platform with no arm (the MK robot)."""
        if self.platform_dexterity is self.dexterity_matrix:
            return self.agility
        return np.sqrt(np.maximum(np.linalg.det(self.platform_dexterity), 0.0))

    @property
    def reliable(self) -> np.ndarray:
        """False where double precision cannot resolve ``D_T``: ``lambda_min / lambda_max``
        below :data:`RELIABLE_RATIO` (a negative eigenvalue, the mark of an integration error,
        included) or an entry of ``M_T`` above :data:`RELIABLE_GRAMIAN`."""
        lam = self.eigenvalues
        ok = lam[..., 0] >= RELIABLE_RATIO * np.maximum(lam[..., -1], np.finfo(float).tiny)
        if self.mobility_matrix is not None:
            ok &= np.max(np.abs(self.mobility_matrix), axis=(-1, -2)) <= RELIABLE_GRAMIAN
        return ok

    def as_dict(self) -> dict[str, object]:
        """Plain values (lists and floats) for JSON output."""
        out: dict[str, object] = {}
        for key in ("agility", "mobility", "condition_number", "kappa", "cond2", "distortion",
                    "log_det", "reliable", "dexterity_matrix", "eigenvalues", "axes",
                    "directions"):
            value = np.asarray(getattr(self, key))
            out[key] = value.tolist() if value.ndim else value.item()
        return out


def measures_from_dexterity(
    dexterity_matrix: np.ndarray,
    platform_dexterity: np.ndarray | None = None,
    mobility_matrix: np.ndarray | None = None,
) -> EndogenousMeasures:
    """Measures (29)-(37) from a dexterity matrix ``D`` of shape ``(..., r, r)``.

    ``platform_dexterity`` gives the mobility (``D`` itself when None); ``mobility_matrix``
    (``M_T``) only enters the reliability flag.
    """
    d = np.asarray(dexterity_matrix, dtype=float)
    if d.ndim < 2 or d.shape[-1] != d.shape[-2] or not np.all(np.isfinite(d)):
        raise ValueError(f"dexterity matrix must be finite with shape (..., r, r), got {d.shape}")
    lam, vec = np.linalg.eigh(d)
    platform = d if platform_dexterity is None else np.asarray(platform_dexterity, dtype=float)
    return EndogenousMeasures(d, lam, vec, platform, mobility_matrix)


def endogenous_measures(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    input_weight: object | None = None,
    output_weight: object | None = None,
    method: str = "auto",
    steps: int | None = None,
) -> EndogenousMeasures:
    """Local endogenous measures of ``system`` at ``control``; see :func:`dexterity`."""
    dex = dexterity(system, control, z0, input_weight=input_weight, output_weight=output_weight,
                    method=method, steps=steps)
    return measures_from_dexterity(dex.dexterity_matrix, dex.platform_dexterity,
                                   dex.mobility_matrix)


@dataclass(frozen=True)
class GlobalMeasure:
    """A global measure (32, 34, 36, 38): the mean of a local one over a region.

    Attributes
    ----------
    mean
        Monte Carlo estimate of ``(1 / vol X) int_X mu(c) dc``.
    standard_error
        Its standard error, ``std / sqrt(samples)``.
    samples
        Number of configurations drawn.
    """

    mean: float
    standard_error: float
    samples: int


GLOBAL_MEASURES = ("agility", "mobility", "kappa", "distortion")


def global_measures(
    system: ControlAffineSystem,
    horizon: float,
    low: object,
    high: object,
    *,
    samples: int = 256,
    seed: int = 0,
    z0: object | None = None,
    omega: float | None = None,
    batch: int = 256,
    method: str = "auto",
    steps: int | None = None,
    progress: bool = False,
) -> dict[str, GlobalMeasure]:
    """Global agility, mobility, condition number and distortion over a box of coefficients.

    Configurations are drawn uniformly from ``[low, high]`` (coefficient vectors of length
    ``m (2k + 1)``, e.g. :func:`paper_box`) with ``numpy.random.default_rng(seed)`` and
    evaluated in batches of ``batch``.

    Returns
    -------
    dict
        ``{"agility", "mobility", "kappa", "distortion"}`` -> :class:`GlobalMeasure`.
    """
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if low.ndim != 1 or low.shape != high.shape or not np.all(np.isfinite(low + high)) \
            or np.any(low > high):
        raise ValueError("low and high must be finite vectors of equal length with low <= high")
    if samples < 2 or batch < 1:
        raise ValueError(f"need samples >= 2 and batch >= 1, got {samples}, {batch}")
    draws = np.random.default_rng(seed).uniform(low, high, size=(samples, low.size))
    values: dict[str, list[np.ndarray]] = {k: [] for k in GLOBAL_MEASURES}
    starts = range(0, samples, batch)
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="global measures", unit="batch")
    for start in starts:
        control = BandLimitedControl.from_vector(draws[start:start + batch], system.input_dim,
                                                 horizon, omega)
        local = endogenous_measures(system, control, z0, method=method, steps=steps)
        for key in GLOBAL_MEASURES:
            values[key].append(getattr(local, key))
    out = {}
    for key, chunks in values.items():
        v = np.concatenate(chunks)
        out[key] = GlobalMeasure(float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)),
                                 int(v.size))
    return out
