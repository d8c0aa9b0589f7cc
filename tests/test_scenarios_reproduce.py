"""The paper's scenarios: the readings of purl_gym.scenarios, the reproductions (docs/papers/purl2.md §9)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from purl_gym.cli import main
from purl_gym.kinematics import ee_position
from purl_gym.scenarios import SCENARIOS, get_scenario
from purl_gym_agents.control.plan_problem import PlanProblem, implied_weights
from purl_gym_agents.control.two_phase import SchemeConfig, TwoPhaseScheme, run_scheme
from purl_gym_agents.papers.reproduction import (
    experiment_runs,
    fig10_plan,
    fig11_plans,
    fig12_plans,
    wheel_distances,
)


def test_every_scenario_has_a_consistent_start():
    for s in SCENARIOS.values():
        pose = s.start_pose()
        assert pose.shape == (4,) and np.all(np.isfinite(pose))
        assert len(s.arm_start) == 5 and len(s.goal) == 3
        assert s.planned_joints == (3 if s.geometry == "paper-sim" else 5)
    exp1 = get_scenario("exp1").start_pose()
    tool = ee_position(exp1, get_scenario("exp1").arm_start, "purl2")
    assert tool[2] == pytest.approx(1.30, abs=1e-12) and exp1[2] == pytest.approx(1.169, abs=1e-3)
    with pytest.raises(ValueError, match="unknown scenario"):
        get_scenario("fig13")


# ---------------------------------------------------------------------------- Fig. 10
def test_fig10_start_is_the_printed_start_point_in_the_shoulder_plane():
    s = get_scenario("fig10")
    tool = ee_position(s.start_pose(), s.arm_start, s.geometry)
    np.testing.assert_allclose(tool[[0, 2]] - s.goal_array[[0, 2]], [0.866, 1.666], atol=5e-4)
    assert tool[1] == 0.0


def test_fig10_plan_and_why_the_printed_optimum_is_not_reproduced():
    s = get_scenario("fig10")
    r = fig10_plan()
    assert r.converged and r.monotone
    assert r.platform[1] == 0.0 and r.platform[3] == 0.0 and r.arm[0] == 0.0  # stays in the plane
    np.testing.assert_allclose([r.platform[0], r.platform[2] - s.goal_array[2]], [-0.887, 0.737], atol=5e-4)
    np.testing.assert_allclose(np.degrees(r.arm[1:3]), [15.05, 109.57], atol=5e-3)
    # the printed optimum is stationary for no non-negative weights from this start
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          lift_limits=False)
    _, residual = implied_weights(problem, np.radians([0.0, 0.0, *s.reported["arm_deg"]]))
    assert residual > 0.5
    # and the start implied by W = I stationarity at it (docs/planner.md, Fig. 10 reading) makes it a saddle
    implied = PlanProblem((1.96788, 0.0, 0.56319, 0.0), np.radians((0.0, 96.1884, -77.5748, 0, 0)),
                          (0.0, 0.0, 0.0), "paper-sim", planned_joints=3, weights="identity",
                          lift_limits=False)
    _, grad, hess = implied.cost_gradient_hessian(np.radians([0.0, 0.0, 36.22, 79.28]))
    assert np.linalg.norm(grad) < 1e-3 and np.linalg.eigvalsh(hess)[0] < 0


# ---------------------------------------------------------------------------- Fig. 11
def test_fig11_implied_weights_reproduce_the_printed_optimum():
    s = get_scenario("fig11")
    results = fig11_plans()
    r = results["implied W_m"]
    assert r.converged and r.monotone
    np.testing.assert_allclose(r.platform[:3], s.reported["platform"][:3], atol=5e-3)
    assert math.degrees(r.platform[3]) == pytest.approx(s.reported["platform"][3], abs=0.05)
    np.testing.assert_allclose(np.degrees(r.arm[:3]), s.reported["arm_deg"], atol=5e-3)
    assert r.weights_m[3] == pytest.approx(1.0, abs=0.01)
    # no reading of (30) does
    for label in ("(30) e = distance", "(30) e = 0.1"):
        assert np.max(np.abs(results[label].platform[:3] - s.reported["platform"][:3])) > 0.05


# ---------------------------------------------------------------------------- Fig. 12
def test_fig12_start_reading():
    s = get_scenario("fig12")
    pose, arm = s.start_pose(), np.asarray(s.arm_start)
    # the lift on the lower stop of the paper-sim range, the point of action as close to the
    # text's "desired point" (-0.95, 1.07, 0.64) as that allows
    assert pose[2] == pytest.approx(0.70)
    point = ee_position(pose, arm, s.geometry)
    np.testing.assert_allclose(point, [-1.0872, 1.3370, 0.7979], atol=1e-4)
    distance = np.linalg.norm(point - s.reported["start_fragments"]["desired_point"])
    assert distance == pytest.approx(0.339, abs=1e-3)
    # optimality identity (docs/papers/purl2.md §4.7): theta_i - q1_i = theta_f - q1_f = -118.64 deg (mod 360)
    diff = (math.degrees(pose[3] - arm[0]) + 118.64 + 180.0) % 360.0 - 180.0
    assert diff == pytest.approx(0.0, abs=0.01)


def test_fig12_w_equal_i_returns_to_the_printed_optimum():
    s = get_scenario("fig12")
    r = fig12_plans()["(20) W = I"]
    assert r.converged and r.monotone and r.armijo_backtracks == 0
    # heading and arm to the printed digits; the platform from (25) within the printed rounding
    assert math.degrees(r.platform[3]) == pytest.approx(s.reported["platform"][3], abs=0.005)
    np.testing.assert_allclose(np.degrees(r.arm[:3]), s.reported["arm_deg"], atol=0.005)
    np.testing.assert_allclose(r.platform[:3], s.reported["platform"][:3], atol=5e-3)
    np.testing.assert_allclose(r.platform[:3], [0.2693, -0.5615, 0.7049], atol=1e-4)
    assert r.ee_error < 1e-12


# ---------------------------------------------------------------------------- experiments
@pytest.fixture(scope="module")
def exp1_runs():
    return experiment_runs("exp1")


def test_exp1_full_pipeline_matches_the_spec_reference(exp1_runs):
    run = exp1_runs["W from (30), e = distance"]
    assert run.success
    h = run.handover["platform"]
    np.testing.assert_allclose(h[:2], (0.814, 1.111), atol=6e-4)
    assert math.degrees(h[3]) == pytest.approx(70.11, abs=5e-3)
    assert run.handover_time == pytest.approx(2.14, abs=0.006)
    assert math.hypot(1.0 - h[0], 1.5 - h[1]) == pytest.approx(0.432, abs=1e-3)  # 0.8 x reach
    plan = run.plan
    np.testing.assert_allclose(plan.weights_m, (1.73, 0.78, 1.54, 1.0), atol=5e-3)
    np.testing.assert_allclose(plan.platform[:3], (0.952, 1.210, 0.599), atol=5e-4)
    assert math.degrees(plan.platform[3]) == pytest.approx(66.35, abs=5e-3)
    np.testing.assert_allclose(np.degrees(plan.arm), (14.24, 28.42, 99.26, 2.56, 0.0), atol=5e-3)
    # pinned on purpose: the spec's table and docs/planner.md state about 2500 iterations, the
    # cost of the stiff lift penalty's small fixed step (eta = 0.0021, checked next)
    assert plan.iterations == pytest.approx(2497, abs=3)
    assert plan.step == pytest.approx(0.0021, abs=5e-5)  # the stiff lift penalty
    assert plan.lift_violation == pytest.approx(1e-3, abs=2e-4)  # lift at its lower stop
    assert run.final_error < 1e-6
    # the lift and arm end on the plan, and V never increased within each phase
    np.testing.assert_allclose(run.platform[-1], plan.platform, atol=2e-6)
    np.testing.assert_allclose(run.arm[-1], plan.arm, atol=1e-12)
    for phase in (0, 1):
        v = run.V[run.phase == phase]
        assert np.max(np.diff(v)) <= 1e-12


def test_exp1_with_the_papers_weights(exp1_runs):
    plan = exp1_runs["paper's W = (10, 10, 2.66, 1)"].plan
    np.testing.assert_allclose(plan.platform[:3], (0.891, 1.190, 0.599), atol=5e-4)
    assert math.degrees(plan.platform[3]) == pytest.approx(61.36, abs=5e-3)
    np.testing.assert_allclose(np.degrees(plan.arm), (9.24, 25.21, 91.29, 0.34, 0.0), atol=5e-3)
    assert plan.iterations == pytest.approx(2274, abs=3)  # pinned: the spec's Exp. 1 table


def test_exp2_full_pipeline():
    run = experiment_runs("exp2")["W from (30), e = distance"]
    assert run.success and run.final_error < 1e-6
    h = run.handover["platform"]
    np.testing.assert_allclose(h[:2], (2.714, 2.677), atol=6e-4)
    assert math.degrees(h[3]) == pytest.approx(51.62, abs=0.015)
    assert run.handover_time == pytest.approx(4.88, abs=0.002)
    np.testing.assert_allclose(run.plan.platform[:3], (2.874, 2.733, 0.599), atol=5e-4)
    assert math.degrees(run.plan.platform[3]) == pytest.approx(49.13, abs=0.015)


def test_wheel_distances_of_a_turn_on_the_spot_and_a_straight_line():
    line = np.array([[0.0, 0.0, 1.0, 0.0], [0.5, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, 0.0]])
    assert wheel_distances(line, 0.225) == pytest.approx((1.0, 1.0))
    turn = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 1.0, math.pi / 2]])
    right, left = wheel_distances(turn, 0.225)
    assert right == pytest.approx(0.225 * math.pi / 2) and left == pytest.approx(-right)


def test_scheme_state_machine_for_policies():
    """The controller used step by step from measured states, as a policy would."""
    s = get_scenario("exp1")
    scheme = TwoPhaseScheme(s.goal, "purl2", SchemeConfig(solver="fast"))
    scheme.reset(s.start_pose(), s.arm_start)
    cmd = scheme.step(s.start_pose(), s.arm_start)
    assert cmd.phase == "approach" and cmd.nu > 0 and cmd.lift == pytest.approx(s.start_pose()[2])
    near = np.array([0.9, 1.3, s.start_pose()[2], 1.0])
    cmd = scheme.step(near, s.arm_start)
    assert scheme.phase == "converge" and scheme.plan_result.converged
    assert cmd.phase == "converge"
    with pytest.raises(ValueError):
        scheme.step(near[:3], s.arm_start)


def test_scheme_reports_a_failed_plan_and_stops(monkeypatch):
    import purl_gym_agents.control.two_phase as pipeline
    from purl_gym_agents.control.planner import solve

    monkeypatch.setattr(pipeline, "solve", lambda problem, solver: solve(problem, solver, max_iter=1))
    s = get_scenario("exp1")
    run = run_scheme(s.start_pose(), s.arm_start, s.goal, s.geometry, SchemeConfig(solver="gradient"))
    assert not run.success and "planner did not converge" in run.reason
    assert run.phase[-1] == 3  # "failed"
    assert run.time[-1] == pytest.approx(run.handover_time)


def test_scheme_step_before_reset_is_an_error():
    with pytest.raises(RuntimeError, match="reset"):
        TwoPhaseScheme((1.0, 1.5, 0.5)).step((0, 0, 1.0, 0), np.zeros(5))


def test_scheme_unreachable_goal_raises_at_the_handover():
    scheme = TwoPhaseScheme((1.0, 1.5, 3.0), "purl2")
    scheme.reset((0, 0, 1.0, 0), np.radians((18, 60, 90, 0, 0)))
    with pytest.raises(ValueError, match="cannot be reached"):
        scheme.step((0.9, 1.3, 1.0, 1.0), np.radians((18, 60, 90, 0, 0)))


def test_reproduce_command_json():
    assert main(["reproduce", "scenarios", "--only", "fig11", "fig12", "--json"]) == 0


def test_reproduce_command_prints_ours_beside_the_papers(capsys):
    main(["reproduce", "scenarios", "--only", "fig10", "fig11", "--json"])
    out = capsys.readouterr().out
    data = json.loads(out.strip().splitlines()[-1])
    assert set(data) == {"fig10", "fig11"}
    assert data["fig10"]["paper"]["arm_deg"] == [36.22, 79.28]
    assert "not reproduced" in data["fig10"]["explanation"]
    variants = {v["variant"]: v for v in data["fig11"]["variants"]}
    assert variants["(20) W = I"]["iterations"] == 131  # pinned: the spec's Fig. 11 table
    assert "paper" in out and "(0.040, -0.500, 1.140, 44.10)" in out
