"""The fast training pipeline against its reference, stock stable-baselines3 + torch."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml
from stable_baselines3 import SAC, HerReplayBuffer
from stable_baselines3.common.env_util import make_vec_env

from purl_gym.cli import main
from purl_gym_agents.learning import learners
from purl_gym_agents.learning.features import EgocentricGoalExtractor
from purl_gym_agents.learning.her_replay import ColumnarHerReplayBuffer
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.learners import make_learner, resolve_learner
from purl_gym_agents.learning.train import train

pytest.importorskip("sbx", reason="the fast pipeline needs purl-gym[fast]")
KINEMATIC_TWIST = {"base_model": "kinematic", "control_type": "twist"}


def _filled_buffers(env_id: str, steps: int) -> tuple[HerReplayBuffer, ColumnarHerReplayBuffer]:
    """A stock and a columnar HER buffer (info dicts kept) holding the same random rollout."""
    env = make_vec_env(env_id, n_envs=1, seed=4, env_kwargs=KINEMATIC_TWIST)
    kwargs = {"env": env, "copy_info_dict": True, "goal_selection_strategy": "future",
              "n_sampled_goal": 4}
    buffers = [cls(3000, env.observation_space, env.action_space, **kwargs)
               for cls in (HerReplayBuffer, ColumnarHerReplayBuffer)]
    rng = np.random.default_rng(0)
    obs = env.reset()
    for _ in range(steps):
        action = rng.uniform(-1, 1, (1, *env.action_space.shape)).astype(np.float32)
        next_obs, reward, done, infos = env.step(action)
        # what SB3 stores: the final observation of an episode, not the next episode's first
        stored = {k: v.copy() for k, v in next_obs.items()}
        if done[0]:
            stored = {k: infos[0]["terminal_observation"][k][None] for k in stored}
        for buffer in buffers:
            buffer.add(obs, stored, action, reward, done, infos)
        obs = next_obs
    return buffers[0], buffers[1]


@pytest.mark.parametrize(("env_id", "steps"), [("PurlReach-v0", 320), ("PurlPickAndPlace-v0", 430)])
def test_columnar_her_gives_the_stock_samples_and_rewards(env_id, steps):
    stock, columnar = _filled_buffers(env_id, steps)
    assert "object_released" in columnar.info_columns or env_id == "PurlReach-v0"
    for seed in (0, 1):
        np.random.seed(seed)  # noqa: NPY002 (HerReplayBuffer draws from the global generator)
        want = stock.sample(512)
        np.random.seed(seed)  # noqa: NPY002 (HerReplayBuffer draws from the global generator)
        got = columnar.sample(512)
        for key in want.observations:
            assert torch.equal(want.observations[key], got.observations[key])
            assert torch.equal(want.next_observations[key], got.next_observations[key])
        assert torch.equal(want.actions, got.actions) and torch.equal(want.dones, got.dones)
        assert torch.equal(want.rewards, got.rewards)
        # relabelled goals give both outcomes, so the rewards are a real check
        assert len(torch.unique(got.rewards)) >= 2


@pytest.mark.parametrize("goal_dim", [3, 4])
def test_jax_features_equal_the_torch_extractor(goal_dim):
    from purl_gym_agents.learning.jax_sac import egocentric_inputs

    box = gym.spaces.Box(-1, 1, (goal_dim,), np.float32)
    space = gym.spaces.Dict({"observation": gym.spaces.Box(-1, 1, (20,), np.float32),
                             "achieved_goal": box, "desired_goal": box})
    space.seed(0)
    batch = [space.sample() for _ in range(8)]
    obs = {k: np.stack([b[k] for b in batch]) for k in space.spaces}
    want = EgocentricGoalExtractor(space)({k: torch.as_tensor(v) for k, v in obs.items()}).numpy()
    flat = np.concatenate([obs[k] for k in space.spaces], axis=1)  # sbx's flattening order
    assert list(space.spaces) == ["achieved_goal", "desired_goal", "observation"]
    np.testing.assert_allclose(np.asarray(egocentric_inputs(flat, goal_dim)), want, rtol=1e-6, atol=1e-6)


def _reach_params() -> dict:
    params = load_hyperparams("PurlReach-v0", "sac")
    for key in ("n_timesteps", "env_kwargs"):
        params.pop(key)
    return {**params, "replay_buffer_class": HerReplayBuffer, "buffer_size": 2000,
            "learning_starts": 200}


def test_saved_jax_model_is_a_stock_sb3_model_with_the_same_actions(tmp_path):
    from purl_gym_agents.learning.jax_sac import to_sb3

    env = make_vec_env("PurlReach-v0", n_envs=1, seed=1, env_kwargs=KINEMATIC_TWIST)
    model = make_learner("sac", "jax", env, 1, _reach_params())
    model.learn(400)
    model.save(tmp_path / "fast.zip")
    loaded = SAC.load(tmp_path / "fast.zip", env=env, device="cpu")
    assert isinstance(loaded.actor.features_extractor, EgocentricGoalExtractor)
    obs = env.reset()
    for _ in range(5):
        jax_action, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], jax_action, atol=1e-5)
        obs, *_ = env.step(jax_action)
    # the critics and targets come across too
    twin = to_sb3(model)
    sample = model.replay_buffer.sample(16)
    q_torch = torch.stack(twin.critic(sample.observations, sample.actions)).squeeze(-1).detach().numpy()
    flat = np.concatenate([sample.observations[k].numpy() for k in env.observation_space.spaces], 1)
    q_jax = np.asarray(model.policy.qf.apply(model.policy.qf_state.params, flat,
                                              sample.actions.numpy())).squeeze(-1)
    np.testing.assert_allclose(q_torch, q_jax, rtol=1e-4, atol=1e-4)


def test_the_jax_learner_starts_from_stock_sb3s_weights_for_the_seed():
    from purl_gym_agents.learning.jax_sac import to_sb3

    env = make_vec_env("PurlReach-v0", n_envs=1, seed=3, env_kwargs=KINEMATIC_TWIST)
    fast = to_sb3(make_learner("sac", "jax", env, 3, _reach_params()))
    stock = make_learner("sac", "torch", env, 3, _reach_params())
    other = make_learner("sac", "torch", env, 4, _reach_params())
    fast_weights = fast.policy.state_dict()
    assert set(fast_weights) == set(stock.policy.state_dict())
    for name, value in stock.policy.state_dict().items():
        assert torch.equal(fast_weights[name], value), name
    assert not torch.equal(fast_weights["actor.mu.weight"], other.policy.state_dict()["actor.mu.weight"])


def test_numpy_exploration_samples_the_jax_actors_distribution():
    from purl_gym_agents.learning.jax_sac import _dense_pairs, egocentric_inputs, squashed_gaussian_action

    env = make_vec_env("PurlReach-v0", n_envs=1, seed=5, env_kwargs=KINEMATIC_TWIST)
    model = make_learner("sac", "jax", env, 5, _reach_params())
    model.learn(260)  # a few updates, so the log-std layer is no longer at its start
    policy = model.policy
    obs = {k: np.stack([env.observation_space[k].sample() for _ in range(6)])
           for k in env.observation_space.spaces}
    flat, _ = policy.prepare_obs(obs)
    params = policy.actor_state.params
    dist = policy.actor.apply(params, flat)
    noise = np.random.default_rng(0).standard_normal((6, env.action_space.shape[0]))
    gaussian = dist.distribution
    want = np.tanh(np.asarray(gaussian.mean()) + np.asarray(gaussian.stddev()) * noise)
    layers = _dense_pairs(params["params"]["SquashedGaussianActor_0"])
    got = squashed_gaussian_action(layers, egocentric_inputs(flat, 3, np), noise)
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(squashed_gaussian_action(layers, egocentric_inputs(flat, 3, np), 0 * noise),
                               np.asarray(dist.mode()), rtol=1e-5, atol=1e-5)
    # exploration acts with the actor of the update before the one in flight, as handed over
    policy.act_with(params)
    assert all(np.array_equal(a, b) for (a, _), (b, _) in zip(policy.acting_layers, layers, strict=True))


def test_fast_training_evaluates_through_the_common_evaluate(tmp_path, capsys):
    out = tmp_path / "fast"
    params = {**load_hyperparams("PurlReach-v0", "sac"), "buffer_size": 2000, "learning_starts": 200}
    result = train("PurlReach-v0", "sac", out, timesteps=320, seed=2, her=True, eval_freq=160,
                   eval_episodes=1, checkpoint_freq=160, hyperparams=params, progress=False,
                   learner="jax")
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["backend"] == "jax"
    assert main(["evaluate", "--model", result.model_path, "--env", "PurlReach-v0",
                 "--episodes", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["policy"] == f"model:{result.model_path}" and report["control_type"] == "twist"
    assert len(report["per_episode"]) == 1 and 0.0 <= report["success_rate"] <= 1.0
    assert list((out / "checkpoints").glob("*.zip"))
    for checkpoint in (out / "checkpoints").glob("*.zip"):
        SAC.load(checkpoint, device="cpu")


def test_the_backend_choice_and_the_missing_extra(monkeypatch):
    params = load_hyperparams("PurlReach-v0", "sac")
    assert resolve_learner("auto", "sac", params) == "jax"
    assert resolve_learner("auto", "td3", load_hyperparams("PurlReach-v0", "td3")) == "torch"
    assert resolve_learner("torch", "sac", params) == "torch"
    with pytest.raises(ValueError, match="learner must be"):
        resolve_learner("tpu", "sac", params)
    with pytest.raises(ValueError, match="SAC with EgocentricGoalExtractor"):
        resolve_learner("jax", "td3", load_hyperparams("PurlReach-v0", "td3"))
    real = learners.importlib.util.find_spec
    monkeypatch.setattr(learners.importlib.util, "find_spec",
                        lambda name, *a: None if name == "sbx" else real(name, *a))
    assert resolve_learner("auto", "sac", params) == "torch"
    with pytest.raises(RuntimeError, match=r"purl-gym\[fast\] \(missing: sbx\)"):
        resolve_learner("jax", "sac", params)


def test_bench_train_measures_both_pipelines_in_one_run(capsys):
    assert main(["bench", "train", "--env", "PurlReach-v0", "--algo", "sac", "--her",
                 "--steps", "16", "--rounds", "1", "--warmup", "16", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["ours"]["backend"] == "jax" and report["stock"]["backend"] == "torch"
    for name in ("ours", "stock"):
        parts = report[name]["ms_per_step"]
        assert set(parts) == {"env", "sample", "update", "rest"}
        assert parts["env"] > 0 and parts["update"] > 0 and parts["sample"] > 0
    assert report["ratio"] == pytest.approx(report["ours"]["steps_per_second"]
                                            / report["stock"]["steps_per_second"])
