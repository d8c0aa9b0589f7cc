"""Semantics of the PURL-II environments: scenarios, actions, episodes, rewards, randomisation."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import purl_gym  # noqa: F401
from purl_gym import kinematics
from purl_gym.control import IncrementalPID
from purl_gym.envs import PurlEnv, split_observation
from purl_gym.parameters import get_parameters
from purl_gym.rewards import ActionCost, GoalDistance
from purl_gym.scenarios import SCENARIOS
from purl_gym.tasks.base import CUBE_SIZE, placement_reachable
from purl_gym_agents.control.posture import FAST_GAINS, posture_controller

ZERO = np.zeros(9, np.float32)


# ---------------------------------------------------------------------- scenarios
@pytest.mark.parametrize("name", ["fig10", "fig11", "fig12"])
def test_reach_scenarios_set_start_and_goal_exactly(name):
    scenario = SCENARIOS[name]
    env = gym.make("PurlReach-v0", geometry="paper-sim")
    obs, info = env.reset(seed=0, options={"scenario": name})
    f = split_observation(obs, "reach")
    x, y, z, theta = scenario.platform_start
    np.testing.assert_array_equal(f["platform_position"], np.float32([x, y]))
    np.testing.assert_array_equal(f["lift_height"], np.float32([z]))
    np.testing.assert_array_equal(f["heading_cos_sin"], np.float32([math.cos(theta), math.sin(theta)]))
    np.testing.assert_array_equal(f["arm_position"], np.float32(scenario.arm_start))
    np.testing.assert_array_equal(obs["desired_goal"], np.float32(scenario.goal))
    start_ee = kinematics.ee_position(np.array([x, y, z, theta]), np.array(scenario.arm_start), "paper-sim")
    np.testing.assert_allclose(f["ee_position"], start_ee, atol=1e-5)
    assert info["scenario"] == name and info["distance"] > 0.5
    env.close()


def test_fig11_start_matches_the_papers_point_of_action():
    env = gym.make("PurlReach-v0", geometry="paper-sim", base_model="wheels")
    obs, _ = env.reset(options={"scenario": "fig11"})
    np.testing.assert_allclose(obs["achieved_goal"], [-0.716, 0.336, 1.666], atol=2e-3)  # papers/purl2.md §8
    np.testing.assert_allclose(obs["desired_goal"], [1.0, 0.5, 0.7])
    env.close()


@pytest.mark.parametrize(("name", "target"), [("exp1", (1.0, 1.5, 0.5)), ("exp2", (3.0, 3.0, 0.5))])
@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_carry_experiments_start_with_the_cube_grasped(name, target, base_model):
    env = gym.make("PurlCarry-v0", base_model=base_model)
    obs, info = env.reset(seed=0, options={"scenario": name})
    f = split_observation(obs, "carry")
    np.testing.assert_allclose(f["platform_position"], [0, 0], atol=2e-3)  # settled grasp
    np.testing.assert_allclose(f["arm_position"], np.radians([18, 60, 90, 0, 0]), atol=2e-3)
    assert abs(f["ee_position"][2] - 1.30) < 5e-3  # the lift puts the tool point at 1.30 m
    np.testing.assert_allclose(obs["desired_goal"], target)
    assert info["object_grasped"] == 1.0 and info["object_released"] == 0.0
    assert np.linalg.norm(f["object_relative_position"]) < CUBE_SIZE
    # Holding the gripper closed keeps the cube while the robot drives.
    hold = np.array([0.6, 0.6, 0, 0, 0, 0, 0, 0, -1], np.float32)
    for _ in range(25):
        obs, *_, info = env.step(hold)
    assert info["object_grasped"] == 1.0
    assert obs["achieved_goal"][2] > 1.0
    # The stand under the target carries the cube there.
    table = env.unwrapped.task.tables[0]
    pos, _ = pb.getBasePositionAndOrientation(table, physicsClientId=env.unwrapped.sim.client)
    np.testing.assert_allclose(pos[:2], target[:2])
    env.close()


def test_scenario_errors():
    reach = gym.make("PurlReach-v0")
    with pytest.raises(ValueError, match="geometry='paper-sim'"):
        reach.reset(options={"scenario": "fig11"})
    with pytest.raises(ValueError, match="carry"):
        reach.reset(options={"scenario": "exp1"})
    with pytest.raises(ValueError, match="unknown scenario"):
        reach.reset(options={"scenario": "fig99"})
    with pytest.raises(ValueError, match="unknown reset options"):
        reach.reset(options={"goal": [0, 0, 1]})
    reach.reset(options={})  # empty options are fine
    reach.reset(options={"scenario": None})
    with pytest.raises(ValueError, match="cannot run"):
        gym.make("PurlNavigate-v0").reset(options={"scenario": "exp1"})
    with pytest.raises(ValueError, match="geometry='purl2'"):
        gym.make("PurlCarry-v0", geometry="paper-sim").reset(options={"scenario": "exp1"})
    reach.close()


@pytest.mark.parametrize("bad", [
    {"geometry": "purl3"}, {"control_type": "cartesian"}, {"base_model": "tracks"},
    {"wheel_control": "pwm"}, {"reward_type": "shaped"}, {"reward_terms": [("bonus", 1.0)]},
    {"reward_terms": []}, {"friction_range": (0.5,)}, {"friction_range": (1.0, 0.5)},
    {"mass_scale_range": (-1, 1)}, {"wheel_radius_error": -0.1}, {"observation_noise": -1.0},
    {"observation_noise": {"elbow": 0.1}}, {"render_mode": "video"}, {"render_width": 0},
    {"camera": {"zoom": 2}},
])
@pytest.mark.filterwarnings("ignore:.*render_mode")  # gymnasium's own warning before ours
def test_invalid_kwargs_raise_value_error(bad):
    with pytest.raises(ValueError):
        gym.make("PurlReach-v0", **bad)


# ---------------------------------------------------------------------- random episodes
def test_random_episodes_are_seeded_varied_and_reachable():
    env = gym.make("PurlPickAndPlace-v0")
    u = env.unwrapped
    goals = []
    for seed in range(8):
        obs, info = env.reset(seed=seed)
        f = split_observation(obs, "pick_and_place")
        goals.append(obs["desired_goal"])
        start = f["platform_position"]
        assert 0.9 < np.linalg.norm(obs["desired_goal"][:2] - start) < 2.6
        assert 0.6 < f["lift_height"][0] + 1e-6 and f["lift_height"][0] < 1.3 + 1e-6
        # The cube lies on its table, and both the cube and the target can be grasped.
        assert f["object_position"][2] > 0.45
        table, _ = pb.getBasePositionAndOrientation(u.task.tables[0], physicsClientId=u.sim.client)
        support = (table[0], table[1], f["object_position"][2] - CUBE_SIZE / 2)
        assert placement_reachable(f["object_position"], support, u.params)
        assert info["object_released"] == 1.0 and not info["is_success"]
    assert len({g.tobytes() for g in goals}) == 8
    # The purl2 lift cannot reach the floor; the paper-sim arm can.
    assert not placement_reachable((0, 0, CUBE_SIZE / 2), None, u.params)
    sim_env = gym.make("PurlPickAndPlace-v0", geometry="paper-sim")
    heights = [split_observation(sim_env.reset(seed=s)[0], "pick_and_place")["object_position"][2]
               for s in range(8)]
    assert min(heights) < 0.03 < max(heights)
    env.close()
    sim_env.close()


def test_random_reach_goals_are_reachable_by_the_whole_body():
    env = gym.make("PurlReach-v0")
    for seed in range(10):
        obs, _ = env.reset(seed=seed)
        goal = obs["desired_goal"]
        start = split_observation(obs, "reach")["platform_position"]
        assert goal[2] >= 0.3 - 1e-6
        assert np.linalg.norm(goal[:2] - start) < 2.0 + 1.0 + 0.6
    env.close()


# ---------------------------------------------------------------------- actions and control
def _drive(env_id, kwargs, action, steps=25, seed=0):
    env = gym.make(env_id, **kwargs)
    obs0, _ = env.reset(seed=seed)
    for _ in range(steps):
        obs, *_ = env.step(action)
    env.close()
    return split_observation(obs0, "navigate"), split_observation(obs, "navigate")


@pytest.mark.parametrize("control_type", ["joints", "twist"])
def test_forward_drive_speed_matches_the_action_scaling(control_type):
    # joints: both wheels at 0.5 * 12 rad/s -> 0.45 m/s; twist: nu = 0.5 * 0.9 m/s. The
    # kinematic base follows the unicycle exactly; the wheeled base: tests/test_wheeled_base.py.
    action = np.zeros(9, np.float32)
    action[:2] = (0.5, 0.5) if control_type == "joints" else (0.5, 0.0)
    a, b = _drive("PurlNavigate-v0", {"base_model": "kinematic", "control_type": control_type},
                  action)
    c, s = a["heading_cos_sin"]
    travelled = (b["platform_position"] - a["platform_position"]) @ np.array([c, s])
    assert abs(travelled - 0.45) < 1e-3, travelled
    assert abs(b["platform_velocity"][0] - 0.45) < 1e-3


@pytest.mark.parametrize(("base_model", "wheel_control"), [
    ("kinematic", "pid"), ("wheels", "pid"), ("wheels", "motor")])
def test_turning_follows_eq_26(base_model, wheel_control):
    # Right wheel forward, left backward: turn left in place at r * 2 * 6 / (2 l) = 2 rad/s.
    action = np.array([0.5, -0.5, 0, 0, 0, 0, 0, 0, 0], np.float32)
    a, b = _drive("PurlNavigate-v0", {"base_model": base_model, "wheel_control": wheel_control},
                  action, steps=10)
    turned = math.atan2(*b["heading_cos_sin"][::-1]) - math.atan2(*a["heading_cos_sin"][::-1])
    turned = (turned + math.pi) % (2 * math.pi) - math.pi
    expected = 2.0 * 0.4
    assert abs(turned - expected) < (1e-3 if base_model == "kinematic" else 0.15), turned
    assert np.linalg.norm(b["platform_position"] - a["platform_position"]) < 0.05


def test_lift_arm_and_gripper_actions():
    env = gym.make("PurlReach-v0")
    obs0, _ = env.reset(seed=0)
    a0 = split_observation(obs0, "reach")
    up = 1.0 if a0["lift_height"][0] < 0.95 else -1.0  # away from the nearer lift stop
    action = np.array([0, 0, 0.4 * up, 0.2, 0, 0, 0, 0, -1.0], np.float32)  # lift 0.1 m/s
    for _ in range(5):
        obs, *_ = env.step(action)
    a1 = split_observation(obs, "reach")
    np.testing.assert_allclose(a1["lift_height"] - a0["lift_height"], 0.1 * 0.2 * up, atol=5e-3)
    np.testing.assert_allclose(a1["arm_position"][0] - a0["arm_position"][0], 0.3 * 0.2, atol=5e-3)
    np.testing.assert_allclose(a1["arm_position"][1:] - a0["arm_position"][1:], 0, atol=1e-4)
    assert a1["gripper_opening"][0] < a0["gripper_opening"][0] - 0.01
    # The lift stops at its limit.
    action[2] = up
    for _ in range(80):
        obs, *_ = env.step(action)
    lift = split_observation(obs, "reach")["lift_height"][0]
    assert lift == pytest.approx(1.3 if up > 0 else 0.6, abs=2e-3)
    env.close()


@pytest.mark.parametrize("control_type", ["joints", "twist"])
def test_command_action_round_trip_and_saturation(control_type):
    env = gym.make("PurlReach-v0", control_type=control_type).unwrapped
    rng = np.random.default_rng(0)
    for _ in range(20):
        nu, omega = rng.uniform(-0.3, 0.3), rng.uniform(-1.0, 1.0)
        arm = rng.uniform(-1, 1, 5)
        action = env.action_from_command(nu, omega, 0.1, arm, 0.05)
        cmd = env.command_from_action(action)
        np.testing.assert_allclose([cmd.nu, cmd.omega, cmd.lift_rate, cmd.gripper_opening],
                                   [nu, omega, 0.1, 0.05], atol=1e-6)
        np.testing.assert_allclose(cmd.arm_rates, arm, atol=1e-6)
    # Beyond the wheel-rate limit the twist is scaled down with its curvature kept.
    p = env.params
    cmd = env.command_from_action(env.action_from_command(2.0, 2.0))
    qr, ql = kinematics.twist_to_wheel_rates(cmd.nu, cmd.omega, p)
    assert max(abs(qr), abs(ql)) == pytest.approx(p.wheel_rate_limit, rel=1e-6)
    assert cmd.omega / cmd.nu == pytest.approx(1.0, rel=1e-6)
    assert env.action_from_command(0, 0)[8] == -1.0  # gripper closed by default
    assert len(env.action_fields) == 9 and env.control_dt == pytest.approx(0.04)
    env.close()


def test_wheel_pid_is_the_papers_incremental_pid(monkeypatch):
    """The scalar PID of the wheeled base gives exactly IncrementalPID's torques (eqs. 38-39)."""
    env = gym.make("PurlNavigate-v0", base_model="wheels", wheel_control="pid")
    env.reset(seed=0)
    robot = env.unwrapped.robot
    rates, torques = [], []
    real_states, real_set = pb.getJointStates, pb.setJointMotorControlArray

    def states(body, joints, *args, **kw):
        out = real_states(body, joints, *args, **kw)
        if list(joints) == robot._wheels:
            rates.append([s[1] for s in out])
        return out

    def set_motors(body, joints, mode, *args, **kw):
        if mode == pb.TORQUE_CONTROL:  # forces is the sixth argument
            torques.append(list(args[2] if len(args) > 2 else kw["forces"]))
        return real_set(body, joints, mode, *args, **kw)

    monkeypatch.setattr(pb, "getJointStates", states)
    monkeypatch.setattr(pb, "setJointMotorControlArray", set_motors)
    action = np.array([0.8, 0.3, 0, 0, 0, 0, 0, 0, 0], np.float32)
    for _ in range(3):
        env.step(action)
    monkeypatch.undo()
    reference = IncrementalPID(2.0, 20.0, 0.0, sample_time=0.004,
                               limit=robot.params.wheel_effort_limit, channels=2)
    target = action[:2].astype(float) * robot.params.wheel_rate_limit
    expected = [reference(target - np.array(r)).tolist() for r in rates]
    assert len(torques) == 30
    assert torques == expected
    env.close()


