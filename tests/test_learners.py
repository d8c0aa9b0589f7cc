"""Training, evaluation, the benchmark and Minari collection, end to end on tiny budgets."""

from __future__ import annotations

import csv
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import SAC, HerReplayBuffer

from purl_gym.cli import main
from purl_gym_agents.common.rollout import run_episode, run_episodes
from purl_gym_agents.common.run_directory import DEMONSTRATION_SEED
from purl_gym_agents.experiments.benchmark import run_benchmark, write_outputs
from purl_gym_agents.learning.demonstrations import add_demonstrations
from purl_gym_agents.learning.features import EgocentricGoalExtractor
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.registry import ALGORITHMS
from purl_gym_agents.learning.train import train
from purl_gym_agents.loading.policies import load_policy, policy_env_kwargs

TINY = {"buffer_size": 2000, "batch_size": 32, "learning_starts": 260}  # > one episode (HER)


def tiny_hyperparams(env_id: str, algo: str) -> dict:
    """The shipped hyperparameters (features extractor included) on tiny networks and buffers."""
    params = load_hyperparams(env_id, algo)
    params["policy_kwargs"] = {**params["policy_kwargs"], "net_arch": [32, 32]}
    if algo == "ppo":
        return {**params, "n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1}
    return {**params, **TINY}


@pytest.mark.parametrize(("env_id", "algo", "her"), [
    ("PurlReach-v0", "sac", True),
    ("PurlNavigate-v0", "td3", True),
    ("PurlReach-v0", "ddpg", True),
    ("PurlReachDense-v0", "ppo", False),
    ("PurlReach-v0", "tqc", True),
])
def test_each_algorithm_family_trains_end_to_end(tmp_path, env_id, algo, her):
    out = tmp_path / algo
    result = train(env_id, algo, out, timesteps=320, seed=3, her=her, eval_freq=160,
                   eval_episodes=1, checkpoint_freq=160, hyperparams=tiny_hyperparams(env_id, algo),
                   progress=False)
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["env_id"] == env_id and config["algo"] == algo and config["her"] == her
    assert config["torch_threads"] == 1 and config["seed"] == 3
    assert {"stable-baselines3", "torch", "numpy", "gymnasium", "pybullet"} <= set(config["versions"])
    assert (out / "model.zip").is_file() and list((out / "checkpoints").glob("*.zip"))
    evaluations = np.load(out / "eval" / "evaluations.npz")
    assert len(evaluations["timesteps"]) >= 1
    assert list((out / "tb").iterdir()), "no TensorBoard logs"
    saved = json.loads((out / "result.json").read_text())
    assert saved["success_rate"] == result.success_rate and 0.0 <= result.success_rate <= 1.0
    # Evaluations and the benchmark act in the training's action space.
    checkpoint = next((out / "checkpoints").glob("*.zip"))
    for spec in (f"model:{out / 'model.zip'}", f"{algo}:{checkpoint}"):
        assert policy_env_kwargs(spec) == {k: config["env_kwargs"][k]
                                           for k in ("control_type", "base_model")}
    assert policy_env_kwargs("planner") == {}
    # The saved model is usable through the common policy loader, egocentric features included.
    assert config["hyperparams"]["policy_kwargs"]["features_extractor_class"] == \
        "EgocentricGoalExtractor"
    policy = load_policy(f"model:{out / 'model.zip'}", env_id)
    assert isinstance(policy, ALGORITHMS[algo].model_class())
    extractor = policy.policy.features_extractor if algo == "ppo" else \
        policy.actor.features_extractor
    assert isinstance(extractor, EgocentricGoalExtractor)
    records = run_episodes(policy, env_id, 1, seed=0, env_kwargs=config["env_kwargs"],
                           progress=False)
    assert records[0].steps > 0


def test_planner_demonstrations_fill_the_replay_buffer_episode_by_episode():
    kwargs = {"base_model": "kinematic", "control_type": "twist"}
    env = gym.make("PurlReach-v0", **kwargs)
    model = SAC("MultiInputPolicy", env, buffer_size=1000, replay_buffer_class=HerReplayBuffer,
                policy_kwargs={"net_arch": [16]}, seed=0)
    assert add_demonstrations(model, "PurlReach-v0", 2, seed=7, env_kwargs=kwargs) == 1.0
    buffer, steps = model.replay_buffer, env.spec.max_episode_steps
    assert buffer.size() == 2 * steps and not buffer.full
    np.testing.assert_array_equal(buffer.ep_length[: 2 * steps, 0], steps)  # complete episodes
    assert buffer.dones[steps - 1, 0] == 1 and buffer.timeouts[steps - 1, 0] == 1  # truncation

    class Actions:  # the same planner episode, replayed: its actions are what the buffer holds
        def reset(self, obs):
            self.actions = []

        def step(self, action, obs, reward, terminated, truncated, info):
            self.actions.append(action)

    record = Actions()
    run_episode(load_policy("planner", env), env, 7 + DEMONSTRATION_SEED + 1, recorder=record)
    np.testing.assert_allclose(buffer.actions[steps: 2 * steps, 0], np.array(record.actions))
    sampled = buffer.sample(64)  # HER relabels across the demonstrations
    assert sampled.rewards.shape == (64, 1)
    with pytest.raises(ValueError, match="positive"):
        add_demonstrations(model, "PurlReach-v0", 0, seed=0)
    env.close()


def test_training_rejects_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="unknown environment id"):
        train("PurlFly-v0", "sac", tmp_path)
    with pytest.raises(ValueError, match="off-policy"):
        train("PurlReachDense-v0", "ppo", tmp_path, her=True,
              hyperparams=tiny_hyperparams("PurlReachDense-v0", "ppo"))
    with pytest.raises(ValueError, match="off-policy"):
        train("PurlReachDense-v0", "ppo", tmp_path, demonstrations=2,
              hyperparams=tiny_hyperparams("PurlReachDense-v0", "ppo"))


