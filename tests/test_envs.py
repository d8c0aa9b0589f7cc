"""The PURL-II environments against the Gymnasium / stable-baselines3 API and reliability checks."""

from __future__ import annotations

import copy
import gc
import os
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import purl_gym
from purl_gym.envs import OBSERVATION_FIELDS, PurlEnv, split_observation

TASK_OF = {"PurlReach": "reach", "PurlCarry": "carry", "PurlPickAndPlace": "pick_and_place",
           "PurlNavigate": "navigate"}
PURL_IDS = [i for i in purl_gym.ENV_IDS if i.startswith("Purl")]


def task_of(env_id: str) -> str:
    return TASK_OF[env_id.split("-")[0].removesuffix("Dense")]


def rollout(env, actions, seed=0, options=None):
    """Observations, rewards, terminations and infos of a seeded rollout."""
    obs, info = env.reset(seed=seed, options=options)
    out = [(obs, 0.0, False, info)]
    for a in actions:
        obs, reward, terminated, _, info = env.step(a)
        out.append((obs, reward, terminated, info))
    return out


def assert_same_rollout(a, b):
    for (oa, ra, ta, ia), (ob, rb, tb, ib) in zip(a, b, strict=True):
        for key in oa:
            assert oa[key].tobytes() == ob[key].tobytes(), key
        assert ra == rb and ta == tb
        assert ia == ib


# ---------------------------------------------------------------------- registration
def test_env_ids_are_registered_and_exported():
    expected = {"PurlReach-v0", "PurlCarry-v0", "PurlPickAndPlace-v0", "PurlNavigate-v0"}
    ids = set(purl_gym.ENV_IDS)
    assert expected <= ids
    assert {i.replace("-v0", "Dense-v0") for i in expected} <= ids
    for env_id in purl_gym.ENV_IDS:
        assert env_id in gym.registry
    for env_id in PURL_IDS:
        spec = gym.spec(env_id)
        assert spec.max_episode_steps in (150, 250, 400, 500)
        assert spec.kwargs.get("reward_type", "sparse") == ("dense" if "Dense" in env_id else "sparse")


