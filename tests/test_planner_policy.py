"""The planner policy: the paper's two-phase scheme as an SB3-style policy in every purl-gym env.

Default tests solve a few seeded episodes of every env and the paper's scenarios, check the
policy's interface (batches, episode starts, both control types) and its geometry helpers, and
the posture law's Lyapunov function in ``PurlNavigate-v0``. The 100-episode success-rate sweeps
of docs/planner.md are marked slow (``pytest -m slow``).
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import purl_gym
from purl_gym.kinematics import arm_forward_kinematics, arm_position, ee_pose
from purl_gym.parameters import get_parameters
from purl_gym.scenarios import SCENARIOS
from purl_gym_agents.common.rollout import run_episode, run_episodes, summarize
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve
from purl_gym_agents.control.posture import PostureRegulator, lyapunov, posture_errors
from purl_gym_agents.control.two_phase import SchemeConfig, TwoPhaseScheme
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.planner import (
    GAINS,
    TUNING,
    PlannerPolicy,
    Table,
    finger_roll,
    footprint_clear,
    measure,
    route_clear,
    side_posture,
)

TASK_IDS = [i for i in purl_gym.ENV_IDS if i.startswith("Purl")]
SPARSE_IDS = [i for i in TASK_IDS if "Dense" not in i]


def _episode(env_id: str, seed: int = 0, options: dict | None = None, **kwargs):
    env = gym.make(env_id, **kwargs)
    try:
        return run_episode(PlannerPolicy(env.unwrapped), env, seed, options=options)
    finally:
        env.close()


# ---------------------------------------------------------------------- solving episodes
@pytest.mark.parametrize("env_id", TASK_IDS)
def test_solves_seeded_episodes_of_every_env(env_id):
    for seed in (0, 1):
        record = _episode(env_id, seed)
        assert record.success and record.final_distance < 0.05, (env_id, seed, record)
        assert not record.physics_failure


@pytest.mark.parametrize("env_id", SPARSE_IDS)
def test_solves_a_seeded_episode_with_the_wheeled_base(env_id):
    record = _episode(env_id, 0, base_model="wheels")
    assert record.success and record.final_distance < 0.05, record


@pytest.mark.parametrize("env_id", ["PurlNavigate-v0", "PurlPickAndPlace-v0"])
def test_twist_control(env_id):
    record = _episode(env_id, 1, control_type="twist")
    assert record.success, record


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_solves_every_paper_scenario(name, base_model):
    s = SCENARIOS[name]
    env_id = "PurlReach-v0" if s.task == "reach" else "PurlCarry-v0"
    record = _episode(env_id, 0, {"scenario": name}, geometry=s.geometry, base_model=base_model)
    assert record.success and record.final_distance < 0.05, record


def test_every_scenario_starts_inside_its_limits():
    for s in SCENARIOS.values():
        p = get_parameters(s.geometry)
        lo, hi = p.arm_limits
        assert p.lift_range[0] <= s.start_pose()[2] <= p.lift_range[1], s.name
        assert np.all(np.asarray(s.arm_start) >= lo) and np.all(np.asarray(s.arm_start) <= hi)


def test_fig12_start_on_the_lift_stop_makes_the_printed_optimum_stationary():
    s = SCENARIOS["fig12"]
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          weights="identity", lift_limits=False)
    printed = np.radians([s.reported["platform"][3], *s.reported["arm_deg"]])
    assert np.linalg.norm(problem.cost_and_gradient(printed)[1]) < 1e-4  # (23) vanishes there
    assert s.start_pose()[2] == get_parameters("paper-sim").lift_range[0]
    diff = (math.degrees(s.start_pose()[3] - s.arm_start[0]) + 118.64 + 180.0) % 360.0 - 180.0
    assert diff == pytest.approx(0.0, abs=0.01)  # optimality identity, docs/papers/purl2.md §4.7
    result = solve(problem, "gradient")  # the paper's method returns to the printed optimum
    assert result.converged and result.monotone
    np.testing.assert_allclose(np.degrees([result.platform[3], *result.arm[:3]]),
                               [s.reported["platform"][3], *s.reported["arm_deg"]], atol=0.01)


# ---------------------------------------------------------------------- Navigate: V of (32)
def _navigate_starts() -> dict[str, int]:
    """Seeds of PurlNavigate-v0 whose start has the goal behind, sideways, and alpha = 0."""
    env = gym.make("PurlNavigate-v0")
    wanted = {"behind": lambda a: abs(abs(a) - math.pi) < 0.15,
              "sideways": lambda a: abs(abs(a) - math.pi / 2) < 0.1,
              "alpha = 0": lambda a: abs(a) < 0.05}
    found: dict[str, int] = {}
    for seed in range(300):
        obs, _ = env.reset(seed=seed)
        _, alpha, _ = _polar(obs)
        for name, test in wanted.items():
            if name not in found and test(alpha):
                found[name] = seed
        if len(found) == len(wanted):
            break
    env.close()
    assert len(found) == len(wanted), found
    return found


def _polar(obs) -> tuple[float, float, float]:
    m = measure(obs, "navigate")
    g = m.goal
    return tuple(float(v) for v in posture_errors(m.pose, (g[0], g[1], math.atan2(g[3], g[2]))))


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_navigate_lyapunov_function_decreases_and_the_platform_converges(base_model):
    """V (32) from the observation: in the kinematic base it never increases (float32 rounding
    of the observation aside) while the law acts; the terminal region (e < 5 mm) only turns on
    the spot. With wheels (slip) the platform converges all the same. V is judged where the
    law acts: the polar angles alpha and theta are undefined at e = 0, and a platform that
    stops a millimetre past the goal has both near pi."""
    env = gym.make("PurlNavigate-v0", base_model=base_model)
    policy = PlannerPolicy(env.unwrapped)
    for name, seed in _navigate_starts().items():
        obs, _ = env.reset(seed=seed)
        values, distances, start = [], [], True
        for _ in range(env.spec.max_episode_steps):
            e, alpha, theta = _polar(obs)
            values.append(float(lyapunov(e, alpha, theta, GAINS)))
            distances.append(e)
            action, _ = policy.predict(obs, episode_start=np.array([start]))
            start = False
            obs, _, _, _, info = env.step(action)
        v, e = np.array(values), np.array(distances)
        # arrived: within the regulator's tolerances (1 cm, 0.03 rad) or their hysteresis band
        assert info["is_success"] and info["distance"] < 0.02 and info["heading_error"] < 0.06, name
        law = e > 0.005
        assert v[law][-1] < 1e-3 * v[0], name
        if base_model == "kinematic":
            assert np.max(np.diff(v)[law[:-1]]) <= 1e-6, name
    env.close()


# ---------------------------------------------------------------------- interface
def test_predict_follows_the_sb3_convention():
    env = gym.make("PurlReach-v0")
    policy = load_policy("planner", env)
    obs, _ = env.reset(seed=3)
    action, state = policy.predict(obs, state="kept", episode_start=np.array([True]))
    assert action.shape == (9,) and action.dtype == np.float32 and state == "kept"
    assert np.all(np.abs(action) <= 1.0)
    batch = {k: v[None] for k, v in obs.items()}
    actions, _ = policy.predict(batch, episode_start=np.array([True]))
    assert actions.shape == (1, 9)
    np.testing.assert_array_equal(actions[0], action)
    env.close()


def test_a_vec_env_of_two_runs_two_episodes_at_once():
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: gym.make("PurlReach-v0")] * 2)
    venv.seed(3)
    policy = PlannerPolicy(venv.envs[0].unwrapped)
    obs, starts, outcomes = venv.reset(), np.ones(2, bool), []
    for _ in range(150):
        actions, _ = policy.predict(obs, episode_start=starts)
        assert actions.shape == (2, 9)
        obs, _, starts, infos = venv.step(actions)
        outcomes += [info["is_success"] for info, done in zip(infos, starts, strict=True) if done]
    assert outcomes == [True, True]
    venv.close()


def test_a_changed_goal_starts_a_new_episode_without_episode_start():
    env = gym.make("PurlNavigate-v0")
    policy = PlannerPolicy(env.unwrapped)
    for seed in (4, 5):
        obs, _ = env.reset(seed=seed)
        for _ in range(env.spec.max_episode_steps):
            action, _ = policy.predict(obs)
            obs, _, _, _, info = env.step(action)
        assert info["is_success"]
    env.close()


def test_the_env_may_be_closed_after_the_policy_is_made():
    policy = load_policy("planner", "PurlCarry-v0")  # makes the env and closes it
    record = run_episodes(policy, "PurlCarry-v0", 1, 2, progress=False)[0]
    assert record.success


def test_bad_input_raises_value_error():
    with pytest.raises(ValueError, match="PurlEnv"):
        PlannerPolicy(gym.make("MKMotionPattern-v0").unwrapped)
    env = gym.make("PurlReach-v0")
    policy = PlannerPolicy(env.unwrapped)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="dict observation"):
        policy.predict(obs["observation"])
    with pytest.raises(ValueError, match="desired_goal"):
        policy.predict({"observation": obs["observation"]})
    with pytest.raises(ValueError, match="entries"):
        policy.predict({**obs, "observation": obs["observation"][:10]})
    env.close()


def test_measure_reads_the_public_fields():
    env = gym.make("PurlPickAndPlace-v0")
    obs, _ = env.reset(seed=2)
    m = measure(obs, "pick_and_place")
    ep = env.unwrapped._episode
    np.testing.assert_allclose(m.pose, ep.platform_pose, atol=1e-5)
    np.testing.assert_allclose(m.arm, ep.arm_position, atol=1e-5)
    np.testing.assert_allclose(m.cube, ep.object_pose[0], atol=2e-3)
    np.testing.assert_allclose(m.cube_offset, m.cube - m.ee, atol=1e-5)
    _, _, z, w = ep.object_pose[1]  # the cube starts with a yaw only
    assert m.cube_yaw == pytest.approx(2 * math.atan2(z, w) if w >= 0 else 2 * math.atan2(-z, -w),
                                       abs=1e-3)
    env.close()


# ---------------------------------------------------------------------- geometry helpers
def test_footprint_and_route_clearance():
    p = get_parameters("purl2")
    table = Table(0.0, 0.5, 0.12, 0.6)
    # beside the table, square to it: the wheels (0.245 m) reach 0.255 m from the axis
    assert footprint_clear((0.0, 0.0, 0.0), p, [table], margin=0.0)
    assert not footprint_clear((0.0, 0.2, 0.0), p, [table], margin=0.0)
    # turned by 45 deg the chassis corner reaches into it
    assert not footprint_clear((0.0, 0.0, math.pi / 4), p, [table], margin=0.0)
    assert route_clear((-1.0, -0.2), (1.0, -0.2), [table], 0.2)
    assert not route_clear((-1.0, 0.2), (1.0, 0.2), [table], 0.2)
    assert not route_clear((0.0, 0.0), (0.0, 0.0), [table], 0.4)  # a turn on the spot


@pytest.mark.parametrize("geometry", ["purl2", "paper-sim"])
@pytest.mark.parametrize("elevation", [-math.pi / 2, math.radians(-80)])
def test_side_posture_puts_the_tool_beside_the_platform(geometry, elevation):
    p = get_parameters(geometry)
    for side in (1, -1):
        lift, arm = side_posture((0.0, 0.0, 0.7), side, p, 0.4, 0.3, elevation=elevation)
        tool = arm_position(arm, p)
        assert tool[0] == pytest.approx(0.0, abs=1e-9) and tool[1] == pytest.approx(side * 0.4)
        assert lift + tool[2] == pytest.approx(0.7)
        assert arm[1] - arm[2] - arm[3] == pytest.approx(elevation) and arm[4] == 0.3
        assert p.lift_range[0] <= lift <= p.lift_range[1]
    assert side_posture((0.0, 0.0, 0.7), 1, get_parameters("purl2"), 2.0)[1] is not None
    assert side_posture((0.0, 0.0, 3.0), 1, get_parameters("purl2"), 0.4) is None


def test_finger_roll_squares_the_fingers_to_the_cube():
    rng = np.random.default_rng(0)
    p = get_parameters("purl2")
    for _ in range(50):
        theta, q1, yaw = rng.uniform(-math.pi, math.pi, 3)
        roll = finger_roll(theta + q1, yaw)
        assert abs(roll) <= math.pi / 4 + 1e-12
        q = np.array([q1, math.radians(40), math.radians(60), math.radians(70), roll])  # psi -90
        assert arm_forward_kinematics(q, p)[1][2, 2] == pytest.approx(-1.0)  # pointing down
        _, rot = ee_pose(np.array([0.0, 0.0, 1.0, theta]), q, p)
        fingers = rot[:, 0]  # they slide along the tool's x axis
        assert abs(fingers[2]) < 1e-12
        angle = (math.atan2(fingers[1], fingers[0]) - yaw) % (math.pi / 2)
        assert min(angle, math.pi / 2 - angle) < 1e-9


# ---------------------------------------------------------------------- controller pieces
def test_regulator_reverse_bidirectional_and_limits():
    reg = PostureRegulator(GAINS, "purl2")
    # goal 1 m straight behind: forward, the law turns round; reversed it backs up straight
    forward = reg((1.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    back = reg((1.0, 0.0, 0.0), (0.0, 0.0, 0.0), reverse=True)
    assert abs(forward.omega) > 1.0
    assert back.nu < 0 and back.omega == pytest.approx(0.0, abs=1e-9)
    both = PostureRegulator(GAINS, "purl2", bidirectional=True)
    assert both((1.0, 0.0, 0.0), (0.0, 0.0, 0.0)).nu < 0 and both.backwards
    capped = reg((1.0, 0.5, 0.0), (0.0, 0.0, 0.0), speed_limit=0.1, turn_limit=0.2)
    free = reg((1.0, 0.5, 0.0), (0.0, 0.0, 0.0))
    assert abs(capped.nu) <= 0.1 + 1e-12 and abs(capped.omega) <= 0.2 + 1e-12
    assert capped.nu * free.omega == pytest.approx(capped.omega * free.nu)  # curvature kept
    # both caps binding: the staged regulator multiplies their scales, the feedback
    # planner's scales once, by the tighter cap, which it then meets exactly
    scales = (0.1 / abs(free.nu), 0.2 / abs(free.omega))
    assert max(scales) < 1.0
    assert capped.nu == pytest.approx(free.nu * scales[0] * scales[1])
    once = PostureRegulator(GAINS, "purl2", compound_limits=False)
    tight = once((1.0, 0.5, 0.0), (0.0, 0.0, 0.0), speed_limit=0.1, turn_limit=0.2)
    assert tight.nu == pytest.approx(free.nu * min(scales))
    assert max(abs(tight.nu) / 0.1, abs(tight.omega) / 0.2) == pytest.approx(1.0)


def test_a_carrying_turn_grows_from_the_measured_yaw_rate_or_from_its_floor():
    from purl_gym_agents.policies.planner import TUNING, Body, Measured
    from purl_gym_agents.policies.planner.stages import STAGED_CAPS, CarryCaps, Regulate

    body = Body(get_parameters("purl2"), 0.04)
    arm = np.radians([90.0, 60.0, 90.0, 0.0, 0.0])
    pose = np.array([0.0, 0.0, 0.8, 0.0])
    standing = Measured(pose, arm, 0.0, 0.02, 0.04, ee_pose(pose, arm, body.params)[0],
                        np.zeros(3))
    growth = TUNING.carry_acceleration * body.dt / body.params.arm_reach
    turns = {}
    for name, caps in (("staged", STAGED_CAPS), ("floor", CarryCaps(turn_floor=1.0))):
        leg = Regulate((0.0, 0.0, math.pi / 2), body, 0.06, 0.15, None, turn_radius=0.06,
                       carrying=True, caps=caps)
        turns[name] = leg.act(standing)[0].omega  # a quarter turn on the spot
    assert turns["staged"] == pytest.approx(0.02 + growth)  # the measured 0.02 rad/s, one step on
    assert turns["floor"] == pytest.approx(1.0 + growth)


def test_regulator_terminal_region_turns_then_arrives_with_hysteresis():
    reg = PostureRegulator(GAINS, "purl2", 0.02, 0.05, 0.02)
    cmd = reg((0.015, 0.0, 0.5), (0.0, 0.0, 0.0))
    assert cmd.mode == "turn" and cmd.nu == 0.0 and cmd.omega < 0
    assert reg((0.03, 0.0, 0.4), (0.0, 0.0, 0.0)).mode == "turn"  # below twice the radius
    assert reg((0.03, 0.0, 0.01), (0.0, 0.0, 0.0)).arrived  # within twice the tolerance
    assert reg((0.035, 0.0, 0.0), (0.0, 0.0, 0.0)).arrived
    assert not reg((0.05, 0.0, 0.0), (0.0, 0.0, 0.0)).arrived  # drifted out: the law again


def test_scheme_waits_at_the_handover_and_plans_with_the_given_planner():
    calls = []

    def planner(pose, arm):
        calls.append(pose.copy())
        return solve(PlanProblem(pose, arm, (1.0, 1.5, 0.5), "purl2"), "fast")

    config = SchemeConfig(gains=GAINS, handover_speed=0.05, approach_deceleration=1.5,
                          turn_limit=1.0)
    scheme = TwoPhaseScheme((1.0, 1.5, 0.5), "purl2", config, planner)
    arm = np.radians([18.0, 60.0, 90.0, 0.0, 0.0])
    scheme.reset((0.0, 0.0, 1.0, 0.0), arm)
    with pytest.raises(ValueError, match="platform_speed"):
        scheme.step((0.9, 1.3, 1.0, 1.0), arm)
    far = scheme.step((-2.0, -2.0, 1.0, 0.9), arm, 0.0)
    assert far.phase == "approach" and abs(far.omega) <= 1.0 + 1e-12
    slow = scheme.step((0.7, 1.0, 1.0, 1.0), arm, 0.0)  # 0.15 m beyond the hand-over
    cap = math.sqrt(2 * 1.5 * (math.hypot(0.3, 0.5) - scheme.handover_distance)) + 0.025
    assert slow.phase == "approach" and slow.nu == pytest.approx(cap)
    moving = scheme.step((0.8, 1.2, 1.0, 1.0), arm, 0.5)
    assert moving.phase == "approach" and moving.nu == 0.0 and not calls  # brakes first
    scheme.step((0.8, 1.2, 1.0, 1.0), arm, 0.01)
    assert scheme.phase == "converge" and len(calls) == 1


def test_approach_range_steers_to_the_point_that_far_on_the_way_and_hands_over_by_the_goal():
    goal = (3.0, 4.0, 0.9)  # 5 m from the start
    arm = np.radians([0.0, 60.0, 90.0, 0.0, 0.0])
    start = (0.0, 0.0, 0.8, 1.2)
    plain = TwoPhaseScheme(goal, "purl2", SchemeConfig(gains=GAINS))
    ranged = TwoPhaseScheme(goal, "purl2", SchemeConfig(gains=GAINS, approach_range=1.0))
    carrot = TwoPhaseScheme((0.6, 0.8, 0.9), "purl2", SchemeConfig(gains=GAINS))
    for scheme in (plain, ranged, carrot):
        scheme.reset(start, arm)
    carrot.approach_goal = plain.approach_goal.copy()  # the same heading, 1 m along the way
    carrot.approach_goal[:2] = (0.6, 0.8)
    far, near, at_one = (s.step(start, arm) for s in (plain, ranged, carrot))
    assert far.phase == near.phase == "approach" and near.e == pytest.approx(5.0)
    assert (near.nu, near.omega) == pytest.approx((at_one.nu, at_one.omega))
    assert abs(near.omega / near.nu) > 2 * abs(far.omega / far.nu)  # a sharper turn
    inside = (2.6, 3.5, 0.8, 0.9)  # 0.5 m from the goal: the goal itself
    a, b = ranged.step(inside, arm), plain.step(inside, arm)
    assert (a.nu, a.omega, a.e, a.V) == (b.nu, b.omega, b.e, b.V)
    handover = (2.8, 3.7, 0.8, 0.9)  # 0.36 m: inside the hand-over distance
    assert ranged.step(handover, arm).phase == "converge"
    with pytest.raises(ValueError, match="approach_range must be positive"):
        SchemeConfig(approach_range=0.0)


def test_the_feedback_reach_takes_the_handover_posture_while_it_drives():
    from purl_gym_agents.policies.feedback.closed_scheme import closed_scheme, handover_pose
    from purl_gym_agents.policies.feedback.laws import REACH
    from purl_gym_agents.policies.planner import Body, Measured
    from purl_gym_agents.policies.planner.reach import RobustPlanner

    params = get_parameters("purl2")
    body = Body(params, 0.04)
    goal = np.array([-2.0, 0.5, 1.1])  # behind the platform
    pose, arm = np.array([0.0, 0.0, 0.8, 0.0]), np.radians([0.0, 60.0, 90.0, 0.0, 0.0])
    m = Measured(pose, arm, 0.0, 0.0, 0.04, ee_pose(pose, arm, params)[0], goal)
    planner = RobustPlanner(goal, params)
    args = (body, goal, m, REACH, planner, m.gripper)
    cmd, plan = closed_scheme(*args, posture_ahead=True)
    standing, _ = closed_scheme(*args)
    assert plan is None and not np.any(standing.arm_rates) and standing.lift_rate == 0.0
    scheme = TwoPhaseScheme(goal, params, REACH, planner)
    scheme.reset(pose, arm)
    at = handover_pose(scheme, m)
    assert math.dist(at[:2], goal[:2]) == pytest.approx(scheme.handover_distance)
    assert at[3] == pytest.approx(math.atan2(0.5, -2.0))
    coming = planner(at, arm)
    assert coming.converged
    lift_rate, rates = body.track(m, coming.platform[2], coming.arm)
    assert cmd.lift_rate == lift_rate and np.array_equal(cmd.arm_rates, rates)
    assert np.max(np.abs(rates)) > 0.1 and lift_rate > 0.0  # both already under way


def test_a_scheme_replans_when_the_platform_is_pushed_off_its_way():
    from purl_gym_agents.policies.planner import Body, Measured, Scheme

    body = Body(get_parameters("purl2"), 0.04)
    goal = np.array([1.0, 0.5, 0.9])
    arm = np.radians([0.0, 60.0, 90.0, 0.0, 0.0])

    def state(x: float, y: float) -> Measured:
        pose = np.array([x, y, 0.8, 0.0])
        return Measured(pose, arm, 0.0, 0.0, 0.04, ee_pose(pose, arm, body.params)[0], goal)

    config = SchemeConfig(gains=GAINS, handover_distance=math.inf, handover_speed=0.05)
    stage = Scheme(body, goal, state(0.3, 0.2), 0.04, config)
    stage.act(state(0.3, 0.2))
    first = stage.scheme.plan_result
    assert stage.scheme.phase == "converge" and stage.replans == 0
    stage.act(state(0.35, 0.2))  # on its way: no re-plan
    assert stage.replans == 0 and stage.scheme.plan_result is first
    stage.act(state(0.0, -0.3))  # pushed 0.3 m further away: the distance grew
    assert stage.replans == 1 and stage.scheme.plan_result is not first
    np.testing.assert_allclose(stage.scheme.handover["platform"][:2], (0.0, -0.3))


# ---------------------------------------------------------------------- success rates (slow)
TARGETS = {"PurlReach-v0": 0.95, "PurlNavigate-v0": 0.95, "PurlCarry-v0": 0.95,
           "PurlPickAndPlace-v0": 0.90}


@pytest.mark.slow
@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
@pytest.mark.parametrize("env_id", list(TARGETS))
def test_success_rate_over_100_seeded_episodes(env_id, base_model):
    env = gym.make(env_id)
    policy = PlannerPolicy(env.unwrapped)
    env.close()
    records = run_episodes(policy, env_id, 100, 0, {"base_model": base_model}, progress=False)
    summary = summarize(records)
    assert summary["success_rate"] >= TARGETS[env_id], summary
    assert summary["physics_failures"] == 0


def test_route_clear_skips_far_tables_with_the_sampled_answer():
    from purl_gym_agents.policies.planner.tables import Table, route_clear, sampled_route_clear

    rng = np.random.default_rng(0)
    agree = blocked = 0
    for _ in range(3000):
        tables = [Table(*rng.uniform(-1.5, 1.5, 2), rng.uniform(0.05, 0.2), 0.6)
                  for _ in range(rng.integers(1, 4))]
        start = rng.uniform(-2.0, 2.0, 2)
        end = start if rng.random() < 0.2 else rng.uniform(-2.0, 2.0, 2)
        width = rng.uniform(0.0, 0.6)
        fast, reference = route_clear(start, end, tables, width), sampled_route_clear(
            start, end, tables, width)
        agree += fast == reference
        blocked += not reference
    assert agree == 3000 and 300 < blocked < 2700  # both answers occur
    # a table just beyond the corridor along one axis is skipped, just inside it is not
    table = Table(0.0, 0.0, 0.1, 0.6)
    assert route_clear((-1.0, 0.35 + 1e-6), (1.0, 0.35 + 1e-6), [table], 0.25)
    assert not route_clear((-1.0, 0.35 - 1e-6), (1.0, 0.35 - 1e-6), [table], 0.25)


def test_route_clear_at_the_corridor_edge_keeps_the_sampled_answer():
    """Widths within 2 cm of the segment's exact distance to a table, where the exact
    distance cannot settle what the points 2 cm apart show: the answer is still theirs."""
    from purl_gym_agents.policies.planner.tables import _segment_distance, sampled_route_clear

    rng = np.random.default_rng(1)
    blocked = 0
    for _ in range(3000):
        table = Table(*rng.uniform(-1.0, 1.0, 2), rng.uniform(0.05, 0.3), 0.6)
        start = rng.uniform(-2.0, 2.0, 2)
        end = start + rng.normal(0.0, rng.choice([0.02, 0.5]), 2)
        width = max(_segment_distance(tuple(start), tuple(end), table)
                    + rng.uniform(-0.02, 0.02), 0.0)
        reference = sampled_route_clear(start, end, [table], width)
        assert route_clear(start, end, [table], width) == reference
        blocked += not reference
    assert 300 < blocked < 2700
    # a 3.9 cm drive past a corner, 5 cm from it at its middle: its two sampled points (its
    # ends, 5.37 cm from the corner) clear a 5.2 cm corridor, though the segment does not
    table, out = Table(0.0, 0.0, 0.1, 0.6), 0.05 / math.sqrt(2)
    middle, along = np.array([0.1 + out, 0.1 + out]), 0.0195 * np.array([1.0, -1.0]) / math.sqrt(2)
    start, end = middle - along, middle + along
    assert _segment_distance(tuple(start), tuple(end), table) == pytest.approx(0.05)
    assert route_clear(start, end, [table], 0.052) and sampled_route_clear(start, end, [table], 0.052)


def test_segment_distance_to_a_table_is_the_least_over_its_points():
    from purl_gym_agents.policies.planner.tables import _segment_distance

    rng = np.random.default_rng(2)
    for _ in range(300):
        table = Table(*rng.uniform(-1.0, 1.0, 2), rng.uniform(0.05, 0.3), 0.6)
        start = rng.uniform(-2.0, 2.0, 2)
        end = start if rng.random() < 0.1 else start + rng.normal(0.0, 0.7, 2)
        points = start + np.linspace(0.0, 1.0, 20001)[:, None] * (end - start)
        outside = np.maximum(np.abs(points - (table.x, table.y)) - table.half, 0.0)
        dense = float(np.min(np.hypot(outside[:, 0], outside[:, 1])))
        assert _segment_distance(tuple(start), tuple(end), table) == pytest.approx(dense, abs=1e-6)


def test_ways_route_is_the_shortest_clear_detour_the_first_of_equal_ones():
    """The route against its definition: every waypoint's detour length, in order, the
    shortest clear one kept (a later one of equal length does not replace it)."""
    from purl_gym_agents.policies.planner.routing import Ways

    env = gym.make("PurlPickAndPlace-v0")
    obs, _ = env.reset(seed=0)
    env.close()
    m, p = measure(obs, "pick_and_place"), get_parameters("purl2")
    rng = np.random.default_rng(3)
    detours = 0
    for _ in range(200):
        tables = [Table(*rng.uniform(-1.5, 1.5, 2), 0.2, rng.uniform(0.3, 0.9))
                  for _ in range(rng.integers(1, 4))]
        ways = Ways(p, tables, np.array([*tables[0][:2], 0.7]), 0.5, 0.05, m)
        start, end = rng.uniform(-2.5, 2.5, 2), rng.uniform(-2.5, 2.5, 2)
        expected, length = ([end], 0.0) if ways.line(start, end) else (None, math.inf)
        for w in ways.waypoints if expected is None else []:
            total = float(np.linalg.norm(w - start) + np.linalg.norm(end - w))
            if total < length and ways.turn(w) and ways.line(start, w) and ways.line(w, end):
                expected, length = [w, end], total
        route = ways.route(start, end)
        assert (route is None) == (expected is None)
        if route is not None:
            assert all(np.array_equal(a, b) for a, b in zip(route, expected, strict=True))
            detours += len(route) == 2
    assert detours > 20


def test_task_posture_is_the_first_side_posture_that_reaches_as_a_fresh_array():
    """The remembered posture against its definition (the side posture of each elevation in
    turn, with the roll as ``q5``), rolls beyond their limits included."""
    from purl_gym_agents.policies.planner.postures import task_posture

    p, rng = get_parameters("purl2"), np.random.default_rng(4)
    lo, hi = p.arm_limits
    found = 0
    for _ in range(2000):
        height, side, reach = rng.uniform(0.2, 1.4), int(rng.choice([1, -1])), rng.uniform(0.2, 0.9)
        roll = float(rng.uniform(lo[4] - 0.5, hi[4] + 0.5))
        low = None if rng.random() < 0.3 else height - rng.uniform(0.0, 0.3)
        elevations = tuple(rng.choice([TUNING.top_down, -1.4, -1.2], size=rng.integers(1, 3)))
        for elevation in elevations:
            expected = side_posture((0.0, 0.0, height), side, p, reach, roll, low, elevation)
            if expected is not None and \
                    math.hypot(*arm_position(expected[1], p)[:2]) >= reach - 1e-6:
                break
        got = task_posture(height, side, p, reach, roll, low, elevations)
        assert (got is None) == (expected is None)
        if got is not None:
            found += 1
            assert got[0] == expected[0] and np.array_equal(got[1], expected[1])
            assert got[2] == elevation
            got[1][:] = 99.0  # a caller's change does not reach what is remembered
            assert np.array_equal(task_posture(height, side, p, reach, roll, low, elevations)[1],
                                  expected[1])
    assert 400 < found < 1600
