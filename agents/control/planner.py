"""The solvers of the PURL-II paper's optimal-configuration planner: eq. (24) and two others.

``docs/papers/purl2.md`` §4; the problem, its cost (29) and the reconstruction (25) are
:mod:`purl_gym_agents.control.plan_problem`'s. Three solvers minimise the same cost from the
same start ``z0 = (theta_m,i, q_t,i)``:

``gradient``
    The paper's method (24): ``z <- P(z - eta grad L)`` with the analytic gradient (23), fixed
    step ``eta = 1 / lambda_max(H_GN(z0))``, the Armijo guard of §4.5 (halve ``eta`` for one
    step if the cost would not decrease enough) and the stop rule ``||grad L|| < tol``
    (projected gradient when a joint limit is active).
``fast``
    Projected Newton on the exact Hessian of the same cost, shifted to positive definite where
    it is not, with Armijo backtracking; same stop rule. Cost, gradient, Hessian and the Newton
    solve run as straight-line code generated for the problem's arm geometry
    (:mod:`purl_gym_agents.control.kernels`).
``scipy``
    :func:`scipy.optimize.minimize` (L-BFGS-B with the joint limits as bounds) on the same cost
    and analytic gradient, the reference.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from purl_gym.kinematics import ee_position
from purl_gym.parameters import RobotParameters
from purl_gym_agents.control.kernels import cholesky_kernel, packed
from purl_gym_agents.control.plan_problem import ParamsLike, PlanProblem, WeightsLike

__all__ = ["LIFT_TOLERANCE", "SOLVERS", "PlanResult", "plan", "solve"]

SOLVERS = ("gradient", "fast", "scipy")
ARMIJO_SIGMA = 1e-4
"""Sufficient-decrease constant of the Armijo guard (docs/papers/purl2.md §4.5)."""
_ROUNDING = 4 * np.finfo(float).eps
LIFT_TOLERANCE = 1e-2
"""Lift-range violation (m) above which a solve is reported as not converged."""
_MAX_ITER = {"gradient": 50_000, "fast": 500, "scipy": 5_000}
_MAX_NEWTON_STEP = 1.0
"""Longest first trial step of the projected Newton method (rad), a guard far from the optimum."""


@dataclass(frozen=True)
class PlanResult:
    """Planned final configuration and the solver's diagnostics.

    Attributes
    ----------
    platform
        Final platform pose ``(x, y, z, theta)`` from the reconstruction (25).
    arm
        Final arm configuration ``q1..q5`` (unplanned joints at their start values).
    converged
        ``True`` when the (projected) gradient norm fell below ``tol`` and the lift range is
        respected to within :data:`LIFT_TOLERANCE`.
    reason
        Why the solve stopped.
    iterations
        Solver iterations.
    cost
        Final cost; ``cost_history`` holds the cost after every accepted iterate.
    gradient_norm
        Norm of the (projected) gradient at the result.
    solver
        ``gradient``, ``fast`` or ``scipy``.
    weights_m, weights_t
        Diagonals of ``W_m`` and ``W_t`` used.
    step
        ``eta`` of the gradient method (``None`` for the other solvers).
    armijo_backtracks
        Step halvings by the Armijo guard (gradient method).
    evaluations
        Cost evaluations.
    lift_violation
        Distance of the planned lift height outside the lift range (m; 0 inside).
    trace
        Decision vectors ``(theta, q1..q_nt)`` of every accepted iterate, shape ``(k, 1 + n_t)``.
    goal
        The goal ``X_t,d``.
    params
        The robot parameter set.
    """

    platform: np.ndarray
    arm: np.ndarray
    converged: bool
    reason: str
    iterations: int
    cost: float
    cost_history: np.ndarray
    gradient_norm: float
    solver: str
    weights_m: np.ndarray
    weights_t: np.ndarray
    step: float | None
    armijo_backtracks: int
    evaluations: int
    lift_violation: float
    trace: np.ndarray
    goal: np.ndarray
    params: RobotParameters

    @property
    def ee_error(self) -> float:
        """Distance of the planned point of action from the goal (m), by forward kinematics.

        Zero up to rounding, since the platform is reconstructed by (25).
        """
        return float(np.linalg.norm(ee_position(self.platform, self.arm, self.params)
                                    - self.goal))

    @property
    def monotone(self) -> bool:
        """Whether the cost never increased from one accepted iterate to the next."""
        return bool(np.all(np.diff(self.cost_history) <= 1e-15 * max(1.0, self.cost_history[0])))

    def summary(self) -> dict[str, object]:
        """JSON-friendly view; angles in degrees."""
        return {
            "platform": [*map(float, self.platform[:3]), math.degrees(self.platform[3])],
            "arm": np.degrees(self.arm).tolist(),
            "converged": self.converged,
            "reason": self.reason,
            "iterations": self.iterations,
            "cost": self.cost,
            "initial_cost": float(self.cost_history[0]),
            "gradient_norm": self.gradient_norm,
            "solver": self.solver,
            "weights_m": self.weights_m.tolist(),
            "weights_t": self.weights_t.tolist(),
            "step": self.step,
            "armijo_backtracks": self.armijo_backtracks,
            "evaluations": self.evaluations,
            "lift_violation": self.lift_violation,
            "ee_error": self.ee_error,
            "monotone": self.monotone,
        }


@dataclass
class _Run:
    z: np.ndarray
    iterations: int
    history: list[float]
    trace: list[np.ndarray]
    converged: bool
    reason: str
    evaluations: int
    step: float | None = None
    backtracks: int = 0
    gradient_norm: float = math.nan
    displacement: tuple[float, float, float] | None = None
    """``X_m,f - X_m,i`` of (25) at ``z``, where the solver has it at hand."""


def _stops(run: _Run, gnorm: float, tol: float, max_iter: int) -> bool:
    """The stop rule every solver shares: the (projected) gradient below ``tol``, converged, or
    the iteration cap reached; sets ``run``'s outcome."""
    if gnorm < tol:
        run.converged, run.reason = True, f"||grad L|| = {gnorm:.2e} < {tol:g}"
        return True
    if run.iterations >= max_iter:
        run.reason = f"max_iter = {max_iter} reached with ||grad L|| = {gnorm:.2e}"
        return True
    return False


