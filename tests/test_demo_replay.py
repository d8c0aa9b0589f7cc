"""The demonstration buffer (purl_gym_agents.learning.demo_replay, train --demos N --demo-ratio R)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import DummyVecEnv

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym_agents.learning.demo_replay import DemonstrationReplayBuffer
from purl_gym_agents.learning.demonstrations import add_demonstrations
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.train import train

KWARGS = {"base_model": "kinematic", "control_type": "twist"}


def _episode(buffer, env: gym.Env, action: float, seed: int) -> None:
    """One episode into ``buffer`` whose every stored action is ``action``."""
    obs, _ = env.reset(seed=seed)
    steps = env.spec.max_episode_steps
    for t in range(steps):
        marked = np.full(env.action_space.shape, action, dtype=np.float32)
        next_obs, reward, terminated, _, info = env.step(marked)
        end = terminated or t == steps - 1
        buffer.add({k: v[None] for k, v in obs.items()}, {k: v[None] for k, v in next_obs.items()},
                   marked[None], np.array([reward], dtype=np.float32), np.array([end]),
                   [{**info, "TimeLimit.truncated": not terminated and end}])
        obs = next_obs
        if end:
            return


@pytest.fixture
def marked_buffer():
    """A buffer with one learner episode (actions -1) and one demonstration (actions +1)."""
    env = gym.make("PurlReach-v0", **KWARGS)
    vec = DummyVecEnv([lambda: gym.make("PurlReach-v0", **KWARGS)])
    buffer = DemonstrationReplayBuffer(1000, env.observation_space, env.action_space, env=vec,
                                       demo_ratio=0.25, demo_buffer_size=500)
    _episode(buffer, env, -1.0, seed=1)
    _episode(buffer.demonstrations, env, 1.0, seed=2)
    yield buffer
    env.close()
    vec.close()


@pytest.mark.parametrize(("ratio", "batch"), [(0.25, 256), (0.5, 100), (0.1, 7), (0.9, 33)])
def test_every_minibatch_takes_the_ratio_from_the_demonstrations(marked_buffer, ratio, batch):
    marked_buffer.demo_ratio = ratio
    n_demo = round(ratio * batch)
    for _ in range(5):
        sample = marked_buffer.sample(batch)
        actions = sample.actions.numpy()[:, 0]
        assert actions.shape == (batch,)
        np.testing.assert_array_equal(actions[: batch - n_demo], -1.0)  # the learner's first
        np.testing.assert_array_equal(actions[batch - n_demo:], 1.0)
        assert all(v.shape[0] == batch for v in sample.observations.values())
        assert sample.rewards.shape == sample.dones.shape == (batch, 1)


def test_demonstrations_are_relabelled_within_their_own_episodes(marked_buffer):
    """HER's future goals of a demonstration row come from the demonstration episode."""
    demo = marked_buffer.demonstrations
    stored = demo.next_observations["achieved_goal"][: demo.size(), 0]
    sample = marked_buffer.sample(400)
    goals = sample.observations["desired_goal"].numpy()[-100:]
    relabelled = [g for g in goals if np.isclose(stored, g, atol=1e-6).all(axis=1).any()]
    assert len(relabelled) >= 50  # HER's share, 4 of 5 with n_sampled_goal = 4


def test_an_empty_demonstration_buffer_and_bad_ratios_are_refused():
    env = gym.make("PurlReach-v0", **KWARGS)
    vec = DummyVecEnv([lambda: gym.make("PurlReach-v0", **KWARGS)])
    for bad in (0.0, 1.0, -0.5, 2.0):
        with pytest.raises(ValueError, match="demo_ratio"):
            DemonstrationReplayBuffer(100, env.observation_space, env.action_space, env=vec,
                                      demo_ratio=bad)
    buffer = DemonstrationReplayBuffer(1000, env.observation_space, env.action_space, env=vec)
    _episode(buffer, env, -1.0, seed=1)
    with pytest.raises(RuntimeError, match="no complete episode"):
        buffer.sample(8)
    env.close()
    vec.close()


def test_planner_demonstrations_go_to_the_demonstration_buffer():
    env = gym.make("PurlReach-v0", **KWARGS)
    model = SAC("MultiInputPolicy", env, buffer_size=1000,
                replay_buffer_class=DemonstrationReplayBuffer,
                replay_buffer_kwargs={"demo_ratio": 0.5, "demo_buffer_size": 600},
                policy_kwargs={"net_arch": [16]}, seed=0)
    assert add_demonstrations(model, "PurlReach-v0", 2, seed=7, env_kwargs=KWARGS) == 1.0
    steps = env.spec.max_episode_steps
    assert model.replay_buffer.size() == 0 and model.replay_buffer.demonstrations.size() == 2 * steps
    env.close()


def test_train_with_a_demonstration_ratio_end_to_end(tmp_path):
    """Past learning_starts, so the SAC updates draw their minibatches from both buffers."""
    params = {**load_hyperparams("PurlReach-v0", "sac"), "buffer_size": 2000, "batch_size": 32,
              "learning_starts": 260, "demo_ratio": 0.5}
    out = tmp_path / "run"
    train("PurlReach-v0", "sac", out, timesteps=400, seed=1, her=True, eval_freq=400,
          eval_episodes=1, hyperparams=params, demonstrations=2, progress=False)
    config = yaml.safe_load((out / "config.yml").read_text())
    assert config["demo_ratio"] == 0.5 and config["demonstrations"] == 2
    assert config["hyperparams"]["replay_buffer_class"] == "DemonstrationReplayBuffer"
    steps = gym.spec("PurlReach-v0").max_episode_steps
    assert config["hyperparams"]["replay_buffer_kwargs"]["demo_buffer_size"] == 2 * steps
    assert (out / "model.zip").is_file()