# ---------------------------------------------------------------------- episode semantics
def info_distance(obs):
    return float(np.linalg.norm(obs["achieved_goal"][:2] - obs["desired_goal"][:2]))


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_navigate_success_does_not_terminate_and_time_limit_truncates(base_model):
    env = gym.make("PurlNavigate-v0", base_model=base_model, control_type="twist")
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    gx, gy, gc, gs = obs["desired_goal"]
    goal = (float(gx), float(gy), math.atan2(gs, gc))
    successes, steps = [], 0
    while True:
        f = split_observation(obs, "navigate")
        c, s = f["heading_cos_sin"]
        pose = (*f["platform_position"].tolist(), math.atan2(s, c))
        nu, omega = posture_controller(pose, goal, FAST_GAINS, params=None)
        if info_distance(obs) < 0.01:  # alpha and theta are undefined at e = 0 (docs/papers/purl2.md §6)
            nu, omega = 0.0, 3.0 * ((goal[2] - pose[2] + math.pi) % (2 * math.pi) - math.pi)
        obs, reward, terminated, truncated, info = env.step(u.action_from_command(nu, omega))
        steps += 1
        successes.append(info["is_success"])
        assert not terminated
        assert reward == (0.0 if info["is_success"] else -1.0)
        if truncated:
            break
    assert steps == 250
    assert any(successes) and successes[-1]
    assert info["distance"] < 0.05 and info["heading_error"] < 0.1
    assert info["platform_path_length"] > 0.5
    env.close()


