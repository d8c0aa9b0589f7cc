"""Planners against learners on identical seeded episodes.

Every (environment, base model, policy) cell runs the same episodes: episode ``i`` is reset
with ``seed + i``. Episodes are spread over worker processes (``executor="process"``) or Ray
tasks (``executor="ray"``, optionally on a cluster at ``address``). Each worker builds its own
environment and policy from the spec strings, so nothing unpicklable crosses processes.
:func:`write_outputs` writes the JSON, CSV, Markdown and PNG outputs.
"""

from __future__ import annotations

import csv
import json
import shlex
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import astuple, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm.auto import tqdm

import purl_gym
from purl_gym.envs.disturbances import APPLIES_TO, known_names
from purl_gym.files import atomic_path, write_text
from purl_gym_agents.common.executors import EXECUTORS, RAY_CONNECT_TIMEOUT_S, check_executor, run_jobs
from purl_gym_agents.common.rollout import (
    METRICS,
    EpisodeRecord,
    format_metric,
    run_episode,
    strict_json,
    summarize,
)
from purl_gym_agents.experiments.journal import JOURNAL_DIR, Journal, pending_chunks
from purl_gym_agents.experiments.recording import head_commit
from purl_gym_agents.loading.policies import load_policy, parse_policy_spec, policy_env_kwargs

__all__ = [
    "EXECUTORS",
    "LABEL_WIDTH",
    "RAY_CONNECT_TIMEOUT_S",
    "REPORT_FILE",
    "Cell",
    "benchmark",
    "benchmark_command",
    "cell_label",
    "check_benchmark_arguments",
    "run_benchmark",
    "write_outputs",
]

BASE_MODELS = ("kinematic", "wheels")
REPORT_FILE = "benchmark.json"
"""The report of a benchmark's output directory (and the file that marks one)."""


@dataclass(frozen=True)
class Cell:
    """One (environment, base model, policy, disturbance) combination of the benchmark;
    ``disturbance`` is a name of :data:`purl_gym.envs.disturbances.DISTURBANCES`, or ``""``
    for none."""

    env_id: str
    base_model: str
    policy: str
    disturbance: str = ""


def _run_chunk(cell: Cell, seeds: Sequence[int], first_episode: int) -> list[dict[str, Any]]:
    """Worker: run the episodes with these seeds for one cell (a top-level, picklable call)."""
    import os

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import torch

    torch.set_num_threads(1)
    disturbed = {"disturbances": (cell.disturbance,)} if cell.disturbance else {}
    env = gym.make(cell.env_id, **{**policy_env_kwargs(cell.policy), "base_model": cell.base_model,
                                   **disturbed})
    try:
        policy = load_policy(cell.policy, env, seed=seeds[0] if seeds else 0)
        return [run_episode(policy, env, seed, first_episode + k).as_dict()
                for k, seed in enumerate(seeds)]
    finally:
        env.close()


def check_benchmark_arguments(env_ids: Sequence[str], policies: Sequence[str], episodes: int,
                              base_models: Sequence[str] = BASE_MODELS, workers: int = 1,
                              executor: str = "process", address: str | None = None,
                              disturbances: Sequence[str] = ()) -> None:
    """Check a benchmark's arguments before any episode runs.

    Raises
    ------
    ValueError
        On unknown ids, executors, base models, policy kinds or disturbance names, a name
        given twice (its cell would run, and be counted, twice), or a non-positive count.
    FileNotFoundError
        If a policy's model file does not exist.
    ConnectionError
        If the Ray ``address`` does not answer within :data:`RAY_CONNECT_TIMEOUT_S`.
    """
    _no_repeats({"--envs": env_ids, "--policies": policies, "--base-models": base_models,
                 "--disturbance": disturbances})
    unknown = [e for e in env_ids if e not in purl_gym.ENV_IDS]
    if unknown:
        raise ValueError(f"unknown environment ids {unknown}; expected some of {purl_gym.ENV_IDS}")
    bad = [b for b in base_models if b not in BASE_MODELS]
    if bad:
        raise ValueError(f"unknown base models {bad}; expected 'kinematic' and/or 'wheels'")
    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    for spec in policies:  # fail fast on malformed specs, before any worker starts
        parse_policy_spec(spec)
    known_names(disturbances)
    check_executor(executor, workers, address)


