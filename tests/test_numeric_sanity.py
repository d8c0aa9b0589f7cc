"""Numbers a user gives are refused, by name and with the limit, when they make no sense.

Each row of :data:`BAD` is one entry point given one bad number: outside the physically
meaningful range, beyond what float64 resolves at the robot's scale, of a kind that is no
real number, NaN or infinite, or of the wrong shape. The test checks the exception's type and
that its one-line message names the argument and the limit. :data:`EDGES` gives each limit
itself (accepted) and the nearest float beyond it (refused).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym import kinematics
from purl_gym.control import IncrementalPID
from purl_gym.envs.mk_motion_pattern import MKMotionPatternEnv
from purl_gym.envs.randomisation import DynamicsRandomisation, ObservationNoise
from purl_gym.envs.reward import GoalReward
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.mk import MKParameters, make_system, mk_measures, mk_steps
from purl_gym.metrics.variational import simulate
from purl_gym.parameters import COORDINATE_LIMIT, get_parameters
from purl_gym.rewards.terms import Success
from purl_gym.robots.actions import ActionMapping
from purl_gym.sim import Camera
from purl_gym.tasks import TASKS
from purl_gym.validation import InputTypeError

PURL2 = get_parameters("purl2")
MAPPING = ActionMapping(PURL2)
SLICES = {"platform_position": slice(0, 2), "lift_height": slice(2, 3)}
Q_T = np.zeros(5)
Q_M = np.array([0.0, 0.0, 1.0, 0.0])
FAR = 1e30
"""A coordinate where a millimetre is far below float64's resolution (1.4e14 m there)."""


def make(**kwargs):
    return gym.make("PurlReach-v0", **kwargs)


def reach_reward(achieved, desired):
    """``compute_reward`` of the Reach ids (:class:`GoalReward` of the task, no world)."""
    task = TASKS["reach"](PURL2)
    return GoalReward(task, task.sparse_terms)(np.asarray(achieved), np.asarray(desired), {})


def unicycle_control(horizon=1.0):
    return BandLimitedControl.from_vector(np.ones(3), 3, horizon)