def test_info_accumulators_follow_their_definitions():
    env = gym.make("PurlReach-v0")
    obs, info = env.reset(seed=4)
    assert info["platform_path_length"] == info["joint_displacement_cost"] == 0.0

    def config(o):
        f = split_observation(o, "reach")
        theta = math.atan2(f["heading_cos_sin"][1], f["heading_cos_sin"][0])
        return np.r_[f["platform_position"], f["lift_height"], theta, f["arm_position"]].astype(float)

    q0 = q_prev = config(obs)
    path, cost, heading = 0.0, 0.0, 0.0
    action = np.array([0.9, 0.2, 0.5, 0.3, -0.2, 0.1, 0.4, 0, 0], np.float32)
    for _ in range(80):
        obs, _, _, _, info = env.step(action)
        q = config(obs)
        dq = q - q_prev
        dq[3] = (dq[3] + math.pi) % (2 * math.pi) - math.pi
        heading += dq[3]
        path += math.hypot(dq[0], dq[1])
        cost += dq @ dq
        q_prev = q
    d0 = q - q0
    d0[3] = heading
    assert info["platform_path_length"] == pytest.approx(path, rel=1e-4)
    assert info["joint_displacement_cost"] == pytest.approx(cost, rel=1e-3)
    assert info["configuration_displacement"] == pytest.approx(d0 @ d0, rel=1e-3)
    assert heading > math.pi  # the unwrapped heading is used for the displacement
    for key in ("is_success", "distance", "collision", "action_cost", "reward_terms",
                "physics_failure", "physics_failure_reason", "action_clipped", "scenario"):
        assert key in info
    env.close()