def _solve_gradient(problem: PlanProblem, tol: float, max_iter: int, step: float | None) -> _Run:
    """Gradient method (24) with the Armijo guard and joint-limit projection.

    The fixed step is ``eta = 1 / lambda_max(H_GN)`` at ``z0``; it is re-evaluated only when the
    lift penalty switches on or off, since its stiffness ``2 mu J_z^T J_z`` changes the largest
    curvature by orders of magnitude.
    """
    z = problem.z0.copy()
    if step is not None and not step > 0:
        raise ValueError(f"step must be positive, got {step}")

    def fixed_step(at: np.ndarray) -> float:
        return step or 1.0 / float(np.linalg.eigvalsh(problem.gauss_newton_hessian(at))[-1])

    eta = fixed_step(z)
    penalised = bool(problem.lift_excess(z) != 0.0)
    cost, grad = problem.cost_and_gradient(z)
    run = _Run(z, 0, [cost], [z], False, "", 1, eta)
    while True:
        gnorm = float(np.linalg.norm(problem.projected_gradient(z, grad)))
        if _stops(run, gnorm, tol, max_iter):
            break
        trial_eta = eta
        while True:
            trial = problem.project(z - trial_eta * grad)  # (24)
            trial_cost, trial_grad = problem.cost_and_gradient(trial)
            run.evaluations += 1
            # Armijo guard; the slack admits changes below the rounding of the cost.
            if trial_cost <= cost + ARMIJO_SIGMA * grad @ (trial - z) + _ROUNDING * abs(cost):
                break
            trial_eta *= 0.5
            run.backtracks += 1
            if trial_eta < eta * 2.0**-60:
                run.reason = "Armijo guard found no decrease along the gradient"
                break
        if run.reason:
            break
        z, cost, grad = trial, trial_cost, trial_grad
        run.iterations += 1
        run.history.append(cost)
        run.trace.append(z)
        if bool(problem.lift_excess(z) != 0.0) != penalised:
            penalised = not penalised
            eta = fixed_step(z)
    run.z, run.gradient_norm = z, gnorm
    return run


_Shape = list[tuple[int, int, float, float, float, float]]
"""Per shape variable of :func:`_solve_fast`: index in ``y``, packed diagonal index, reference,
weight, lower and upper limit."""