BAD = [
    # (entry point and value, call, exception, substrings of the message: argument, limit)
    ("make mass_scale_range 1e6", lambda: make(mass_scale_range=(1e6, 1e6)), ValueError,
     ["mass_scale_range[0]", "[0.1, 10]", "links' masses", "1000000.0"]),
    ("make mass_scale_range zero", lambda: make(mass_scale_range=(0.0, 1.0)), ValueError,
     ["mass_scale_range[0]", "[0.1, 10]"]),
    ("make mass_scale_range complex", lambda: make(mass_scale_range=(1j, 1.0)), InputTypeError,
     ["mass_scale_range[0]", "real number", "[0.1, 10]"]),
    ("make mass_scale_range text", lambda: make(mass_scale_range="0.5, 2"), InputTypeError,
     ["mass_scale_range", "(low, high) pair", "[0.1, 10]"]),
    ("make friction_range nan", lambda: make(friction_range=(math.nan, 1.0)), ValueError,
     ["friction_range[0]", "[0.01, 10]"]),
    ("make friction_range 1e3", lambda: make(friction_range=(0.5, 1e3)), ValueError,
     ["friction_range[1]", "[0.01, 10]"]),
    ("make wheel_radius_error flag", lambda: make(wheel_radius_error=True), InputTypeError,
     ["wheel_radius_error", "[0, 0.5)"]),
    ("make wheel_radius_error inf", lambda: make(wheel_radius_error=math.inf), ValueError,
     ["wheel_radius_error", "[0, 0.5)"]),
    ("make observation_noise 1e6", lambda: make(observation_noise=1e6), ValueError,
     ["observation_noise", "[0, 1]"]),
    ("make observation_noise field complex",
     lambda: make(observation_noise={"platform_position": 0.1j}), InputTypeError,
     ["observation_noise['platform_position']", "[0, 1]"]),
    ("make reward weight 1e9", lambda: make(reward_terms=[("success", 1e9)]), ValueError,
     ["weight of 'success'", "[-1e+06, 1e+06]"]),
    ("make render_width float", lambda: make(render_width=480.0), InputTypeError,
     ["render_width", "[1, 8192]"]),
    ("make camera distance 1e30", lambda: make(camera={"distance": FAR}), ValueError,
     ["camera['distance']", "(0, 1000]"]),
    ("make camera yaw complex", lambda: make(camera={"yaw": np.complex128(1)}),
     InputTypeError, ["camera['yaw']", "[-360, 360]"]),
    ("make camera target far", lambda: make(camera={"target": (FAR, 0, 0)}), ValueError,
     ["camera['target']", "+-1e+06"]),
    ("make reward_type", lambda: make(reward_type="shaped"), ValueError,
     ["reward_type", "('sparse', 'dense')"]),
    ("compute_reward goal 1e30", lambda: reach_reward([0.0, 0.0, 1.0], [FAR, 0.0, 1.0]),
     ValueError, ["desired_goal entry 0", "[-50, 50]", "goal space"]),
    ("compute_reward goal below the floor space",
     lambda: reach_reward([[0.0, 0.0, -6.0]], [[0.0, 0.0, 1.0]]), ValueError,
     ["achieved_goal entry 2", "[-5, 10]"]),
    ("compute_reward complex goal", lambda: reach_reward([0.0, 0.0, 1j], [0.0, 0.0, 1.0]),
     InputTypeError, ["achieved_goal", "real numbers"]),
    ("compute_reward goal size", lambda: reach_reward([0.0, 0.0], [0.0, 0.0, 1.0]),
     ValueError, ["achieved_goal", "(..., 3)"]),
    ("compute_reward nan goal", lambda: reach_reward([0.0, 0.0, 1.0], [math.nan, 0.0, 1.0]),
     ValueError, ["desired_goal", "finite"]),
    ("parameters platform mass 1e6", lambda: PURL2.replace(platform_mass=1e6), ValueError,
     ["platform_mass", "(0, 1000]"]),
    ("parameters zero length", lambda: PURL2.replace(a2=0.0), ValueError, ["a2", "(0, 10]"]),
    ("parameters negative link mass",
     lambda: PURL2.replace(link_masses=(1.5, 1.2, 0.8, 0.3, -0.2)), ValueError,
     ["link_masses[4]", "(0, 1000]"]),
    ("parameters complex wheel radius", lambda: PURL2.replace(wheel_radius=0.075 + 0j),
     InputTypeError, ["wheel_radius", "(0, 10]"]),
    ("parameters joint limit 1e30",
     lambda: PURL2.replace(arm_upper=(FAR, 2.0, 2.0, 2.0, 3.0)), ValueError,
     ["arm_upper[0]", "[-6.28319, 6.28319]"]),
    ("action complex", lambda: MAPPING.validate(np.full(9, 0.5 + 0.5j)), InputTypeError,
     ["action", "real numbers", "complex128"]),
    ("action flags", lambda: MAPPING.validate([True] * 9), InputTypeError,
     ["action", "real numbers", "bool"]),
    ("action text", lambda: MAPPING.validate(["0.5"] * 9), InputTypeError,
     ["action", "real numbers"]),
    ("action objects", lambda: MAPPING.validate([0.0] * 8 + [None]), InputTypeError,
     ["action", "real numbers", "object"]),
    ("action ragged", lambda: MAPPING.validate([[0.0] * 9, [0.0]]), ValueError,
     ["action", "array of real numbers"]),
    ("action shape", lambda: MAPPING.validate(np.zeros(8, np.float32)), ValueError,
     ["action", "(9,)"]),
    ("action nan", lambda: MAPPING.validate([math.nan] * 9), ValueError, ["action", "finite"]),
    ("action_from_command complex nu", lambda: MAPPING.action_from_command(1j, 0.0),
     InputTypeError, ["nu", "real number"]),
    ("action_from_command text arm rates",
     lambda: MAPPING.action_from_command(0.0, 0.0, arm_rates="fast"), InputTypeError,
     ["arm_rates", "real numbers"]),
    ("kinematics pose far", lambda: kinematics.ee_position([FAR, 0, 1, 0], Q_T), ValueError,
     ["q_m", "+-1e+06", "float64"]),
    ("kinematics complex configuration", lambda: kinematics.arm_position(Q_T + 0j),
     InputTypeError, ["q_t", "real numbers"]),
    ("kinematics heading far", lambda: kinematics.rotation_z(FAR), ValueError,
     ["theta", "+-1e+06"]),
    ("kinematics IK target text", lambda: kinematics.arm_inverse_kinematics(["a", "b", "c"]),
     InputTypeError, ["position", "real numbers"]),
    ("kinematics wheel rates inf", lambda: kinematics.wheel_rates_to_twist(math.inf, 0.0),
     ValueError, ["qdot_r", "finite"]),
    ("system state far", lambda: make_system("purl2").check_state(np.full(9, FAR)),
     ValueError, ["state", "+-1e+06"]),
    ("mk_steps horizon 1e30", lambda: mk_steps(FAR), ValueError,
     ["horizon", "(0, 100]", "MAX_HORIZON"]),
    ("mk_measures horizon 1e3", lambda: mk_measures(np.ones(2), horizon=1e3), ValueError,
     ["horizon", "(0, 100]"]),
    ("mk_measures complex coefficients", lambda: mk_measures(np.ones(2) * 1j), InputTypeError,
     ["coefficient vector", "real numbers"]),
    ("mk parameters mass 1e6", lambda: MKParameters(m_c=1e6), ValueError,
     ["m_c", "(0, 1000]"]),
    ("mk parameters text", lambda: MKParameters(g="9.81"), InputTypeError, ["g", "[0, 100]"]),
    ("control horizon complex", lambda: BandLimitedControl.from_vector(np.ones(2), 2, 1j),
     InputTypeError, ["horizon T", "(0, inf]"]),
    ("control inputs flag", lambda: BandLimitedControl.from_vector(np.ones(2), True, 1.0),
     InputTypeError, ["n_inputs", ">= 1"]),
    ("simulate steps flag",
     lambda: simulate(make_system("wheeled-jack"), unicycle_control(), steps=True),
     InputTypeError, ["steps", ">= 1"]),
    ("simulate steps zero",
     lambda: simulate(make_system("wheeled-jack"), unicycle_control(), steps=0),
     ValueError, ["steps", ">= 1"]),
    ("mk env horizon 1e30", lambda: MKMotionPatternEnv(horizon=FAR), ValueError,
     ["horizon", "(0, 100]"]),
    ("mk env omega negative", lambda: MKMotionPatternEnv(omega=-1.0), ValueError,
     ["omega", "(0, inf]"]),
    ("mk env action complex", lambda: MKMotionPatternEnv().step(np.ones(2) * 1j),
     InputTypeError, ["action", "real numbers"]),
    ("mk env action shape", lambda: MKMotionPatternEnv().step(np.ones(3)), ValueError,
     ["action", "(..., 2)"]),
    ("pid sample time 1 hour", lambda: IncrementalPID(1.0, 0.0, 0.0, 3600.0), ValueError,
     ["sample_time", "(0, 1]"]),
    ("pid complex gain", lambda: IncrementalPID(1j, 0.0, 0.0, 0.004), InputTypeError,
     ["kp", "real number"]),
    ("pid negative limit", lambda: IncrementalPID(1.0, 0.0, 0.0, 0.004, limit=-1.0), ValueError,
     ["limit", ">= 0"]),
    ("pid nan limit", lambda: IncrementalPID(1.0, 0.0, 0.0, 0.004, limit=math.nan), ValueError,
     ["limit", "NaN"]),
    ("pid channels float", lambda: IncrementalPID(1.0, 0.0, 0.0, 0.004, channels=2.0),
     InputTypeError, ["channels", ">= 1"]),
    ("camera fov 180", lambda: Camera(fov=180.0), ValueError, ["camera['fov']", "(0, 180)"]),
    ("reward term weight inf", lambda: Success(math.inf), ValueError,
     ["weight of 'success'", "[-1e+06, 1e+06]"]),
]