def _strip_timing(report: dict) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "compute_time_per_action_ms"}
            for row in report["results"]]


def test_benchmark_outputs_are_consistent_and_reproducible(tmp_path):
    envs, policies = ["PurlReach-v0", "PurlNavigate-v0"], ["random"]
    results = run_benchmark(envs, policies, episodes=3, seed=5, base_models=["kinematic"],
                            progress=False)
    report = write_outputs(results, tmp_path / "a", {"seed": 5})
    for name in ("benchmark.json", "episodes.csv", "benchmark.md", "success_rates.png",
                 "path_length.png", "joint_displacement_cost.png"):
        assert (tmp_path / "a" / name).is_file(), name
    rows = list(csv.DictReader(open(tmp_path / "a" / "episodes.csv")))
    assert len(rows) == len(envs) * len(policies) * 3
    for summary in report["results"]:
        mine = [r for r in rows if r["env"] == summary["env"]]
        assert [int(r["seed"]) for r in mine] == [5, 6, 7]
        assert summary["success_rate"] == np.mean([r["success"] == "True" for r in mine])
        assert summary["path_length"] == pytest.approx(np.mean([float(r["path_length"])
                                                                for r in mine]))
    # Same seeds, more workers: the same table (timings aside).
    again = run_benchmark(envs, policies, episodes=3, seed=5, base_models=["kinematic"],
                          workers=2, progress=False)
    assert _strip_timing(write_outputs(again, tmp_path / "b", {"seed": 5})) == \
        _strip_timing(report)


def _benchmark_on_local_ray() -> dict:
    import ray

    try:
        return run_benchmark(["PurlNavigate-v0"], ["random"], episodes=2, seed=1,
                             base_models=["kinematic"], workers=2, executor="ray", progress=False)
    finally:
        ray.shutdown()


def test_benchmark_runs_on_local_ray(tmp_path):
    pytest.importorskip("ray")
    local = run_benchmark(["PurlNavigate-v0"], ["random"], episodes=2, seed=1,
                          base_models=["kinematic"], progress=False)
    # Ray starts its processes by fork and exec: from a spawned driver, not from this process,
    # where JAX (other tests) may have started threads
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        on_ray = pool.submit(_benchmark_on_local_ray).result(timeout=600)
    assert _strip_timing(write_outputs(on_ray, tmp_path / "ray", {})) == \
        _strip_timing(write_outputs(local, tmp_path / "local", {}))


def test_benchmark_cli_prints_json_last(tmp_path, capsys):
    assert main(["benchmark", "--envs", "PurlNavigate-v0", "--policies", "random",
                 "--episodes", "2", "--base-models", "kinematic", "--out", str(tmp_path),
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["results"][0]["episodes"] == 2
    assert report["results"][0]["success_ci95"][0] <= report["results"][0]["success_rate"]


@pytest.mark.parametrize(("envs", "policies", "match"), [
    (["PurlFly-v0"], ["random"], "unknown environment ids"),
    (["PurlReach-v0"], ["greedy"], "unknown policy"),
])
def test_benchmark_rejects_bad_input(envs, policies, match):
    with pytest.raises(ValueError, match=match):
        run_benchmark(envs, policies, episodes=1, progress=False)


def test_minari_dataset_round_trip(tmp_path):
    pytest.importorskip("minari")
    from purl_gym_agents.experiments.collect import collect_dataset

    dataset = collect_dataset("random", "PurlNavigate-v0", episodes=2, name="nav-random",
                              seed=11, data_path=tmp_path, progress=False)
    assert dataset.total_episodes == 2
    # Replay the same seeded episodes and compare with what was stored.
    import gymnasium as gym

    env = gym.make("PurlNavigate-v0")
    policy = load_policy("random", env)
    for k, episode in enumerate(dataset.iterate_episodes()):
        obs, _ = env.reset(seed=11 + k)
        policy.seed_episode(11 + k)
        np.testing.assert_array_equal(episode.observations["observation"][0], obs["observation"])
        for t, stored in enumerate(episode.actions):
            action, _ = policy.predict(obs)
            np.testing.assert_array_equal(stored, action)
            obs, *_ = env.step(action)
            np.testing.assert_array_equal(episode.observations["observation"][t + 1],
                                          obs["observation"])
    env.close()
    # The same seeded policy through run_episodes: the first stored episode again.
    first = next(iter(dataset.iterate_episodes()))
    (record,) = run_episodes(policy, "PurlNavigate-v0", 1, 11, progress=False)
    assert record.seed == 11 and record.steps == len(first.actions)
