"""The optimal-configuration planner, eqs. (19)-(25) and (29)-(30) (docs/papers/purl2.md §4)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from purl_gym.kinematics import ee_position
from purl_gym.parameters import get_parameters
from purl_gym_agents.control.kernels import cholesky_kernel, packed, position_kernel
from purl_gym_agents.control.plan_problem import (
    MobilityWeighting,
    PlanProblem,
    arm_height_range,
    implied_weights,
    reconstruct_platform,
)
from purl_gym_agents.control.planner import plan, solve

FIG11 = {"platform_start": (-1.0, -1.0, 1.3, math.radians(60.0)),
         "arm_start": np.radians((18.0, 60.0, 90.0, 0.0, 0.0)), "goal": (1.0, 0.5, 0.7)}


def fig11_problem(**kwargs: object) -> PlanProblem:
    options = {"planned_joints": 3, "lift_limits": False, **kwargs}
    return PlanProblem(FIG11["platform_start"], FIG11["arm_start"], FIG11["goal"], "paper-sim",
                       **options)


def random_problem(rng: np.random.Generator, geometry: str, **kwargs: object) -> PlanProblem:
    """A random start inside the joint limits and a reachable goal 0.5-2.5 m away."""
    p = get_parameters(geometry)
    lower, upper = p.arm_limits
    arm = rng.uniform(lower + 0.2 * (upper - lower), upper - 0.2 * (upper - lower))
    lift = rng.uniform(*p.lift_range)
    pose = np.array([*rng.uniform(-1, 1, 2), lift, rng.uniform(-np.pi, np.pi)])
    direction = rng.uniform(-np.pi, np.pi)
    dist = rng.uniform(0.5, 2.5)
    goal_z = rng.uniform(p.lift_range[0] + 0.1, p.lift_range[1] + 0.1)
    goal = [pose[0] + dist * math.cos(direction), pose[1] + dist * math.sin(direction), goal_z]
    options = {"planned_joints": 3 if geometry == "paper-sim" else 5,
               "weights": rng.uniform(0.2, 3.0, 4), "arm_weights": None, **kwargs}
    if options["arm_weights"] is None:
        options["arm_weights"] = rng.uniform(0.5, 2.0, options["planned_joints"])
    return PlanProblem(pose, arm, goal, geometry, **options)


# ---------------------------------------------------------------------------- gradient (23)
@pytest.mark.parametrize("geometry", ["paper-sim", "purl2"])
@pytest.mark.parametrize("lift_limits", [False, True])
def test_gradient_and_hessian_match_finite_differences_of_the_kinematics_cost(geometry, lift_limits):
    rng = np.random.default_rng(7)
    worst_grad = worst_hess = 0.0
    for _ in range(10):
        problem = random_problem(rng, geometry, lift_limits=lift_limits,
                                 reference_arm=None if rng.random() < 0.5 else
                                 rng.uniform(-1, 1, 5))
        z = problem.z0 + rng.normal(0, 0.3, problem.z0.shape)
        z = problem.project(z)
        if lift_limits:  # stay clear of the penalty's kink, where (23) is only one-sided
            s = problem.lift_excess(z)
            assume = abs(s) > 1e-3 or problem.lift_range[0] + 1e-3 < problem.platform(z)[2] \
                < problem.lift_range[1] - 1e-3
            if not assume:
                continue
        cost, grad, hess = problem.cost_gradient_hessian(z)
        assert cost == pytest.approx(problem.cost(z), rel=1e-12)  # scalar model == kinematics
        h = 1e-6
        eye = np.eye(len(z))
        fd = np.array([(problem.cost(z + h * e) - problem.cost(z - h * e)) / (2 * h) for e in eye])
        fd_h = np.array([(problem.cost_and_gradient(z + h * e)[1]
                          - problem.cost_and_gradient(z - h * e)[1]) / (2 * h) for e in eye])
        worst_grad = max(worst_grad, np.max(np.abs(fd - grad)) / max(1.0, np.max(np.abs(grad))))
        worst_hess = max(worst_hess, np.max(np.abs(fd_h - hess)) / max(1.0, np.max(np.abs(hess))))
        np.testing.assert_allclose(hess, hess.T)
    assert worst_grad < 1e-7
    assert worst_hess < 1e-6


def test_reconstruction_25_puts_the_point_of_action_on_the_goal():
    rng = np.random.default_rng(3)
    for geometry in ("paper-sim", "purl2"):
        theta = rng.uniform(-np.pi, np.pi, 50)
        q = rng.uniform(-2, 2, (50, 5))
        goal = np.array([0.3, -1.2, 0.9])
        platform = reconstruct_platform(theta, q, goal, geometry)
        np.testing.assert_allclose(platform[:, 3], theta)
        np.testing.assert_allclose(ee_position(platform, q, geometry), np.broadcast_to(goal, (50, 3)),
                                   atol=1e-14)


# -------------------------------------------------------------------------- Fig. 11 (docs/papers/purl2.md §9)
SPEC_FIG11 = {
    # variant: (weights, platform (x, y, z, theta deg), arm deg, iterations, L0, L)
    "(20) W = I": ("identity", (-0.198, -0.558, 0.876, 41.72), (-0.28, 30.22, 73.01), 131,
                   3.905, 1.5805),
    "(22) literal": ("position-only", (-0.280, -0.460, 0.876, 18.87), (18.00, 30.17, 72.87), 888,
                     3.905, 1.3516),
    "(30) e = distance": (MobilityWeighting(distance="distance"), (0.055, -0.572, 0.943, 45.31),
                          (3.31, 33.87, 87.07), 35, 2.014, 0.9213),
    "(30) e = 0.1": (MobilityWeighting(distance="epsilon"), (-0.351, -0.542, 0.850, 39.82),
                     (-2.18, 26.06, 62.16), 221, 6.922, 2.2303),
}


@pytest.mark.parametrize("variant", list(SPEC_FIG11))
def test_fig11_gradient_method_reproduces_the_spec_reference_table(variant):
    weights, platform, arm, iterations, cost0, cost = SPEC_FIG11[variant]
    problem = fig11_problem(weights=weights)
    result = solve(problem, "gradient")
    assert result.converged and result.gradient_norm < 1e-6
    # pinned on purpose: the spec's reference table (and docs/planner.md) states the count, so
    # a change to the step rule (24) or the stopping test shows here, with the docs to update
    assert result.iterations == iterations
    assert result.armijo_backtracks == 0  # the guard never fires on a paper scenario
    assert result.monotone
    np.testing.assert_allclose(result.platform[:3], platform[:3], atol=5e-4)
    assert math.degrees(result.platform[3]) == pytest.approx(platform[3], abs=5e-3)
    np.testing.assert_allclose(np.degrees(result.arm[:3]), arm, atol=5e-3)
    assert result.cost_history[0] == pytest.approx(cost0, abs=5e-4)
    assert result.cost == pytest.approx(cost, abs=5e-5)
    assert result.ee_error < 1e-12  # by (25)
    # a stationary point of (29): the gradient vanishes and the Hessian is positive definite
    _, grad, hess = problem.cost_gradient_hessian(result.trace[-1])
    assert np.linalg.norm(grad) < 1e-6
    if variant != "(22) literal":  # (22) leaves theta - q1 free: one zero curvature
        assert np.linalg.eigvalsh(hess)[0] > 0


def test_fig11_literal_22_keeps_the_waist_and_turns_the_platform():
    result = solve(fig11_problem(weights="position-only"), "fast")
    assert math.degrees(result.arm[0]) == pytest.approx(18.0, abs=1e-6)


def test_fig11_weights_30_match_the_spec_reading():
    np.testing.assert_allclose(fig11_problem(weights="mobility").weights_m,
                               [0.345, 0.331, 1.06, 1.0], atol=5e-3)
    np.testing.assert_allclose(fig11_problem(weights=MobilityWeighting(distance="epsilon")).weights_m,
                               [2.0, 1.61, 1.06, 1.0], atol=5e-3)


def test_fig11_with_the_lift_range_has_the_same_optimum():
    free = solve(fig11_problem(weights="identity"), "fast")
    limited = solve(fig11_problem(weights="identity", lift_limits=True), "fast")
    np.testing.assert_allclose(limited.trace[-1], free.trace[-1], atol=1e-6)  # stop rule 1e-6
    assert limited.lift_violation == 0.0


def test_tomm_reference_posture_reproduces_the_spec():
    weights, _ = implied_weights(fig11_problem(), np.radians([44.1, 1.99, 25.57, 86.63]))
    result = solve(fig11_problem(weights=weights,
                                 reference_arm=np.radians((0.0, 45.0, 90.0, 0.0, 0.0))), "gradient")
    np.testing.assert_allclose(result.platform[:3], (-0.077, -0.421, 1.186), atol=5e-4)
    assert math.degrees(result.platform[3]) == pytest.approx(50.30, abs=5e-3)
    np.testing.assert_allclose(np.degrees(result.arm[:3]), (-9.76, 22.57, 82.99), atol=5e-3)


# ---------------------------------------------------------------------------- solvers agree
@pytest.mark.parametrize("geometry", ["paper-sim", "purl2"])
def test_gradient_method_fast_solver_and_scipy_land_on_the_same_optimum(geometry):
    rng = np.random.default_rng(11 if geometry == "purl2" else 5)
    for _ in range(6):
        problem = random_problem(rng, geometry, lift_limits=bool(rng.random() < 0.5))
        results = {s: solve(problem, s) for s in ("gradient", "fast", "scipy")}
        for name, r in results.items():
            assert r.converged, (name, r.reason)
            assert r.monotone, name
        ref = results["gradient"].trace[-1]
        # ||grad|| < 1e-6 bounds the distance to the optimum by 1e-6 / lambda_min(H)
        lam = np.linalg.eigvalsh(problem.cost_gradient_hessian(ref)[2])[0]
        for name in ("fast", "scipy"):
            np.testing.assert_allclose(results[name].trace[-1], ref, atol=max(2e-6 / lam, 1e-7),
                                       err_msg=name)
            assert results[name].cost == pytest.approx(results["gradient"].cost, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("geometry", ["paper-sim", "purl2"])
@pytest.mark.parametrize("planned", [1, 2, 4, 5])
def test_any_number_of_planned_joints_and_a_tomm_reference(geometry, planned):
    problem = PlanProblem((-1, -1, 1.0, math.radians(60)), np.radians((18, 60, 90, 10, 5)),
                          (1.0, 0.5, 1.1), geometry, planned_joints=planned, weights="identity",
                          reference_arm=np.radians((0, 45, 80, 0, 20)))
    results = [solve(problem, s) for s in ("gradient", "fast", "scipy")]
    assert all(r.converged for r in results)
    for r in results[1:]:
        np.testing.assert_allclose(r.trace[-1], results[0].trace[-1], atol=1e-5)
    np.testing.assert_array_equal(results[1].arm[planned:], problem.arm_start[planned:])
    if planned == 5:  # q5 does not move the point of action: it goes to its reference
        assert results[1].arm[4] == pytest.approx(math.radians(20))


@pytest.mark.parametrize("size", [1, 2, 3, 4, 5])
def test_cholesky_kernel_against_numpy(size):
    """The generated Cholesky solves (A + shift I) x = b as numpy does, and refuses exactly the
    shifted matrices that are not positive definite."""
    rng = np.random.default_rng(size)
    solve_packed = cholesky_kernel(size)
    rows = [(i, j) for i in range(size) for j in range(i + 1)]
    refused = 0
    for _ in range(200):
        half = rng.normal(size=(size, size))
        matrix = half + half.T + rng.uniform(-1.0, 4.0) * np.eye(size)
        rhs, shift = rng.normal(size=size), float(rng.uniform(0.0, 2.0))
        x = solve_packed([matrix[i, j] for i, j in rows], rhs.tolist(), shift)
        lam = np.linalg.eigvalsh(matrix)[0] + shift
        if x is None:
            refused += 1
            assert lam <= 1e-12
        else:
            assert lam > 0
            np.testing.assert_allclose(x, np.linalg.solve(matrix + shift * np.eye(size), rhs),
                                       rtol=1e-8, atol=1e-10)
    assert 10 < refused < 190  # both branches exercised
    assert [packed(i, j) for i, j in rows] == list(range(len(rows)))


def test_position_kernel_is_compiled_once_per_arm_geometry():
    """Problems with the same chain share one compiled function (the numbers differ); another
    geometry gets its own, and the generated source is straight-line code."""
    a, b = fig11_problem(), fig11_problem(weights="identity", lift_limits=True)
    c = fig11_problem(weights="identity")
    assert a._position.__code__ is c._position.__code__
    assert a._position.__code__ is not b._position.__code__  # with the lift penalty
    d = PlanProblem((0, 0, 1.0, 0), np.zeros(5), (1.0, 0.5, 1.2), "purl2", planned_joints=5)
    assert d._position.__code__ not in (a._position.__code__, b._position.__code__)
    factory = position_kernel(tuple(terms for _, _, terms in d._links), 3, True)
    assert "for " not in factory.source and factory.source.count("cos(") == 4
    assert pickle.loads(pickle.dumps(d)).cost_and_gradient(d.z0)[0] == d.cost_and_gradient(d.z0)[0]


def test_solvers_agree_with_an_active_joint_limit():
    p = get_parameters("paper-sim")
    lower = list(p.arm_lower)
    lower[2] = math.radians(80.0)  # the W = I optimum has q3 = 73.0 deg
    params = p.replace(arm_lower=tuple(lower))
    problem = PlanProblem(FIG11["platform_start"], FIG11["arm_start"], FIG11["goal"], params,
                          planned_joints=3, weights="identity", lift_limits=False)
    results = {s: solve(problem, s) for s in ("gradient", "fast", "scipy")}
    for name, r in results.items():
        assert r.converged, (name, r.reason)
        assert math.degrees(r.arm[2]) == pytest.approx(80.0, abs=1e-9), name
        np.testing.assert_allclose(r.trace[-1], results["gradient"].trace[-1], atol=1e-5)
    _, grad = problem.cost_and_gradient(results["fast"].trace[-1])
    assert grad[3] > 0  # the bound holds q3 up: the cost would decrease below it


def test_optimality_identity_holds_at_every_stationary_point():
    """w_theta (theta_f - theta_i) = W_t11 (q1_f - q1_ref) (docs/papers/purl2.md §4.7)."""
    rng = np.random.default_rng(21)
    for k in range(12):
        geometry = ("paper-sim", "purl2")[k % 2]
        problem = random_problem(rng, geometry, lift_limits=bool(k % 3))
        result = solve(problem, "fast" if k % 2 else "gradient", tol=1e-9 if k % 2 else 1e-6)
        assert result.converged
        z = result.trace[-1]
        q1_free = problem.lower[1] < z[1] < problem.upper[1]
        if q1_free:
            lhs = problem.weights_m[3] * (z[0] - problem.platform_start[3])
            rhs = problem.weights_t[0] * (z[1] - problem.q_ref[0])
            assert lhs == pytest.approx(rhs, abs=1e-6)


# ---------------------------------------------------------------------------- mobility weighting
def test_mobility_weighting_moves_motion_to_the_platform_along_its_heading():
    """Goal 1.15 m ahead (+x) of the same start tool point; weights (30) with e = 0.1."""
    moves, arm_moves, w_x = [], [], []
    for heading in (0.0, 45.0, 90.0):
        pose = np.array([0.0, 0.0, 1.3, math.radians(heading)])
        arm = np.radians([-heading, 60.0, 90.0, 0.0, 0.0])  # the arm points along world +x
        goal = ee_position(pose, arm, "paper-sim") + np.array([1.15, 0.0, 0.0])
        r = plan(pose, arm, goal, "paper-sim", planned_joints=3, solver="fast",
                 weights=MobilityWeighting(distance="epsilon"), lift_limits=False)
        w_x.append(r.weights_m[0])
        moves.append(r.platform[0] - pose[0])
        arm_moves.append(np.linalg.norm(r.arm - arm))
    np.testing.assert_allclose(w_x, [1 / 1.1, 1 / (math.sqrt(0.5) + 0.1), 10.0], rtol=1e-12)
    assert moves[0] > moves[1] > moves[2]  # platform share falls as the heading turns away
    assert arm_moves[0] < arm_moves[1] < arm_moves[2]
    assert moves[0] > 0.75 * 1.15 and moves[2] < 0.55 * 1.15


def test_uniform_weights_trade_platform_against_arm_motion():
    pose = np.array([0.0, 0.0, 1.3, 0.0])
    arm = np.radians([0.0, 60.0, 90.0, 0.0, 0.0])
    goal = ee_position(pose, arm, "paper-sim") + np.array([1.15, 0.0, 0.0])
    moves, arm_moves = [], []
    for w in (0.1, 1.0, 10.0):
        r = plan(pose, arm, goal, "paper-sim", planned_joints=3, weights=(w, w, w, w),
                 solver="fast", lift_limits=False)
        moves.append(r.platform[0])
        arm_moves.append(math.degrees(np.linalg.norm(r.arm - arm)))
    assert 1.05 < moves[0] < 1.15 and moves[0] > moves[1] > moves[2]
    assert arm_moves[0] < 5.0 < arm_moves[1] < arm_moves[2]


# ---------------------------------------------------------------------------- implied weights
def test_implied_weights_make_the_printed_fig11_optimum_stationary():
    problem = fig11_problem()
    z_paper = np.radians([44.1, 1.99, 25.57, 86.63])
    weights, residual = implied_weights(problem, z_paper)
    assert residual < 1e-12 and np.all(weights > 0)
    assert weights[3] == pytest.approx(1.0, abs=0.01)  # the heading row's weight is ~1
    result = solve(fig11_problem(weights=weights), "gradient")
    assert result.converged and result.monotone
    np.testing.assert_allclose(result.trace[-1], z_paper, atol=1e-6)
    np.testing.assert_allclose(result.platform, (0.04, -0.50, 1.14, math.radians(44.1)),
                               atol=5e-3)


# ---------------------------------------------------------------------------- limits and input
def test_arm_height_range():
    assert arm_height_range("paper-sim") == pytest.approx((-2.0, 2.0), abs=1e-6)
    lo, hi = arm_height_range("purl2")
    assert lo < 0.1 < hi
    fixed = arm_height_range("purl2", (0.0, 1.0, 0.5, 0.2, 0.0))
    assert fixed[0] == fixed[1]


@pytest.mark.parametrize("goal, arm", [((1.0, 0.5, 1.2), (0, 0, 0, 0, 0)),
                                       ((2.0, -1.0, 0.8), (0.3, 0.5, 0.4, 0.2, 0.0)),
                                       ((0.6, 0.2, 0.5), (0.0, 1.0, 0.5, -0.2, 0.0))])
def test_fast_solver_counts_each_cost_evaluation_once(monkeypatch, goal, arm):
    """The fast solver's ``evaluations`` is the number of times it evaluated the cost: its
    reduced cost and the full model (the start it records), counted here from outside."""
    from purl_gym_agents.control import planner

    calls = []
    reduced_cost = planner._reduced_cost

    def counted(problem):
        reduced, *rest = reduced_cost(problem)
        return (lambda y: calls.append("reduced") or reduced(y)), *rest

    monkeypatch.setattr(planner, "_reduced_cost", counted)
    problem = PlanProblem((0, 0, 1.0, 0), np.array(arm, float), goal, "purl2")
    model = problem._model
    monkeypatch.setattr(problem, "_model", lambda *a, **k: calls.append("model") or model(*a, **k))
    result = solve(problem, "fast")
    assert result.iterations >= 1 and "reduced" in calls
    assert result.evaluations == len(calls)


def test_reachable_heights_follow_the_joint_limits():
    """Without its joint limits the arm reaches lower (0.44 m below the platform frame against
    0.33 m): a goal between the two depths below the lift's lowest stop is refused only with
    the limits."""
    limited, free = arm_height_range("purl2")[0], arm_height_range("purl2", joint_limits=False)[0]
    assert free < limited - 0.05
    lowest = PlanProblem((0, 0, 1.0, 0), np.zeros(5), (1.0, 0.5, 1.2), "purl2").lift_range[0]
    goal = (1.0, 0.5, lowest + (limited + free) / 2)
    assert PlanProblem((0, 0, 1.0, 0), np.zeros(5), goal, "purl2", joint_limits=False).goal[2] \
        == goal[2]
    with pytest.raises(ValueError, match="cannot be reached"):
        PlanProblem((0, 0, 1.0, 0), np.zeros(5), goal, "purl2")


def test_unreachable_goal_height_raises():
    with pytest.raises(ValueError, match="cannot be reached"):
        PlanProblem(FIG11["platform_start"], FIG11["arm_start"], (1.0, 0.5, 3.5), "paper-sim")
    with pytest.raises(ValueError, match="cannot be reached"):
        PlanProblem((0, 0, 1.0, 0), np.zeros(5), (1.0, 1.0, 2.5), "purl2")
    # without the lift range the platform absorbs any height: no error
    PlanProblem((0, 0, 1.0, 0), np.zeros(5), (1.0, 1.0, 2.5), "purl2", lift_limits=False)


@pytest.mark.parametrize("kwargs, message", [
    ({"platform_start": (0, 0, 1.0, float("nan"))}, "finite"),
    ({"platform_start": (0, 0, 1.0)}, "platform_start must have shape"),
    ({"arm_start": np.zeros(3)}, "arm_start must have shape"),
    ({"goal": (1.0, float("inf"), 0.5)}, "finite"),
    ({"goal": np.zeros((2, 3))}, "goal must have shape"),
    ({"weights": (1, 1, -1, 1)}, "weights"),
    ({"weights": (1, 1, 1)}, "weights must have shape"),
    ({"weights": "uniform"}, "unknown weights"),
    ({"arm_weights": (1, 0, 1, 1, 1)}, "arm_weights"),
    ({"planned_joints": 6}, "planned_joints"),
    ({"reference_arm": np.zeros(2)}, "reference_arm"),
    ({"arm_start": np.radians((0, 0, -20, 0, 0))}, "outside the joint limits"),
])
def test_bad_input_raises_value_error(kwargs, message):
    args = {"platform_start": (0, 0, 1.0, 0), "arm_start": np.radians((18, 60, 90, 0, 0)),
            "goal": (1.0, 1.5, 0.5), "params": "purl2", **kwargs}
    with pytest.raises(ValueError, match=message):
        PlanProblem(**args)


def test_bad_solver_options_raise():
    problem = fig11_problem(weights="identity")
    with pytest.raises(ValueError, match="unknown solver"):
        solve(problem, "newton")
    with pytest.raises(ValueError, match="tol"):
        solve(problem, "fast", tol=0.0)
    with pytest.raises(ValueError, match="step"):
        solve(problem, "gradient", step=-1.0)


def test_iteration_cap_and_lift_violation_are_reported_not_silent():
    problem = fig11_problem(weights="identity")
    capped = solve(problem, "gradient", max_iter=10)
    assert not capped.converged and "max_iter" in capped.reason and capped.iterations == 10
    # the start posture put on the goal needs the lift far below its range
    stuck = solve(fig11_problem(weights="identity", lift_limits=True), "gradient", max_iter=0)
    assert not stuck.converged
    assert "lift range" in stuck.reason and stuck.lift_violation > 0.3


def test_summary_reports_degrees():
    result = solve(fig11_problem(weights="identity"), "fast")
    summary = result.summary()
    assert summary["platform"][3] == pytest.approx(41.72, abs=5e-3)
    assert summary["arm"][:3] == pytest.approx([-0.28, 30.22, 73.01], abs=5e-3)
    assert summary["converged"] is True


# --------------------------------------------------------------------------- the interface
def test_plan_runs_the_solver_and_budget_it_is_given():
    args = (FIG11["platform_start"], FIG11["arm_start"], FIG11["goal"], "paper-sim")
    options = {"planned_joints": 3, "weights": "identity", "lift_limits": False}
    fast = plan(*args, **options, solver="fast")
    assert fast.solver == "fast" and fast.summary()["solver"] == "fast"
    short = plan(*args, **options, max_iter=3)
    assert short.iterations == 3 and not short.converged
    # the default solver is the paper's gradient method
    assert solve(fig11_problem(weights="identity")).solver == "gradient"


def test_the_summary_reports_the_weights_and_the_solver():
    result = solve(fig11_problem(weights="identity", arm_weights=2.0), "fast")
    summary = result.summary()
    assert summary["weights_m"] == [1.0, 1.0, 1.0, 1.0] and summary["weights_t"] == [2.0, 2.0, 2.0]
    assert summary["solver"] == "fast"


def test_without_joint_limits_the_arm_is_unbounded():
    problem = fig11_problem(joint_limits=False)
    assert np.all(np.isinf(problem.upper)) and np.all(np.isinf(problem.lower))


def test_unknown_weights_are_refused_with_the_presets():
    with pytest.raises(ValueError, match=r"^unknown weights 'heavy'; expected one of 'mobility', "
                                         r"'identity'(, '[\w-]+')* or \(w_x, w_y, w_z, w_theta\)$"):
        fig11_problem(weights="heavy")


def test_with_no_iteration_every_solver_reports_its_start_as_not_converged():
    gradient = solve(fig11_problem(weights="identity"), "gradient", max_iter=0)
    fast = solve(fig11_problem(weights="identity"), "fast", max_iter=0)
    for result in (gradient, fast):
        assert (result.converged, result.iterations) == (False, 0)
        assert result.reason.startswith("max_iter = 0 reached with ||grad L|| = ")
        assert result.lift_violation == 0.0  # no lift range: nothing to violate
    # both measure the projected gradient of the whole problem at the start
    assert fast.gradient_norm == pytest.approx(gradient.gradient_norm, rel=1e-9)
    assert gradient.step > 0.0 and fast.step is None  # eta belongs to the gradient method


@pytest.mark.parametrize("solver", ["gradient", "fast"])
def test_the_history_starts_at_the_start_and_holds_each_accepted_iterate_once(solver):
    problem = fig11_problem(weights="identity")
    result = solve(problem, solver)
    assert result.cost_history[0] == pytest.approx(problem.cost(problem.z0), rel=1e-12)
    assert len(result.cost_history) == len(result.trace)
    assert np.all(np.any(np.diff(result.trace, axis=0) != 0.0, axis=1))  # no iterate twice
