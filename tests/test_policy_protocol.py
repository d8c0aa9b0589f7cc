"""The :class:`~purl_gym_agents.loading.policies.Policy` protocol: SB3's ``predict`` convention."""

from __future__ import annotations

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
