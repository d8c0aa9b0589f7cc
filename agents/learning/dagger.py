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
from purl_gym_agents.learning.checkpoint import (
    FORMAT,
    random_states,
    read_checkpoint,
    set_random_states,
    write_checkpoint,
)
from purl_gym_agents.learning.experts import make_expert
from purl_gym_agents.learning.finetune import FINETUNE_DEFAULTS, check_finetune, fine_tune
from purl_gym_agents.learning.hyperparams import yaml_ready
from purl_gym_agents.learning.imitation import Demonstrations, label_episodes, rate_twins
from purl_gym_agents.learning.imitation_forms import RECIPE_DEFAULTS, check_recipe, make_learner
from purl_gym_agents.learning.registry import IMITATION

__all__ = ["IMITATION_KEYS", "check_imitation_arguments", "imitate", "resume_imitation"]

IMITATION_KEYS = {
    "policy_kwargs": "the SAC policy's kwargs (features extractor, net_arch)",
    "env_kwargs": "env arguments (world, control type)",
    "demonstrations": "planner episodes of round 0 (behaviour cloning's data)",
    "dagger_rounds": "rounds after round 0 in which the learner acts and the planner labels",
    "dagger_episodes": "learner episodes per DAgger round",
    "dagger_beta": "p of the mixture beta_i = p^i: the expert acts at a step of round i with "
                   "probability beta_i",
    "epochs": "passes over the aggregated data after each round",
    "batch_size": "minibatch of the least-squares fit",
    "learning_rate": "Adam's step size",
    "expert": "who labels: planner (the staged scheme) or feedback-planner",
    "loss": "the fit's loss per action entry: mse, l1 or huber",
    "near_goal_weight": "extra weight of the steps within 0.15 m of the goal",
    "rate_twins": "twins of every labelled step whose observed rates are another step's of "
                  "its round, each labelled by the expert (against the copycat shortcut)",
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
    """Round 0: the expert's own episodes; round ``i``: the learner's, labelled by it; then
    the ``rate_twins`` of the round's steps (:func:`~.imitation.rate_twins`, drawn from a
    generator of ``(seed, round_)``: a round redone after a resume draws the same)."""
    if round_ == 0:
        data, records = label_episodes(expert, expert, make_env, params["demonstrations"],
                                       seed + DEMONSTRATION_SEED)
    else:
        first = seed + (round_ - 1) * params["dagger_episodes"]
        data, records = label_episodes(model, expert, make_env, params["dagger_episodes"], first,
                                       params["dagger_beta"] ** round_)
    if params["rate_twins"]:
        data.merge(rate_twins(data, expert, params["rate_twins"],
                              np.random.default_rng([seed, round_])))
    return data, records


def imitate(env_id: str, out_dir: str | Path, params: dict[str, Any], seed: int = 0,
            eval_episodes: int = 20, torch_threads: int = 1, progress: bool = True,
            resume: bool = False) -> TrainResult:
    """Clone the expert on ``env_id``, then run DAgger rounds; save the run under ``out_dir``.

    Round 0 labels ``demonstrations`` expert episodes (reset from
    ``seed + DEMONSTRATION_SEED``); each of the ``dagger_rounds`` rounds runs
    ``dagger_episodes`` episodes of the current learner (seeds ``seed, seed + 1, ...``,
    continuing across rounds), labels them with the expert and fits again on everything.
    After every round the learner is evaluated (``eval_episodes`` episodes from
    ``seed + EVALUATION_SEED``); the final model is evaluated as
    :func:`~purl_gym_agents.learning.train.train` does (from ``seed + FINAL_EVALUATION_SEED``;
    the offsets of :mod:`~purl_gym_agents.common.run_directory`).

    A checkpoint is written after every round (``checkpoints/checkpoint.pkl``: the learner and
    its optimiser, the data set, the evaluations, every generator) and after every stage of
    the fine-tuning (its model's whole state besides); with ``resume`` the run in ``out_dir``
    continues from its last one, redoing the round or stage it was killed in, and ends as it
    would have uninterrupted, bit for bit.

    Returns the run's :class:`~purl_gym_agents.common.run_directory.TrainResult`, whose
    ``timesteps`` counts the environment steps of all rounds.

    Raises
    ------
    ValueError
        With ``resume``, if ``out_dir`` holds no checkpoint or one of another run.
    """
    pin_numerics()
    params = {**RECIPE_DEFAULTS, **FINETUNE_DEFAULTS, **copy.deepcopy(params)}
    check_imitation_arguments(params)
    run = {"env_id": env_id, "params": params, "seed": seed, "eval_episodes": eval_episodes,
           "torch_threads": torch_threads}
    out = Path(out_dir)
    state = _checked_checkpoint(run, out) if resume else None
    if state is None:
        empty_run_directory(out)
    torch.set_num_threads(torch_threads)
    env_kwargs = params.get("env_kwargs", {})
    make_env = lambda: gym.make(env_id, **env_kwargs)  # noqa: E731
    learner, expert = _learner(env_id, params, seed)
    out.mkdir(parents=True, exist_ok=True)
    rounds = _Rounds(learner, params, seed, out, run)
    if state is None:
        write_config(out, rounds.saved)
    else:
        rounds.restore(state)
    start = time.perf_counter() - rounds.elapsed_before
    for round_ in tqdm(range(rounds.first, params["dagger_rounds"] + 1), desc="bc + dagger rounds",
                       disable=not progress, initial=rounds.first,
                       total=params["dagger_rounds"] + 1):
        new, records = _round_episodes(round_, learner.policy, expert, make_env, params,
                                        seed)
        rounds.fit(round_, new, records)
        evaluation = run_episodes(learner.policy, make_env, eval_episodes,
                                  seed + EVALUATION_SEED, progress=False)
        rounds.history.add(rounds.steps, evaluation, time.perf_counter() - start)
        rounds.history.write(out)
        write_checkpoint(out, rounds.state(round_, time.perf_counter() - start))
    if params["finetune_steps"]:
        rounds.fine_tune(make_env, start, None if state is None else state.get("finetune"))
    wall = time.perf_counter() - start
    saved = {**rounds.saved, "timesteps": rounds.steps}
    write_config(out, saved)
    path = learner.save(out)
    success = learner.success(path, env_id, make_env, eval_episodes,
                              seed + FINAL_EVALUATION_SEED, env_kwargs)
    result = TrainResult(env_id, IMITATION, seed, rounds.steps, wall, success, eval_episodes,
                         str(path))
    result.save(out)
    return result


def resume_imitation(out_dir: str | Path, progress: bool = True) -> TrainResult:
    """Continue the imitation run in ``out_dir`` from its checkpoint, with the arguments it
    started with (:func:`imitate` with ``resume``)."""
    state = read_checkpoint(Path(out_dir))
    if state["kind"] != IMITATION:
        raise ValueError(f"--resume {out_dir}: the run there is not a --algo {IMITATION} run")
    return imitate(out_dir=out_dir, progress=progress, resume=True, **state["run"])


def _checked_checkpoint(run: dict[str, Any], out: Path) -> dict[str, Any]:
    """The checkpoint in ``out``, if it is one of an imitation run of ``run``'s arguments
    (``ValueError`` naming the first that differs, or if there is none)."""
    state = read_checkpoint(out)
    if state["kind"] != IMITATION:
        raise ValueError(f"--resume {out}: the run there is not a --algo {IMITATION} run")
    for name, value in run.items():
        if state["run"][name] != value:
            raise ValueError(f"--resume {out}: {name} {value!r} contradicts the run's "
                             f"{state['run'][name]!r} (its config.yml)")
    return state


class _Rounds:
    """The rounds of one imitation run so far: the learner's fit, the aggregated data set,
    the evaluations, and all that a resumed run continues from."""

    def __init__(self, learner: Any, params: dict[str, Any], seed: int, out: Path,
                 run: dict[str, Any]) -> None:
        self.learner, self.params, self.run, self.out = learner, params, run, out
        self.actor = learner.actor
        self.optimizer = torch.optim.Adam(self.actor.parameters(), lr=params["learning_rate"])
        self.rng = np.random.default_rng(seed)
        self.data, self.history, self.steps = Demonstrations(), _History(), 0
        self.first, self.elapsed_before = 0, 0.0
        self.saved = {"env_id": run["env_id"], "algo": IMITATION,
                      "method": f"{IMITATION}+dagger" if params["dagger_rounds"] else IMITATION,
                      "seed": seed, "env_kwargs": params.get("env_kwargs", {}),
                      "torch_threads": run["torch_threads"],
                      "eval_episodes": run["eval_episodes"], "hyperparams": yaml_ready(params),
                      "versions": library_versions(), "numerics": numerics_record()}

    def fit(self, round_: int, new: Demonstrations, records: list[EpisodeRecord]) -> None:
        """Add a round's labelled steps and fit the learner on all the data."""
        if round_ == 0:
            self.saved["demonstration_success"] = float(np.mean([r.success for r in records]))
        self.data.merge(new)
        if round_ == 0 and hasattr(self.learner.extractor, "standardise"):
            self.learner.extractor.standardise(self.data.tensors())  # frozen from here on
        self.steps += sum(r.steps for r in records)
        self.learner.fit(self.data, self.optimizer, self.params, self.rng)

    def fine_tune(self, make_env: Callable[[], gym.Env], start: float,
                  resumed: dict[str, Any] | None) -> None:
        """Fine-tune the clone after the last round (:func:`~.finetune.fine_tune`), evaluated
        after each stage as a round is and checkpointed after each (``resumed``: the
        checkpoint's fine-tuning state to continue from); the learner's model becomes the
        fine-tuned one."""
        params, seed, episodes = self.params, self.run["seed"], self.run["eval_episodes"]

        def after(tuned: Any, done: int) -> None:
            evaluation = run_episodes(tuned, make_env, episodes, seed + EVALUATION_SEED,
                                      progress=False)
            self.history.add(self.steps + done, evaluation, time.perf_counter() - start)
            self.history.write(self.out)

        def save(tuning: dict[str, Any]) -> None:
            write_checkpoint(self.out, {**self.state(params["dagger_rounds"],
                                                     time.perf_counter() - start),
                                        "finetune": tuning})

        self.learner.model, expert_steps = fine_tune(
            self.learner.model, self.run["env_id"], params, seed, after, FINETUNE_EVALUATIONS,
            save, resumed)
        self.steps += params["finetune_steps"] + expert_steps

    def state(self, round_: int, elapsed: float) -> dict[str, Any]:
        """The checkpoint after ``round_``."""
        return {"format": FORMAT, "kind": IMITATION, "versions": library_versions(),
                "run": self.run, "round": round_, "actor": self.actor.state_dict(),
                "optimizer": self.optimizer.state_dict(), "rng": self.rng.bit_generator.state,
                "data": self.data, "history": self.history, "steps": self.steps,
                "saved": self.saved, "elapsed": elapsed, "random": random_states()}

    def restore(self, state: dict[str, Any]) -> None:
        """Continue after the round of ``state``; the evaluation files are rewritten from it,
        so the records of a round redone now are not there twice."""
        self.actor.load_state_dict(state["actor"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.rng.bit_generator.state = state["rng"]
        self.data, self.history, self.steps = state["data"], state["history"], state["steps"]
        self.saved, self.first = state["saved"], state["round"] + 1
        self.elapsed_before = state["elapsed"]
        self.history.write(self.out)
        set_random_states(state["random"])
