"""Several training seeds from one call: ``purl-gym train --seeds 0,1,2``.

Each seed is one :func:`purl_gym_agents.train.train` run in its own worker (a spawned process,
or a Ray task on a cluster: :mod:`purl_gym_agents.executors`), written to
``OUT/seed-S/`` exactly as ``purl-gym train --seed S --out OUT/seed-S`` would write it, so a
seed's run is the same whichever way it was started. ``OUT/seeds.json`` names the seeds and the
arguments when the runs start and their results (one row per seed, and the spread of the
success rates) when all have ended.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from purl_gym_agents.executors import check_backend, run_jobs
from purl_gym_agents.train import TrainResult, empty_run_directory

__all__ = ["SEEDS_FILE", "seed_directory", "summary_table", "train_seeds"]

SEEDS_FILE = "seeds.json"


def seed_directory(out: str | Path, seed: int) -> Path:
    """The run directory of ``seed`` inside a multi-seed directory ``out``."""
    return Path(out) / f"seed-{seed}"


def _train_one(arguments: dict[str, Any]) -> dict[str, Any]:
    """Worker: one seed's run (a top-level, picklable call)."""
    from purl_gym_agents.train import train

    return asdict(train(**arguments))


def train_seeds(env_id: str, algo: str, out_dir: str | Path, seeds: list[int],
                executor: str = "process", workers: int | None = None,
                address: str | None = None, progress: bool = True,
                **arguments: Any) -> list[TrainResult]:
    """Train ``seeds`` side by side, each as :func:`~purl_gym_agents.train.train` would alone.

    Parameters
    ----------
    out_dir
        Missing or empty; seed ``S`` writes ``out_dir/seed-S``.
    executor, workers, address
        Where the runs go (``backend``, ``workers`` and ``address`` of
        :func:`purl_gym_agents.executors.run_jobs`); ``workers`` defaults to one per seed, at
        most the CPUs of this machine.
    arguments
        Any further keyword arguments of :func:`~purl_gym_agents.train.train` (``timesteps``,
        ``hyperparams``, ...), the same for every seed.

    Raises
    ------
    ValueError
        On no seeds, a repeated seed, or as :func:`~purl_gym_agents.executors.check_backend`.
    FileExistsError
        If ``out_dir`` is not empty.
    """
    import os

    from tqdm.auto import tqdm

    if not seeds or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct and at least one, got {seeds}")
    workers = workers or min(len(seeds), os.cpu_count() or 1)
    check_backend(executor, workers, address)
    out = empty_run_directory(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    shared = {"env_id": env_id, "algo": algo, **arguments, "progress": False}
    manifest = {"env_id": env_id, "algo": algo, "seeds": seeds, "executor": executor,
                "arguments": {k: v for k, v in arguments.items() if k != "hyperparams"}}
    (out / SEEDS_FILE).write_text(json.dumps(manifest, indent=2, default=str))
    jobs = [({**shared, "seed": s, "out_dir": str(seed_directory(out, s))},) for s in seeds]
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
    (out / SEEDS_FILE).write_text(json.dumps(manifest, indent=2, default=str))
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