def _reduced_cost(problem: PlanProblem) -> tuple[Callable, Callable, _Shape, int]:
    """The cost (29) on the reduced variables ``y = (beta, q2..q_m)`` of :func:`_solve_fast`,
    with the split of ``beta`` and the held shape joints eliminated.

    Returns ``reduced(y) -> (cost, grad, hess, q1, g_q1, dp)``, ``decision(y, q1)`` (the full
    decision vector ``z``), the shape variables and ``m``, the number of reduced variables.
    """
    n = problem.n
    lower, upper = problem.lower.tolist(), problem.upper.tolist()
    ref, diag = problem._ref, problem._diag
    w_theta, w_1 = diag[0], diag[1]
    # The coupled shape joints are the leading run q2..q_m (PlanProblem._coupled), so
    # y = (beta, q2..q_m) holds exactly the variables that move the point of action.
    m = 1 + len(problem._coupled)
    held = [min(max(ref[k], lower[k]), upper[k]) for k in range(m + 1, n + 1)]  # z[m+1:]
    constant = sum([diag[k] * (v - ref[k]) ** 2 for k, v in enumerate(held, m + 1)])
    shape = [(i, packed(i, i), ref[i + 1], diag[i + 1], lower[i + 1], upper[i + 1])
             for i in range(1, m)]
    """Per shape variable ``y[i] = q_{i+1}``: its diagonal entry, reference, weight, limits."""
    share, waist_low, waist_high = w_theta / (w_theta + w_1), lower[1], upper[1]
    split_curvature = 2.0 * w_theta * w_1 / (w_theta + w_1)
    position = problem._position

    def reduced(y: list[float]) -> tuple:
        cost, grad, _, dp, hess = position(y, True)
        q1 = ref[1] + share * (y[0] - ref[0] - ref[1])  # the split minimising the quadratic
        if waist_low <= q1 <= waist_high:
            hess[0] += split_curvature
        else:
            q1 = waist_low if q1 < waist_low else waist_high
            hess[0] += 2.0 * w_theta
        dtheta, dq1 = y[0] - q1 - ref[0], q1 - ref[1]
        g_q1 = grad[0] + 2.0 * w_1 * dq1  # full gradient of the waist row
        if (q1 <= waist_low and g_q1 > 0.0) or (q1 >= waist_high and g_q1 < 0.0):
            g_q1 = 0.0
        cost += w_theta * dtheta * dtheta + w_1 * dq1 * dq1 + constant
        grad[0] += 2.0 * w_theta * dtheta  # the heading row
        for i, d, q_ref, weight, _, _ in shape:
            dev = y[i] - q_ref
            cost += weight * dev * dev
            grad[i] += 2.0 * weight * dev
            hess[d] += 2.0 * weight
        return cost, grad, hess, q1, g_q1, dp

    def decision(y: list[float], q1: float) -> list[float]:
        return [y[0] - q1, q1, *y[1:], *held]

    return reduced, decision, shape, m


def _solve_fast(problem: PlanProblem, tol: float, max_iter: int) -> _Run:
    """Projected Newton on the reduced variables ``(beta, coupled shape joints)``.

    Two exact eliminations shrink the problem without changing its minimisers:

    * the split of ``beta = theta + q1`` between the heading and the waist only enters the
      quadratic ``w_theta (theta - theta_i)^2 + w_1 (q1 - q1_ref)^2``, minimised in closed form
      (clipped to the waist limits); at the optimum ``w_theta dtheta = w_1 dq1`` (docs/papers/purl2.md §4.7);
    * shape joints that do not move the point of action (q5; q4 when ``d5 = 0``) sit at their
      reference, clipped to their limits.

    Each step solves ``(H_ff + tau I) d = -g_f`` with the exact Hessian on the variables not held
    by an active limit (``tau = 0`` where ``H_ff`` is positive definite, otherwise the first of
    ``tau_k = 4^k 10^-3 max |diag H_ff|`` that makes it so), then backtracks along the projected
    arc, from a first step of at most :data:`_MAX_NEWTON_STEP`, until the Armijo condition
    holds. The stop rule is the same as for the other solvers: the projected gradient of the
    full cost (29) below ``tol``. The cost and the Newton system are the straight-line kernels
    of :mod:`purl_gym_agents.control.kernels`; the Hessian is packed by lower rows.
    """
    reduced, decision, shape, m = _reduced_cost(problem)
    solve_all = cholesky_kernel(m)
    z_start = problem.z0.tolist()
    y = [z_start[0] + z_start[1], *z_start[2:m + 1]]
    cost, grad, hess, q1, g_q1, dp = reduced(y)
    z = decision(y, q1)
    run = _Run(problem.z0, 0, [cost], [z_start], False, "", 1)
    if z != z_start:  # the eliminations moved the start: record it as the first iterate
        run.history.insert(0, problem._model(z_start, False)[0])
        run.trace.append(z)
        run.evaluations += 1
    everything = list(range(m))
    while True:
        free, g_free, sub, solve_free = _free_system(shape, everything, y, grad, hess, solve_all)
        gnorm = math.hypot(g_q1, *g_free)
        if _stops(run, gnorm, tol, max_iter):
            break
        run.iterations += 1
        direction = _shifted_newton_direction(solve_free, sub, [-g for g in g_free])
        step = _projected_search(reduced, run, y, cost, free, g_free, direction, shape)
        if step is None:
            run.reason = "projected Newton found no decrease"
            break
        y, (cost, grad, hess, q1, g_q1, dp) = step
        run.history.append(cost)
        run.trace.append(decision(y, q1))
    run.z = np.array(decision(y, q1))
    run.gradient_norm = gnorm
    run.displacement = dp
    return run


