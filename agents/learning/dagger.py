"""``purl-gym train --algo bc``: behaviour cloning and DAgger rounds with a planner as expert.

:func:`imitate` writes the run directory of :mod:`purl_gym_agents.common.run_directory`
(``config.yml``; ``model.zip``, an SB3 SAC model whose actor is what was fitted, or the
``model.pt`` of a history or chunk form (:mod:`~purl_gym_agents.learning.imitation_forms`);
``eval/evaluations.npz`` and ``wall_time.csv``, one evaluation after each round;
``result.json``), so ``purl-gym evaluate --model``, ``benchmark --policies``, ``results record``
and ``curves`` read it as any other run. The budget is counted in environment steps, the expert's and the
learner's together (every step yields one labelled pair).

The hyperparameters live in ``agents/hyperparams/bc.yml`` (one section per env id, keys
:data:`IMITATION_KEYS`; those of :data:`~.imitation_forms.RECIPE_DEFAULTS` may be left out);
``policy_kwargs`` is written as in the zoo files.
"""

from __future__ import annotations

import copy
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tqdm.auto import tqdm

from purl_gym_agents.common.numerics import numerics_record, pin_numerics
from purl_gym_agents.common.rollout import EpisodeRecord, run_episodes
from purl_gym_agents.common.run_directory import (
    DEMONSTRATION_SEED,
    EVALUATION_SEED,
    FINAL_EVALUATION_SEED,
    TrainResult,
    empty_run_directory,
    library_versions,
    write_config,
    write_evaluations,
)
from purl_gym_agents.learning.experts import make_expert
from purl_gym_agents.learning.finetune import FINETUNE_DEFAULTS, check_finetune, fine_tune
from purl_gym_agents.learning.hyperparams import yaml_ready
from purl_gym_agents.learning.imitation import Demonstrations, label_episodes
from purl_gym_agents.learning.imitation_forms import RECIPE_DEFAULTS, check_recipe, make_learner
from purl_gym_agents.learning.registry import IMITATION

__all__ = ["IMITATION_KEYS", "check_imitation_arguments", "imitate"]

IMITATION_KEYS = {
    "policy_kwargs": "the SAC policy's kwargs (features extractor, net_arch)",
    "env_kwargs": "env arguments (world, control type)",
    "demonstrations": "planner episodes of round 0 (behaviour cloning's data)",
    "dagger_rounds": "rounds after round 0 in which the learner acts and the planner labels",
    "dagger_episodes": "learner episodes per DAgger round",
    "epochs": "passes over the aggregated data after each round",
    "batch_size": "minibatch of the least-squares fit",
    "learning_rate": "Adam's step size",
    "expert": "who labels: planner (the staged scheme) or feedback-planner",
    "loss": "the fit's loss per action entry: mse, l1 or huber",
    "near_goal_weight": "extra weight of the steps within 0.15 m of the goal",
    "history": "observations the learner sees, the current one and up to 3 before it",
    "chunk": "future actions predicted at once, executed with temporal ensembling",
    "ensemble_decay": "temporal ensembling's weight exp(-decay * i), i = 0 the oldest chunk",
    "finetune_steps": "env steps of reinforcement learning from the clone after the rounds",
    "finetune_algo": "the off-policy algorithm that fine-tunes (its own file's section)",
    "finetune_warmup": "of those, the first steps, in which the critics learn and the actor not",
    "finetune_std": "the actor's spread when fine-tuning starts (normalised action units)",
    "finetune_demos": "expert episodes in the fine-tuning replay buffer",
}
"""The keys of a ``bc.yml`` section, and what each sets."""
FINETUNE_EVALUATIONS = 5
"""Evaluations during fine-tuning, after the warm-up (one more)."""


def check_imitation_arguments(params: dict[str, Any]) -> None:
    """Check a ``bc.yml`` section before anything is built.

    Raises
    ------
    ValueError
        On an unknown key (named), a missing one, or a count or rate out of range.
    """
    unknown = sorted(set(params) - set(IMITATION_KEYS))
    if unknown:
        raise ValueError(f"unknown bc hyperparameters {unknown}; bc takes {sorted(IMITATION_KEYS)}")
    missing = sorted(set(IMITATION_KEYS) - set(params) - {"policy_kwargs", "env_kwargs"}
                     - set(RECIPE_DEFAULTS) - set(FINETUNE_DEFAULTS))
    if missing:
        raise ValueError(f"bc hyperparameters lack {missing}")
    for key, low in (("demonstrations", 1), ("dagger_rounds", 0), ("dagger_episodes", 1),
                     ("epochs", 1), ("batch_size", 1)):
        value = params[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"bc hyperparameter {key} must be an integer >= {low}, got {value!r}")
    rate = params["learning_rate"]
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not 0 < rate < 1:
        raise ValueError(f"bc hyperparameter learning_rate must be in (0, 1), got {rate!r}")
    if not isinstance(params.get("env_kwargs", {}), dict):
        raise ValueError(f"env_kwargs must be a mapping, got {params['env_kwargs']!r}")
    check_recipe(params)
    check_finetune(params)


