"""A resumable run's envs give their state and take it back, in this process and in workers
(purl_gym_agents.learning.resumable_env, through the checkpoint's env_state / restore_env)."""

from __future__ import annotations

import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

from purl_gym_agents.learning.checkpoint import env_state, restore_env
from purl_gym_agents.learning.resumable_env import Resumable, resumable_vec_env

KW = {"base_model": "kinematic", "control_type": "twist"}


def _steps(vec_env, actions: np.ndarray) -> list[np.ndarray]:
    out = []
    for action in actions:
        vec_env.step_async(action)
        obs, reward, done, _ = vec_env.step_wait()
        out.append(np.concatenate([obs["observation"].ravel(), reward, done]))
    return out


@pytest.mark.parametrize("kind", [DummyVecEnv, SubprocVecEnv])
def test_a_restored_vec_env_steps_on_as_the_one_captured(kind) -> None:
    vec_env = resumable_vec_env("PurlReach-v0", 2, 3, KW, kind)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (90, 2, *vec_env.action_space.shape)).astype(np.float32)
    try:
        vec_env.reset()
        _steps(vec_env, actions[:30])
        state = env_state(vec_env)
        ahead = _steps(vec_env, actions[30:])  # an episode ends (50 steps) on the way
        restore_env(vec_env, state)
        again = _steps(vec_env, actions[30:])
    finally:
        vec_env.close()
    np.testing.assert_array_equal(np.stack(again), np.stack(ahead))


def test_every_env_is_resumable_outermost() -> None:
    vec_env = resumable_vec_env("PurlReach-v0", 1, 0, KW)
    assert isinstance(vec_env.envs[0], Resumable)
    assert vec_env.env_is_wrapped(Monitor) == [True]
    vec_env.close()
