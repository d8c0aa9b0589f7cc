"""``purl-gym train --algo bc``: behaviour cloning and DAgger rounds with the planner as expert.

:func:`imitate` writes the same run directory as :func:`purl_gym_agents.train.train`::

    config.yml          the exact configuration (hyperparameters, seeds, versions, numerics)
    model.zip           the learner, an SB3 SAC model (its actor is what was fitted)
    eval/               evaluations.npz (one evaluation after each round) and wall_time.csv
    result.json         final success rate, environment steps, wall time

so ``purl-gym evaluate --model``, ``benchmark --policies``, ``results record`` and ``curves``
read it as any other run. The budget is counted in environment steps, the expert's and the
learner's together (every step yields one labelled pair).

The hyperparameters live in ``agents/hyperparams/bc.yml`` (one section per env id, keys
:data:`IMITATION_KEYS`); ``policy_kwargs`` is written as in the zoo files.
"""

from __future__ import annotations

import copy
import time
from pathlib import Path
from typing import Any

import numpy as np

from purl_gym_agents.numerics import numerics_record, pin_numerics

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
}
"""The keys of a ``bc.yml`` section, and what each sets."""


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
    missing = sorted(set(IMITATION_KEYS) - set(params) - {"policy_kwargs", "env_kwargs"})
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


def _write_evaluations(out: Path, steps: list[int], successes: list[list[bool]],
                       returns: list[list[float]], lengths: list[list[int]],
                       wall: list[float]) -> None:
    """``eval/evaluations.npz`` as SB3's ``EvalCallback`` writes it, and ``wall_time.csv``."""
    folder = out / "eval"
    folder.mkdir(parents=True, exist_ok=True)
    np.savez(folder / "evaluations.npz", timesteps=np.array(steps), results=np.array(returns),
             ep_lengths=np.array(lengths), successes=np.array(successes))
    rows = "".join(f"{s},{w:.3f}\n" for s, w in zip(steps, wall, strict=True))
    (folder / "wall_time.csv").write_text("timesteps,wall_time_s\n" + rows)


def imitate(env_id: str, out_dir: str | Path, params: dict[str, Any], seed: int = 0,
            eval_episodes: int = 20, torch_threads: int = 1, progress: bool = True) -> Any:
    """Clone the planner on ``env_id``, then run DAgger rounds; save the run under ``out_dir``.

    Round 0 labels ``demonstrations`` planner episodes (reset with ``seed + 50_000 + i``);
    each of the ``dagger_rounds`` rounds runs ``dagger_episodes`` episodes of the current
    learner (seeds ``seed, seed + 1, ...``, continuing across rounds), labels them with the
    planner and fits again on everything. After every round the learner is evaluated
    (``eval_episodes`` episodes from ``seed + 10_000``); the final model is evaluated as
    :func:`~purl_gym_agents.train.train` does (from ``seed + 20_000``).

    Returns a :class:`~purl_gym_agents.train.TrainResult` whose ``timesteps`` counts the
    environment steps of all rounds.
    """
    pin_numerics()
    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch
    import yaml
    from tqdm.auto import tqdm

    from purl_gym_agents.imitation import Demonstrations, fit_actor, label_episodes
    from purl_gym_agents.policies import load_policy
    from purl_gym_agents.rollout import run_episodes
    from purl_gym_agents.train import (
        DEMONSTRATION_SEED,
        TrainResult,
        empty_run_directory,
        evaluate_model,
        library_versions,
        yaml_ready,
    )

    params = copy.deepcopy(params)
    check_imitation_arguments(params)
    out = empty_run_directory(out_dir)
    torch.set_num_threads(torch_threads)
    env_kwargs = params.get("env_kwargs", {})
    make_env = lambda: gym.make(env_id, **env_kwargs)  # noqa: E731
    env = make_env()
    try:
        expert = load_policy("planner", env)
        model = sb3.SAC("MultiInputPolicy", env, buffer_size=1, seed=seed, device="cpu",
                        policy_kwargs=copy.deepcopy(params.get("policy_kwargs")))
    finally:
        env.close()
    out.mkdir(parents=True, exist_ok=True)
    saved = {"env_id": env_id, "algo": "bc",
             "method": "bc+dagger" if params["dagger_rounds"] else "bc", "seed": seed,
             "env_kwargs": env_kwargs,
             "torch_threads": torch_threads, "hyperparams": yaml_ready(params),
             "versions": library_versions(), "numerics": numerics_record()}
    (out / "config.yml").write_text(yaml.safe_dump(saved, sort_keys=False))
    actor = model.policy.actor
    optimizer = torch.optim.Adam(actor.parameters(), lr=params["learning_rate"])
    rng = np.random.default_rng(seed)
    data = Demonstrations()
    steps, history = 0, {"steps": [], "successes": [], "returns": [], "lengths": [], "wall": []}
    start = time.perf_counter()
    rounds = range(params["dagger_rounds"] + 1)
    for round_ in tqdm(rounds, desc="bc + dagger rounds", disable=not progress):
        if round_ == 0:
            new, records = label_episodes(expert, expert, make_env, params["demonstrations"],
                                          seed + DEMONSTRATION_SEED)
            saved["demonstration_success"] = float(np.mean([r.success for r in records]))
        else:
            first = seed + (round_ - 1) * params["dagger_episodes"]
            new, records = label_episodes(model, expert, make_env, params["dagger_episodes"],
                                          first)
        data.merge(new)
        if round_ == 0 and hasattr(actor.features_extractor, "standardise"):
            actor.features_extractor.standardise(data.tensors())  # frozen from here on
        steps += sum(r.steps for r in records)
        fit_actor(actor, optimizer, data, params["epochs"], params["batch_size"], rng)
        evaluation = run_episodes(model, make_env, eval_episodes, seed + 10_000, progress=False)
        for key, values in (("successes", [r.success for r in evaluation]),
                            ("returns", [r.episode_return for r in evaluation]),
                            ("lengths", [r.steps for r in evaluation])):
            history[key].append(values)
        history["steps"].append(steps)
        history["wall"].append(time.perf_counter() - start)
        _write_evaluations(out, history["steps"], history["successes"], history["returns"],
                           history["lengths"], history["wall"])
    wall = time.perf_counter() - start
    saved["timesteps"] = steps
    (out / "config.yml").write_text(yaml.safe_dump(saved, sort_keys=False))
    model.save(out / "model.zip")
    success = evaluate_model(out / "model.zip", env_id, eval_episodes, seed + 20_000, env_kwargs)
    result = TrainResult(env_id, "bc", seed, steps, wall, success, eval_episodes,
                         str(out / "model.zip"))
    result.save(out)
    return result