def test_collision_flag():
    env = gym.make("PurlPickAndPlace-v0")
    obs, info = env.reset(seed=0)
    assert info["collision"] == 0.0
    u = env.unwrapped
    table = u.task.tables[0]
    x, y = split_observation(obs, "pick_and_place")["platform_position"]
    # Put the first table right next to the chassis: the robot touches it.
    pb.resetBasePositionAndOrientation(table, (x, y, 0.6 - 1.5), (0, 0, 0, 1), physicsClientId=u.sim.client)
    *_, info = env.step(ZERO)
    assert info["collision"] == 1.0
    env.close()


# ---------------------------------------------------------------------- rewards
def test_pluggable_reward_terms_are_reported_every_step():
    terms = [("goal_distance", 2.0), ActionCost(0.5), ("collision", 1.0)]
    env = gym.make("PurlReach-v0", reward_terms=terms)
    env.reset(seed=0)
    action = np.full(9, 0.5, np.float32)
    obs, reward, *_, info = env.step(action)
    values = info["reward_terms"]
    assert set(values) == {"goal_distance", "action_cost", "collision"}
    assert values["goal_distance"] == pytest.approx(-2.0 * info["distance"])
    assert values["action_cost"] == pytest.approx(-0.5 * 0.25)
    # 2 * -distance + 0.5 * -(mean squared action = 0.25) + 1 * -collision, from the goals
    distance = float(np.linalg.norm(obs["achieved_goal"].astype(float) - obs["desired_goal"]))
    assert reward == pytest.approx(-2.0 * distance - 0.125 - info["collision"], abs=1e-12)
    assert env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == reward
    # Two terms of the same kind get distinct names.
    env2 = gym.make("PurlReach-v0", reward_terms=[GoalDistance(1.0), GoalDistance(0.5)])
    env2.reset(seed=0)
    assert set(env2.step(ZERO)[-1]["reward_terms"]) == {"goal_distance", "goal_distance#2"}
    env.close()
    env2.close()