def _python(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_make_with_module_prefix_and_light_import():
    made = _python("import gymnasium as gym\n"
                   "env = gym.make('purl_gym:PurlNavigate-v0'); env.reset(seed=0); env.close()\n"
                   "print('MADE', env.spec.id)")
    assert "MADE PurlNavigate-v0" in made
    heavy = _python("import sys, purl_gym\n"
                    "print('HEAVY', [m for m in ('torch', 'stable_baselines3', 'pybullet', "
                    "'purl_gym.envs') if m in sys.modules], len(purl_gym.ENV_IDS))")
    assert f"HEAVY [] {len(purl_gym.ENV_IDS)}" in heavy


# ---------------------------------------------------------------------- checkers
@pytest.mark.parametrize("env_id", purl_gym.ENV_IDS)
def test_gymnasium_and_sb3_check_env_without_warnings(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)  # SB3 reads compute_reward off the env itself
        env.close()


def test_spaces_are_float32_finite_and_documented():
    for env_id in PURL_IDS:
        env = gym.make(env_id)
        space = env.observation_space
        for key in ("observation", "achieved_goal", "desired_goal"):
            box = space[key]
            assert box.dtype == np.float32
            assert np.all(np.isfinite(box.low)) and np.all(np.isfinite(box.high))
        assert env.action_space == gym.spaces.Box(-1, 1, (9,), np.float32)
        task = task_of(env_id)
        assert space["observation"].shape == (sum(OBSERVATION_FIELDS[task].values()),)
        assert env.unwrapped.__doc__ and "Action space" in env.unwrapped.__doc__
        env.close()


# ---------------------------------------------------------------------- determinism
@pytest.mark.parametrize(("env_id", "kwargs"), [
    ("PurlPickAndPlace-v0", {"base_model": "wheels"}),
    ("PurlCarry-v0", {"base_model": "kinematic", "control_type": "twist"}),
])
def test_same_seed_gives_bitwise_identical_rollouts(env_id, kwargs):
    actions = np.random.default_rng(5).uniform(-1, 1, (200, 9)).astype(np.float32)
    env_a, env_b = gym.make(env_id, **kwargs), gym.make(env_id, **kwargs)
    first = rollout(env_a, actions, seed=11)
    assert_same_rollout(first, rollout(env_b, actions, seed=11))
    # The same env, after an episode of another seed: the full state is restored on reset.
    env_a.reset(seed=99)
    for a in actions[:30]:
        env_a.step(-a)
    assert_same_rollout(first, rollout(env_a, actions, seed=11))
    # A different seed gives a different episode.
    other = env_b.reset(seed=12)[0]
    assert other["desired_goal"].tobytes() != first[0][0]["desired_goal"].tobytes()
    env_a.close()
    env_b.close()


# ---------------------------------------------------------------------- reward / HER
def _carry_hold_then_release(env, seed=0):
    """A Carry rollout that holds the cube, drops it, backs away and waits until it rests."""
    hold = np.zeros(9, np.float32)
    hold[8] = -1.0
    release = np.zeros(9, np.float32)
    release[8] = 1.0
    back = release.copy()
    back[:2] = -0.5
    env.reset(seed=seed, options={"scenario": "exp1"})
    return [hold] * 10 + [release] * 25 + [back] * 10 + [release] * 15


def test_compute_reward_equals_step_reward_single_and_batched():
    env = gym.make("PurlCarryDense-v0")
    actions = _carry_hold_then_release(env)
    env.reset(seed=0, options={"scenario": "exp1"})
    achieved, desired, infos, rewards = [], [], [], []
    for a in actions:
        obs, reward, *_, info = env.step(a)
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
    u = env.unwrapped
    for ag, dg, info, reward in zip(achieved, desired, infos, rewards, strict=True):
        assert u.compute_reward(ag, dg, info) == reward
        # Dense Carry, from the documented rule: -distance - 1 + success, with success when the
        # cube is within 0.05 m of the target, released and slower than 0.05 m/s.
        distance = float(np.linalg.norm(ag.astype(float) - dg.astype(float)))
        success = distance < 0.05 and info["object_released"] == 1.0 and info["object_speed"] < 0.05
        assert info["is_success"] is success
        assert reward == pytest.approx(-distance - 1.0 + success, abs=1e-12)
    batch = u.compute_reward(np.array(achieved), np.array(desired), np.array(infos, dtype=object))
    assert batch.shape == (len(actions),)
    assert batch.tolist() == rewards
    # Relabelled with the achieved goal: success exactly where the cube is released and at rest.
    relabelled = u.compute_reward(np.array(achieved), np.array(achieved), infos)
    free = np.array([i["object_released"] == 1.0 and i["object_speed"] < 0.05 for i in infos])
    assert free.any() and (~free).any()
    np.testing.assert_array_equal(relabelled, np.where(free, 0.0, -1.0))
    env.close()


def test_compute_reward_the_way_her_replay_buffer_calls_it():
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv

    vec = DummyVecEnv([lambda: gym.make("PurlCarry-v0")])
    env = vec.envs[0]
    # Carry's success reads the goal-independent flags (released, at rest) from info, so
    # HER must pass the stored info dicts to compute_reward.
    buffer = HerReplayBuffer(500, vec.observation_space, vec.action_space, env=vec,
                             n_sampled_goal=4, goal_selection_strategy="future", device="cpu",
                             copy_info_dict=True)
    actions = _carry_hold_then_release(env.unwrapped)
    vec.seed(0)
    obs = vec.reset()
    stored = []
    for step, a in enumerate(actions):
        next_obs, reward, done, infos = vec.step(a[None])
        if step == len(actions) - 1:
            done[:] = True  # close the episode for HER
        buffer.add(obs, next_obs, a[None], reward, done, infos)
        stored.append((next_obs["achieved_goal"][0], next_obs["desired_goal"][0], infos[0], reward[0]))
        obs = next_obs
    # The stored (real) rewards are what compute_reward gives on the stored goals.
    for ag, dg, info, reward in stored:
        assert np.float32(env.unwrapped.compute_reward(ag, dg, info)) == reward
    # Sampled batches (about 80 % relabelled) carry compute_reward's value for their goals.
    samples = buffer.sample(256)
    next_ag = samples.next_observations["achieved_goal"].numpy()
    desired = samples.observations["desired_goal"].numpy()
    rewards = samples.rewards.numpy().ravel()
    by_goal = {ag.tobytes(): info for ag, _, info, _ in stored}
    sampled_infos = [by_goal[ag.tobytes()] for ag in next_ag]
    expected = np.array([env.unwrapped.compute_reward(ag, dg, info)
                         for ag, dg, info in zip(next_ag, desired, sampled_infos, strict=True)],
                        np.float32)
    np.testing.assert_array_equal(rewards, expected)
    assert (rewards == 0).any() and (rewards == -1).any()
    # Without the info dicts the env says what is missing and how to pass it.
    blind = HerReplayBuffer(500, vec.observation_space, vec.action_space, env=vec, device="cpu")
    blind.add(obs, next_obs, actions[0][None], reward, np.array([True]), infos)
    with pytest.raises(KeyError, match="copy_info_dict"):
        blind.sample(4)
    vec.close()


# ---------------------------------------------------------------------- actions
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_raises(bad):
    env = gym.make("PurlReach-v0")
    env.reset(seed=0)
    action = np.zeros(9, np.float32)
    action[3] = bad
    with pytest.raises(ValueError, match="finite"):
        env.step(action)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(8, np.float32))
    env.close()


