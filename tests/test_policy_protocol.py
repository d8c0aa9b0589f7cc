"""The :class:`~purl_gym_agents.common.policy.Policy` protocol: SB3's ``predict`` convention."""

from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym_agents.common.policy import Policy
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.planner import PlannerPolicy
from purl_gym_agents.policies.random import RandomPolicy


@pytest.mark.parametrize("spec", ["random", "planner"])
def test_the_shipped_policies_satisfy_the_protocol(spec):
    policy = load_policy(spec, "PurlReach-v0", seed=0)
    assert isinstance(policy, Policy)
    assert isinstance(policy, {"random": RandomPolicy, "planner": PlannerPolicy}[spec])


def test_a_policy_built_directly_satisfies_the_protocol_and_predicts():
    env = gym.make("PurlReach-v0")
    try:
        obs, _ = env.reset(seed=0)
        for policy in (RandomPolicy(env.action_space, seed=0), PlannerPolicy(env.unwrapped)):
            assert isinstance(policy, Policy)
            action, state = policy.predict(obs, state=None, episode_start=np.array([True]),
                                           deterministic=True)
            assert isinstance(action, np.ndarray) and action.shape == env.action_space.shape
            assert state is None
    finally:
        env.close()


def test_an_object_without_predict_is_not_a_policy():
    class Actor:
        def act(self, observation):
            return observation

    assert not isinstance(Actor(), Policy)
    assert not isinstance(object(), Policy)


_WITHOUT_TRAIN_EXTRA = """
import sys

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("stable_baselines3", "sb3_contrib", "torch", "yaml", "jax", "sbx"):
            raise ModuleNotFoundError(f"No module named {name!r}", name=name)

sys.meta_path.insert(0, Block())
import gymnasium as gym

import purl_gym
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.loading.policies import load_policy
import purl_gym_agents.experiments.benchmark, purl_gym_agents.experiments.evaluation

env = gym.make("PurlNavigate-v0")
print(run_episode(load_policy("planner", env), env, 0).steps > 0)
"""


def test_the_built_in_policies_need_no_training_extra():
    """The planner and random policies, evaluation and the benchmark import without the train
    and fast extras (stable-baselines3, torch, PyYAML, JAX)."""
    done = subprocess.run([sys.executable, "-c", _WITHOUT_TRAIN_EXTRA], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "True"
