"""The run directory: what one training run writes, under which names, and how it is read.

:func:`~purl_gym_agents.learning.train.train` and :func:`~purl_gym_agents.learning.dagger.imitate`
write, and the loaders, ``results record``, ``curves`` and ``reproduce learners`` read::

    config.yml            the exact configuration (hyperparameters, seeds, versions, numerics)
    model.zip             the final model
    checkpoints/          the latest checkpoint: checkpoint.pkl, everything a resumed run
                          continues from, and model.zip, its model (loadable as any model)
    eval/evaluations.npz  the periodic evaluations (rewards, lengths, successes)
    eval/best_model.zip   the best of them (SB3 runs)
    eval/wall_time.csv    seconds since training started at each evaluation
    tb/                   TensorBoard logs (SB3 runs)
    result.json           final success rate, timesteps, wall time (:class:`TrainResult`)

A directory of several seeds holds ``seeds.json`` and one run directory per seed,
``seed-S/``.

Seeds. A run of seed ``S`` trains on episodes ``S, S + 1, ...``, evaluates periodically on
episodes from ``S + EVALUATION_SEED``, and finally on episodes from ``S + FINAL_EVALUATION_SEED``;
the planner's demonstrations are reset from ``S + DEMONSTRATION_SEED``.
"""

from __future__ import annotations

import inspect
import json
from collections.abc import Collection, Sequence
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np

import purl_gym
from purl_gym.envs import PurlEnv
from purl_gym.files import atomic_path, write_text

__all__ = ["BEST_MODEL_FILE", "CHECKPOINTS_DIR", "CHECKPOINT_FILE", "CHECKPOINT_MODEL_FILE",
           "CHUNKED_MODEL_FILE", "CONFIG_FILE", "DEMONSTRATION_SEED",
           "EVALUATIONS_FILE", "EVALUATION_SEED", "EVAL_DIR", "FINAL_EVALUATION_SEED",
           "MODEL_FILE", "RESULT_FILE", "SEEDS_FILE", "TENSORBOARD_DIR", "WALL_TIME_FILE",
           "WALL_TIME_HEADER", "TrainResult", "empty_run_directory", "library_versions",
           "read_config", "seed_directory", "training_config", "write_config",
           "write_evaluations"]

CONFIG_FILE = "config.yml"
MODEL_FILE = "model.zip"
CHUNKED_MODEL_FILE = "model.pt"
"""The model of an imitation run with a history or action chunks
(:mod:`purl_gym_agents.learning.imitation_forms`), in place of ``model.zip``."""
RESULT_FILE = "result.json"
CHECKPOINTS_DIR = "checkpoints"
CHECKPOINT_FILE = f"{CHECKPOINTS_DIR}/checkpoint.pkl"
"""The latest checkpoint of a run (:mod:`purl_gym_agents.learning.checkpoint`)."""
CHECKPOINT_MODEL_FILE = f"{CHECKPOINTS_DIR}/model.zip"
"""The model of the latest checkpoint, as a loadable SB3 zip."""
TENSORBOARD_DIR = "tb"
EVAL_DIR = "eval"
EVALUATIONS_FILE = f"{EVAL_DIR}/evaluations.npz"
BEST_MODEL_FILE = f"{EVAL_DIR}/best_model.zip"
WALL_TIME_FILE = f"{EVAL_DIR}/wall_time.csv"
WALL_TIME_HEADER = "timesteps,wall_time_s\n"
"""The first line of ``wall_time.csv``; each further line is ``timesteps,seconds``."""
SEEDS_FILE = "seeds.json"
"""The manifest of a directory of several seeds' runs."""

EVALUATION_SEED = 10_000
"""Offset of the periodic evaluations' first episode from the run's seed."""
FINAL_EVALUATION_SEED = 20_000
"""Offset of the final evaluation's first episode from the run's seed."""
DEMONSTRATION_SEED = 50_000
"""Offset of the planner's demonstrations' first episode from the run's seed."""


@dataclass
class TrainResult:
    """Outcome of one training run (its ``result.json``)."""

    env_id: str
    algo: str
    seed: int
    timesteps: int
    wall_time_s: float
    success_rate: float
    eval_episodes: int
    model_path: str

    def save(self, out: Path) -> None:
        """Write the run's ``result.json``."""
        write_text(out / RESULT_FILE, json.dumps(asdict(self), indent=2))


