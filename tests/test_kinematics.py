"""The analytic kinematics against PyBullet, finite differences, closed forms and docs/papers/purl2.md."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as pb
import pytest

from purl_gym import kinematics as kin
from purl_gym.parameters import PARAMETER_SETS, get_parameters
from purl_gym.robots.urdf import urdf_path

GEOMETRIES = tuple(PARAMETER_SETS)


def random_configurations(rng: np.random.Generator, n: int, name: str):
    p = get_parameters(name)
    lo, hi = p.arm_limits
    q_t = rng.uniform(lo, hi, size=(n, 5))
    q_m = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-3, 3, n),
                           rng.uniform(*p.lift_range, n), rng.uniform(-np.pi, np.pi, n)])
    return q_m, q_t


class PlanarRobot:
    """The planar-base URDF in a DIRECT client, with joints looked up by name."""

    def __init__(self, name: str) -> None:
        self.cid = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(urdf_path(name, "planar")), useFixedBase=True,
                                flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.cid)
        n = pb.getNumJoints(self.body, physicsClientId=self.cid)
        infos = [pb.getJointInfo(self.body, j, physicsClientId=self.cid) for j in range(n)]
        self.joint = {i[1].decode(): i[0] for i in infos}
        self.link = {i[12].decode(): i[0] for i in infos}
        # calculateJacobian wants one entry per movable joint, in index order.
        self.movable = [i[0] for i in infos if i[2] != pb.JOINT_FIXED]

    def set(self, q_m: np.ndarray, q_t: np.ndarray) -> None:
        names = ("base_x", "base_y", "lift", "base_yaw", "joint1", "joint2", "joint3", "joint4",
                 "joint5")
        for name, value in zip(names, np.r_[q_m, q_t], strict=True):
            pb.resetJointState(self.body, self.joint[name], value, physicsClientId=self.cid)

    def column(self, name: str) -> int:
        return self.movable.index(self.joint[name])

    def close(self) -> None:
        pb.disconnect(self.cid)


@pytest.fixture(params=GEOMETRIES)
def planar(request):
    robot = PlanarRobot(request.param)
    robot.name = request.param
    yield robot
    robot.close()


def test_forward_kinematics_matches_pybullet_link_state(planar):
    q_m, q_t = random_configurations(np.random.default_rng(0), 200, planar.name)
    pos, rot = kin.ee_pose(q_m, q_t, planar.name)
    for k in range(len(q_m)):
        planar.set(q_m[k], q_t[k])
        state = pb.getLinkState(planar.body, planar.link["tool"], computeForwardKinematics=True,
                                physicsClientId=planar.cid)
        rot_pb = np.array(pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        # PyBullet returns link states in single precision.
        np.testing.assert_allclose(state[4], pos[k], atol=5e-7)
        np.testing.assert_allclose(rot_pb, rot[k], atol=1e-6)


def test_whole_body_jacobian_matches_pybullet(planar):
    q_m, q_t = random_configurations(np.random.default_rng(1), 100, planar.name)
    jac = kin.whole_body_jacobian(q_m, q_t, planar.name)
    columns = [planar.column(n) for n in ("base_x", "base_y", "lift", "base_yaw", "joint1",
                                          "joint2", "joint3", "joint4", "joint5")]
    zeros = [0.0] * len(planar.movable)
    worst = 0.0
    for k in range(len(q_m)):
        planar.set(q_m[k], q_t[k])
        positions = [pb.getJointState(planar.body, j, physicsClientId=planar.cid)[0]
                     for j in planar.movable]
        lin, ang = pb.calculateJacobian(planar.body, planar.link["tool"], [0, 0, 0], positions,
                                        zeros, zeros, physicsClientId=planar.cid)
        jac_pb = np.vstack([np.asarray(lin)[:, columns], np.asarray(ang)[:, columns]])
        worst = max(worst, np.abs(jac_pb - jac[k]).max())
    assert worst < 1e-9


def test_arm_jacobian_matches_finite_differences():
    for name in GEOMETRIES:
        _, q_t = random_configurations(np.random.default_rng(2), 200, name)
        jac = kin.arm_jacobian(q_t, name)
        eps = 1e-6
        for i in range(5):
            dq = eps * np.eye(5)[i]
            p_plus, r_plus = kin.arm_forward_kinematics(q_t + dq, name)
            p_minus, r_minus = kin.arm_forward_kinematics(q_t - dq, name)
            np.testing.assert_allclose((p_plus - p_minus) / (2 * eps), jac[:, :3, i], atol=1e-8)
            # Angular velocity: the skew part of dR R^T.
            _, rot = kin.arm_forward_kinematics(q_t, name)
            w = ((r_plus - r_minus) / (2 * eps)) @ np.swapaxes(rot, -1, -2)
            omega = np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], axis=-1)
            np.testing.assert_allclose(omega, jac[:, 3:, i], atol=1e-8)


def test_whole_body_jacobian_matches_finite_differences():
    q_m, q_t = random_configurations(np.random.default_rng(3), 100, "purl2")
    jac = kin.whole_body_jacobian(q_m, q_t)
    q = np.concatenate([q_m, q_t], axis=-1)
    eps = 1e-6
    for i in range(9):
        dq = eps * np.eye(9)[i]
        plus, minus = q + dq, q - dq
        fd = (kin.ee_position(plus[:, :4], plus[:, 4:]) - kin.ee_position(minus[:, :4],
                                                                          minus[:, 4:])) / (2 * eps)
        np.testing.assert_allclose(fd, jac[:, :3, i], atol=1e-8)


def test_rotation_is_proper_and_matches_spec_columns():
    _, q_t = random_configurations(np.random.default_rng(4), 100, "purl2")
    _, rot = kin.arm_forward_kinematics(q_t)
    np.testing.assert_allclose(rot @ np.swapaxes(rot, -1, -2), np.broadcast_to(np.eye(3), rot.shape),
                               atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-14)
    psi = q_t[:, 1] - q_t[:, 2] - q_t[:, 3]
    approach = np.column_stack([np.cos(q_t[:, 0]) * np.cos(psi), np.sin(q_t[:, 0]) * np.cos(psi),
                                np.sin(psi)])
    np.testing.assert_allclose(rot[:, :, 2], approach, atol=1e-14)


def test_fig11_and_fig12_reported_optima_reach_their_goals():
    """Spec section 2.6: FK of the paper's reported optima lands within its 3-5 mm rounding."""
    fig11 = kin.ee_position([0.04, -0.50, 1.14, np.radians(44.1)],
                            np.radians([1.99, 25.57, 86.63, 0, 0]), "paper-sim")
    np.testing.assert_allclose(fig11, [1.0012, 0.4985, 0.6965], atol=1e-4)
    assert np.linalg.norm(fig11 - [1.0, 0.5, 0.7]) < 4.5e-3
    fig12 = kin.ee_position([0.27, -0.56, 0.70, np.radians(-139.79)],
                            np.radians([-21.15, 66.64, 85.48, 0, 0]), "paper-sim")
    np.testing.assert_allclose(fig12, [-0.9993, -0.9985, 1.2951], atol=1e-4)


