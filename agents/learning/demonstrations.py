"""An expert's episodes in an off-policy learner's replay buffer, before it learns."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from purl_gym_agents.common.rollout import run_episodes
from purl_gym_agents.common.run_directory import DEMONSTRATION_SEED
from purl_gym_agents.learning.experts import make_expert

__all__ = ["ReplayRecorder", "add_demonstrations"]


class ReplayRecorder:
    """Writes one policy's episodes into an off-policy model's replay buffer (one env)."""

    def __init__(self, buffer: Any) -> None:
        self.buffer = buffer

    def reset(self, obs: dict[str, np.ndarray]) -> None:
        self.obs = obs

    def step(self, action: np.ndarray, obs: dict[str, np.ndarray], reward: float,
             terminated: bool, truncated: bool, info: dict[str, Any]) -> None:
        def one(o: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
            return {k: np.asarray(v)[None] for k, v in o.items()}

        # as SB3 stores its own steps: a time-limit end is not a terminal state
        info = {**info, "TimeLimit.truncated": bool(truncated and not terminated)}
        self.buffer.add(one(self.obs), one(obs), np.asarray(action)[None],
                        np.array([reward], dtype=np.float32),
                        np.array([terminated or truncated]), [info])
        self.obs = obs


def add_demonstrations(model: Any, env_id: str, episodes: int, seed: int,
                       env_kwargs: dict[str, Any] | None = None, expert: str = "planner") -> float:
    """Put ``episodes`` episodes of the paper's planner policy (or of another of
    :data:`~purl_gym_agents.learning.experts.EXPERTS`) into ``model``'s replay buffer (its
    ``demonstrations`` where it has them).

    The episodes are reset with seeds ``seed + DEMONSTRATION_SEED + i`` in an env made with
    ``env_kwargs``; they count neither as training steps nor towards ``learning_starts``.
    Returns the expert's success rate on them.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    if not hasattr(model, "replay_buffer"):
        raise ValueError("demonstrations need an off-policy algorithm with a replay buffer")
    # a DemonstrationReplayBuffer keeps them apart from the learner's steps
    buffer = getattr(model.replay_buffer, "demonstrations", model.replay_buffer)
    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        policy = make_expert(expert, env.unwrapped)
    except BaseException:
        env.close()
        raise
    records = run_episodes(policy, lambda: env, episodes, seed + DEMONSTRATION_SEED,
                           progress=False, recorder=ReplayRecorder(buffer))
    return float(np.mean([r.success for r in records]))