@dataclass
class _History:
    """The evaluations after each round, as ``eval/evaluations.npz`` holds them."""

    steps: list[int] = field(default_factory=list)
    successes: list[list[bool]] = field(default_factory=list)
    returns: list[list[float]] = field(default_factory=list)
    lengths: list[list[int]] = field(default_factory=list)
    wall: list[float] = field(default_factory=list)

    def add(self, steps: int, evaluation: list[EpisodeRecord], wall: float) -> None:
        self.steps.append(steps)
        self.successes.append([r.success for r in evaluation])
        self.returns.append([r.episode_return for r in evaluation])
        self.lengths.append([r.steps for r in evaluation])
        self.wall.append(wall)

    def write(self, out: Path) -> None:
        write_evaluations(out, self.steps, self.successes, self.returns, self.lengths, self.wall)


def _learner(env_id: str, params: dict[str, Any], seed: int) -> tuple[Any, Any]:
    """The untrained learner (:func:`~.imitation_forms.make_learner`) and the expert that
    labels its states."""
    env = gym.make(env_id, **params.get("env_kwargs", {}))
    try:
        expert = make_expert(params["expert"], env.unwrapped)
        learner = make_learner(env, params, seed)
    finally:
        env.close()
    return learner, expert


def _round_episodes(round_: int, model: Any, expert: Any,
                    make_env: Callable[[], gym.Env], params: dict[str, Any],
                    seed: int) -> tuple[Demonstrations, list[EpisodeRecord]]:
    """Round 0: the expert's own episodes; round ``i``: the learner's, labelled by it."""
    if round_ == 0:
        return label_episodes(expert, expert, make_env, params["demonstrations"],
                              seed + DEMONSTRATION_SEED)
    first = seed + (round_ - 1) * params["dagger_episodes"]
    return label_episodes(model, expert, make_env, params["dagger_episodes"], first)


def imitate(env_id: str, out_dir: str | Path, params: dict[str, Any], seed: int = 0,
            eval_episodes: int = 20, torch_threads: int = 1, progress: bool = True) -> TrainResult:
    """Clone the expert on ``env_id``, then run DAgger rounds; save the run under ``out_dir``.

    Round 0 labels ``demonstrations`` expert episodes (reset from
    ``seed + DEMONSTRATION_SEED``); each of the ``dagger_rounds`` rounds runs
    ``dagger_episodes`` episodes of the current learner (seeds ``seed, seed + 1, ...``,
    continuing across rounds), labels them with the expert and fits again on everything.
    After every round the learner is evaluated (``eval_episodes`` episodes from
    ``seed + EVALUATION_SEED``); the final model is evaluated as
    :func:`~purl_gym_agents.learning.train.train` does (from ``seed + FINAL_EVALUATION_SEED``;
    the offsets of :mod:`~purl_gym_agents.common.run_directory`).

    Returns the run's :class:`~purl_gym_agents.common.run_directory.TrainResult`, whose
    ``timesteps`` counts the environment steps of all rounds.
    """
    pin_numerics()
    params = {**RECIPE_DEFAULTS, **FINETUNE_DEFAULTS, **copy.deepcopy(params)}
    check_imitation_arguments(params)
    out = empty_run_directory(out_dir)
    torch.set_num_threads(torch_threads)
    env_kwargs = params.get("env_kwargs", {})
    make_env = lambda: gym.make(env_id, **env_kwargs)  # noqa: E731
    learner, expert = _learner(env_id, params, seed)
    out.mkdir(parents=True, exist_ok=True)
    saved = {"env_id": env_id, "algo": IMITATION,
             "method": f"{IMITATION}+dagger" if params["dagger_rounds"] else IMITATION,
             "seed": seed, "env_kwargs": env_kwargs,
             "torch_threads": torch_threads, "hyperparams": yaml_ready(params),
             "versions": library_versions(), "numerics": numerics_record()}
    write_config(out, saved)
    optimizer = torch.optim.Adam(learner.actor.parameters(), lr=params["learning_rate"])
    rng = np.random.default_rng(seed)
    data, history, steps = Demonstrations(), _History(), 0
    start = time.perf_counter()
    rounds = range(params["dagger_rounds"] + 1)
    for round_ in tqdm(rounds, desc="bc + dagger rounds", disable=not progress):
        new, records = _round_episodes(round_, learner.policy, expert, make_env, params, seed)
        if round_ == 0:
            saved["demonstration_success"] = float(np.mean([r.success for r in records]))
        data.merge(new)
        if round_ == 0 and hasattr(learner.extractor, "standardise"):
            learner.extractor.standardise(data.tensors())  # frozen from here on
        steps += sum(r.steps for r in records)
        learner.fit(data, optimizer, params, rng)
        evaluation = run_episodes(learner.policy, make_env, eval_episodes, seed + EVALUATION_SEED,
                                  progress=False)
        history.add(steps, evaluation, time.perf_counter() - start)
        history.write(out)
    if params["finetune_steps"]:
        def after(tuned: Any, done: int) -> None:
            evaluation = run_episodes(tuned, make_env, eval_episodes, seed + EVALUATION_SEED,
                                      progress=False)
            history.add(steps + done, evaluation, time.perf_counter() - start)
            history.write(out)

        learner.model, expert_steps = fine_tune(learner.model, env_id, params, seed, after,
                                                FINETUNE_EVALUATIONS)
        steps += params["finetune_steps"] + expert_steps
    wall = time.perf_counter() - start
    saved["timesteps"] = steps
    write_config(out, saved)
    path = learner.save(out)
    success = learner.success(path, env_id, make_env, eval_episodes,
                              seed + FINAL_EVALUATION_SEED, env_kwargs)
    result = TrainResult(env_id, IMITATION, seed, steps, wall, success, eval_episodes, str(path))
    result.save(out)
    return result
