"""Hindsight experience replay whose info dicts are columns of numbers, not copied dicts.

stable-baselines3's ``HerReplayBuffer(copy_info_dict=True)`` keeps every step's info dict and
deep-copies the sampled ones for each minibatch, so that ``compute_reward`` can read what
``step`` measured (a cube's speed, whether it is released). :class:`ColumnarHerReplayBuffer`
keeps each numeric info value in a float array instead, and hands ``compute_reward`` one
mapping of arrays for the whole batch, which purl-gym's rewards read like a list of dicts
(:func:`purl_gym.rewards.info_values`). Everything else, and every random draw, is
``HerReplayBuffer``'s, so the same seed gives the same samples and the same rewards.
"""

from __future__ import annotations

from numbers import Real
from typing import Any

import numpy as np
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

__all__ = ["ColumnarHerReplayBuffer"]


class ColumnarHerReplayBuffer(HerReplayBuffer):
    """``HerReplayBuffer`` with the info values ``compute_reward`` reads kept as float columns.

    Takes ``HerReplayBuffer``'s arguments. With ``copy_info_dict=True`` every numeric entry
    (``float``, ``int``, ``bool``) of the step infos is stored, one ``(buffer_size, n_envs)``
    column per key, made at the first step that has it; other entries (strings, nested dicts)
    are not kept, since no reward reads them. With ``copy_info_dict=False`` nothing is kept,
    as in ``HerReplayBuffer``.
    """

    def __init__(self, *args: Any, copy_info_dict: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, copy_info_dict=False, **kwargs)
        self.keep_info = copy_info_dict
        self.info_columns: dict[str, np.ndarray] = {}

    def add(self, obs: dict[str, np.ndarray], next_obs: dict[str, np.ndarray],  # type: ignore[override]
            action: np.ndarray, reward: np.ndarray, done: np.ndarray,
            infos: list[dict[str, Any]]) -> None:
        """Store one step of every env, its numeric info values in their columns."""
        if self.keep_info:
            for env_index, info in enumerate(infos):
                for key, value in info.items():
                    if isinstance(value, Real):
                        column = self.info_columns.get(key)
                        if column is None:
                            column = self.info_columns[key] = np.zeros(
                                (self.buffer_size, self.n_envs))
                        column[self.pos, env_index] = value
        super().add(obs, next_obs, action, reward, done, infos)

    def batch_info(self, batch_indices: np.ndarray, env_indices: np.ndarray) -> dict[str, np.ndarray]:
        """The stored info values of the given transitions: one array per key."""
        return {key: column[batch_indices, env_indices] for key, column in self.info_columns.items()}

    def _get_virtual_samples(self, batch_indices: np.ndarray, env_indices: np.ndarray,
                             env: Any = None) -> DictReplayBufferSamples:
        """Relabelled transitions, as ``HerReplayBuffer``'s, with the infos as one mapping."""
        obs = {key: obs[batch_indices, env_indices, :] for key, obs in self.observations.items()}
        next_obs = {key: obs[batch_indices, env_indices, :]
                    for key, obs in self.next_observations.items()}
        new_goals = self._sample_goals(batch_indices, env_indices)
        obs["desired_goal"] = new_goals
        next_obs["desired_goal"] = new_goals
        if self.env is None:
            raise RuntimeError("ColumnarHerReplayBuffer needs its VecEnv to compute rewards")
        info = self.batch_info(batch_indices, env_indices) if self.keep_info else {}
        # r_t = reward(s_{t+1}'s achieved goal, the new desired goal), as in HerReplayBuffer
        rewards = self.env.env_method("compute_reward", next_obs["achieved_goal"], new_goals,
                                      info, indices=[0])[0]
        rewards = np.broadcast_to(np.asarray(rewards, dtype=np.float32), (len(batch_indices),))
        obs = self._normalize_obs(obs, env)
        next_obs = self._normalize_obs(next_obs, env)
        dones = self.dones[batch_indices, env_indices] * (1 - self.timeouts[batch_indices, env_indices])
        return DictReplayBufferSamples(
            observations={key: self.to_torch(value) for key, value in obs.items()},
            actions=self.to_torch(self.actions[batch_indices, env_indices]),
            next_observations={key: self.to_torch(value) for key, value in next_obs.items()},
            dones=self.to_torch(dones).reshape(-1, 1),
            rewards=self.to_torch(self._normalize_reward(rewards.reshape(-1, 1), env)),
        )
