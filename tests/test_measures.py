"""Endogenous measures against closed forms, scipy and finite differences; classical measures."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

from purl_gym.kinematics import whole_body_jacobian
from purl_gym.metrics.band_limited import BandLimitedControl, paper_box
from purl_gym.metrics.endogenous import (
    dexterity,
    endogenous_measures,
    global_measures,
    measures_from_dexterity,
)
from purl_gym.metrics.manipulability import (
    arm_manipulability,
    condition_number,
    inverse_condition_number,
    manipulability,
    max_arm_manipulability,
    mobile_jacobian,
    whole_body_manipulability,
)
from purl_gym.metrics.mk import make_system
from purl_gym.metrics.systems import ControlAffineSystem, KinematicPurl2, WheeledJack
from purl_gym.metrics.variational import endpoint_jacobian, simulate


def get_limits(name: str) -> tuple[np.ndarray, np.ndarray]:
    from purl_gym.parameters import get_parameters

    return get_parameters(name).arm_limits


FIG11_STATE = np.r_[-1.0, -1.0, 1.3, math.radians(60), np.radians([18, 60, 90, 0, 0])]


class LinearSystem(ControlAffineSystem):
    """``z' = A z + B u``, ``y = C z``: the LTI test system."""

    name = "lti"

    def __init__(self, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
        self.a, self.b, self.c = a, b, c
        self.state_names = tuple(f"z{i}" for i in range(a.shape[0]))
        self.input_names = tuple(f"u{i}" for i in range(b.shape[1]))
        self.output_names = tuple(f"y{i}" for i in range(c.shape[0]))

    def drift(self, z):
        return z @ self.a.T

    def input_matrix(self, z):
        return np.broadcast_to(self.b, (*np.shape(z)[:-1], *self.b.shape))

    def state_jacobian(self, z, u):
        return np.broadcast_to(self.a, (*np.shape(z)[:-1], *self.a.shape))

    def output(self, z):
        return z @ self.c.T

    def output_jacobian(self, z):
        return np.broadcast_to(self.c, (*np.shape(z)[:-1], *self.c.shape))


@pytest.fixture(scope="module")
def lti() -> LinearSystem:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 4)) - 3 * np.eye(4)  # Hurwitz
    assert np.all(np.linalg.eigvals(a).real < 0)
    return LinearSystem(a, rng.normal(size=(4, 2)), rng.normal(size=(2, 4)))


# --------------------------------------------------------------------------- controls
def test_band_limited_control_follows_eq_42():
    t = np.linspace(0, 2, 7)
    c = np.array([0.1, 0.2, 0.3, 0.4, 0.5, -0.2, 0.05, 0.0, 0.3, 0.1])  # m = 2, k = 2
    ctrl = BandLimitedControl.from_vector(c, 2, 2.0)
    w = 2 * math.pi / 2.0
    expected = np.stack([
        c[0] + c[1] * np.sin(w * t) + c[2] * np.cos(w * t) + c[3] * np.sin(2 * w * t)
        + c[4] * np.cos(2 * w * t),
        c[5] + c[6] * np.sin(w * t) + c[7] * np.cos(w * t) + c[8] * np.sin(2 * w * t)
        + c[9] * np.cos(2 * w * t),
    ], axis=-1)
    assert ctrl.harmonics == 2 and ctrl.n_inputs == 2
    np.testing.assert_allclose(ctrl(t), expected, atol=1e-15)
    np.testing.assert_array_equal(ctrl.vector, c)


def test_band_limited_control_batches_and_custom_omega():
    c = np.random.default_rng(0).normal(size=(5, 3, 9))  # m = 3 inputs, k = 1
    ctrl = BandLimitedControl.from_vector(c, 3, 1.5, omega=1.0)
    assert ctrl.batch_shape == (5, 3) and ctrl.omega == 1.0 and ctrl.harmonics == 1
    assert ctrl(np.zeros(4)).shape == (5, 3, 4, 3)
    per_input = c.reshape(5, 3, 3, 3)
    np.testing.assert_allclose(ctrl(0.0), per_input[..., 0] + per_input[..., 2], atol=1e-15)
    np.testing.assert_allclose(ctrl(math.pi / 2), per_input[..., 0] + per_input[..., 1],
                               atol=1e-15)