def _free_system(shape: _Shape, everything: list[int], y: list[float], grad: list[float],
                 hess: list[float], solve_all: Callable) -> tuple[list[int], list[float],
                                                                  list[float], Callable]:
    """The Newton system of :func:`_solve_fast` on the variables not held by an active limit
    (the gradient pushes into it): their indices, gradient, packed Hessian and Cholesky kernel."""
    blocked = [i for i, _, _, _, low, high in shape
               if (y[i] <= low and grad[i] > 0.0) or (y[i] >= high and grad[i] < 0.0)]
    if not blocked:
        return everything, grad, hess, solve_all
    free = [a for a in everything if a not in blocked]
    g_free = [grad[a] for a in free]
    sub = [hess[packed(a, b)] for i, a in enumerate(free) for b in free[:i + 1]]
    return free, g_free, sub, cholesky_kernel(len(free))


def _shifted_newton_direction(solve_free: Callable, sub: list[float], neg_g: list[float]
                              ) -> list[float]:
    """``d`` of ``(H_ff + tau I) d = -g_f``: ``tau = 0`` where ``H_ff`` is positive definite,
    otherwise the first of ``tau_k = 4^k 10^-3 max |diag H_ff|`` that makes it so."""
    shift = 0.0
    while (direction := solve_free(sub, neg_g, shift)) is None:  # shift to pos. definite
        shift = max(4.0 * shift,
                    1e-3 * max([abs(sub[packed(i, i)]) for i in range(len(neg_g))]))
    return direction


def _projected_search(reduced: Callable, run: _Run, y: list[float], cost: float, free: list[int],
                      g_free: list[float], direction: list[float], shape: _Shape
                      ) -> tuple[list[float], tuple] | None:
    """Backtracking of :func:`_solve_fast` along the projected arc from ``y``, from a first step
    of at most :data:`_MAX_NEWTON_STEP`, until the Armijo condition holds: the accepted point and
    its ``reduced`` values, or ``None`` when the step shrinks below ``1e-12``."""
    length = math.hypot(*direction)
    t = _MAX_NEWTON_STEP / length if length > _MAX_NEWTON_STEP else 1.0
    while True:
        trial = list(y)
        for a, d in zip(free, direction, strict=True):
            trial[a] += t * d
        for i, _, _, _, low, high in shape:
            v = trial[i]
            if v < low or v > high:
                trial[i] = low if v < low else high
        # Armijo along the projected arc: the linear decrease g^T (trial - y).
        decrease = sum([g * (trial[a] - y[a]) for a, g in zip(free, g_free, strict=True)])
        trial_out = reduced(trial)
        run.evaluations += 1
        if trial_out[0] <= cost + ARMIJO_SIGMA * decrease + _ROUNDING * abs(cost):
            return trial, trial_out
        t *= 0.5
        if t < 1e-12:
            return None