def test_inverse_kinematics_round_trip():
    for name in GEOMETRIES:
        p = get_parameters(name)
        rng = np.random.default_rng(5)
        q = np.column_stack([rng.uniform(-3, 3, 500), rng.uniform(-1.0, 2.0, 500),
                             rng.uniform(0.05, 3.0, 500), rng.uniform(-1.5, 1.5, 500),
                             rng.uniform(-3, 3, 500)])
        psi = q[:, 1] - q[:, 2] - q[:, 3]
        # The IK's branch has the tool and the wrist centre in front of the waist axis.
        pos = kin.arm_position(q, p)
        signed_rho = pos[:, 0] * np.cos(q[:, 0]) + pos[:, 1] * np.sin(q[:, 0])
        front = (signed_rho > 0) & (signed_rho - p.d5 * np.cos(psi) > 0)
        q, pos, psi = q[front], pos[front], psi[front]
        assert len(q) > 200
        q_ik = kin.arm_inverse_kinematics(pos, p, approach_elevation=psi, roll=q[:, 4])
        np.testing.assert_allclose(kin.arm_position(q_ik, p), pos, atol=1e-12)
        np.testing.assert_allclose(q_ik[:, 1] - q_ik[:, 2] - q_ik[:, 3], psi, atol=1e-12)
        assert np.all(q_ik[:, 2] >= 0)  # elbow-up branch


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(ValueError, match="out of reach"):
        kin.arm_inverse_kinematics([1.0, 0.0, 0.1], "purl2")