@pytest.mark.parametrize("env_id", ["PurlNavigateDense-v0", "PurlPickAndPlaceDense-v0"])
def test_dense_rewards_are_shaped(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    _, reward, *_, info = env.step(ZERO)
    assert reward < 0 and reward != -1.0
    if "Navigate" in env_id:
        assert reward == pytest.approx(-info["distance"] - 0.5 * info["heading_error"])
    else:
        assert reward == pytest.approx(-info["distance"] - 0.5 * info["ee_object_distance"] - 1.0)
    env.close()


# ---------------------------------------------------------------------- randomisation
def test_domain_randomisation_is_seeded_and_changes_the_world():
    kwargs = {"friction_range": (0.3, 1.2), "mass_scale_range": (0.7, 1.3)}
    env_a = gym.make("PurlCarry-v0", base_model="wheels", **kwargs)
    env_b = gym.make("PurlCarry-v0", base_model="wheels", **kwargs)
    u = env_a.unwrapped
    masses, frictions = [], []
    for seed in (0, 1):
        env_a.reset(seed=seed)
        masses.append(pb.getDynamicsInfo(u.robot.body, -1, physicsClientId=u.sim.client)[0])
        frictions.append(pb.getDynamicsInfo(u.sim.plane, -1, physicsClientId=u.sim.client)[1])
    assert masses[0] != masses[1] and frictions[0] != frictions[1]
    assert all(0.7 * 40 <= m <= 1.3 * 40 for m in masses) and all(0.3 <= f <= 1.2 for f in frictions)
    actions = np.random.default_rng(0).uniform(-1, 1, (30, 9)).astype(np.float32)
    ra = [env_a.reset(seed=5)[0]] + [env_a.step(a)[0] for a in actions]
    rb = [env_b.reset(seed=5)[0]] + [env_b.step(a)[0] for a in actions]
    for oa, ob in zip(ra, rb, strict=True):
        assert oa["observation"].tobytes() == ob["observation"].tobytes()
    # Off by default: the nominal values.
    plain = gym.make("PurlCarry-v0", base_model="wheels").unwrapped
    plain.reset(seed=0)
    assert pb.getDynamicsInfo(plain.robot.body, -1, physicsClientId=plain.sim.client)[0] == 40.0
    for e in (env_a, env_b, plain):
        e.close()


def test_wheel_radius_error_scales_the_realised_motion():
    # The kinematic base: the odometry factor; the wheeled base: tests/test_wheeled_base.py.
    action = np.array([0.5, 0.5, 0, 0, 0, 0, 0, 0, 0], np.float32)
    env = gym.make("PurlNavigate-v0", base_model="kinematic", wheel_radius_error=0.2)
    travelled = []
    for seed in range(3):
        obs0, _ = env.reset(seed=seed)
        factor = env.unwrapped.robot.wheel_radius_factor
        for _ in range(25):
            obs, *_ = env.step(action)
        d = np.linalg.norm(obs["observation"][:2] - obs0["observation"][:2])
        travelled.append((factor, d))
    for factor, d in travelled:
        assert 0.8 <= factor <= 1.2
        assert d == pytest.approx(0.45 * factor, abs=1e-3)
    assert len({f for f, _ in travelled}) == 3
    env.close()


def test_observation_noise_touches_the_observation_only():
    clean = gym.make("PurlCarry-v0")
    noisy = gym.make("PurlCarry-v0", observation_noise={"platform_position": 0.01, "object_position": 0.02})
    oc, _ = clean.reset(seed=0)
    on, _ = noisy.reset(seed=0)
    diff = split_observation(on["observation"] - oc["observation"], "carry")
    assert 0 < np.abs(diff["platform_position"]).max() < 0.1
    assert 0 < np.abs(diff["object_position"]).max() < 0.2
    assert not diff["arm_position"].any()
    np.testing.assert_array_equal(on["achieved_goal"], oc["achieved_goal"])
    np.testing.assert_array_equal(on["desired_goal"], oc["desired_goal"])
    everywhere = gym.make("PurlReach-v0", observation_noise=0.001)
    o1, _ = everywhere.reset(seed=0)
    o2, _ = everywhere.reset(seed=0)
    np.testing.assert_array_equal(o1["observation"], o2["observation"])  # seeded
    for e in (clean, noisy, everywhere):
        e.close()


def test_model_based_policy_needs_are_exposed():
    env = PurlEnv(task="carry")
    assert env.params.name == "purl2" and env.control_dt == pytest.approx(0.04)
    assert env.action_scale.shape == (9,) and env.action_scale[0] == env.params.wheel_rate_limit
    env.close()


# ---------------------------------------------------------------------- a scripted solution
@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_experiment_1_is_solvable_and_success_is_seen(base_model, example):
    """The scripted policy of examples/render_strip.py places the cube on the exp1 stand."""
    env = gym.make("PurlCarry-v0", base_model=base_model)
    info, _ = example("render_strip").run_carry(env, "exp1", max_steps=200)
    assert info["is_success"] and info["distance"] < 0.05
    assert info["object_released"] == 1.0 and info["object_speed"] < 0.05
    assert not info["physics_failure"]
    assert 2.0 < info["platform_path_length"] < 3.0
    env.close()


def test_measure_based_reward_terms_plug_in():
    """The performance-measure terms measure in step and reward from info (HER-safe)."""
    terms = [("goal_distance", 1.0), ("mobility", 0.2), ("agility", 0.1)]
    env = gym.make("PurlReach-v0", reward_terms=terms)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    achieved, desired, infos, rewards = [], [], [], []
    for _ in range(5):
        obs, reward, *_, info = env.step(rng.uniform(-1, 1, 9).astype(np.float32))
        assert 0.0 <= info["mobility"] <= 1.0 and info["agility"] > 0
        assert set(info["reward_terms"]) == {"goal_distance", "mobility", "agility"}
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
    batch = env.unwrapped.compute_reward(np.array(achieved), np.array(desired), np.array(infos, dtype=object))
    assert batch.tolist() == rewards
    env.close()


def test_placement_reachability_check():
    purl2, sim = get_parameters("purl2"), get_parameters("paper-sim")
    for z, expected in ((0.3, False), (0.5, True), (1.2, True), (2.0, False)):
        assert placement_reachable((1.0, 2.0, z), (1.0, 2.0, z - CUBE_SIZE / 2), purl2) is expected
    assert placement_reachable((0, 0, CUBE_SIZE / 2), None, sim)  # the 1 m arm reaches the floor
