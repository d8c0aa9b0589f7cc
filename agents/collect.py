"""Policy rollouts as a Minari dataset (Farama's offline-RL format).

The paper's planner becomes a demonstrator: imitation learning and offline RL can start from
its episodes. Episode ``i`` is reset with ``seed + i``, as in evaluation and the benchmark.
"""

from __future__ import annotations

import os
import re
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

    from agents.policies import load_policy

    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    if data_path is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(data_path).resolve())
    ds_id = dataset_id(name)
    env = minari.DataCollector(gym.make(env_id, **(env_kwargs or {})), record_infos=False)
    try:
        policy = load_policy(policy_spec, env, seed=seed)
        for i in tqdm(range(episodes), desc="collecting", disable=not progress):
            obs, _ = env.reset(seed=seed + i)
            state, start = None, True
            while True:
                action, state = policy.predict(obs, state=state, episode_start=np.array([start]),
                                               deterministic=True)
                start = False
                obs, _, terminated, truncated, _ = env.step(
                    np.asarray(action, np.float32).reshape(env.action_space.shape))
                if terminated or truncated:
                    break
        return env.create_dataset(
            dataset_id=ds_id, algorithm_name=policy_spec,
            code_permalink="agents/collect.py", author="purl-gym",
            description=f"{episodes} episodes of policy {policy_spec!r} in {env_id} "
                        f"(env kwargs {env_kwargs or {}}), episode i reset with seed {seed} + i.")
    finally:
        env.close()