def test_wheel_constraints_hold_for_eq10_motion():
    """Eqs. (5)-(7) are satisfied by any motion generated by the wheel Jacobian (10)."""
    p = get_parameters("purl2")
    rng = np.random.default_rng(6)
    theta = rng.uniform(-np.pi, np.pi, 500)
    rates = rng.normal(size=(500, 3))
    xdot, ydot, _, thetadot = np.moveaxis(
        np.einsum("...ij,...j->...i", kin.wheel_jacobian(theta, p), rates), -1, 0)
    r, l = p.wheel_radius, p.half_track
    c, s = np.cos(theta), np.sin(theta)
    np.testing.assert_allclose(-c * xdot - s * ydot - l * thetadot + r * rates[:, 0], 0, atol=1e-15)
    np.testing.assert_allclose(-c * xdot - s * ydot + l * thetadot + r * rates[:, 1], 0, atol=1e-15)
    np.testing.assert_allclose(-s * xdot + c * ydot, 0, atol=1e-15)


def test_pseudo_inverses_match_numpy_pinv():
    theta = np.random.default_rng(7).uniform(-np.pi, np.pi, 50)
    for name in GEOMETRIES:
        np.testing.assert_allclose(kin.wheel_jacobian_pinv(theta, name),
                                   np.linalg.pinv(kin.wheel_jacobian(theta, name)), atol=1e-12)
    np.testing.assert_allclose(kin.platform_jacobian_pinv(theta),
                               np.linalg.pinv(kin.platform_jacobian(theta)), atol=1e-14)
    jp = kin.wheel_jacobian_pinv(theta) @ kin.wheel_jacobian(theta)
    np.testing.assert_allclose(jp, np.broadcast_to(np.eye(3), jp.shape), atol=1e-14)


def test_wheel_rates_and_twist_are_inverse_and_use_one_sign_convention():
    nu, omega = kin.wheel_rates_to_twist(np.array([10.0, 4.0]), np.array([4.0, 10.0]))
    assert omega[0] > 0 > omega[1]  # right wheel faster turns left (counter-clockwise)
    qr, ql = kin.twist_to_wheel_rates(nu, omega)
    np.testing.assert_allclose(qr, [10.0, 4.0])
    np.testing.assert_allclose(ql, [4.0, 10.0])
    # Consistent with eq. (10)'s heading row.
    jw = kin.wheel_jacobian(0.0)
    assert jw[3] @ [10.0, 4.0, 0.0] == pytest.approx(omega[0])


def test_wheel_rate_jacobian_composes_pose_jacobian_and_eq10():
    q_m, q_t = random_configurations(np.random.default_rng(8), 20, "purl2")
    j8 = kin.wheel_rate_jacobian(q_m, q_t)
    j9 = kin.whole_body_jacobian(q_m, q_t)
    rates = np.random.default_rng(9).normal(size=(20, 8))
    pose_rates = np.einsum("...ij,...j->...i", kin.wheel_jacobian(q_m[:, 3]), rates[:, :3])
    expected = np.einsum("...ij,...j->...i", j9, np.concatenate([pose_rates, rates[:, 3:]], -1))
    np.testing.assert_allclose(np.einsum("...ij,...j->...i", j8, rates), expected, atol=1e-12)


