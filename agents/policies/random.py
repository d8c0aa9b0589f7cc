"""Uniform random actions, seeded per episode: the floor every benchmark is read against."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["RandomPolicy"]


class RandomPolicy:
    """Uniform random actions from the action space, seeded for reproducible benchmarks.

    :func:`purl_gym_agents.common.rollout.run_episode` reseeds it with each episode's seed
    (:meth:`seed_episode`), so its actions do not depend on how episodes are spread over
    workers.
    """

    def __init__(self, action_space: gym.spaces.Box, seed: int | None = None) -> None:
        self.action_space = action_space
        self.rng = np.random.default_rng(seed)

    def seed_episode(self, seed: int) -> None:
        """Restart the action stream for the episode reset with ``seed``."""
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        low, high = self.action_space.low, self.action_space.high
        return self.rng.uniform(low, high).astype(self.action_space.dtype), None