@pytest.mark.parametrize(("call", "error", "parts"), [row[1:] for row in BAD],
                         ids=[row[0] for row in BAD])
def test_a_bad_number_is_refused_by_name_with_its_limit(call, error, parts):
    with pytest.raises(error) as caught:
        call()
    message = str(caught.value)
    assert "\n" not in message
    for part in parts:
        assert part in message, (part, message)


def test_a_type_error_is_a_value_error_too():
    """Callers that report bad input by catching ``ValueError`` (the command line) catch it."""
    with pytest.raises(ValueError, match="real numbers"):
        MAPPING.validate(np.full(9, 1j))


def test_a_complex_action_is_refused_by_the_env():
    env = make()
    env.reset(seed=0)
    with pytest.raises(InputTypeError, match=r"action must be real numbers, got dtype complex"):
        env.step(np.zeros(9, np.complex64))
    with pytest.raises(InputTypeError, match="action must be real numbers"):
        env.step(["0"] * 9)
    env.close()


def _beyond(limit: float) -> float:
    """The nearest float64 past ``limit``, away from zero."""
    return float(np.nextafter(limit, math.copysign(math.inf, limit)))


EDGES = [
    # (what, call with a value, the limit, a value just beyond it)
    ("mass scale high", lambda v: DynamicsRandomisation(mass_scale_range=(1.0, v)), 10.0,
     _beyond(10.0)),
    ("mass scale low", lambda v: DynamicsRandomisation(mass_scale_range=(v, 1.0)), 0.1,
     float(np.nextafter(0.1, 0.0))),
    ("friction high", lambda v: DynamicsRandomisation(friction_range=(1.0, v)), 10.0,
     _beyond(10.0)),
    ("noise", lambda v: ObservationNoise(v, SLICES), 1.0, _beyond(1.0)),
    ("wheel radius error below its open end",
     lambda v: DynamicsRandomisation(wheel_radius_error=v), float(np.nextafter(0.5, 0.0)), 0.5),
    ("reward weight", Success, 1e6, _beyond(1e6)),
    ("reward weight negative", Success, -1e6, _beyond(-1e6)),
    ("coordinate", lambda v: kinematics.ee_position([v, 0.0, 1.0, 0.0], Q_T), COORDINATE_LIMIT,
     _beyond(COORDINATE_LIMIT)),
    ("coordinate negative", lambda v: kinematics.ee_position([-1.0, v, 1.0, 0.0], Q_T),
     -COORDINATE_LIMIT, _beyond(-COORDINATE_LIMIT)),
    ("mk horizon", mk_steps, 100.0, _beyond(100.0)),
    ("link length", lambda v: PURL2.replace(a2=v), 10.0, _beyond(10.0)),
    ("mass", lambda v: PURL2.replace(platform_mass=v), 1000.0, _beyond(1000.0)),
    ("camera distance", lambda v: Camera(distance=v), 1000.0, _beyond(1000.0)),
    ("pid sample time", lambda v: IncrementalPID(1.0, 0.0, 0.0, v), 1.0, _beyond(1.0)),
    ("goal space", lambda v: reach_reward([0.0, 0.0, 1.0], [v, 0.0, 1.0]), 50.0, _beyond(50.0)),
]


@pytest.mark.parametrize(("call", "limit", "beyond"), [row[1:] for row in EDGES],
                         ids=[row[0] for row in EDGES])
def test_the_limit_itself_is_accepted_and_the_next_float_refused(call, limit, beyond):
    call(limit)
    with pytest.raises(ValueError, match="must"):
        call(beyond)


def test_the_coordinate_limit_is_where_float64_still_resolves_the_robot():
    """At the limit float64 resolves below a nanometre; at 1e30 m a millimetre is lost."""
    assert np.spacing(COORDINATE_LIMIT) < min(1e-9, 2e-9 * PURL2.wheel_radius)
    assert FAR + 1e-3 == FAR


def test_valid_inputs_pass_unchanged():
    values, clipped = MAPPING.validate([0.5, 2, -3, 0, 0, 0, 0, 0, np.float32(0.25)])
    assert values == [0.5, 1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.25] and clipped
    assert all(type(v) is float for v in values)
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert kinematics.as_array(q, 5, "q_t") is q  # a float64 array: no copy
    assert DynamicsRandomisation(mass_scale_range=[np.float32(0.5), 2]).mass_scale_range \
        == (0.5, 2.0)
