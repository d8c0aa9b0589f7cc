"""Policy rollouts as a Minari dataset (Farama's offline-RL format).

The paper's planner becomes a demonstrator: imitation learning and offline RL can start from
its episodes. Episode ``i`` is reset with ``seed + i``, as in evaluation and the benchmark.
The dataset records the env's full spec, keyword arguments included, so
``dataset.recover_environment()`` makes the env it was recorded in, and its ``requirements``
name the purl-gym release that recorded it; each episode carries the ``info`` entries of every
step (``is_success``, ``distance``, the reward terms, the text ``physics_failure_reason``, ...)
as Minari's own ``DataCollector(record_infos=True)`` keeps them: text as bytes, entries that
are ``None`` (``scenario`` of a random start) left out. The episodes are kept as they are
recorded and the dataset is written in one step at the end
(:class:`~purl_gym_agents.experiments.partial_dataset.PartialDataset`), so a stopped
collection continues with ``resume``.
"""

from __future__ import annotations

import os
import re
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

import purl_gym
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.experiments.partial_dataset import PartialDataset
from purl_gym_agents.loading.policies import load_policy, parse_policy_spec

__all__ = ["collect_dataset", "dataset_id", "recorded_infos"]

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


def recorded_infos(info: dict[str, Any]) -> dict[str, Any]:
    """The entries of a step's ``info`` a dataset keeps: numbers, flags and text, and mappings
    of them (``reward_terms``); ``None`` is left out, as Minari's ``DataCollector`` does."""
    kept: dict[str, Any] = {}
    for key, value in info.items():
        if isinstance(value, bool | int | float | str | np.number | np.bool_):
            kept[key] = value
        elif isinstance(value, dict):
            inner = recorded_infos(value)
            if inner:
                kept[key] = inner
    return kept


def _stack(infos: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-key arrays over the steps of a list of (nested) info dicts with the same keys."""
    first = infos[0]
    return {k: _stack([i[k] for i in infos]) if isinstance(first[k], dict)
            else np.array([i[k].encode() for i in infos], dtype=object) if isinstance(first[k], str)
            else np.asarray([i[k] for i in infos]) for k in first}


class _ResetInfo(gym.Wrapper):
    """Keeps the ``info`` of the last reset (a recorder sees only the observation)."""

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, self.info = self.env.reset(**kwargs)
        return obs, self.info


class _Trajectory:
    """Collects one episode's transitions into the lists a Minari episode buffer holds."""

    def __init__(self, source: _ResetInfo) -> None:
        self.source = source

    def reset(self, obs: dict[str, np.ndarray]) -> None:
        self.infos = [recorded_infos(self.source.info)]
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
        self.infos.append(recorded_infos(info))

    def buffer(self, episode: int, seed: int):
        from minari.data_collector.episode_buffer import EpisodeBuffer

        return EpisodeBuffer(id=episode, seed=seed,
                             observations={k: np.stack(v) for k, v in self.observations.items()},
                             actions=np.stack(self.actions), rewards=self.rewards,
                             terminations=self.terminations, truncations=self.truncations,
                             infos=_stack(self.infos))


def collect_dataset(policy_spec: str, env_id: str, episodes: int, name: str, seed: int = 0,
                    env_kwargs: dict[str, Any] | None = None, data_path: str | Path | None = None,
                    progress: bool = True, overwrite: bool = False, resume: bool = False):
    """Run ``episodes`` seeded episodes of a policy and store them as a Minari dataset.

    Parameters
    ----------
    data_path
        Directory of the Minari datasets (``MINARI_DATASETS_PATH``); default Minari's own.
    overwrite
        Replace a dataset of the same name (it stays until the new one is whole) and a
        stopped collection of it; without it, an existing one is refused before any episode
        runs.
    resume
        Continue a stopped collection of the dataset: only the episodes it lacks run. With
        the dataset complete already (recorded with these arguments), nothing runs.

    Returns
    -------
    minari.MinariDataset
        The dataset, loaded back from disk.

    Raises
    ------
    ValueError
        On a non-positive episode count, a malformed name or policy spec, an id that is
        not a PURL-II task, ``resume`` with ``overwrite``, or ``resume`` of a collection
        that had other arguments.
    FileExistsError
        If the dataset, or a stopped collection of it, exists and neither ``overwrite`` nor
        (for a stopped collection) ``resume`` is given.
    """
    import minari  # the offline extra
    from minari.storage import get_dataset_path

    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    if env_id not in purl_gym.ENV_IDS or not env_id.startswith("Purl"):
        raise ValueError(f"collect records the PURL-II task ids, got {env_id!r}")
    if resume and overwrite:
        raise ValueError("--resume continues a stopped collection and --overwrite starts it "
                         "again: give one of them")
    ds_id = dataset_id(name)
    parse_policy_spec(policy_spec)
    if data_path is not None:
        os.environ["MINARI_DATASETS_PATH"] = str(Path(data_path).resolve())
    description = (f"{episodes} episodes of policy {policy_spec!r} in {env_id} (env kwargs "
                   f"{env_kwargs or {}}), episode i reset with seed {seed} + i.")
    local = minari.list_local_datasets()
    if ds_id in local and not overwrite:
        if resume and local[ds_id].get("description") == description:
            return minari.load_dataset(ds_id)
        raise FileExistsError(f"dataset {ds_id} exists already (in {get_dataset_path()}); "
                              "pass --overwrite to replace it, or choose another name")
    store = PartialDataset(get_dataset_path(), ds_id,
                           {"--policy": policy_spec, "--env": env_id, "--episodes": episodes,
                            "--seed": seed, "env kwargs": env_kwargs or {}}, resume, overwrite)
    env = _ResetInfo(gym.make(env_id, **(env_kwargs or {})))
    try:
        buffers = _record(store, load_policy(policy_spec, env, seed=seed), env, episodes, seed,
                          progress)
        with warnings.catch_warnings():  # Minari's advice to add a contact e-mail
            warnings.filterwarnings("ignore", message=".*author_email.*")
            store.create(lambda: minari.create_dataset_from_buffers(
                dataset_id=ds_id, buffer=buffers, env=env.env.spec, eval_env=env.env.spec,
                algorithm_name=policy_spec, requirements=[f"purl-gym=={purl_gym.__version__}"],
                code_permalink="agents/experiments/collect.py", author="purl-gym",
                description=description))
    finally:
        env.close()
    return minari.load_dataset(ds_id)


def _record(store: PartialDataset, policy: Any, env: _ResetInfo, episodes: int, seed: int,
            progress: bool) -> list[Any]:
    """The episode buffers of all ``episodes``: those in ``store`` and, recorded now and
    added to it one by one, the others."""
    buffers = store.episodes()
    missing = [i for i in range(episodes) if i not in buffers]
    for i in tqdm(missing, desc="collecting", initial=len(buffers), total=episodes,
                  disable=not progress):
        trajectory = _Trajectory(env)
        run_episode(policy, env, seed + i, i, recorder=trajectory)
        buffers[i] = trajectory.buffer(i, seed + i)
        store.add(i, buffers[i])
    return [buffers[i] for i in range(episodes)]