def test_out_of_bound_actions_are_clipped():
    actions = np.random.default_rng(1).uniform(-3, 3, (20, 9)).astype(np.float32)
    env_a, env_b = gym.make("PurlReach-v0"), gym.make("PurlReach-v0")
    wild = rollout(env_a, actions)
    tame = rollout(env_b, np.clip(actions, -1, 1))
    for (oa, ra, _, ia), (ob, rb, _, ib) in zip(wild[1:], tame[1:], strict=True):
        assert oa["observation"].tobytes() == ob["observation"].tobytes() and ra == rb
        assert ia["action_clipped"] and not ib["action_clipped"]
        assert ia["action_cost"] == ib["action_cost"] <= 1.0
    env_a.close()
    env_b.close()


# ---------------------------------------------------------------------- lifecycle
def _connected_clients(upto: int) -> set[int]:
    return {c for c in range(upto) if pb.isConnected(physicsClientId=c)}


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def test_make_step_close_cycles_leave_no_client_and_bounded_memory():
    gc.collect()
    before = _connected_clients(64)
    action = np.zeros(9, np.float32)
    clients = []
    rss = []
    for cycle in range(300):
        env = gym.make("PurlReach-v0")
        env.reset(seed=cycle)
        env.step(action)
        clients.append(env.unwrapped.sim.client)
        env.close()
        assert not pb.isConnected(physicsClientId=clients[-1])
        if cycle in (49, 299):
            gc.collect()
            rss.append(_rss_bytes())
    env.close()  # a second close is allowed
    assert _connected_clients(max(64, max(clients) + 2)) == before
    growth = rss[1] - rss[0]
    print(f"RSS growth over 250 make/step/close cycles: {growth / 2**20:.2f} MiB")
    assert growth < 40 * 2**20


def test_step_after_close_and_before_reset_raise():
    env = PurlEnv(task="navigate")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(9))
    env.close()
    with pytest.raises(RuntimeError, match="closed"):
        env.reset(seed=0)


