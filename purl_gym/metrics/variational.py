"""The linearisation of a control-affine system along its trajectory (measures paper, eq. 8).

For ``z' = f(z) + g(z) u`` under a band-limited control, ``xi' = A(t) xi + B(t) du``: the
trajectory, the state Gramian ``M_T`` (eq. 23: ``W' = A W + W A^T + B R^-1 B^T``,
``W(0) = 0``) and the sensitivity to the control's coefficients (the endogenous Jacobian,
eq. 7). Two integrators, both vectorised over batches of configurations:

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
from functools import cache

import numpy as np

from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.systems import ControlAffineSystem, UnicycleSystem
from purl_gym.validation import whole_number

__all__ = ["DEFAULT_STEP", "METHODS", "endpoint_jacobian", "simulate", "spd_weight", "variational"]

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
    if steps is not None:
        whole_number(steps, "steps", 1)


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


def spd_weight(weight: object | None, size: int, name: str) -> np.ndarray | None:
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


def variational(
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
    """``z(T)``, the Gramians ``M_T`` (eq. 23) and, if asked, the coefficient sensitivity.

    Parameters
    ----------
    system, control, z0
        The system, its band-limited control (possibly a batch) and the initial state (the
        system's default when None).
    input_weight
        ``R`` of the configuration-space metric (12); identity when None.
    platform
        Also return the platform's Gramian (the arm's controls held at 0) as the last one,
        where the system has inputs beyond the platform's.
    sensitivity
        Also integrate ``S' = A S + B E(t)``, the state's sensitivity to the coefficients.
    method, steps
        One of :data:`METHODS`; Runge-Kutta steps or quadrature panels (None: the default).

    Raises
    ------
    ValueError
        On mismatched shapes, non-finite values, a non-SPD weight or an unknown method.
    """
    z0 = _prepare(system, control, z0)
    method = _check_method(system, method)
    _check_steps(steps)
    r = spd_weight(input_weight, system.input_dim, "input_weight R")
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
    z_end, _, sens = variational(system, control, z0, input_weight=None, platform=False,
                                  sensitivity=True, method=method, steps=steps)
    return system.output_jacobian(z_end) @ sens