def test_batches_broadcast_like_single_calls():
    q_m, q_t = random_configurations(np.random.default_rng(10), 6, "purl2")
    batch = kin.whole_body_jacobian(q_m.reshape(2, 3, 4), q_t.reshape(2, 3, 5))
    assert batch.shape == (2, 3, 6, 9)
    np.testing.assert_array_equal(batch[1, 2], kin.whole_body_jacobian(q_m[5], q_t[5]))
    # One platform pose against many arm configurations.
    assert kin.ee_position(q_m[0], q_t).shape == (6, 3)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: kin.arm_position(np.zeros(3)), r"q_t must have shape \(\.\.\., 5\)"),
        (lambda: kin.arm_jacobian([0, 0, np.nan, 0, 0]), "q_t must be finite"),
        (lambda: kin.ee_position(np.zeros(3), np.zeros(5)), r"q_m must have shape \(\.\.\., 4\)"),
        (lambda: kin.whole_body_jacobian(np.zeros(4), [0, np.inf, 0, 0, 0]), "finite"),
        (lambda: kin.wheel_jacobian(np.nan), "theta must be finite"),
        (lambda: kin.arm_position(np.zeros(5), "rob3"), "unknown robot parameter set 'rob3'"),
        (lambda: kin.arm_inverse_kinematics([0.3, 0.0], "purl2"), r"position must have shape"),
    ],
)
def test_bad_input_raises_value_error(call, match):
    with pytest.raises(ValueError, match=match):
        call()


# --------------------------------------------------------------------------- properties
def test_wrap_angle_maps_into_minus_pi_to_pi_and_keeps_the_direction():
    angles = np.array([-7.0, -np.pi, -0.5, 0.0, 3.0, np.pi, 9.5, 100.0])
    wrapped = kin.wrap_angle(angles)
    assert np.all((-np.pi <= wrapped) & (wrapped < np.pi))
    np.testing.assert_allclose(np.cos(wrapped), np.cos(angles), rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.sin(wrapped), np.sin(angles), rtol=0, atol=1e-12)
    # computed in double precision whatever the input's type (a float32 heading included)
    assert kin.wrap_angle(np.arange(-4, 5)).dtype == kin.wrap_angle(np.float32([4.0])).dtype == np.float64


def test_a_batch_of_platform_poses_shares_one_arm_configuration():
    q_m = np.array([[0.0, 0.0, 0.1, 0.0], [1.0, -2.0, 0.3, 1.2], [0.5, 0.5, 0.2, -2.5]])
    q_t = np.radians([10.0, 50.0, 80.0, -20.0, 5.0])
    batch = kin.whole_body_jacobian(q_m, q_t)
    assert batch.shape == (3, 6, 9)
    np.testing.assert_array_equal(batch, [kin.whole_body_jacobian(q, q_t) for q in q_m])


def test_a_point_too_close_to_the_shoulder_folds_the_elbow():
    # With unequal links (both shipped sets have a2 = a3) the wrist centre on the shoulder is
    # inside the reach: cos q3 < -1, and the nearest reachable point folds the arm.
    p = dataclasses.replace(get_parameters(), a3=0.12)
    q2, q3, q4, c3, _ = kin.planar_arm_inverse_kinematics(p.d5, p.d1, 0.0, p)
    assert c3 < -1.0 and q3 == pytest.approx(np.pi, abs=1e-12)
    assert np.isfinite([q2, q4]).all()


def test_an_unreachable_point_is_refused_with_its_distance_and_the_reach():
    p = get_parameters()
    with pytest.raises(ValueError, match=rf"^position out of reach of the arm: wrist-centre distance "
                                         rf"\d+\.\d{{4}} m from the shoulder, reachable range "
                                         rf"\[{abs(p.a2 - p.a3):.4f}, {p.a2 + p.a3:.4f}\] m$"):
        kin.arm_inverse_kinematics(np.array([5.0, 0.0, 0.3]), p)


@pytest.mark.parametrize(("call", "message"), [
    (lambda: kin.platform_jacobian(np.nan), r"^theta must be finite"),
    (lambda: kin.twist_to_wheel_rates(np.inf, 0.0), r"^nu must be finite"),
    (lambda: kin.twist_to_wheel_rates(0.0, np.nan), r"^omega must be finite"),
    (lambda: kin.whole_body_jacobian(np.zeros(3), np.zeros(5)), r"^q_m must have shape \(\.\.\., 4\)"),
    (lambda: kin.whole_body_jacobian(np.zeros(4), np.zeros(4)), r"^q_t must have shape \(\.\.\., 5\)"),
    (lambda: kin.arm_forward_kinematics(np.zeros(4)), r"^q_t must have shape \(\.\.\., 5\)"),
])
def test_bad_coordinates_are_refused_naming_the_argument(call, message):
    with pytest.raises(ValueError, match=message):
        call()