def test_pickle_and_deepcopy_reproduce_the_episode():
    actions = np.random.default_rng(2).uniform(-1, 1, (60, 9)).astype(np.float32)
    env = gym.make("PurlPickAndPlace-v0")
    env.reset(seed=3)
    for a in actions[:30]:
        env.step(a)
    copies = [pickle.loads(pickle.dumps(env)), copy.deepcopy(env)]
    results = []
    for e in (env, *copies):
        results.append([e.step(a) for a in actions[30:]])
    for other in results[1:]:
        for (oa, ra, ta, tra, ia), (ob, rb, tb, trb, ib) in zip(results[0], other, strict=True):
            assert oa["observation"].tobytes() == ob["observation"].tobytes()
            assert (ra, ta, tra) == (rb, tb, trb) and ia == ib
    # The copies have their own clients.
    clients = {e.unwrapped.sim.client for e in (env, *copies)}
    assert len(clients) == 3
    for e in (env, *copies):
        e.close()
    # A never-reset env copies too.
    fresh = pickle.loads(pickle.dumps(gym.make("PurlNavigate-v0")))
    fresh.reset(seed=0)
    fresh.close()


def test_async_vector_env_with_two_workers():
    # forkserver: the workers are not forked from this process, where JAX (other tests) may
    # have started threads; they import purl_gym through the id's module prefix
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("purl_gym:PurlCarry-v0")] * 2,
                                     context="forkserver")
    obs, infos = envs.reset(seed=[4, 5])
    single = gym.make("PurlCarry-v0")
    ref, _ = single.reset(seed=5)
    np.testing.assert_array_equal(obs["observation"][1], ref["observation"])
    actions = np.random.default_rng(0).uniform(-1, 1, (5, 2, 9)).astype(np.float32)
    for a in actions:
        obs, rewards, _, _, infos = envs.step(a)
        ref, *_ = single.step(a[1])
    np.testing.assert_array_equal(obs["observation"][1], ref["observation"])
    assert rewards.shape == (2,) and "is_success" in infos
    envs.close()
    single.close()


# ---------------------------------------------------------------------- physics failures
def test_object_through_the_floor_ends_the_episode_with_a_flag():
    env = gym.make("PurlPickAndPlace-v0")
    obs0, _ = env.reset(seed=1)
    obs1, *_ = env.step(np.zeros(9, np.float32))
    u = env.unwrapped
    pb.resetBasePositionAndOrientation(u.task.object, (0, 0, -1.0), (0, 0, 0, 1),
                                       physicsClientId=u.sim.client)
    obs, _, terminated, truncated, info = env.step(np.zeros(9, np.float32))
    assert terminated and not truncated
    assert info["physics_failure"] and info["physics_failure_reason"] == "object_below_floor"
    np.testing.assert_array_equal(obs["observation"], obs1["observation"])  # the last valid one
    again = env.step(np.zeros(9, np.float32))
    assert again[2] and again[4]["physics_failure"]
    obs_new, info_new = env.reset(seed=1)
    assert not info_new["physics_failure"]
    np.testing.assert_array_equal(obs_new["observation"], obs0["observation"])
    env.close()


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
def test_nan_state_is_detected_and_reset_recovers(base_model):
    env = gym.make("PurlReach-v0", base_model=base_model)
    fresh = gym.make("PurlReach-v0", base_model=base_model)
    env.reset(seed=2)
    u = env.unwrapped
    pb.resetJointState(u.robot.body, u.robot.joints["joint2"], float("nan"), 0.0,
                       physicsClientId=u.sim.client)
    obs, _, terminated, _, info = env.step(np.zeros(9, np.float32))
    assert terminated and info["physics_failure"]
    assert info["physics_failure_reason"] == "state_not_finite"
    assert np.all(np.isfinite(obs["observation"]))
    actions = np.random.default_rng(3).uniform(-1, 1, (20, 9)).astype(np.float32)
    assert_same_rollout(rollout(env, actions, seed=7), rollout(fresh, actions, seed=7))
    env.close()
    fresh.close()


