"""The MK robot (eqs. 39-41): derivatives, integration accuracy, reference values, Tables 1-4."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from purl_gym.cli import main
from purl_gym.commands.reproduce_mk_tables import closest_image
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import dexterity
from purl_gym.metrics.mk import MKParameters, MKRobot, mk_measures, mk_steps
from purl_gym.metrics.motion_patterns import PAPER_TABLES, maximise_mobility, symmetry_images

RNG = np.random.default_rng(17)
STATES = RNG.normal(size=(6, 8))
INPUTS = RNG.normal(size=(6, 2))
FRICTION = MKParameters(k1=0.3, k2=0.1)


def _central(f, x, eps=1e-6):
    cols = [(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(x.shape[-1])]
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("kind", ["compliance", "admittance"])
def test_derivatives_against_finite_differences(kind):
    robot = MKRobot(kind, FRICTION)
    field, a, g = robot.linearize(STATES, INPUTS)
    np.testing.assert_allclose(field, robot.vector_field(STATES, INPUTS), atol=1e-15)
    np.testing.assert_allclose(a, _central(lambda z: robot.vector_field(z, INPUTS), STATES),
                               atol=1e-6)
    np.testing.assert_allclose(g, _central(lambda u: robot.vector_field(STATES, u), INPUTS),
                               atol=1e-6)
    np.testing.assert_allclose(robot.output_jacobian(STATES),
                               _central(robot.output, STATES), atol=1e-7)


def test_dynamics_40_41_hold_and_inertia_is_positive_definite():
    robot = MKRobot(params=FRICTION)
    field = robot.vector_field(STATES, INPUTS)
    m = robot.inertia_matrix(STATES[:, 4])
    forces = robot._forces(np.sin(STATES[:, 4]), np.cos(STATES[:, 4]), STATES[:, 5:])["C"]
    b0 = 2 * FRICTION.d**2 / FRICTION.R
    torque = np.concatenate([b0 * INPUTS, np.zeros((6, 1))], axis=1)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", m, field[:, 5:]) + forces, torque,
                               atol=1e-12)  # M eta' + C = B u
    np.testing.assert_allclose(field[:, 5:], np.linalg.solve(m, (torque - forces)[..., None])[..., 0],
                               atol=1e-12)
    alphas = np.linspace(-np.pi, np.pi, 37)
    eig = np.linalg.eigvalsh(robot.inertia_matrix(alphas))
    assert np.all(eig > 0)
    p = FRICTION
    theta = p.R / (2 * p.d) * (STATES[:, 3] - STATES[:, 2])
    eta = STATES[:, 5:]
    np.testing.assert_allclose(field[:, 0], eta.sum(1) * np.cos(theta))  # (39)
    np.testing.assert_allclose(field[:, 4], eta[:, 2] / p.R)


def test_admittance_output_is_the_task_point_velocity():
    compliance, admittance = MKRobot("compliance"), MKRobot("admittance")
    rate = np.einsum("bij,bj->bi", compliance.output_jacobian(STATES),
                     compliance.vector_field(STATES, INPUTS))
    np.testing.assert_allclose(admittance.output(STATES), rate, atol=1e-14)
    rate_other_input = np.einsum("bij,bj->bi", compliance.output_jacobian(STATES),
                                 compliance.vector_field(STATES, 5 * INPUTS))
    np.testing.assert_allclose(rate_other_input, rate, atol=1e-13)  # k' does not depend on u


def test_rest_is_an_equilibrium_and_the_task_point_hangs_below_the_axle():
    robot = MKRobot()
    np.testing.assert_array_equal(robot.vector_field(np.zeros(8), np.zeros(2)), np.zeros(8))
    p = robot.params
    np.testing.assert_allclose(robot.output(np.zeros(8)), [0, 0, p.R - p.ell - p.r_c])


def _reference(robot, ctrl, rtol):
    def rhs(t, y):
        f, a, b = robot.linearize(y[:8], ctrl(t))
        w = y[8:].reshape(8, 8)
        return np.concatenate([f, (a @ w + w @ a.T + b @ b.T).ravel()])

    sol = solve_ivp(rhs, (0, ctrl.horizon), np.zeros(72), method="DOP853", rtol=rtol,
                    atol=1e-12)
    z, w = sol.y[:8, -1], sol.y[8:, -1].reshape(8, 8)
    c = robot.output_jacobian(z)
    return np.sqrt(np.linalg.det(c @ w @ c.T))


@pytest.mark.parametrize("kind, coefficients", [
    ("compliance", [0.5, 0.5]),
    ("admittance", [0.3, -0.2]),
    ("compliance", [0.5, 0.25, -0.1, 0.4, 0.25, 0.25]),
])
def test_integration_against_tight_solve_ivp(kind, coefficients):
    robot = MKRobot(kind)
    ctrl = BandLimitedControl.from_vector(coefficients, 2, 3.0)
    reference = _reference(robot, ctrl, rtol=1e-11)
    for method in ("dop853", "rk4"):
        d = dexterity(robot, ctrl, method=method).dexterity_matrix
        assert float(np.sqrt(np.linalg.det(d))) == pytest.approx(reference, rel=2e-6)


def test_integration_at_t7_within_1e5_of_solve_ivp():
    robot = MKRobot("compliance")
    ctrl = BandLimitedControl.from_vector([0.4432, 0.5], 2, 7.0)
    assert float(mk_measures([0.4432, 0.5], "compliance", 7.0).mobility) == pytest.approx(
        _reference(robot, ctrl, rtol=1e-11), rel=1e-5)


def test_values_of_an_independent_implementation():
    # docs/papers/measures.md §7 (frictionless reading, omega = 2 pi / T)
    assert float(mk_measures([0.5, 0.5], "compliance", 3.0).mobility) == pytest.approx(0.576,
                                                                                       rel=1e-3)
    assert float(mk_measures([0.5, 0.5], "admittance", 3.0).mobility) == pytest.approx(4.752,
                                                                                       rel=1e-3)
    corner = [0.5, 0.25, 0.25, 0.5, 0.25, 0.25]
    assert float(mk_measures(corner, "compliance", 3.0).mobility) == pytest.approx(0.790,
                                                                                  rel=1e-3)


@pytest.mark.parametrize("kind", ["compliance", "admittance"])
def test_mobility_is_invariant_under_reversal_and_wheel_swap(kind):
    c = np.array([0.31, 0.2, -0.1, 0.45, -0.05, 0.15])
    images = symmetry_images(c, 1)
    np.testing.assert_array_equal(images[2], [0.45, -0.05, 0.15, 0.31, 0.2, -0.1])
    np.testing.assert_array_equal(images[1], -c)
    values = mk_measures(images, kind, 3.0).mobility
    np.testing.assert_allclose(values, values[0], rtol=1e-9)
    assert mk_measures(c[[0, 3]], kind, 3.0).mobility == pytest.approx(
        float(mk_measures(symmetry_images(c[[0, 3]], 0)[3], kind, 3.0).mobility), rel=1e-9)


def test_state_gramian_is_singular_on_the_straight_line_but_not_the_dexterity_matrix():
    robot = MKRobot()
    dex = dexterity(robot, BandLimitedControl.from_vector([0.5, 0.5], 2, 3.0))
    lam = np.linalg.eigvalsh(dex.mobility_matrix)
    assert lam[0] < 1e-12 * lam[-1]  # x - R/2 (phi1 + phi2) - R alpha is conserved
    lam_d = np.linalg.eigvalsh(dex.dexterity_matrix)
    assert lam_d[0] > 1e-6 * lam_d[-1]


def test_friction_dissipates_mobility():
    free = float(mk_measures([0.45, 0.5], "compliance", 7.0).mobility)
    damped = float(mk_measures([0.45, 0.5], "compliance", 7.0,
                               params=MKParameters(k1=0.1, k2=0.1)).mobility)
    assert damped < free / 10


@pytest.mark.parametrize("bad", [dict(m_c=-1.0), dict(R=0.0), dict(k1=-0.1),
                                 dict(g=float("nan"))])
def test_parameters_reject_bad_values(bad):
    with pytest.raises(ValueError):
        MKParameters(**bad)


def test_robot_rejects_bad_input():
    with pytest.raises(ValueError, match="output"):
        MKRobot("velocity")
    with pytest.raises(ValueError, match="MKParameters"):
        MKRobot(params={"R": 0.2})
    with pytest.raises(ValueError, match="state"):
        MKRobot().output(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        MKRobot().vector_field(np.zeros(8), [np.nan, 0.0])
    with pytest.raises(ValueError):
        mk_measures([0.1, 0.2, 0.3], "compliance", 3.0)


def test_steps_rule():
    assert mk_steps(3.0) == 60 and mk_steps(7.0) == 140 and mk_steps(12.0) == 960


def test_maximise_mobility_finds_the_corner_at_t3():
    best = maximise_mobility("compliance", 0, 3.0, grid=5, starts=2)
    np.testing.assert_allclose(np.abs(best.coefficients), [0.5, 0.5])
    assert best.value == pytest.approx(0.5764, rel=1e-3)
    assert best.reliable and best.converged and best.step_error < 1e-5 and best.evaluations > 25
    capped = maximise_mobility("compliance", 0, 3.0, grid=3, starts=1, max_iterations=1)
    assert not capped.converged and capped.evaluations == 9 + 16 + 2
    forward = maximise_mobility("compliance", 0, 3.0, grid=3, starts=1, forward=True)
    assert np.all(forward.coefficients >= 0)
    with pytest.raises(ValueError, match="harmonics"):
        maximise_mobility("compliance", 2, 3.0)


def test_closest_image_respects_the_symmetries():
    assert closest_image([-0.5, -0.45], (0.4432, 0.5), 0) == [0.45, 0.5]
    assert closest_image([0.1, 0.2, 0.3, 0.4, 0.5, 0.6], (-0.4, -0.5, -0.6, 0, 0, 0), 1) == \
        [-0.4, -0.5, -0.6, -0.1, -0.2, -0.3]


def test_paper_tables_cover_tables_1_to_4():
    assert sorted({r.table for r in PAPER_TABLES}) == [1, 2, 3, 4]
    assert all(len(r.coefficients) == 2 * (2 * r.harmonics + 1) for r in PAPER_TABLES)


def test_reproduce_command_on_a_reduced_problem(capsys):
    assert main(["reproduce", "mk-tables", "--tables", "1,3", "--horizons", "3", "--grid", "3",
                 "--starts", "1", "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    result = json.loads(lines[-1])
    assert [(r["table"], r["T"]) for r in result["rows"]] == [(1, 3.0), (3, 3.0)]
    for row in result["rows"]:
        assert set(row["ours"]) >= {"c", "value"} and set(row["paper"]) == {"c", "value"}
        assert row["ours"]["value"] == pytest.approx(row["ours_at_paper_c"], rel=1e-6)
    assert any("0.0112" in line for line in lines)  # the paper's value beside ours
    assert main(["reproduce", "mk-tables", "--tables", "5"]) == 2


# --------------------------------------------------------------------------- MKMotionPattern-v0
def test_mk_env_passes_the_checkers_without_warnings():
    import warnings

    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    import purl_gym  # noqa: F401  (registers the environments)

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for kwargs in ({"table": 1}, {"table": 4, "horizon": 2.0}):
            env = gym.make("MKMotionPattern-v0", **kwargs)
            check_env(env.unwrapped)
            sb3_check_env(env.unwrapped, warn=True)
            env.close()


def test_mk_env_rewards_the_chosen_mobility():
    from purl_gym.envs.mk_motion_pattern import LOG10_FLOOR, MKMotionPatternEnv

    env = MKMotionPatternEnv(table=3, horizon=3.0)
    first, _ = env.reset(seed=5)
    again, _ = env.reset(seed=5)
    np.testing.assert_array_equal(first, again)
    assert env.observation_space.contains(first)
    obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.6], np.float32))
    np.testing.assert_array_equal(obs, first)
    value = float(mk_measures([0.5, 0.3], "admittance", 3.0).mobility)
    assert terminated and not truncated and info["coefficients"] == pytest.approx([0.5, 0.3])
    assert reward == pytest.approx(np.log10(value)) and info["mobility"] == pytest.approx(value)
    assert info["paper_value"] == 0.7098 and info["reliable"]
    batch = env.batch_reward(np.array([[1.0, 0.6], [-1.0, -0.6], [3.0, 3.0]]))
    np.testing.assert_allclose(batch[:2], reward)
    assert batch[2] == pytest.approx(env.batch_reward(np.array([[1.0, 1.0]]))[0])  # clipped
    linear = MKMotionPatternEnv(kind="admittance", harmonics=0, horizon=3.0, reward="linear")
    assert linear.step(np.array([1.0, 0.6]))[1] == pytest.approx(value)
    assert MKMotionPatternEnv(horizon=3.0).step(np.array([-1.0, 1.0]))[1] == LOG10_FLOOR  # spin
    assert "paper_value" not in MKMotionPatternEnv(horizon=4.0).step(np.zeros(2))[4]


@pytest.mark.parametrize("kwargs", [dict(table=5), dict(table=1, kind="compliance"),
                                    dict(kind="velocity"), dict(harmonics=2),
                                    dict(horizon=0.0), dict(reward="exp")])
def test_mk_env_rejects_bad_options(kwargs):
    from purl_gym.envs.mk_motion_pattern import MKMotionPatternEnv

    with pytest.raises(ValueError):
        MKMotionPatternEnv(**kwargs)


def test_mk_env_rejects_bad_actions():
    from purl_gym.envs.mk_motion_pattern import MKMotionPatternEnv

    env = MKMotionPatternEnv()
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(6))
