"""The optimal-configuration problem of the PURL-II paper's planner, eqs. (19)-(25) and (29)-(30).

``docs/papers/purl2.md`` §4. The decision vector is ``z = (theta_m,f, q_t,f)``
(platform heading and the planned arm joints, eq. 19); the platform's final position follows
from the goal by the reconstruction (25), ``X_m,f = X_t,d - R(theta_m,f) f(q_t,f)``, so the
point of action always ends on the goal (constraint 21). The cost is (29) with the heading
row::

    L(z) = dm^T W_m dm + (q_t,f - q_ref)^T W_t (q_t,f - q_ref) [+ mu s^2]
    dm   = (X_m,f(z) - X_m,i, theta_m,f - theta_m,i)

with ``W_m = diag(w_x, w_y, w_z, w_theta)``, ``W_t`` diagonal, ``q_ref`` the initial posture
(minimal movement, eqs. 20/22/29) or a desired task posture (the paper's TOMM variant) and the
optional lift-range penalty ``mu s^2`` of docs/papers/purl2.md §4.6 (``s`` = how far the reconstructed
lift height lies outside the lift range, ``mu = 1e3``). Joint limits are a box on the planned
joints, enforced by projection.

The solvers are :mod:`purl_gym_agents.control.planner`'s.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize, nnls

from purl_gym.kinematics import arm_jacobian, arm_position, as_array, ee_position
from purl_gym.metrics.mobility import mobility_weights
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym_agents.control.kernels import packed, position_kernel

__all__ = [
    "LIFT_PENALTY",
    "WEIGHT_PRESETS",
    "MobilityWeighting",
    "ParamsLike",
    "PlanProblem",
    "WeightsLike",
    "arm_height_range",
    "implied_weights",
    "reconstruct_platform",
]

WEIGHT_PRESETS = {
    "identity": (1.0, 1.0, 1.0, 1.0),  # eq. (20): W_m = I
    "position-only": (1.0, 1.0, 1.0, 0.0),  # eq. (22) literal: no heading row
}
"""Named explicit weight sets ``(w_x, w_y, w_z, w_theta)``; ``"mobility"`` selects eq. (30)."""
LIFT_PENALTY = 1e3
"""``mu`` of the lift-range penalty ``mu s^2`` (docs/papers/purl2.md §4.6)."""

ParamsLike = RobotParameters | str


@dataclass(frozen=True)
class MobilityWeighting:
    """Options of the mobility-derived weights ``W_m`` of eq. (30), as read in docs/papers/purl2.md §4.3.

    Attributes
    ----------
    distance
        ``"distance"``: ``e`` is the platform-goal distance floored at ``eps`` (the default);
        ``"epsilon"``: ``e = eps``.
    omega
        Yaw rate at which the mobility (28) is evaluated (rad/s); 0 gives ``nu_hat = 1``.
    k1
        Gain of ``w_z = k1 / ((z_d - z_EE)^2 + eps_z)``.
    eps, eps_z
        Regularisers of the ``w_x, w_y`` and ``w_z`` denominators.
    """

    distance: str = "distance"
    omega: float = 0.0
    k1: float = 1.0
    eps: float = 0.1
    eps_z: float = 1e-2

    def weights(
        self, platform_pose: np.ndarray, goal: np.ndarray, ee_height: float, params: ParamsLike
    ) -> np.ndarray:
        """``(w_x, w_y, w_z, w_theta)`` of eq. (30) at the given planning state."""
        return mobility_weights(platform_pose, goal, ee_height, self.omega, params, self.k1,
                                self.eps, self.eps_z, self.distance)


WeightsLike = str | Sequence[float] | np.ndarray | MobilityWeighting


def reconstruct_platform(
    theta: float, q_t: np.ndarray, goal: np.ndarray, params: ParamsLike = "purl2"
) -> np.ndarray:
    """Platform pose ``(x, y, z, theta)`` that puts the point of action on ``goal``, eq. (25).

    ``X_m,f = X_t,d - R(theta) f(q_t)``; batched over leading dimensions of ``theta``/``q_t``.
    """
    theta = as_array(theta, None, "theta")
    f = arm_position(q_t, params)
    goal = as_array(goal, 3, "goal")
    c, s = np.cos(theta), np.sin(theta)
    x = goal[..., 0] - (c * f[..., 0] - s * f[..., 1])  # (25)
    y = goal[..., 1] - (s * f[..., 0] + c * f[..., 1])
    z = goal[..., 2] - f[..., 2]
    return np.stack(np.broadcast_arrays(x, y, z, theta), axis=-1)


@functools.lru_cache(maxsize=256)
def _height_range(params: RobotParameters, fixed: tuple[float | None, ...],
                  limits: bool) -> tuple[float, float]:
    lower, upper = params.arm_limits if limits else (np.full(5, -np.pi), np.full(5, np.pi))
    free = [i for i in (1, 2, 3) if fixed[i] is None]  # q2..q4 move the height
    base = np.array([0.0 if v is None else v for v in fixed])
    if not free:
        h = float(arm_position(base, params)[2])
        return h, h
    axes = np.meshgrid(*[np.linspace(lower[i], upper[i], 37) for i in free], indexing="ij")
    grid = np.broadcast_to(base, (*axes[0].shape, 5)).copy()
    for i, ax in zip(free, axes, strict=True):
        grid[..., i] = ax
    heights = arm_position(grid, params)[..., 2].ravel()
    points = grid.reshape(-1, 5)
    bounds = [(lower[i], upper[i]) for i in free]

    def extreme(sign: float) -> float:
        def fun(x: np.ndarray) -> tuple[float, np.ndarray]:
            q = base.copy()
            q[free] = x
            return sign * float(arm_position(q, params)[2]), sign * arm_jacobian(q, params)[2, free]

        start = points[np.argmin(sign * heights), free]
        res = minimize(fun, start, jac=True, method="L-BFGS-B", bounds=bounds)
        return sign * min(float(res.fun), float(np.min(sign * heights)))

    return extreme(1.0), extreme(-1.0)


def arm_height_range(
    params: ParamsLike = "purl2",
    fixed_arm: Sequence[float | None] = (None,) * 5,
    joint_limits: bool = True,
) -> tuple[float, float]:
    """Lowest and highest tool-point height of the arm above the platform frame {1} (m).

    Parameters
    ----------
    params
        Parameter set.
    fixed_arm
        Five entries; a number holds that joint fixed (rad), ``None`` lets it move.
    joint_limits
        Respect ``params.arm_lower``/``arm_upper`` (otherwise every joint turns freely).
    """
    p = get_parameters(params)
    if len(fixed_arm) != 5:
        raise ValueError(f"fixed_arm must have 5 entries, got {len(fixed_arm)}")
    fixed = tuple(None if v is None else float(v) for v in fixed_arm)
    return _height_range(p, fixed, bool(joint_limits))


class PlanProblem:
    """One instance of the optimal-configuration problem (29), ready for a solver.

    Parameters
    ----------
    platform_start
        Initial platform pose ``q_m,i = (x, y, z, theta)`` (m, rad).
    arm_start
        Initial arm configuration ``q_t,i = (q1..q5)`` (rad).
    goal
        Desired point of action ``X_t,d = (x, y, z)`` in the world frame (m).
    params
        Robot parameter set (name or :class:`~purl_gym.parameters.RobotParameters`).
    planned_joints
        ``n_t``: the planner moves ``q1..q_{n_t}``; the others stay at ``arm_start``. The paper's
        simulations plan 3 (the wrist centre), its experiments all 5.
    weights
        ``"mobility"`` (eq. 30 at the start state, default options), a
        :class:`MobilityWeighting`, ``"identity"`` (eq. 20), ``"position-only"`` (eq. 22
        literal) or an explicit ``(w_x, w_y, w_z, w_theta)``.
    arm_weights
        Diagonal of ``W_t`` (scalar or ``n_t`` values); default 1 (the paper's ``W_t = I``).
    reference_arm
        ``None``: ``q_ref = q_t,i`` (minimal movement, eq. 29 as printed). Otherwise the desired
        task posture ``q_t,d`` of the TOMM variant (5 values, or ``n_t``).
    lift_limits
        Add the lift-range penalty of docs/papers/purl2.md §4.6 (range ``params.lift_range``).
    joint_limits
        Keep the planned joints inside ``params.arm_lower``/``arm_upper`` by projection.

    Raises
    ------
    ValueError
        On malformed or non-finite input, negative weights, a start outside the joint limits, or
        a goal height that no lift height and arm posture can reach.
    """

    def __init__(
        self,
        platform_start: Sequence[float] | np.ndarray,
        arm_start: Sequence[float] | np.ndarray,
        goal: Sequence[float] | np.ndarray,
        params: ParamsLike = "purl2",
        *,
        planned_joints: int = 5,
        weights: WeightsLike = "mobility",
        arm_weights: float | Sequence[float] | np.ndarray | None = None,
        reference_arm: Sequence[float] | np.ndarray | None = None,
        lift_limits: bool = True,
        joint_limits: bool = True,
    ) -> None:
        self.params = p = get_parameters(params)
        self.platform_start = _vector(platform_start, 4, "platform_start")
        self.arm_start = _vector(arm_start, 5, "arm_start")
        self.goal = _vector(goal, 3, "goal")
        if not isinstance(planned_joints, (int, np.integer)) or not 1 <= planned_joints <= 5:
            raise ValueError(f"planned_joints must be an integer in 1..5, got {planned_joints!r}")
        self.n = n = int(planned_joints)
        self.weights_m = self._mobile_weights(weights)
        self.weights_t = self._arm_weights(arm_weights)
        if reference_arm is None:
            self.q_ref = self.arm_start[:n].copy()
        else:
            ref = as_array(reference_arm, None, "reference_arm")
            if ref.shape not in ((5,), (n,)):
                raise ValueError(f"reference_arm must have 5 or {n} (planned) entries, "
                                 f"got shape {ref.shape}")
            self.q_ref = ref[:n].copy()
        self.tomm = reference_arm is not None
        self.lift_range = p.lift_range if lift_limits else None
        lower, upper = p.arm_limits
        self.lower = np.concatenate([[-np.inf], lower[:n] if joint_limits else np.full(n, -np.inf)])
        self.upper = np.concatenate([[np.inf], upper[:n] if joint_limits else np.full(n, np.inf)])
        q0 = self.arm_start[:n]
        if np.any(q0 < self.lower[1:] - 1e-9) or np.any(q0 > self.upper[1:] + 1e-9):
            raise ValueError(
                f"arm_start {np.degrees(q0).round(3).tolist()} deg lies outside the joint limits "
                f"[{np.degrees(self.lower[1:]).round(1).tolist()}, "
                f"{np.degrees(self.upper[1:]).round(1).tolist()}] deg of {p.name!r}"
            )
        self.z0 = np.concatenate([[self.platform_start[3]], q0])
        self._check_reachable(joint_limits)
        # The arm chain of docs/papers/purl2.md §2.3 for the solvers' inner loop. Each link (a2, a3, d5) of
        # non-zero length has the elevation phi = phi0 + sum(c * q_k) over the planned joints
        # q2..q4 (k = joint number - 2, the index into the "shape" vector q2..q_nt); unplanned
        # joints are folded into phi0.
        elevations = ((p.a2, {0: 1.0}), (p.a3, {0: 1.0, 1: -1.0}),
                      (p.d5, {0: 1.0, 1: -1.0, 2: -1.0}))
        self._links = tuple(
            (length,
             sum(c * self.arm_start[k + 1] for k, c in coef.items() if k + 2 > n),
             tuple((k, c) for k, c in coef.items() if k + 2 <= n))
            for length, coef in elevations if length > 0
        )
        self._coupled = tuple(sorted({k for _, _, terms in self._links for k, _ in terms}))
        """Shape joints (q2.. as indices 0..) that move the point of action: a leading run, since
        each link's elevation sums q2 up to its own joint (the fast solver relies on it)."""
        assert self._coupled == tuple(range(len(self._coupled)))
        self._d1 = float(p.d1)
        self._target = tuple(float(v) for v in self.goal - self.platform_start[:3])
        self._wp = tuple(float(w) for w in self.weights_m[:3])
        self._goal_z = float(self.goal[2])
        self._lift = None if self.lift_range is None else tuple(map(float, self.lift_range))
        self._ref = (float(self.platform_start[3]), *map(float, self.q_ref))
        self._start = tuple(map(float, self.platform_start))
        self._unplanned = tuple(map(float, self.arm_start[n:]))
        self._diag = (float(self.weights_m[3]), *map(float, self.weights_t))
        self._position = self._position_kernel()

    def _position_kernel(self) -> Callable:
        """The position term of (29) and the lift penalty over ``y = (beta, coupled shape
        joints)``: :func:`~purl_gym_agents.control.kernels.position_kernel` for this problem's chain."""
        factory = position_kernel(tuple(terms for _, _, terms in self._links),
                                  len(self._coupled), self._lift is not None)
        return factory([float(length) for length, _, _ in self._links],
                       [float(phi0) for _, phi0, _ in self._links], self._d1, self._target,
                       self._wp, self._lift, self._goal_z, LIFT_PENALTY)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        del state["_position"]  # compiled code: rebuilt on unpickling
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._position = self._position_kernel()

    # ------------------------------------------------------------------ set-up
    def _mobile_weights(self, weights: WeightsLike) -> np.ndarray:
        if isinstance(weights, str):
            if weights == "mobility":
                weights = MobilityWeighting()
            elif weights in WEIGHT_PRESETS:
                return np.array(WEIGHT_PRESETS[weights])
            else:
                known = ", ".join(repr(k) for k in ("mobility", *WEIGHT_PRESETS))
                raise ValueError(f"unknown weights {weights!r}; expected one of {known} or "
                                 "(w_x, w_y, w_z, w_theta)")
        if isinstance(weights, MobilityWeighting):
            ee_height = float(ee_position(self.platform_start, self.arm_start, self.params)[2])
            return weights.weights(self.platform_start, self.goal, ee_height, self.params)
        w = _vector(weights, 4, "weights")
        if np.any(w < 0) or np.any(w[:3] == 0):
            raise ValueError(f"weights (w_x, w_y, w_z, w_theta) must be >= 0 with positive "
                             f"w_x, w_y, w_z, got {w.tolist()}")
        return w

    def _arm_weights(self, arm_weights: float | Sequence[float] | np.ndarray | None) -> np.ndarray:
        if arm_weights is None:
            return np.ones(self.n)
        w = as_array(arm_weights, None, "arm_weights")
        if w.ndim == 0:
            w = np.full(self.n, float(w))
        if w.shape != (self.n,) or np.any(w <= 0):
            raise ValueError(f"arm_weights (diagonal of W_t) must be a positive scalar or "
                             f"{self.n} positive values, got {w.tolist()}")
        return w

    def _check_reachable(self, joint_limits: bool) -> None:
        if self.lift_range is None:
            return
        fixed = [None if i < self.n else float(v) for i, v in enumerate(self.arm_start)]
        h_lo, h_hi = arm_height_range(self.params, fixed, joint_limits)
        lo, hi = self.lift_range[0] + h_lo, self.lift_range[1] + h_hi
        if not lo - 1e-9 <= self.goal[2] <= hi + 1e-9:
            raise ValueError(
                f"goal height {self.goal[2]:.4f} m cannot be reached: lift range "
                f"[{self.lift_range[0]:.3f}, {self.lift_range[1]:.3f}] m plus arm heights "
                f"[{h_lo:.3f}, {h_hi:.3f}] m cover [{lo:.3f}, {hi:.3f}] m"
            )

    # ------------------------------------------------------------------ evaluation
    def arm(self, z: np.ndarray) -> np.ndarray:
        """Full arm configuration ``(..., 5)`` of decision vectors ``z`` of shape ``(..., 1+n_t)``."""
        z = np.asarray(z, float)
        q = np.broadcast_to(self.arm_start, (*z.shape[:-1], 5)).copy()
        q[..., : self.n] = z[..., 1:]
        return q

    def platform(self, z: np.ndarray) -> np.ndarray:
        """Reconstructed platform pose ``(..., 4)`` of eq. (25)."""
        z = np.asarray(z, float)
        return reconstruct_platform(z[..., 0], self.arm(z), self.goal, self.params)

    def lift_excess(self, z: np.ndarray) -> np.ndarray:
        """Signed distance ``s`` of the reconstructed lift height outside the lift range (m)."""
        if self.lift_range is None:
            return np.zeros(np.shape(z)[:-1])
        lift = self.goal[2] - arm_position(self.arm(z), self.params)[..., 2]
        return lift - np.clip(lift, *self.lift_range)

    def cost(self, z: np.ndarray) -> np.ndarray | float:
        """Cost (29) (+ lift penalty); batched over leading dimensions of ``z``."""
        z = np.asarray(z, float)
        dm = self.platform(z)
        dm = dm - self.platform_start  # (x, y, z, theta) rows of the mobile term
        dq = z[..., 1:] - self.q_ref
        cost = (dm**2 @ self.weights_m + dq**2 @ self.weights_t
                + LIFT_PENALTY * self.lift_excess(z) ** 2)
        return float(cost) if cost.ndim == 0 else cost

    def _jacobian(self, z: Sequence[float]) -> np.ndarray:
        """``d P / d (beta, q2..q_nt)`` at ``z`` (3 x n_t): the point of action's Jacobian.

        ``rho = sum_j L_j cos phi_j`` and ``h = d1 + sum_j L_j sin phi_j`` over the links of the
        chain (docs/papers/purl2.md §2.3), differentiated through the elevations ``phi_j``.
        """
        shape = z[2:]
        rho, rho_q, h_q = 0.0, [0.0] * len(shape), [0.0] * len(shape)
        for length, phi0, terms in self._links:
            phi = phi0
            for k, c in terms:
                phi += c * shape[k]
            lc, ls = length * math.cos(phi), length * math.sin(phi)
            rho += lc
            for k, c in terms:
                rho_q[k] -= ls * c
                h_q[k] += lc * c
        cb, sb = math.cos(z[0] + z[1]), math.sin(z[0] + z[1])
        return np.array([[-rho * sb, *(r * cb for r in rho_q)],
                         [rho * cb, *(r * sb for r in rho_q)], [0.0, *h_q]])

    def _model(self, z: Sequence[float], hessian: bool) -> tuple:
        """Cost (29), gradient (23) and optionally the exact Hessian over the full ``z``.

        ``z = (theta, q1, q2..)`` maps to the position variables ``(beta, coupled q2..)`` with
        ``beta = theta + q1`` (the joints that do not move the point of action add nothing to
        the position term); the heading and arm rows add ``w_theta (theta - theta_i)^2`` and
        ``(q - q_ref)^T W_t (q - q_ref)``. Returns ``(L, dL, s, X_m,f - X_m,i, d2L or None)``.
        """
        m, coupled = len(z), len(self._coupled)
        value, dpos, excess, dp, hpos = self._position([z[0] + z[1], *z[2:2 + coupled]], hessian)
        ref, diag = self._ref, self._diag
        # (23): -2 (SP, SP, R J_v)^T W_p dp + penalty; zero for the uncoupled joints
        grad = [dpos[0], *dpos, *[0.0] * (m - 2 - coupled)]
        cost = value
        for a in range(m):
            dev = z[a] - ref[a]
            cost += diag[a] * dev * dev
            grad[a] += 2.0 * diag[a] * dev  # (23): 2 (w_theta dtheta, W_t dq)
        if not hessian:
            return cost, grad, excess, dp, None
        index = [0, 0, *range(1, coupled + 1)] + [None] * (m - 2 - coupled)
        hess = [[0.0 if a is None or b is None else hpos[packed(max(a, b), min(a, b))]
                 for b in index] for a in index]
        for a in range(m):
            hess[a][a] += 2.0 * diag[a]
        return cost, grad, excess, dp, hess

    def cost_and_gradient(self, z: np.ndarray) -> tuple[float, np.ndarray]:
        """Cost (29) and its analytic gradient (23) at one decision vector ``z``."""
        cost, grad = self._model(np.asarray(z, float).tolist(), False)[:2]
        return cost, np.array(grad)

    def cost_gradient_hessian(self, z: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Cost (29), gradient (23) and the exact Hessian at one decision vector ``z``."""
        cost, grad, _, _, hess = self._model(np.asarray(z, float).tolist(), True)
        return cost, np.array(grad), np.array(hess)

    def gauss_newton_hessian(self, z: np.ndarray) -> np.ndarray:
        """``H_GN = 2 (G^T W_m G + diag(0, W_t)) [+ 2 mu J_z^T J_z]`` at ``z`` (docs/papers/purl2.md §4.5).

        ``G = d(X_m,f, theta)/dz``; the penalty term is added where the lift penalty is active.
        """
        z = np.asarray(z, float).tolist()
        excess = self._model(z, False)[2]
        jp = self._jacobian(z)[:, [0, 0, *range(1, self.n)]]  # columns (theta, q1, q2..)
        hess = 2.0 * (jp.T * self.weights_m[:3]) @ jp + 2.0 * np.diag(self._diag)
        if excess != 0.0:
            hess += 2.0 * LIFT_PENALTY * np.outer(jp[2], jp[2])
        return hess

    # ------------------------------------------------------------------ constraints
    def project(self, z: np.ndarray) -> np.ndarray:
        """Clip the planned joints to their limits (the heading is unbounded)."""
        return np.clip(z, self.lower, self.upper)

    def projected_gradient(self, z: np.ndarray, grad: np.ndarray) -> np.ndarray:
        """The gradient with the components that push into an active joint limit zeroed."""
        blocked = ((z <= self.lower) & (grad > 0)) | ((z >= self.upper) & (grad < 0))
        return np.where(blocked, 0.0, grad)


def implied_weights(problem: PlanProblem, z: Sequence[float] | np.ndarray) -> tuple[np.ndarray, float]:
    """Mobile weights ``W_m`` for which ``z`` is a stationary point of the cost (29) of ``problem``.

    The gradient (23) is linear in ``(w_x, w_y, w_z, w_theta)`` for fixed ``W_t`` and ``q_ref``,
    so the stationarity conditions ``grad L(z) = 0`` are solved for non-negative weights by
    :func:`scipy.optimize.nnls` (docs/papers/purl2.md §4.8: the weights behind a reported optimum).
    The problem's own ``W_m`` is not used; the lift penalty is ignored.

    Returns
    -------
    weights, residual
        ``(w_x, w_y, w_z, w_theta)`` and the norm of the remaining gradient (0 when exact).
    """
    z = _vector(z, 1 + problem.n, "z")
    dp = problem._model(z.tolist(), False)[3]
    jp = problem._jacobian(z.tolist())[:, [0, 0, *range(1, problem.n)]]
    system = np.zeros((1 + problem.n, 4))
    system[:, :3] = -2.0 * (jp * np.array(dp)[:, None]).T  # (23): -2 (SP, R J_v)^T W_p dp
    system[0, 3] = 2.0 * (z[0] - problem.platform_start[3])
    rhs = np.zeros(1 + problem.n)
    rhs[1:] = -2.0 * problem.weights_t * (z[1:] - problem.q_ref)
    weights, residual = nnls(system, rhs)
    return weights, float(residual)


def _vector(value: object, size: int, name: str) -> np.ndarray:
    arr = as_array(value, size, name)
    if arr.ndim != 1:
        raise ValueError(f"{name} must have shape ({size},), got shape {arr.shape}")
    return arr.copy()