def _no_repeats(lists: dict[str, Sequence[str]]) -> None:
    """Refuse a name that one of ``lists`` (by its command-line option) gives twice, naming
    the option and the name."""
    for what, names in lists.items():
        twice = sorted(n for n, count in Counter(names).items() if count > 1)
        if twice:
            raise ValueError(f"{what} name {', '.join(map(repr, twice))} more than once; "
                             f"give each once (a cell runs once per env, base model, policy "
                             f"and disturbance)")


def _applying(env_id: str, disturbances: Sequence[str]) -> list[str]:
    """The names of ``disturbances`` that apply to ``env_id``'s task."""
    if not disturbances:
        return []
    env = gym.make(env_id)
    task = getattr(env.unwrapped, "task_name", None)
    env.close()
    return [d for d in disturbances if task in APPLIES_TO[d]]


def _chunks(episodes: int, seed: int, workers: int) -> list[tuple[list[int], int]]:
    size = max(1, -(-episodes // max(workers, 1)))
    return [(list(range(seed + i, seed + min(i + size, episodes))), i)
            for i in range(0, episodes, size)]


def run_benchmark(
    env_ids: Sequence[str],
    policies: Sequence[str],
    episodes: int,
    seed: int = 0,
    base_models: Sequence[str] = BASE_MODELS,
    workers: int = 1,
    executor: str = "process",
    address: str | None = None,
    progress: bool = True,
    disturbances: Sequence[str] = (),
) -> dict[Cell, list[EpisodeRecord]]:
    """Run every cell on the same seeded episodes and return the per-episode records.

    Each (environment, base model, policy) runs undisturbed and with each of
    ``disturbances`` that applies to the environment's task
    (:data:`purl_gym.envs.disturbances.APPLIES_TO`), on the same seeds: every policy meets
    the same events.

    Raises
    ------
    ValueError, FileNotFoundError, ConnectionError
        As :func:`check_benchmark_arguments`.
    """
    check_benchmark_arguments(env_ids, policies, episodes, base_models, workers, executor, address,
                              disturbances)
    return _run_cells(env_ids, policies, episodes, seed, base_models, workers, executor, address,
                      progress, disturbances)


def _run_cells(env_ids: Sequence[str], policies: Sequence[str], episodes: int, seed: int,
               base_models: Sequence[str], workers: int, executor: str, address: str | None,
               progress: bool, disturbances: Sequence[str],
               journal: Journal | None = None) -> dict[Cell, list[EpisodeRecord]]:
    """:func:`run_benchmark` on checked arguments; with a ``journal``, only the chunks it
    lacks run, and each finished chunk is recorded in it."""
    cells = [Cell(e, b, p, d) for e in env_ids for d in ("", *_applying(e, disturbances))
             for b in base_models for p in policies]
    done = journal.records() if journal else {}
    jobs = pending_chunks([(cell, seeds, first) for cell in cells for seeds, first in
                           _chunks(episodes, seed, workers)], done)
    results = {cell: list(done.get(astuple(cell), {}).values()) for cell in cells}
    bar = tqdm(total=len(cells) * episodes, initial=sum(map(len, results.values())),
               desc="benchmark episodes", unit="ep", disable=not progress)
    for i, rows in run_jobs(_run_chunk, jobs, executor, workers, address):
        if journal:
            journal.record(jobs[i][0], rows)
        results[jobs[i][0]].extend(rows)
        bar.update(len(rows))
    bar.close()
    return {cell: [EpisodeRecord(**row) for row in sorted(rows, key=lambda r: r["episode"])]
            for cell, rows in results.items()}


def _markdown(summaries: list[dict[str, Any]]) -> str:
    head = ("| env | base | policy | disturbance | success (95% CI) | success once | "
            "final error (m) | steps to success | path (m) | joint disp. | energy | ms/action |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    rows = []
    for s in summaries:
        lo, hi = (format_metric("success_ci95", bound) for bound in s["success_ci95"])
        cells = [f"{format_metric('success_rate', s['success_rate'])} ({lo}-{hi})",
                 *(format_metric(key, s[key]) for key in METRICS)]
        rows.append(f"| {s['env']} | {s['base_model']} | {s['policy']} | {s['disturbance'] or '-'} | "
                    + " | ".join(cells) + " |")
    return head + "\n".join(rows) + "\n"


LABEL_WIDTH = 34
"""Characters per line of a plot's cell labels; longer policy specs are shortened in the
middle (the full spec is in benchmark.md and benchmark.json)."""


def cell_label(cell: Cell, width: int = LABEL_WIDTH) -> str:
    """A plot label of ``cell``: id and base model, then the policy, each line at most
    ``width`` characters (a longer one keeps its start and end around an ellipsis)."""
    def fit(text: str) -> str:
        if len(text) <= width:
            return text
        keep = width - 1
        return text[: keep // 2] + "…" + text[len(text) - (keep - keep // 2):]

    policy = f"{cell.policy} + {cell.disturbance}" if cell.disturbance else cell.policy
    return f"{fit(f'{cell.env_id} ({cell.base_model})')}\n{fit(policy)}"


def _cell_axes(count: int):
    """A figure with one horizontal row per cell, tall enough for two-line labels."""
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(8.5, 1.2 + 0.55 * count))


def _save(fig: Any, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def _plots(results: dict[Cell, list[EpisodeRecord]], summaries: list[dict[str, Any]],
           out: Path) -> list[Path]:
    """Success rates (a bar per cell, its value written beside it, so 0 % shows too) and the
    distributions of path length and joint displacement, with the cells as rows."""
    import matplotlib

    matplotlib.use("Agg")

    labels = [cell_label(c) for c in results]
    rows = np.arange(len(labels))
    fig, ax = _cell_axes(len(labels))
    rates = np.array([s["success_rate"] for s in summaries])
    err = np.array([[s["success_rate"] - s["success_ci95"][0], s["success_ci95"][1] -
                     s["success_rate"]] for s in summaries]).T.clip(min=0.0)  # rounding at 0 / 1
    ax.barh(rows, rates, xerr=err, capsize=3, color="tab:blue", edgecolor="black", linewidth=0.6)
    for row, rate, hi in zip(rows, rates, rates + err[1], strict=True):
        ax.text(min(hi, 1.0) + 0.02, row, f"{100 * rate:.0f} %", va="center", fontsize=8)
    ax.set_yticks(rows, labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlim(0, 1.15)
    ax.set_xlabel("success rate (95 % Wilson CI)")
    ax.set_title("Success at the end of the episode")
    paths = [_save(fig, out / "success_rates.png")]
    for key, label in (("path_length", "platform path length (m)"),
                       ("joint_displacement_cost", "joint displacement cost (sum dq^T dq)")):
        fig, ax = _cell_axes(len(labels))
        ax.boxplot([[getattr(r, key) for r in records] for records in results.values()],
                   orientation="horizontal")
        ax.set_yticks(rows + 1, labels, fontsize=7)
        ax.invert_yaxis()
        ax.set_xlabel(label)
        ax.set_title(f"Distribution of the {label.split(' (')[0]} over episodes")
        paths.append(_save(fig, out / f"{key}.png"))
    return paths


def write_outputs(results: dict[Cell, list[EpisodeRecord]], out_dir: str | Path,
                  meta: dict[str, Any]) -> dict[str, Any]:
    """Write ``benchmark.json``, ``episodes.csv``, ``benchmark.md`` and PNG plots."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summaries = [{"env": c.env_id, "base_model": c.base_model, "policy": c.policy,
                  "disturbance": c.disturbance, **summarize(records),
                  "disturbance_events": [r.disturbances for r in records]}
                 for c, records in results.items()]
    with atomic_path(out / "episodes.csv") as tmp, open(tmp, "w", newline="") as f:
        fields = ["env", "base_model", "policy", "disturbance",
                  *EpisodeRecord.__dataclass_fields__]
        writer = csv.DictWriter(f, fieldnames=fields)
        writer.writeheader()
        for c, records in results.items():
            for r in records:  # the events as one strict JSON list per episode
                writer.writerow({"env": c.env_id, "base_model": c.base_model, "policy": c.policy,
                                 "disturbance": c.disturbance, **r.as_dict(),
                                 "disturbances": json.dumps(r.disturbances)})
    write_text(out / "benchmark.md", _markdown(summaries))
    plots = _plots(results, summaries, out)
    report = {**meta, "results": summaries,
              "files": [str(out / n) for n in (REPORT_FILE, "episodes.csv", "benchmark.md")]
              + [str(p) for p in plots]}
    write_text(out / "benchmark.json", strict_json(report, indent=2))
    return report


def benchmark_command(env_ids: Sequence[str], policies: Sequence[str], episodes: int, seed: int,
                      base_models: Sequence[str], disturbances: Sequence[str], out: str | Path
                      ) -> str:
    """The ``purl-gym benchmark`` command line that runs these cells on these episodes (the
    options that decide the results; workers and backend do not)."""
    words = ["purl-gym", "benchmark", "--envs", ",".join(env_ids), "--policies", ",".join(policies),
             "--episodes", str(episodes), "--seed", str(seed), "--base-models", ",".join(base_models)]
    if disturbances:
        words += ["--disturbance", ",".join(disturbances)]
    return shlex.join([*words, "--out", str(out)])


def _commit() -> str | None:
    """The checkout's commit, or None outside a git checkout."""
    try:
        return head_commit()
    except ValueError:
        return None


def benchmark(env_ids: Sequence[str], policies: Sequence[str], episodes: int,
              claim_out: Callable[[tuple[str, ...]], Path], seed: int = 0,
              base_models: Sequence[str] = BASE_MODELS, workers: int = 1,
              executor: str = "process", address: str | None = None,
              disturbances: Sequence[str] = (), resume: bool = False) -> dict[str, Any]:
    """``purl-gym benchmark``: check the arguments, claim the output directory (``claim_out``,
    given the names that mark an earlier benchmark, returns it empty; with ``resume``, returns
    the directory of the run to continue), run every cell, recording the finished chunks in
    the directory's :class:`~purl_gym_agents.experiments.journal.Journal`, and write the
    outputs; returns :func:`write_outputs`' report, whose ``command`` (the command line,
    :func:`benchmark_command`), ``commit`` (when the cells started; None outside a git
    checkout) and ``wall_time_s`` (of this invocation) say how it was made. With ``resume``,
    only the chunks the journal lacks run, and a finished run (its ``benchmark.json``
    written) runs nothing and returns its report as written.

    Raises
    ------
    ValueError
        As :func:`check_benchmark_arguments`; with ``resume``, if the directory holds no
        journal or its run had other arguments.
    """
    check_benchmark_arguments(env_ids, policies, episodes, base_models, workers, executor, address,
                              disturbances)
    out = claim_out((REPORT_FILE, JOURNAL_DIR))
    journal = Journal(out, {"--envs": list(env_ids), "--policies": list(policies),
                            "--episodes": episodes, "--seed": seed,
                            "--base-models": list(base_models),
                            "--disturbance": list(disturbances)}, resume)
    if resume and (out / REPORT_FILE).is_file():
        return json.loads((out / REPORT_FILE).read_text())
    start, commit = time.perf_counter(), _commit()  # the code the cells run, read before them
    results = _run_cells(env_ids, policies, episodes, seed, base_models, workers, executor,
                         address, True, disturbances, journal)
    meta = {"envs": list(env_ids), "policies": list(policies), "episodes": episodes,
            "seed": seed, "base_models": list(base_models), "backend": executor,
            "disturbances": list(disturbances),
            "command": benchmark_command(env_ids, policies, episodes, seed, base_models,
                                         disturbances, out),
            "commit": commit, "wall_time_s": time.perf_counter() - start}
    return write_outputs(results, out, meta)
