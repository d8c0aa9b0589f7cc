"""Residual reinforcement learning on the planner (purl_gym_agents.learning.residual, --algo residual)."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from gymnasium.utils.env_checker import check_env
from recording import Recording
from stable_baselines3 import SAC
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.cli import main
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.learning.features import PlannerActionExtractor
from purl_gym_agents.learning.hyperparams import check_train_arguments, load_hyperparams
from purl_gym_agents.learning.residual import (
    PLANNER_ACTION,
    ResidualPlanner,
    ResidualPlannerEnv,
    ResidualPolicy,
    zero_residual,
)
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.planner import PlannerPolicy

KW = {"base_model": "kinematic", "control_type": "twist"}


def make(env_id: str = "PurlReach-v0") -> gym.Env:
    return gym.make(env_id, **KW)


def untrained(env: gym.Env, scale: float = 0.3) -> SAC:
    return SAC("MultiInputPolicy", ResidualPlannerEnv(env, scale), seed=0,
               policy_kwargs={"features_extractor_class": PlannerActionExtractor,
                              "net_arch": [16, 16]})


def test_a_gain_scales_each_motion_command_and_keeps_the_gripper_and_every_rest_point() -> None:
    env = make()
    residual = ResidualPlanner(env.unwrapped, 0.5)
    base = np.array([0.8, -0.4, 0.0, 0.2, -0.2, 0.1, 0.0, 0.6, -1.0], np.float32)
    r = np.array([-1.0, 1.0, 1.0, 0.5, -9.0, 0.0, -1.0, 1.0], np.float32)
    np.testing.assert_allclose(residual.action(base, r),
                               [0.4, -0.6, 0.0, 0.25, -0.1, 0.1, 0.0, 0.9, -1.0], atol=1e-6)
    np.testing.assert_allclose(residual.action(np.ones(9, np.float32), np.ones(8, np.float32)),
                               1.0)  # clipped to the action space
    batch = residual.action(np.stack([base, base]), np.stack([r, r]))
    np.testing.assert_array_equal(batch[1], residual.action(base, r))
    for scale in (0.0, 1.0):
        with pytest.raises(ValueError, match="residual scale"):
            ResidualPlanner(env.unwrapped, scale)
    env.close()


def test_the_residual_env_passes_both_checkers_and_shows_the_planners_action() -> None:
    env = ResidualPlannerEnv(make(), 0.3, penalty=0.1)
    check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    obs, _ = env.reset(seed=3)
    planner = PlannerPolicy(env.unwrapped)
    expected, _ = planner.predict({k: v for k, v in obs.items() if k != PLANNER_ACTION},
                                  episode_start=True)
    np.testing.assert_array_equal(obs[PLANNER_ACTION], expected)
    env.close()


def test_the_action_cost_is_in_the_reward_and_in_compute_reward() -> None:
    env = ResidualPlannerEnv(make(), 0.5, penalty=0.2)
    env.reset(seed=4)
    r = np.linspace(-1.0, 1.0, 8).astype(np.float32)
    obs, reward, *_, info = env.step(r)
    assert info["residual_cost"] == pytest.approx(0.2 * float(np.mean(r ** 2)))
    task_reward = env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
    assert reward == pytest.approx(task_reward - info["residual_cost"])
    batch = env.compute_reward(np.stack([obs["achieved_goal"]] * 2),
                               np.stack([obs["desired_goal"]] * 2), [info, info])
    np.testing.assert_allclose(batch, reward, rtol=1e-6)
    with pytest.raises(ValueError, match="penalty"):
        ResidualPlannerEnv(make(), 0.5, penalty=-1.0)
    env.close()


def test_a_zero_correction_is_the_planner_bit_for_bit() -> None:
    env = make("PurlCarry-v0")
    model = untrained(env)
    zero_residual(model)
    learner = Recording(ResidualPolicy(model, env.unwrapped, 0.3))
    planner = Recording(PlannerPolicy(env.unwrapped))
    ours, theirs = run_episode(learner, env, seed=5), run_episode(planner, env, seed=5)
    env.close()
    assert ours.success and theirs.success
    np.testing.assert_array_equal(np.stack(learner.actions), np.stack(planner.actions))


def test_training_and_evaluation_build_the_same_actions() -> None:
    """The env the learner trains in and the policy it is evaluated as apply one correction."""
    env = make()
    model = untrained(env)  # random weights: a non-zero correction
    policy = Recording(ResidualPolicy(model, env.unwrapped, 0.3))
    run_episode(policy, env, seed=7)
    wrapped = ResidualPlannerEnv(make(), 0.3)
    obs, _ = wrapped.reset(seed=7)
    applied, bases = [], []
    for _ in policy.actions:
        residual, _ = model.predict(obs, deterministic=True)
        bases.append(obs[PLANNER_ACTION])
        applied.append(wrapped.residual.action(obs[PLANNER_ACTION], residual))
        obs, *_ = wrapped.step(residual)
    wrapped.close()
    env.close()
    np.testing.assert_array_equal(np.stack(applied), np.stack(policy.actions))
    assert np.abs(np.stack(applied) - np.stack(bases)).max() > 1e-3  # a real gain


def test_residual_refuses_her_demonstrations_and_a_bad_scale() -> None:
    params = load_hyperparams("PurlCarry-v0", "residual")
    with pytest.raises(ValueError, match="without HER"):
        check_train_arguments("residual", params, her=True)
    with pytest.raises(ValueError, match="--demos"):
        check_train_arguments("residual", params, demonstrations=2)
    for scale in (0, 1.0, "big", True):
        with pytest.raises(ValueError, match="residual_scale"):
            check_train_arguments("residual", {**params, "residual_scale": scale})
    with pytest.raises(ValueError, match="residual_penalty"):
        check_train_arguments("residual", {**params, "residual_penalty": -0.1})
    with pytest.raises(ValueError, match="unknown sac hyperparameters"):
        check_train_arguments("sac", params)  # residual_scale is the residual learner's own


def test_every_task_has_a_residual_section() -> None:
    for env_id in ("PurlReach-v0", "PurlNavigate-v0", "PurlCarry-v0", "PurlPickAndPlace-v0"):
        check_train_arguments("residual", load_hyperparams(env_id, "residual"))


def test_a_tiny_wheeled_residual_run_trains_saves_and_evaluates_through_the_cli(tmp_path, capsys) -> None:
    section = {**load_hyperparams("PurlReach-v0", "residual"), "learning_starts": 50,
               "batch_size": 32}
    section["policy_kwargs"] = ("dict(features_extractor_class=PlannerActionExtractor, "
                                "net_arch=[16, 16])")
    (tmp_path / "res.yml").write_text(yaml.safe_dump({"PurlReach-v0": section}))
    out = tmp_path / "run"
    assert main(["train", "--env", "PurlReach-v0", "--algo", "residual", "--hyperparams",
                 str(tmp_path / "res.yml"), "--timesteps", "150", "--eval-freq", "100",
                 "--eval-episodes", "1", "--base-model", "wheels", "--out", str(out),
                 "--json"]) == 0
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["algo"] == "residual" and config["residual_scale"] == 0.5
    assert config["her"] is False and config["env_kwargs"]["base_model"] == "wheels"
    capsys.readouterr()
    assert main(["evaluate", "--model", str(out / "model.zip"), "--env", "PurlReach-v0",
                 "--episodes", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["base_model"] == "wheels" and report["control_type"] == "twist"
    for kind in ("residual", "model"):
        assert isinstance(load_policy(f"{kind}:{out / 'model.zip'}", make()), ResidualPolicy)


def test_a_residual_model_without_its_config_is_refused(tmp_path) -> None:
    env = make()
    model = untrained(env)
    model.save(tmp_path / "model.zip")
    with pytest.raises(ValueError, match="residual_scale"):
        load_policy(f"residual:{tmp_path / 'model.zip'}", env)
    env.close()


def test_seeds_side_by_side_train_as_the_same_seeds_alone(tmp_path, capsys) -> None:
    """--seeds 0,1 in two processes writes, for each seed, the run --seed S writes alone."""
    import torch

    section = {**load_hyperparams("PurlReach-v0", "residual"), "learning_starts": 40,
               "batch_size": 16}
    section["policy_kwargs"] = "dict(features_extractor_class=PlannerActionExtractor, net_arch=[8])"
    (tmp_path / "res.yml").write_text(yaml.safe_dump({"PurlReach-v0": section}))
    common = ["train", "--env", "PurlReach-v0", "--algo", "residual", "--hyperparams",
              str(tmp_path / "res.yml"), "--timesteps", "60", "--eval-freq", "1000",
              "--eval-episodes", "1"]
    assert main([*common, "--seeds", "0,1", "--workers", "2", "--out", str(tmp_path / "both"),
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["seed"] for r in report["runs"]] == [0, 1]
    assert main([*common, "--seed", "1", "--out", str(tmp_path / "one")]) == 0
    summary = json.loads((tmp_path / "both" / "seeds.json").read_text())
    assert summary["seeds"] == [0, 1] and len(summary["runs"]) == 2

    def weights(run):
        return SAC.load(run / "model.zip", device="cpu").policy.state_dict()

    alone, side = weights(tmp_path / "one"), weights(tmp_path / "both" / "seed-1")
    assert all(torch.equal(alone[k], side[k]) for k in alone)
    other = weights(tmp_path / "both" / "seed-0")
    assert not all(torch.equal(alone[k], other[k]) for k in alone)


@pytest.mark.parametrize("env_id", ["PurlReach-v0", "PurlNavigate-v0", "PurlCarry-v0",
                                    "PurlPickAndPlace-v0"])
def test_a_pickled_residual_env_steps_on_as_the_original(env_id) -> None:
    """A checkpoint pickles the residual learner's envs mid-episode, planner inside: the copy
    must act on exactly as the original from there (``train --resume``)."""
    import pickle

    env = ResidualPlannerEnv(gym.make(env_id), scale=0.3)
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(40):
        env.step(rng.uniform(-0.2, 0.2, env.action_space.shape))
    copy = pickle.loads(pickle.dumps(env))
    try:
        for _ in range(60):
            action = rng.uniform(-0.2, 0.2, env.action_space.shape)
            first, second = env.step(action), copy.step(action)
            assert all(np.array_equal(first[0][k], second[0][k]) for k in first[0])
            assert first[1:4] == second[1:4]
    finally:
        env.close()
        copy.close()
