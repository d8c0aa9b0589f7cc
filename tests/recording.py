"""A policy wrapper for tests that compare actions."""

from __future__ import annotations

import numpy as np


class Recording:
    """A policy that remembers the actions it took."""

    def __init__(self, policy) -> None:
        self.policy, self.actions = policy, []

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        action, state = self.policy.predict(obs, state, episode_start, deterministic)
        self.actions.append(np.asarray(action, np.float32))
        return action, state