@pytest.mark.parametrize("bad", [
    dict(vector=[1.0, 2.0, 3.0], n_inputs=2, horizon=1.0),  # not m (2k+1)
    dict(vector=[1.0, 2.0], n_inputs=1, horizon=1.0),  # even width
    dict(vector=[np.nan, 1.0], n_inputs=2, horizon=1.0),
    dict(vector=[1.0, 1.0], n_inputs=2, horizon=0.0),
    dict(vector=[1.0, 1.0], n_inputs=2, horizon=math.inf),
    dict(vector=[1.0, 1.0], n_inputs=0, horizon=1.0),
])
def test_band_limited_control_rejects_bad_input(bad):
    with pytest.raises(ValueError):
        BandLimitedControl.from_vector(**bad)


def test_paper_box():
    low, high = paper_box(2, 1)
    np.testing.assert_array_equal(high, [0.5, 0.25, 0.25, 0.5, 0.25, 0.25])
    np.testing.assert_array_equal(low, -high)
    with pytest.raises(ValueError):
        paper_box(0, 1)


# --------------------------------------------------------------------------- Gramian vs scipy
@pytest.mark.parametrize("method", ["dop853", "rk4"])
def test_lti_gramian_against_lyapunov_and_matrix_exponential(lti, method):
    horizon = 2.0
    ctrl = BandLimitedControl.constant(np.zeros(2), horizon)
    dex = dexterity(lti, ctrl, np.zeros(4), method=method)
    a, bbt = lti.a, lti.b @ lti.b.T
    # Lyapunov: W(T) = W_inf - e^{AT} W_inf e^{A^T T}, A W_inf + W_inf A^T + B B^T = 0
    w_inf = scipy.linalg.solve_continuous_lyapunov(a, -bbt)
    e = scipy.linalg.expm(a * horizon)
    lyap = w_inf - e @ w_inf @ e.T
    # Van Loan: expm([[-A, BB^T], [0, A^T]] T) = [[., F12], [0, F22]], W = F22^T F12
    n = a.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:], block[n:, n:] = -a, bbt, a.T
    f = scipy.linalg.expm(block * horizon)
    van_loan = f[n:, n:].T @ f[:n, n:]
    np.testing.assert_allclose(lyap, van_loan, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(dex.mobility_matrix, van_loan, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(dex.dexterity_matrix, lti.c @ van_loan @ lti.c.T, rtol=1e-7,
                               atol=1e-9)


def test_lti_weights(lti):
    ctrl = BandLimitedControl.constant(np.zeros(2), 1.0)
    plain = dexterity(lti, ctrl, np.zeros(4))
    heavy = dexterity(lti, ctrl, np.zeros(4), input_weight=4 * np.eye(2))
    np.testing.assert_allclose(heavy.dexterity_matrix, plain.dexterity_matrix / 4, rtol=1e-12)
    q = np.array([[2.0, 0.3], [0.3, 1.0]])
    weighted = endogenous_measures(lti, ctrl, np.zeros(4), output_weight=q)
    expected = np.sort(np.linalg.eigvals(q @ plain.dexterity_matrix).real)
    np.testing.assert_allclose(weighted.eigenvalues, expected, rtol=1e-10)
    with pytest.raises(ValueError, match="positive definite"):
        dexterity(lti, ctrl, np.zeros(4), input_weight=-np.eye(2))
    with pytest.raises(ValueError, match="symmetric"):
        dexterity(lti, ctrl, np.zeros(4), output_weight=np.ones((3, 3)))


# --------------------------------------------------------------------------- wheeled jack
def test_wheeled_jack_classical_jacobian_is_singular_everywhere():
    jack = WheeledJack()
    states = np.random.default_rng(1).uniform(-5, 5, size=(500, 4))
    jac = jack.classical_jacobian(states)
    expected = np.zeros((500, 3, 3))
    expected[:, 0, 0], expected[:, 1, 0], expected[:, 2, 2] = np.cos(states[:, 2]), \
        np.sin(states[:, 2]), 1.0
    np.testing.assert_allclose(jac, expected, atol=1e-15)  # eq. (5)'s J
    assert np.all(np.abs(np.linalg.det(jac @ np.swapaxes(jac, -1, -2))) < 1e-14)
    assert np.all(manipulability(jac) < 1e-14)
    assert np.all(np.linalg.matrix_rank(jac) == 2)


@pytest.mark.parametrize("method", ["quadrature", "dop853"])
@pytest.mark.parametrize("u1, horizon", [(0.5, 1.0), (-1.3, 2.5), (2.0, 0.7)])
def test_wheeled_jack_dexterity_closed_form(method, u1, horizon):
    # Constant u = (u1, 0, 0) from z0 = 0: q3 stays 0, A has the single entry dq2'/dq3 = u1, so
    # Phi(T,s) = I + u1 (T - s) e2 e3^T and Phi B = [e1, e3 + u1 (T - s) e2, e4]. Integrating,
    # M = [[T,0,0,0], [0,u1^2 T^3/3, u1 T^2/2, 0], [0, u1 T^2/2, T, 0], [0,0,0,T]] and
    # D = diag(T, u1^2 T^3 / 3, T) for the output (q1, q2, x).
    jack = WheeledJack()
    ctrl = BandLimitedControl.constant([u1, 0.0, 0.0], horizon)
    dex = dexterity(jack, ctrl, method=method)
    t = horizon
    m = np.array([[t, 0, 0, 0], [0, u1**2 * t**3 / 3, u1 * t**2 / 2, 0],
                  [0, u1 * t**2 / 2, t, 0], [0, 0, 0, t]])
    np.testing.assert_allclose(dex.mobility_matrix, m, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(dex.dexterity_matrix, np.diag([t, u1**2 * t**3 / 3, t]),
                               rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(dex.final_state, [u1 * t, 0, 0, 0], atol=1e-13)
    meas = endogenous_measures(jack, ctrl, method=method)
    assert meas.agility == pytest.approx(abs(u1) * t**2.5 / math.sqrt(3), rel=1e-12)
    assert meas.mobility == pytest.approx(abs(u1) * t**2 / math.sqrt(3), rel=1e-12)
    assert meas.distortion == pytest.approx(2 * t + u1**2 * t**3 / 3, rel=1e-12)


def test_wheeled_jack_dexterity_regular_where_jacobian_is_not():
    jack = WheeledJack()
    ctrl = BandLimitedControl.constant([0.5, 0.4, 0.2], 2.0)
    meas = endogenous_measures(jack, ctrl)
    assert meas.agility > 0.1 and meas.kappa > 0.05 and bool(meas.reliable)
    assert float(manipulability(jack.classical_jacobian(jack.initial_state()))) == 0.0
    # ... and at rest the linearisation cannot move sideways: D is singular there.
    rest = endogenous_measures(jack, BandLimitedControl.constant(np.zeros(3), 2.0))
    assert rest.agility < 1e-12 and rest.kappa < 1e-6 and not bool(rest.reliable)


# --------------------------------------------------------------------------- integrators
def _reference_gramian(system, ctrl, z0, rtol=1e-12):
    """Tight solve_ivp (DOP853) of (z, W) with the system's own linearisation."""
    n = system.state_dim

    def rhs(t, y):
        f, a, b = system.linearize(y[:n], ctrl(t))
        w = y[n:].reshape(n, n)
        return np.concatenate([f, (a @ w + w @ a.T + b @ b.T).ravel()])

    sol = solve_ivp(rhs, (0, ctrl.horizon), np.r_[z0, np.zeros(n * n)], method="DOP853",
                    rtol=rtol, atol=1e-13)
    return sol.y[:n, -1], sol.y[n:, -1].reshape(n, n)


@pytest.mark.parametrize("system_name", ["purl2", "wheeled-jack"])
def test_quadrature_and_runge_kutta_against_solve_ivp(system_name):
    system = make_system(system_name, params="paper-sim") if system_name == "purl2" \
        else make_system(system_name)
    rng = np.random.default_rng(5)
    ctrl = BandLimitedControl.from_vector(rng.uniform(-0.6, 0.6, system.input_dim * 3),
                                          system.input_dim, 1.7)
    z0 = FIG11_STATE if system_name == "purl2" else rng.normal(size=4)
    z_ref, w_ref = _reference_gramian(system, ctrl, z0)
    for method in ("quadrature", "dop853", "rk4"):
        dex = dexterity(system, ctrl, z0, method=method)
        np.testing.assert_allclose(dex.final_state, z_ref, rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(dex.mobility_matrix, w_ref, rtol=1e-8, atol=1e-9)


def test_quadrature_needs_a_closed_form_transition(lti):
    with pytest.raises(ValueError, match="closed-form"):
        dexterity(lti, BandLimitedControl.constant(np.zeros(2), 1.0), np.zeros(4),
                  method="quadrature")
    with pytest.raises(ValueError, match="unknown method"):
        dexterity(lti, BandLimitedControl.constant(np.zeros(2), 1.0), np.zeros(4), method="x")


def test_transported_input_matrix_against_the_variational_flow():
    # Phi(T, s) B(s) from the closed form against the numerically integrated transition matrix.
    system = KinematicPurl2("paper-sim")
    ctrl = BandLimitedControl.from_vector(np.random.default_rng(2).uniform(-1, 1, 24), 8, 1.2)
    s_mid = 0.45
    n = system.state_dim

    def rhs(t, y):
        f, a, _ = system.linearize(y[:n], ctrl(t))
        return np.concatenate([f, (a @ y[n:].reshape(n, n)).ravel()])

    first = solve_ivp(rhs, (0, s_mid), np.r_[FIG11_STATE, np.eye(n).ravel()], rtol=1e-12,
                      atol=1e-13, method="DOP853")
    z_s = first.y[:n, -1]
    second = solve_ivp(rhs, (s_mid, ctrl.horizon), np.r_[z_s, np.eye(n).ravel()], rtol=1e-12,
                       atol=1e-13, method="DOP853")
    z_end, phi = second.y[:n, -1], second.y[n:, -1].reshape(n, n)
    np.testing.assert_allclose(system.transported_input_matrix(z_end, z_s),
                               phi @ system.input_matrix(z_s), atol=1e-10)


# --------------------------------------------------------------------------- Jacobian vs FD
@pytest.mark.parametrize("system_name", ["purl2", "wheeled-jack", "mk"])
def test_endpoint_jacobian_against_finite_differences(system_name):
    system = make_system(system_name)
    m = system.input_dim
    rng = np.random.default_rng(11)
    c = rng.uniform(-0.5, 0.5, m * 3)
    z0 = FIG11_STATE if system_name == "purl2" else system.initial_state()
    ctrl = BandLimitedControl.from_vector(c, m, 1.5)
    eps = 1e-6
    plus = BandLimitedControl.from_vector(c + eps * np.eye(c.size), m, 1.5)
    minus = BandLimitedControl.from_vector(c - eps * np.eye(c.size), m, 1.5)
    fd = (system.output(simulate(system, plus, z0)[1][:, -1])
          - system.output(simulate(system, minus, z0)[1][:, -1])).T / (2 * eps)
    for method in ("quadrature", "dop853") if system_name != "mk" else ("dop853",):
        np.testing.assert_allclose(endpoint_jacobian(system, ctrl, z0, method=method), fd,
                                   atol=1e-7)


def test_band_limited_jacobian_is_a_projection_of_the_dexterity_matrix():
    # With an L2-orthonormal basis, J_c J_c^T is D restricted to band-limited variations:
    # D - J_c J_c^T is positive semi-definite and the gap shrinks as harmonics are added.
    jack = WheeledJack()
    horizon, gaps = 2.0, []
    for k in (0, 1, 3):
        c = np.zeros((3, 2 * k + 1))
        c[:, 0] = (0.6, 0.5, 0.1)
        ctrl = BandLimitedControl(c, horizon, 2 * math.pi / horizon)
        scale = np.r_[1 / math.sqrt(horizon), np.full(2 * k, math.sqrt(2 / horizon))]
        jc = endpoint_jacobian(jack, ctrl) * np.tile(scale, 3)
        d = dexterity(jack, ctrl).dexterity_matrix
        gap = np.linalg.eigvalsh(d - jc @ jc.T)
        assert gap.min() > -1e-12
        gaps.append(gap.max())
    assert gaps[0] > gaps[1] > gaps[2] > 0


# --------------------------------------------------------------------------- measures
def test_measures_from_a_known_dexterity_matrix():
    rot = scipy.linalg.expm(np.array([[0, 0.3, -0.2], [-0.3, 0, 0.5], [0.2, -0.5, 0]]))
    d = rot @ np.diag([1.0, 4.0, 9.0]) @ rot.T
    meas = measures_from_dexterity(d)
    np.testing.assert_allclose(meas.eigenvalues, [1, 4, 9], rtol=1e-12)
    np.testing.assert_allclose(meas.axes, [1, 2, 3], rtol=1e-12)
    np.testing.assert_allclose(np.abs(meas.directions.T @ rot), np.eye(3), atol=1e-12)
    assert meas.agility == pytest.approx(6.0)
    assert meas.mobility == pytest.approx(6.0)
    assert meas.log_det == pytest.approx(math.log(36.0))
    assert meas.kappa == pytest.approx(1 / 3) and meas.condition_number == meas.kappa
    assert meas.cond2 == pytest.approx(3.0)
    assert meas.distortion == pytest.approx(14.0)
    assert bool(meas.reliable)
    as_dict = meas.as_dict()
    assert as_dict["agility"] == pytest.approx(6.0) and len(as_dict["dexterity_matrix"]) == 3


def test_measures_of_a_singular_matrix():
    meas = measures_from_dexterity(np.diag([0.0, 1.0, 2.0]))
    assert meas.agility == 0 and meas.kappa == 0 and meas.cond2 == math.inf
    assert meas.log_det == -math.inf and not bool(meas.reliable)


@pytest.mark.parametrize("bad", [np.ones(3), np.ones((2, 3)), np.full((2, 2), np.nan)])
def test_measures_reject_bad_matrices(bad):
    with pytest.raises(ValueError, match="dexterity matrix"):
        measures_from_dexterity(bad)


def test_batched_measures_match_single_evaluations():
    system = KinematicPurl2("purl2")
    rng = np.random.default_rng(8)
    c = rng.uniform(-0.5, 0.5, (4, 8))
    states = FIG11_STATE + rng.normal(scale=0.3, size=(4, 9))
    batch = endogenous_measures(system, BandLimitedControl.constant(c, 1.0), states)
    for i in range(4):
        one = endogenous_measures(system, BandLimitedControl.constant(c[i], 1.0), states[i])
        assert batch.agility[i] == pytest.approx(float(one.agility), rel=1e-12)
        assert batch.mobility[i] == pytest.approx(float(one.mobility), rel=1e-12)


@pytest.mark.parametrize("method", ["quadrature", "dop853"])
def test_batches_broadcast_between_states_and_controls(method):
    system = KinematicPurl2("purl2")
    rng = np.random.default_rng(9)
    states = FIG11_STATE + rng.normal(scale=0.3, size=(3, 9))
    controls = rng.uniform(-0.5, 0.5, (2, 1, 8))
    batch = endogenous_measures(system, BandLimitedControl.constant(controls, 1.0), states,
                                method=method)
    assert batch.agility.shape == (2, 3)
    one_control = endogenous_measures(system, BandLimitedControl.constant(controls[1, 0], 1.0),
                                      states, method=method)
    one_state = endogenous_measures(system, BandLimitedControl.constant(controls[:, 0], 1.0),
                                    states[2], method=method)
    np.testing.assert_allclose(batch.agility[1], one_control.agility, rtol=1e-12)
    np.testing.assert_allclose(batch.agility[:, 2], one_state.agility, rtol=1e-12)


def test_purl2_at_rest_reduces_to_the_classical_jacobian():
    # With u = 0, Phi = I and B is constant: M_T = T G G^T, so D = T J J^T with J of eq. (3)
    # and agility = T^(3/2) sqrt(det J J^T).
    system = KinematicPurl2("paper-sim")
    horizon = 0.8
    meas = dexterity(system, BandLimitedControl.constant(np.zeros(8), horizon), FIG11_STATE)
    jac = system.classical_jacobian(FIG11_STATE)
    np.testing.assert_allclose(meas.dexterity_matrix, horizon * jac @ jac.T, rtol=1e-12)
    np.testing.assert_allclose(jac, mobile_jacobian(FIG11_STATE[:4], FIG11_STATE[4:],
                                                    "paper-sim"), atol=1e-15)
    agility = endogenous_measures(system, BandLimitedControl.constant(np.zeros(8), horizon),
                                  FIG11_STATE).agility
    assert agility == pytest.approx(horizon**1.5 * float(whole_body_manipulability(
        FIG11_STATE[:4], FIG11_STATE[4:], "paper-sim")), rel=1e-10)


def test_purl2_pose_output_uses_the_geometric_jacobian():
    system = KinematicPurl2("purl2", output="pose")
    jac = system.output_jacobian(FIG11_STATE)
    np.testing.assert_array_equal(jac, whole_body_jacobian(FIG11_STATE[:4], FIG11_STATE[4:]))
    # The rotation-vector chart has the geometric Jacobian as derivative at R = I: approach
    # axis up (psi = 90 deg), roll -90 deg, heading 0.
    home = np.zeros(9)
    home[4:] = (0.0, 0.0, 0.0, -math.pi / 2, -math.pi / 2)
    assert np.linalg.norm(system.output(home)[3:]) < 1e-12
    eps = 1e-6
    fd = np.stack([(system.output(home + eps * e) - system.output(home - eps * e)) / (2 * eps)
                   for e in np.eye(9)], axis=-1)
    np.testing.assert_allclose(fd, system.output_jacobian(home), atol=1e-8)
    meas = endogenous_measures(system, BandLimitedControl.constant(np.full(8, 0.2), 1.0),
                               FIG11_STATE)
    assert meas.dexterity_matrix.shape == (6, 6) and meas.agility > 0
    # A moving platform with its lift translates the tool in 3-D and yaws it: 4x4, regular.
    assert meas.mobility > 0


def test_kinematic_purl2_output_is_the_kinematics_module():
    from purl_gym.kinematics import ee_position

    system = KinematicPurl2("paper-sim")
    np.testing.assert_array_equal(system.output(FIG11_STATE),
                                  ee_position(FIG11_STATE[:4], FIG11_STATE[4:], "paper-sim"))
    with pytest.raises(ValueError, match="output"):
        KinematicPurl2(output="twist")


def test_global_measures_are_seeded_averages():
    jack = WheeledJack()
    low, high = paper_box(3, 0)
    first = global_measures(jack, 1.0, low, high, samples=40, seed=4, batch=16)
    again = global_measures(jack, 1.0, low, high, samples=40, seed=4, batch=40)
    draws = np.random.default_rng(4).uniform(low, high, size=(40, 3))
    local = endogenous_measures(jack, BandLimitedControl.constant(draws, 1.0))
    for key in ("agility", "mobility", "kappa", "distortion"):
        values = getattr(local, key)
        assert first[key].mean == pytest.approx(values.mean(), rel=1e-12)
        assert first[key].mean == pytest.approx(again[key].mean, rel=1e-12)
        assert first[key].standard_error == pytest.approx(values.std(ddof=1) / math.sqrt(40))
        assert first[key].samples == 40
    with pytest.raises(ValueError):
        global_measures(jack, 1.0, high, low)


def test_system_factory_and_bad_input():
    assert isinstance(make_system("wheeled-jack"), WheeledJack)
    assert make_system("mk", "admittance").output_kind == "admittance"
    with pytest.raises(ValueError, match="unknown system"):
        make_system("segway")
    with pytest.raises(ValueError, match="kind"):
        make_system("purl2", "compliance")
    jack = WheeledJack()
    with pytest.raises(ValueError, match="inputs"):
        dexterity(jack, BandLimitedControl.constant(np.zeros(2), 1.0))
    with pytest.raises(ValueError, match="state"):
        dexterity(jack, BandLimitedControl.constant(np.zeros(3), 1.0), np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        dexterity(jack, BandLimitedControl.constant(np.zeros(3), 1.0), [0, 0, np.inf, 0])
    with pytest.raises(ValueError, match="steps"):
        dexterity(jack, BandLimitedControl.constant(np.zeros(3), 1.0), steps=0)
    with pytest.raises(ValueError, match="BandLimitedControl"):
        dexterity(jack, np.zeros(3))


# --------------------------------------------------------------------------- classical
def test_yoshikawa_manipulability_and_condition_number():
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(20, 3, 5))
    np.testing.assert_allclose(manipulability(jac),
                               np.sqrt(np.linalg.det(jac @ np.swapaxes(jac, -1, -2))),
                               rtol=1e-10)
    sv = np.linalg.svd(jac, compute_uv=False)
    np.testing.assert_allclose(condition_number(jac), sv[:, 0] / sv[:, -1], rtol=1e-12)
    np.testing.assert_allclose(inverse_condition_number(jac), sv[:, -1] / sv[:, 0], rtol=1e-12)
    tall = rng.normal(size=(6, 5))
    assert manipulability(tall) == 0 and inverse_condition_number(tall) == 0
    assert condition_number(tall) == math.inf
    # A 2R arm with unit links: w = |sin q2|, largest at the right angle.
    q2 = np.linspace(0.1, 3.0, 30)
    two_r = np.stack([np.stack([-np.sin(0.3) - np.sin(0.3 + q2), -np.sin(0.3 + q2)], -1),
                      np.stack([np.cos(0.3) + np.cos(0.3 + q2), np.cos(0.3 + q2)], -1)], -2)
    np.testing.assert_allclose(manipulability(two_r), np.abs(np.sin(q2)), rtol=1e-12)
    with pytest.raises(ValueError):
        manipulability(np.ones(3))
    with pytest.raises(ValueError):
        manipulability(np.full((2, 2), np.nan))


def test_arm_and_whole_body_manipulability():
    q = np.radians([18, 60, 90, 0, 0])
    # paper-sim arm (a2 = a3 = 1): w = rho * |sin q3| with rho the horizontal reach.
    rho = math.cos(math.radians(60)) + math.cos(math.radians(-30))
    assert float(arm_manipulability(q, "paper-sim")) == pytest.approx(rho * 1.0, rel=1e-12)
    assert float(arm_manipulability(q, "paper-sim", rows="pose")) == 0.0
    nine = whole_body_manipulability(FIG11_STATE[:4], q, "paper-sim", columns="pose-rate")
    eight = whole_body_manipulability(FIG11_STATE[:4], q, "paper-sim")
    assert float(nine) >= float(eight) > float(arm_manipulability(q, "paper-sim"))
    top = max_arm_manipulability("paper-sim")
    samples = np.random.default_rng(1).uniform(*get_limits("paper-sim"), size=(2000, 5))
    assert np.all(arm_manipulability(samples, "paper-sim") <= top * (1 + 1e-9))
    with pytest.raises(ValueError, match="rows"):
        arm_manipulability(q, rows="wrench")
    with pytest.raises(ValueError, match="columns"):
        mobile_jacobian(FIG11_STATE[:4], q, columns="wheel")



# --------------------------------------------------------------------------- commands
def _last_json(capsys) -> dict:
    import json

    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_measures_command(capsys):
    from purl_gym.cli import main

    assert main(["measures", "--system", "purl2", "--controls=0.3,0.2", "--horizon", "1.5",
                 "--json"]) == 0
    out = _last_json(capsys)
    for key in ("agility", "mobility", "condition_number", "distortion", "dexterity_matrix",
                "jacobian_manipulability"):
        assert key in out
    system = KinematicPurl2("purl2")
    z0 = system.initial_state()
    direct = endogenous_measures(system, BandLimitedControl.constant([0.3, 0.2, 0, 0, 0, 0, 0, 0],
                                                                     1.5), z0)
    assert out["agility"] == pytest.approx(float(direct.agility), rel=1e-12)
    assert out["condition_number"] == pytest.approx(float(direct.kappa), rel=1e-12)
    assert out["jacobian_manipulability"] == pytest.approx(
        float(manipulability(system.classical_jacobian(z0))), rel=1e-12)
    assert main(["measures", "--system", "wheeled-jack", "--controls=0.5,0.4,0.2", "--horizon",
                 "2", "--json"]) == 0
    jack = _last_json(capsys)
    assert jack["jacobian_manipulability"] == 0 and jack["agility"] > 1
    assert main(["measures", "--system", "mk", "--controls=0.5,0.5", "--horizon", "3",
                 "--kind", "admittance", "--json"]) == 0
    assert _last_json(capsys)["mobility"] == pytest.approx(4.752, rel=1e-3)
    assert main(["measures", "--system", "wheeled-jack", "--controls=1,2,3,4"]) == 2
    assert main(["measures", "--system", "mk", "--kind", "kinematic"]) == 2
    assert main(["measures", "--system", "purl2", "--controls=a,b"]) == 2


def test_reproduce_wheeled_jack_command(capsys):
    from purl_gym.cli import main

    assert main(["reproduce", "wheeled-jack", "--states", "300", "--json"]) == 0
    out = _last_json(capsys)
    assert out["classical"]["max_abs_det_JJT"] < 1e-12 and out["classical"]["max_rank"] == 2
    assert max(out["closed_form"]["max_abs_error"].values()) < 1e-12
    assert out["closed_form"]["agility"] == pytest.approx(out["closed_form"]["agility_closed_form"])
    rest, *moving = out["configurations"]
    assert rest["agility"] == 0 and all(c["agility"] > 0.5 for c in moving)
    assert all(c["jacobian_manipulability"] == 0 for c in out["configurations"])


# --------------------------------------------------------------------------- figures
def test_agility_landscape_figure(tmp_path):
    from purl_gym_agents.papers.measures_figures import _landscape_figure

    path = _landscape_figure(tmp_path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000


@pytest.mark.slow
def test_make_figures(tmp_path):
    from purl_gym_agents.papers.measures_figures import FIGURES, make_figures

    paths = make_figures(tmp_path / "figures")
    assert len(paths) == len(FIGURES) + 1
    assert all(p.read_bytes()[:4] == b"\x89PNG" for p in paths)


def test_bench_measures_command_on_a_small_problem(capsys):
    from purl_gym.cli import main

    assert main(["bench", "measures", "--repeats", "1", "--batch", "4", "--mk-horizon", "1.0",
                 "--json"]) == 0
    out = _last_json(capsys)
    assert out["env_step_reference_s"] > 0 and out["purl2_agility"]["median_s"] > 0
    mk = out["mk_compliance"]
    assert mk["rel_error_ours"] < 1e-6 and mk["rel_error_batched"] == mk["rel_error_ours"]
    assert mk["speedup_batched"] > 0 and mk["speedup_single"] > 0  # timings: no ordering asserted
    with pytest.raises(SystemExit) as exit_info:  # a usage error: argparse exits with 2
        main(["bench", "measures", "--repeats", "0"])
    assert exit_info.value.code == 2
