"""Policy rollouts as a Minari dataset (Farama's offline-RL format).

The paper's planner becomes a demonstrator: imitation learning and offline RL can start from
its episodes. Episode ``i`` is reset with ``seed + i``, as in evaluation and the benchmark.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["collect_dataset", "dataset_id"]

_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")


def dataset_id(name: str) -> str:
    """Minari id ``purl_gym/<name>-v0`` of a dataset name.

    Raises
    ------
    ValueError
        If ``name`` is not lower-case letters, digits, ``_`` and ``-``.
    """
    if not _NAME.match(name):
        raise ValueError(f"dataset name must be lower-case letters, digits, '_' or '-', got {name!r}")
    return f"purl_gym/{name}-v0"


class _Trajectory:
    """Collects one episode's transitions into the lists a Minari episode buffer holds."""

    def reset(self, obs: dict[str, np.ndarray]) -> None:
        self.observations = {k: [np.array(v)] for k, v in obs.items()}
        self.actions: list[np.ndarray] = []
        self.rewards: list[float] = []
        self.terminations: list[bool] = []
        self.truncations: list[bool] = []

    def step(self, action: np.ndarray, obs: dict[str, np.ndarray], reward: float,
             terminated: bool, truncated: bool, info: dict[str, Any]) -> None:
        for k, v in obs.items():
            self.observations[k].append(np.array(v))
        self.actions.append(np.array(action))
        self.rewards.append(float(reward))
        self.terminations.append(bool(terminated))
        self.truncations.append(bool(truncated))

    def buffer(self, episode: int, seed: int):
        from minari.data_collector.episode_buffer import EpisodeBuffer

        return EpisodeBuffer(id=episode, seed=seed,
                             observations={k: np.stack(v) for k, v in self.observations.items()},
                             actions=np.stack(self.actions), rewards=self.rewards,
                             terminations=self.terminations, truncations=self.truncations)


def collect_dataset(policy_spec: str, env_id: str, episodes: int, name: str, seed: int = 0,
                    env_kwargs: dict[str, Any] | None = None, data_path: str | Path | None = None,
                    progress: bool = True):
    """Run ``episodes`` seeded episodes of a policy and store them as a Minari dataset.

    Parameters
    ----------
    data_path
        Directory of the Minari datasets (``MINARI_DATASETS_PATH``); default Minari's own.

    Returns
    -------
    minari.MinariDataset
        The dataset, loaded back from disk.
    """
    import minari
    from tqdm.auto import tqdm

    from purl_gym_agents.policies import load_policy
    from purl_gym_agents.rollout import run_episode

    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    if data_path is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(data_path).resolve())
    ds_id = dataset_id(name)
    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        policy = load_policy(policy_spec, env, seed=seed)
        buffers = []
        for i in tqdm(range(episodes), desc="collecting", disable=not progress):
            trajectory = _Trajectory()
            run_episode(policy, env, seed + i, i, recorder=trajectory)
            buffers.append(trajectory.buffer(i, seed + i))
        with warnings.catch_warnings():  # Minari's advice to add a contact e-mail
            warnings.filterwarnings("ignore", message=".*author_email.*")
            return minari.create_dataset_from_buffers(
                dataset_id=ds_id, buffer=buffers, env=env_id, eval_env=env_id,
                algorithm_name=policy_spec,
                code_permalink="agents/collect.py", author="purl-gym",
                description=f"{episodes} episodes of policy {policy_spec!r} in {env_id} "
                            f"(env kwargs {env_kwargs or {}}), episode i reset with seed "
                            f"{seed} + i.")
    finally:
        env.close()