def empty_run_directory(out_dir: str | Path) -> Path:
    """``out_dir`` as a path, if it is missing or an empty directory (a run directory holds
    one run).

    Raises
    ------
    FileExistsError
        If it is a file or a directory that is not empty.
    """
    out = Path(out_dir)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise FileExistsError(f"{out} is not an empty directory: a run directory holds one run")
    return out


def seed_directory(out: str | Path, seed: int) -> Path:
    """The run directory of ``seed`` inside a multi-seed directory ``out``."""
    return Path(out) / f"seed-{seed}"


def library_versions() -> dict[str, str]:
    """The versions a run's ``config.yml`` records: purl-gym and every library its numbers
    depend on (stable-baselines3, sb3-contrib, torch, numpy, gymnasium, pybullet)."""
    return {"purl-gym": purl_gym.__version__,
            **{name: version(name) for name in ("stable-baselines3", "sb3-contrib", "torch",
                                                 "numpy", "gymnasium", "pybullet")}}


def write_config(out: Path, config: dict[str, Any]) -> None:
    """Write (or rewrite) the run's ``config.yml``, keys in the order given."""
    import yaml  # the train extra's; reading a policy spec does not need it

    write_text(out / CONFIG_FILE, yaml.safe_dump(config, sort_keys=False))


def read_config(path: Path) -> Any:
    """The parsed YAML of the ``config.yml`` at ``path``.

    Raises
    ------
    ValueError
        If it is not valid YAML.
    """
    import yaml

    try:
        return yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path} is not valid YAML: {' '.join(str(exc).split())}") from None


def training_config(model: Path, algorithms: Collection[str]) -> dict[str, Any] | None:
    """The ``config.yml`` of the run that saved the model at ``model``, checked for what
    loading the model reads from it; None when there is none.

    The final model lies beside it, checkpoints and the best model one folder further down.

    Raises
    ------
    ValueError
        If it is not a mapping, names an algorithm not in ``algorithms``, or has
        ``env_kwargs`` that are not a mapping or name arguments the environments do not take.
    """
    for folder in (model.parent, model.parent.parent):
        path = folder / CONFIG_FILE
        if path.is_file():
            return _checked_config(read_config(path), path, algorithms)
    return None


def _checked_config(config: Any, where: Path, algorithms: Collection[str]) -> dict[str, Any]:
    """``config`` if it is a training configuration that loading a model can use."""
    if not isinstance(config, dict):
        raise ValueError(f"{where} is not a training configuration (a mapping)")
    if config.get("algo") not in algorithms:
        raise ValueError(f"{where}: unknown algo {config.get('algo')!r}; expected one of "
                         f"{tuple(algorithms)}")
    env_kwargs = config.get("env_kwargs", {})
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{where}: env_kwargs must be a mapping, got {env_kwargs!r}")
    accepted = set(inspect.signature(PurlEnv).parameters) - {"task"}
    unknown = sorted(set(env_kwargs) - accepted)
    if unknown:
        raise ValueError(f"{where}: unknown env_kwargs {unknown}; the environments take "
                         f"{sorted(accepted)}")
    return config


def write_evaluations(out: Path, steps: Sequence[int], successes: Sequence[Sequence[bool]],
                      returns: Sequence[Sequence[float]], lengths: Sequence[Sequence[int]],
                      wall: Sequence[float]) -> None:
    """``eval/evaluations.npz`` as SB3's ``EvalCallback`` writes it, and ``wall_time.csv``,
    for a run that evaluates without that callback."""
    (out / EVAL_DIR).mkdir(parents=True, exist_ok=True)
    with atomic_path(out / EVALUATIONS_FILE) as tmp:
        np.savez(tmp, timesteps=np.array(steps), results=np.array(returns),
                 ep_lengths=np.array(lengths), successes=np.array(successes))
    rows = "".join(f"{s},{w:.3f}\n" for s, w in zip(steps, wall, strict=True))
    write_text(out / WALL_TIME_FILE, WALL_TIME_HEADER + rows)