# ---------------------------------------------------------------------- rendering
def test_rgb_array_frames():
    env = gym.make("PurlCarry-v0", render_mode="rgb_array", render_width=96, render_height=64)
    env.reset(seed=0, options={"scenario": "exp1"})
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8
    assert frame.std() > 5 and len(np.unique(frame.reshape(-1, 3), axis=0)) > 20
    env.close()
    env = gym.make("PurlNavigate-v0", render_mode="rgb_array", render_width=48, render_height=40,
                   camera="follow")
    env.reset(seed=0)
    first = env.render()
    for _ in range(15):
        env.step(np.array([1, 1, 0, 0, 0, 0, 0, 0, 0], np.float32))
    assert env.render().shape == (40, 48, 3)
    assert env.unwrapped.camera.target[0] != 0.5  # it follows the platform
    assert first.std() > 5
    env.close()
    env = gym.make("PurlReach-v0", render_mode="rgb_array", render_width=32, render_height=32,
                   camera={"distance": 5.0, "yaw": 10.0, "pitch": -60.0, "target": (0, 0, 0)})
    env.reset(seed=0)
    assert env.render().shape == (32, 32, 3)
    env.close()
    with pytest.raises(ValueError, match="camera"):
        gym.make("PurlReach-v0", camera="orbit")


def test_human_mode_without_display_raises_clearly(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="display"):
        gym.make("PurlReach-v0", render_mode="human")


# ---------------------------------------------------------------------- observation layout
def test_split_observation_layout():
    for env_id in ("PurlReach-v0", "PurlCarry-v0", "PurlNavigate-v0"):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=0, options={"scenario": "exp1"} if "Carry" in env_id else None)
        task = task_of(env_id)
        fields = split_observation(obs, task)
        assert list(fields) == list(OBSERVATION_FIELDS[task])
        assert sum(v.size for v in fields.values()) == obs["observation"].size
        theta = env.unwrapped.robot.state().platform_pose[3]
        np.testing.assert_allclose(fields["heading_cos_sin"], [np.cos(theta), np.sin(theta)], atol=1e-6)
        if task == "reach":
            np.testing.assert_array_equal(fields["ee_position"], obs["achieved_goal"])
        if task == "carry":
            np.testing.assert_array_equal(fields["object_position"], obs["achieved_goal"])
            np.testing.assert_allclose(fields["object_relative_position"],
                                       fields["object_position"] - fields["ee_position"], atol=1e-6)
            assert fields["object_orientation"][3] >= 0
        batch = split_observation(np.stack([obs["observation"]] * 3), task)
        assert batch["arm_position"].shape == (3, 5)
        env.close()
    with pytest.raises(ValueError, match="entries"):
        split_observation(np.zeros(5), "reach")
    with pytest.raises(ValueError, match="task"):
        split_observation(np.zeros(28), "fly")


# ---------------------------------------------------------------------- commands
def _cli_json(args, capsys):
    import json

    from purl_gym.cli import main

    assert main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_list_command(capsys):
    out = _cli_json(["list"], capsys)
    rows = {r["id"]: r for r in out["environments"]}
    assert list(rows) == list(purl_gym.ENV_IDS)
    assert rows["PurlCarry-v0"]["observation_size"] == 44 and rows["PurlCarry-v0"]["action_size"] == 9
    assert rows["PurlNavigateDense-v0"]["reward_type"] == "dense"
    assert rows["PurlNavigate-v0"]["goal_size"] == 4 and rows["PurlReach-v0"]["max_episode_steps"] == 150


def test_bench_env_command(capsys):
    out = _cli_json(["bench", "env", "--steps", "20", "--repeats", "1", "--ids", "PurlReach-v0",
                     "--base-model", "wheels", "--no-panda"], capsys)
    (r,) = out["results"]
    assert r["id"] == "PurlReach-v0" and r["base_model"] == "wheels" and r["substeps_per_step"] == 10
    # No bound on a timing (the CPU is shared); what must hold whatever the times are:
    assert r["steps"] == 20 and r["repeats"] == 1 and r["first_episode_seeds"] == [0]
    assert r["ratio_range"] == [r["ratio"], r["ratio"]]  # one repeat: its median is its range
    assert out["targets"]["ratio_met"] is (r["ratio"] <= out["targets"]["ratio_max"])
    assert out["panda_gym"] is None


