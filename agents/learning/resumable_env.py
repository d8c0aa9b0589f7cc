"""Envs whose whole state a checkpoint reads and sets, in this process or in a worker.

A ``DummyVecEnv`` holds its envs here, but SB3's ``SubprocVecEnv`` keeps each in a process of
its own, where the checkpoint cannot pickle it. :class:`Resumable`, the outermost wrapper of
every env a resumable run builds (:func:`resumable_vec_env`), pickles the wrappers and the env
under it where it lives, and replaces them by such a copy; both go through the vectorised env's
``env_method``, which works alike in both kinds. The env pickles as its episode (its keyword
arguments, RNG states, reset and actions since, :mod:`purl_gym.envs.replay`) with its wrappers'
counters, and the copy is rebuilt by replaying it: the same state, bit for bit.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from typing import Any

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

__all__ = ["Resumable", "resumable_vec_env"]


class Resumable(gym.Wrapper):
    """The outermost wrapper of a resumable run's env: its state as bytes, and back."""

    def snapshot(self) -> bytes:
        """The wrappers and the env under this one, pickled."""
        return pickle.dumps(self.env, protocol=5)

    def load_snapshot(self, data: bytes) -> None:
        """Replace the wrappers and the env under this one by those of a :meth:`snapshot`
        (the old ones closed)."""
        self.env.close()
        self.env = pickle.loads(data)


def resumable_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any],
                      vec_env_cls: type[VecEnv] = DummyVecEnv,
                      wrapper_class: Callable[[gym.Env], gym.Env] | None = None) -> VecEnv:
    """SB3's ``make_vec_env`` (each env in its ``Monitor``, then ``wrapper_class``) with every
    env in a :class:`Resumable`, whose snapshots :func:`~purl_gym_agents.learning.checkpoint.capture`
    takes. The id is made as ``purl_gym:ID``, so that a worker process registers the ids
    first whatever its parent's ``__main__`` (a notebook's, pytest's)."""

    def wrap(env: gym.Env) -> gym.Env:
        return Resumable(env if wrapper_class is None else wrapper_class(env))

    module_id = env_id if ":" in env_id else f"purl_gym:{env_id}"
    return make_vec_env(module_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                        vec_env_cls=vec_env_cls, wrapper_class=wrap)
