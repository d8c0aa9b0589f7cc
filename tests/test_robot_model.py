"""The shipped URDFs, the parameter sets and the PyBullet robot agree with each other."""

from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from purl_gym import kinematics as kin
from purl_gym.parameters import PARAMETER_SETS, get_parameters
from purl_gym.robots.purl2 import Purl2Robot
from purl_gym.robots.urdf import BASE_VARIANTS, build_urdf, urdf_path
from purl_gym.sim import Simulation

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", PARAMETER_SETS)
@pytest.mark.parametrize("base", BASE_VARIANTS)
def test_shipped_urdf_is_generated_from_the_parameters(name, base):
    shipped = urdf_path(name, base).read_text()
    assert shipped == build_urdf(name, base), (
        "envs_assets/ is out of date with purl_gym/parameters.py: "
        "run `python -m purl_gym.robots.urdf envs_assets`")


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_urdf_joint_limits_and_geometry_match_the_parameters(name):
    p = get_parameters(name)
    root = ET.fromstring(urdf_path(name).read_text())
    joints = {j.get("name"): j for j in root.iter("joint")}
    for i in range(5):
        limit = joints[f"joint{i + 1}"].find("limit")
        assert float(limit.get("lower")) == p.arm_lower[i]
        assert float(limit.get("upper")) == p.arm_upper[i]
        assert float(limit.get("velocity")) == p.arm_velocity_limit[i]
    lift = joints["lift"].find("limit")
    assert (float(lift.get("lower")), float(lift.get("upper"))) == p.lift_range
    right = [float(v) for v in joints["wheel_right_joint"].find("origin").get("xyz").split()]
    assert right == [0.0, -p.half_track, p.wheel_radius]  # right wheel on the -y side
    radius = root.find("link[@name='wheel_right']/collision/geometry/cylinder").get("radius")
    assert float(radius) == p.wheel_radius


def test_assets_resolve_through_the_installed_package():
    """urdf_path goes through importlib.resources of ``purl_gym.assets``, not the checkout."""
    package_dir = Path(str(resources.files("purl_gym.assets")))
    for name in PARAMETER_SETS:
        for base in BASE_VARIANTS:
            path = urdf_path(name, base)
            assert path.parent == package_dir and path.is_file()


def test_source_tree_finds_the_assets_too():
    """A Python started in the checkout imports the source tree, which has no
    ``purl_gym.assets`` package: the URDFs are then found in ``envs_assets/`` beside it."""
    code = ("import purl_gym, purl_gym.robots.urdf as u; "
            "print(purl_gym.__file__); print(u.urdf_path('purl2'))")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[-2] == str(REPO / "purl_gym" / "__init__.py")
    assert out[-1] == str(REPO / "envs_assets" / "purl2.urdf")


def test_modified_parameters_have_no_shipped_urdf():
    with pytest.raises(ValueError, match="modified parameter set"):
        urdf_path(get_parameters("purl2").replace(wheel_radius=0.08))


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: get_parameters("rob3"), "unknown robot parameter set 'rob3'"),
        (lambda: build_urdf("purl2", "hover"), "unknown base variant 'hover'"),
        (lambda: get_parameters("purl2").replace(lift_range=(1.3, 0.6)), "lift_range"),
        (lambda: get_parameters("purl2").replace(a2=float("nan")), "finite"),
    ],
)
def test_bad_parameters_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()


@pytest.fixture
def sim():
    s = Simulation()
    yield s
    s.close()


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_robot_state_matches_analytic_forward_kinematics(sim, base_model):
    robot = Purl2Robot("purl2", base_model=base_model)
    robot.build(sim)
    q_m = np.array([0.4, -0.3, 1.0, 0.7])
    q_t = np.radians([18.0, 60.0, 90.0, 10.0, 0.0])
    robot.reset(q_m, q_t, 0.08)
    state = robot.state()
    np.testing.assert_allclose(state.platform_pose, q_m, atol=1e-6)
    np.testing.assert_allclose(state.arm_position, q_t, atol=1e-12)
    np.testing.assert_allclose(state.ee_position, kin.ee_position(q_m, q_t), atol=1e-6)


def test_kinematic_base_follows_the_unicycle_arc(sim):
    robot = Purl2Robot("purl2", base_model="kinematic")
    robot.build(sim)
    robot.reset([0, 0, 1.0, 0], np.radians([18, 60, 90, 0, 0]), 0.08)
    nu, omega = 0.5, 0.5
    for _ in range(100):  # 4 s
        robot.apply_command(nu, omega, 0.0, np.zeros(5), 0.08)
        robot.step()
    t = 100 * robot.control_dt
    expected = [nu / omega * np.sin(omega * t), nu / omega * (1 - np.cos(omega * t))]
    state = robot.state()
    np.testing.assert_allclose(state.platform_pose[:2], expected, atol=1e-3)
    assert state.platform_pose[3] == pytest.approx(omega * t, abs=1e-3)
    # Constraint (7): no side slip.
    theta = state.platform_pose[3]
    vx, vy = state.platform_velocity[0] * np.cos(theta), state.platform_velocity[0] * np.sin(theta)
    assert -np.sin(theta) * vx + np.cos(theta) * vy == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("wheel_control", ["pid", "motor"])
def test_wheeled_base_tracks_commanded_wheel_rates(sim, wheel_control):
    robot = Purl2Robot("purl2", base_model="wheels", wheel_control=wheel_control)
    robot.build(sim)
    robot.reset([0, 0, 1.0, 0], np.radians([18, 60, 90, 0, 0]), 0.08)
    errors = []
    for _ in range(50):
        robot.apply_command(0.4, 0.3, 0.0, np.zeros(5), 0.08)
        robot.step()
        errors.append(robot.state().wheel_rates - kin.twist_to_wheel_rates(0.4, 0.3))
    steady = np.abs(np.array(errors[25:]))
    assert steady.mean() < 0.3, steady.mean()  # rad/s, against targets of about 4-6 rad/s
    state = robot.state()
    assert state.platform_velocity[0] == pytest.approx(0.4, abs=0.05)
    assert abs(state.platform_pose[2] - 1.0) < 5e-3  # still standing on its wheels


def test_arm_and_lift_commands_respect_joint_limits(sim):
    robot = Purl2Robot("purl2", base_model="kinematic")
    robot.build(sim)
    p = robot.params
    robot.reset([0, 0, 1.2, 0], np.radians([140, 60, 90, 0, 0]), 0.08)
    for _ in range(40):
        robot.apply_command(0.0, 0.0, p.lift_speed_limit, np.array([1.5, 0, 0, 0, 0]), 0.08)
        robot.step()
    state = robot.state()
    assert state.platform_pose[2] <= p.lift_range[1] + 1e-3
    assert state.arm_position[0] <= p.arm_upper[0] + 1e-3


def test_randomised_body_loads_from_a_generated_urdf(sim):
    nominal = get_parameters("purl2")
    robot = Purl2Robot(nominal, base_model="wheels")
    robot.build(sim, wheel_radius_factor=0.08 / 0.075)
    robot.reset([0, 0, 1.0, 0], np.zeros(5), 0.0)
    assert robot.params.wheel_radius == 0.075
    assert robot.physical_params.wheel_radius == pytest.approx(0.08, rel=1e-12)
    assert robot.physical_params.name != nominal.name  # no shipped URDF: a generated one