def test_bench_env_repeats_cover_different_episodes(monkeypatch):
    """Each repeat replays its own actions from its own episode seeds, the plain and the timed
    rollout of a repeat the same ones."""
    from purl_gym.benchmarks import env as bench_env

    seen = []
    real = bench_env._rollout

    def spy(env, actions, seed):
        seen.append((seed, actions.tobytes()))
        return real(env, actions, seed)

    monkeypatch.setattr(bench_env, "_rollout", spy)
    (r,) = bench_env.measure([("PurlReach-v0", {"base_model": "kinematic"})], steps=10, repeats=2,
                             seed=5)
    _warm_up, *timed = seen
    assert [s for s, _ in timed] == [5, 5, 5 + bench_env.SEED_STRIDE, 5 + bench_env.SEED_STRIDE]
    assert timed[0][1] == timed[1][1] and timed[2][1] == timed[3][1] and timed[0][1] != timed[2][1]
    assert r["first_episode_seeds"] == [5, 5 + bench_env.SEED_STRIDE]
    lo, hi = r["steps_per_second_range"]
    assert lo <= r["steps_per_second"] <= hi


def test_bench_timing_steps_a_bullet_clients_own_world():
    """panda-gym steps through a BulletClient, which binds its client id only to built-ins: the
    timed stepSimulation must still step that client's world, not the default client's."""
    from pybullet_utils.bullet_client import BulletClient

    from purl_gym.benchmarks.env import _timed_step_simulation

    other = pb.connect(pb.DIRECT)  # takes the lowest free id, so the BulletClient's is not it
    client = BulletClient(pb.DIRECT)
    try:
        client.setGravity(0, 0, -9.81)
        ball = client.createMultiBody(1.0, client.createCollisionShape(pb.GEOM_SPHERE, radius=0.1),
                                      basePosition=(0, 0, 1))
        totals = [0.0, 0]
        with _timed_step_simulation(totals, [client]):
            for _ in range(10):
                client.stepSimulation()
        assert totals[1] == 10 and totals[0] > 0
        assert client.getBasePositionAndOrientation(ball)[0][2] < 1.0
        assert "stepSimulation" not in vars(client)  # the plain call is back
    finally:
        client.disconnect()
        pb.disconnect(other)


@pytest.mark.parametrize("env_id", ["PurlReachDense-v0", "PurlNavigateDense-v0", "PurlPickAndPlaceDense-v0"])
def test_batched_compute_reward_is_bitwise_the_step_reward(env_id):
    env = gym.make(env_id)
    env.reset(seed=3)
    rng = np.random.default_rng(3)
    achieved, desired, infos, rewards = [], [], [], []
    for _ in range(30):
        obs, reward, *_, info = env.step(rng.uniform(-1, 1, 9).astype(np.float32))
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        infos.append(info)
        rewards.append(reward)
    u = env.unwrapped
    batch = u.compute_reward(np.stack(achieved), np.stack(desired), np.array(infos, dtype=object))
    assert batch.tolist() == rewards
    # Relabelled goals (each step's goal swapped for another step's achieved goal) agree too.
    relabelled = u.compute_reward(np.stack(achieved), np.stack(achieved[::-1]), infos)
    single = [u.compute_reward(a, d, i) for a, d, i in zip(achieved, achieved[::-1], infos, strict=True)]
    assert relabelled.tolist() == single
    env.close()


def test_tipped_over_robot_is_a_physics_failure():
    env = gym.make("PurlNavigate-v0", base_model="wheels")
    env.reset(seed=0)
    u = env.unwrapped
    pb.resetBasePositionAndOrientation(u.robot.body, (0, 0, 0.5), pb.getQuaternionFromEuler((1.6, 0, 0)),
                                       physicsClientId=u.sim.client)
    *_, terminated, _, info = env.step(np.zeros(9, np.float32))
    assert terminated and info["physics_failure_reason"] == "robot_tipped_over"
    env.close()
