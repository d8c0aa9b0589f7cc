"""The Lyapunov posture controller, eqs. (31)-(36) (docs/papers/purl2.md §6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from purl_gym.kinematics import twist_to_wheel_rates
from purl_gym.parameters import get_parameters
from purl_gym_agents.control.posture import (
    FAST_GAINS,
    RECOMMENDED_GAINS,
    PostureGains,
    closed_loop_step,
    integrate_unicycle,
    lyapunov,
    lyapunov_rate,
    posture_control,
    posture_controller,
    posture_errors,
    saturate_twist,
    simulate_posture,
)


def test_errors_in_the_goal_frame():
    # robot 2 m behind a goal that faces +y, itself facing +y: on the goal's -x axis, aligned
    e, alpha, theta = posture_errors((1.0, -1.0, math.pi / 2), (1.0, 1.0, math.pi / 2))
    assert (e, alpha, theta) == pytest.approx((2.0, 0.0, 0.0), abs=1e-12)
    # goal straight behind the robot: alpha = -pi (the wrap is [-pi, pi))
    e, alpha, theta = posture_errors((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    assert e == pytest.approx(1.0) and alpha == pytest.approx(-math.pi)
    # sideways: the goal is to the robot's right
    e, alpha, _ = posture_errors((0.0, 1.0, 0.0), (0.0, 0.0, 0.0))
    assert alpha == pytest.approx(-math.pi / 2)


def test_errors_are_invariant_under_a_rigid_motion_of_robot_and_goal():
    rng = np.random.default_rng(0)
    pose, goal = rng.uniform(-2, 2, (50, 3)), rng.uniform(-2, 2, (50, 3))
    c, s, shift = math.cos(0.7), math.sin(0.7), np.array([3.0, -1.0])

    def move(p: np.ndarray) -> np.ndarray:
        out = p.copy()
        out[:, 0], out[:, 1] = c * p[:, 0] - s * p[:, 1] + shift[0], s * p[:, 0] + c * p[:, 1] + shift[1]
        out[:, 2] += 0.7
        return out

    for a, b in zip(posture_errors(pose, goal), posture_errors(move(pose), move(goal)), strict=True):
        np.testing.assert_allclose(np.cos(a), np.cos(b), atol=1e-12)
        np.testing.assert_allclose(np.sin(a), np.sin(b), atol=1e-12)


def test_law_35_and_the_sinc_branch():
    g = PostureGains(2.0, 3.0, 4.0)
    nu, omega = posture_control(1.5, 0.0, 0.3, g)  # alpha = 0: sinc(0) = 1
    assert nu == pytest.approx(2.0 * 1.5) and omega == pytest.approx(2.0 * 4.0 * 0.3)
    alpha = 1e-9
    _, omega_small = posture_control(1.5, alpha, 0.3, g)
    assert omega_small == pytest.approx(omega, rel=1e-8)  # continuous through alpha = 0
    nu, omega = posture_control(1.0, 0.5, -0.2, g)
    assert omega == pytest.approx(3.0 * 0.5 + 2.0 * math.cos(0.5) * math.sin(0.5) / 0.5
                                  * (0.5 + 4.0 * -0.2))


def test_open_loop_kinematics_31_and_vdot_36_match_finite_differences():
    """V along the closed loop decreases at the rate (36), checked by a short exact step."""
    rng = np.random.default_rng(1)
    goal = np.array([0.3, -0.2, 0.4])
    for _ in range(20):
        pose = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)])
        e, alpha, theta = posture_errors(pose, goal)
        if e < 0.1 or abs(abs(alpha) - math.pi) < 0.05 or abs(abs(theta) - math.pi) < 0.05:
            continue  # away from the wraps of alpha and theta
        nu, omega = posture_control(e, alpha, theta, RECOMMENDED_GAINS)
        dt = 1e-6
        ahead = integrate_unicycle(pose, float(nu), float(omega), dt)
        behind = integrate_unicycle(pose, float(nu), float(omega), -dt)
        rate = (lyapunov(*posture_errors(ahead, goal)) - lyapunov(*posture_errors(behind, goal))) / (2 * dt)
        assert rate == pytest.approx(lyapunov_rate(e, alpha, RECOMMENDED_GAINS), rel=1e-5, abs=1e-8)
        assert lyapunov_rate(e, alpha, RECOMMENDED_GAINS) <= 0


@pytest.mark.parametrize("gains", [RECOMMENDED_GAINS, FAST_GAINS], ids=["1-3-2", "3-6-1"])
@pytest.mark.parametrize("sampled", [False, True], ids=["continuous", "sampled"])
def test_v_never_increases_and_the_robot_converges_from_random_starts(gains, sampled):
    rng = np.random.default_rng(42)
    for _ in range(5):
        start = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi)])
        goal = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)])
        run = simulate_posture(start, goal, gains, "purl2", sampled=sampled)
        assert run.converged
        assert run.max_v_increase <= 1e-12
        assert run.e[-1] < 1.5e-6 and abs(run.alpha[-1]) < 1.5e-6 and abs(run.theta[-1]) < 1.5e-6


@pytest.mark.parametrize("name, start", [
    ("goal behind", (1.0, 0.0, 0.0)), ("sideways", (0.0, 1.0, 0.0)), ("alpha = 0", (-1.0, 0.0, 0.0))])
def test_special_starts_converge(name, start):
    for gains in (RECOMMENDED_GAINS, FAST_GAINS):
        run = simulate_posture(start, (0.0, 0.0, 0.0), gains, params=None)
        assert run.converged and run.max_v_increase <= 1e-12, name
        if name == "alpha = 0":  # straight in: alpha and theta stay 0, the path is a line
            assert np.max(np.abs(run.alpha)) < 1e-12 and np.max(np.abs(run.pose[:, 1])) < 1e-12


def test_settle_times_match_the_spec():
    """Spec section 9: 2.3-10.6 s over the four starts; the Fig. 11 drive 7.1 s and 2.4 s."""
    starts = [((1.0, 0.0, 0.0), (0.0, 0.0, 0.0)), ((0.0, 1.0, 0.0), (0.0, 0.0, 0.0)),
              ((-1.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
              ((-1.0, -1.0, math.radians(60)), (0.055, -0.572, math.radians(45.31)))]
    times = {g: [simulate_posture(s, goal, g, params=None).settle_time for s, goal in starts]
             for g in (RECOMMENDED_GAINS, FAST_GAINS)}
    every = [t for ts in times.values() for t in ts]
    assert min(every) == pytest.approx(2.3, abs=0.05) and max(every) == pytest.approx(10.6, abs=0.05)
    assert times[RECOMMENDED_GAINS][3] == pytest.approx(7.1, abs=0.1)
    assert times[FAST_GAINS][3] == pytest.approx(2.4, abs=0.05)


def test_wheel_limit_scaling_keeps_the_curvature_and_the_limit():
    p = get_parameters("purl2")
    nu, omega = np.array([3.0, 0.2, -2.0, 0.1]), np.array([10.0, 0.1, 1.0, 0.0])
    sat_nu, sat_omega, scale = saturate_twist(nu, omega, p)
    qr, ql = twist_to_wheel_rates(sat_nu, sat_omega, p)
    assert np.all(np.maximum(np.abs(qr), np.abs(ql)) <= p.wheel_rate_limit * (1 + 1e-12))
    np.testing.assert_allclose(sat_nu * omega, sat_omega * nu)  # same curvature
    assert scale[1] == 1.0 and scale[3] == 1.0 and scale[0] < 1.0
    # the scaled law still decreases V: Vdot scales by s > 0
    assert np.all(lyapunov_rate(1.0, 0.3, RECOMMENDED_GAINS, scale) < 0)


def test_saturated_drive_respects_the_wheel_limit():
    p = get_parameters("purl2")
    run = simulate_posture((-2.0, 1.0, 2.5), (0.0, 0.0, 0.0), FAST_GAINS, p)
    qr, ql = twist_to_wheel_rates(run.nu, run.omega, p)
    assert np.max(np.maximum(np.abs(qr), np.abs(ql))) <= p.wheel_rate_limit * (1 + 1e-12)
    assert np.min(run.scale) < 1.0 and run.converged and run.max_v_increase <= 1e-12


def test_controller_and_closed_loop_step_accept_platform_poses():
    nu4, omega4 = posture_controller((0.5, 0.2, 1.1, 0.3), (0.0, 0.0, 0.0, 0.0))
    nu3, omega3 = posture_controller((0.5, 0.2, 0.3), (0.0, 0.0, 0.0))
    assert (nu4, omega4) == (nu3, omega3)
    moved = closed_loop_step((0.5, 0.2, 0.3), (0.0, 0.0, 0.0), 0.01, params=None)
    assert moved.shape == (3,)


@pytest.mark.parametrize("call", [
    lambda: posture_errors((0.0, float("nan"), 0.0), (0.0, 0.0, 0.0)),
    lambda: posture_errors((0.0, 0.0), (0.0, 0.0, 0.0)),
    lambda: posture_controller((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0)),
    lambda: PostureGains(0.0, 3.0, 2.0),
    lambda: PostureGains(1.0, 3.0, -2.0),
    lambda: saturate_twist(1.0, 1.0, "purl2", wheel_rate_limit=0.0),
    lambda: simulate_posture((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), dt=0.0),
    lambda: simulate_posture(np.zeros((2, 3)), (1.0, 0.0, 0.0)),
])
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()
