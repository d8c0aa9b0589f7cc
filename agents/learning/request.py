"""What ``purl-gym train`` asks for, as values: :class:`TrainRequest`, which
:func:`~purl_gym_agents.learning.launch.launch` checks and runs (importing this module needs
none of the training libraries)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path

__all__ = ["RL_ONLY", "ClaimOut", "TrainRequest"]

ClaimOut = Callable[[str], Path]
"""Claims the output directory once every option is checked: given the file that marks an
earlier run of its kind (``config.yml``, ``seeds.json``), returns the directory, empty."""


@dataclass(frozen=True)
class TrainRequest:
    """The options of one ``purl-gym train`` call (``None``: the hyperparameter file's)."""

    env_id: str
    algo: str
    seed: int = 0
    seeds: list[int] | None = None
    hyperparams: str | None = None
    base_model: str | None = None
    her: bool | None = None
    timesteps: int | None = None
    n_envs: int | None = None
    vec_env: str = "dummy"
    torch_threads: int = 1
    eval_freq: int = 5000
    eval_episodes: int = 20
    checkpoint_freq: int = 25_000
    demos: int | None = None
    demo_ratio: float | None = None
    dagger_rounds: int | None = None
    learner: str = "auto"
    workers: int | None = None
    executor: str = "process"
    address: str | None = None


_DEFAULTS = {f.name: f.default for f in fields(TrainRequest)}
RL_ONLY = {name: _DEFAULTS[name] for name in ("her", "timesteps", "n_envs", "vec_env", "learner",
                                              "eval_freq", "checkpoint_freq", "seeds",
                                              "demo_ratio")}
"""The options of the reinforcement-learning algorithms, by name, with their defaults: the
imitation algorithm refuses any of them set otherwise, its budget is its rounds (and it
checkpoints after every round)."""
