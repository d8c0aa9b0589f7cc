"""Several training seeds from one call: ``purl-gym train --seeds 0,1,2``.

Each seed is one :func:`purl_gym_agents.learning.train.run_training` run in its own worker (a
spawned process, or a Ray task on a cluster: :mod:`purl_gym_agents.common.executors`), written to
``OUT/seed-S/`` exactly as ``purl-gym train --seed S --out OUT/seed-S`` would write it, so a
seed's run is the same whichever way it was started. ``OUT/seeds.json`` names the seeds and the
arguments when the runs start and their results (one row per seed, and the spread of the
success rates) when all have ended.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from purl_gym.files import write_text
from purl_gym_agents.common.executors import check_executor, run_jobs
from purl_gym_agents.common.run_directory import (
    SEEDS_FILE,
    TrainResult,
    empty_run_directory,
    seed_directory,
)
from purl_gym_agents.learning.train import TrainingPlan, run_training

__all__ = ["summary_table", "train_seeds"]


def _train_one(plan: TrainingPlan, out_dir: str) -> dict[str, Any]:
    """Worker: one seed's run (a top-level, picklable call)."""
    return asdict(run_training(plan, out_dir))


def _manifest(plan: TrainingPlan, seeds: list[int], executor: str) -> dict[str, Any]:
    """What ``seeds.json`` says before the runs start: the seeds and the shared arguments."""
    arguments = {"timesteps": plan.timesteps, "her": plan.her, "n_envs": plan.n_envs,
                 "torch_threads": plan.torch_threads, "eval_freq": plan.eval_freq,
                 "eval_episodes": plan.eval_episodes, "vec_env": plan.vec_env,
                 "demonstrations": plan.demonstrations, "backend": plan.learner}
    return {"env_id": plan.env_id, "algo": plan.algo, "seeds": seeds, "executor": executor,
            "arguments": arguments}


def train_seeds(plan: TrainingPlan, out_dir: str | Path, seeds: list[int],
                executor: str = "process", workers: int | None = None,
                address: str | None = None, progress: bool = True) -> list[TrainResult]:
    """Train ``plan`` for each of ``seeds`` side by side, each as
    :func:`~purl_gym_agents.learning.train.run_training` would alone.

    Parameters
    ----------
    plan
        The run (:func:`~purl_gym_agents.learning.train.plan_training`); its own seed is
        replaced by each of ``seeds``.
    out_dir
        Missing or empty; seed ``S`` writes ``out_dir/seed-S``.
    executor, workers, address
        Where the runs go (:func:`purl_gym_agents.common.executors.run_jobs`); ``workers``
        defaults to one per seed, at most the CPUs of this machine.

    Raises
    ------
    ValueError
        On no seeds, a repeated seed, or as
        :func:`~purl_gym_agents.common.executors.check_executor`.
    FileExistsError
        If ``out_dir`` is not empty.
    """
    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct and at least one, got {seeds}")
    workers = workers or min(len(seeds), os.cpu_count() or 1)
    check_executor(executor, workers, address)
    out = empty_run_directory(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest = _manifest(plan, seeds, executor)
    write_text(out / SEEDS_FILE, json.dumps(manifest, indent=2, default=str))
    jobs = [(plan.for_seed(s), str(seed_directory(out, s))) for s in seeds]
    results: list[TrainResult | None] = [None] * len(seeds)
    with tqdm(total=len(seeds), desc="seeds", unit="run", disable=not progress) as bar:
        for i, row in run_jobs(_train_one, jobs, executor, workers, address):
            results[i] = TrainResult(**row)
            bar.update(1)
    done = [r for r in results if r is not None]
    rates = [r.success_rate for r in done]
    manifest["runs"] = [asdict(r) for r in done]
    manifest["success"] = {"median": float(np.median(rates)), "min": min(rates),
                           "max": max(rates)}
    write_text(out / SEEDS_FILE, json.dumps(manifest, indent=2, default=str))
    return done


def summary_table(results: list[TrainResult]) -> str:
    """One Markdown row per seed (success, steps, wall time, model) and the spread."""
    rows = ["| seed | success | steps | wall time | model |", "|---|---|---|---|---|"]
    rows += [f"| {r.seed} | {r.success_rate:.0%} over {r.eval_episodes} | {r.timesteps} | "
             f"{r.wall_time_s:.0f} s | {r.model_path} |" for r in results]
    rates = [r.success_rate for r in results]
    rows.append(f"\nsuccess over {len(rates)} seeds: median {np.median(rates):.0%} "
                f"(min {min(rates):.0%}, max {max(rates):.0%})")
    return "\n".join(rows)