def _solve_scipy(problem: PlanProblem, tol: float, max_iter: int) -> _Run:
    """:func:`scipy.optimize.minimize` (L-BFGS-B) on the same cost and gradient (23)."""
    trace = [problem.z0.copy()]
    bounds = [(None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
              for lo, hi in zip(problem.lower, problem.upper, strict=True)]
    res = minimize(problem.cost_and_gradient, problem.z0, jac=True, method="L-BFGS-B",
                   bounds=bounds, callback=lambda zk: trace.append(np.array(zk, float)),
                   options={"maxiter": max_iter, "gtol": tol / 10, "ftol": 1e-16})
    z = np.asarray(res.x, float)
    _, grad = problem.cost_and_gradient(z)
    gnorm = float(np.linalg.norm(problem.projected_gradient(z, grad)))
    if not np.array_equal(trace[-1], z):
        trace.append(z)
    history = [float(c) for c in np.atleast_1d(problem.cost(np.array(trace)))]
    converged = gnorm < tol
    reason = (f"||grad L|| = {gnorm:.2e} < {tol:g}" if converged
              else f"scipy stopped ({res.message}) with ||grad L|| = {gnorm:.2e}")
    return _Run(z, int(res.nit), history, trace, converged, reason, int(res.nfev) + 1,
                gradient_norm=gnorm)


def solve(
    problem: PlanProblem,
    solver: str = "gradient",
    *,
    tol: float = 1e-6,
    max_iter: int | None = None,
    step: float | None = None,
) -> PlanResult:
    """Minimise the cost (29) of ``problem`` with one of :data:`SOLVERS`.

    Parameters
    ----------
    problem
        The problem.
    solver
        ``"gradient"`` (eq. 24), ``"fast"`` (projected Newton) or ``"scipy"``.
    tol
        Stop when the norm of the (projected) gradient falls below ``tol``.
    max_iter
        Iteration cap (default: 50000 gradient steps, 500 Newton steps, 5000 scipy iterations).
    step
        Step ``eta`` of the gradient method; default ``1 / lambda_max(H_GN(z0))``.

    Returns
    -------
    PlanResult
        ``converged`` is ``False`` with a ``reason`` when the cap was hit, the line search
        failed or the planned lift height lies outside the lift range.
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown solver {solver!r}; expected one of {', '.join(SOLVERS)}")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    max_iter = _MAX_ITER[solver] if max_iter is None else int(max_iter)
    if max_iter < 0:
        raise ValueError(f"max_iter must be >= 0, got {max_iter}")
    if solver == "gradient":
        run = _solve_gradient(problem, tol, max_iter, step)
    elif solver == "fast":
        run = _solve_fast(problem, tol, max_iter)
    else:
        run = _solve_scipy(problem, tol, max_iter)
    z = run.z.tolist()
    dp = run.displacement or problem._model(z, False)[3]  # X_m,f - X_m,i, eq. (25)
    x, y, lift, _ = problem._start
    platform = np.array([x + dp[0], y + dp[1], lift + dp[2], z[0]])
    converged, reason = run.converged, run.reason
    violation = 0.0
    if problem.lift_range is not None:
        low, high = problem._lift
        violation = float(max(low - platform[2], platform[2] - high, 0.0))
        if violation > LIFT_TOLERANCE:
            converged = False
            reason = (f"planned lift height {platform[2]:.4f} m lies {violation:.4f} m outside "
                      f"the lift range {problem.lift_range}; {reason}")
    return PlanResult(
        platform=platform, arm=np.array([*z[1:], *problem._unplanned]), converged=converged,
        reason=reason,
        iterations=run.iterations, cost=run.history[-1], cost_history=np.array(run.history),
        gradient_norm=run.gradient_norm, solver=solver, weights_m=problem.weights_m,
        weights_t=problem.weights_t, step=run.step, armijo_backtracks=run.backtracks,
        evaluations=run.evaluations, lift_violation=violation, trace=np.array(run.trace),
        goal=problem.goal, params=problem.params,
    )


def plan(
    platform_start: Sequence[float] | np.ndarray,
    arm_start: Sequence[float] | np.ndarray,
    goal: Sequence[float] | np.ndarray,
    params: ParamsLike = "purl2",
    *,
    planned_joints: int = 5,
    weights: WeightsLike = "mobility",
    arm_weights: float | Sequence[float] | np.ndarray | None = None,
    reference_arm: Sequence[float] | np.ndarray | None = None,
    solver: str = "gradient",
    lift_limits: bool = True,
    joint_limits: bool = True,
    tol: float = 1e-6,
    max_iter: int | None = None,
    step: float | None = None,
) -> PlanResult:
    """Plan the optimal final configuration that puts the point of action on ``goal``.

    Builds a :class:`PlanProblem` (see it for the parameters) and runs :func:`solve`. Angles in
    radians, lengths in metres.

    Examples
    --------
    >>> import numpy as np
    >>> res = plan((-1, -1, 1.3, np.radians(60)), np.radians((18, 60, 90, 0, 0)),
    ...            (1, 0.5, 0.7), "paper-sim", planned_joints=3, weights="identity",
    ...            lift_limits=False)
    >>> res.converged, res.iterations
    (True, 131)
    """
    problem = PlanProblem(platform_start, arm_start, goal, params, planned_joints=planned_joints,
                          weights=weights, arm_weights=arm_weights, reference_arm=reference_arm,
                          lift_limits=lift_limits, joint_limits=joint_limits)
    return solve(problem, solver, tol=tol, max_iter=max_iter, step=step)
