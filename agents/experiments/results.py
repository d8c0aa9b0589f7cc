"""The published learner results: one record per training run, and the tables made from them.

``results/learners.json`` holds ``{"records": [...]}``; each record names the env and world,
the algorithm, the seed, the budget, the commit and the exact training and evaluation commands,
and the evaluation's success with its 95 % Wilson interval and the run's wall time
(:data:`RECORD_KEYS`). The learner tables of docs/learners.md are generated from the file
(:func:`learner_table`, between the markers of :data:`TABLE_MARKERS`), so page and file cannot
disagree; ``purl-gym results table --check`` and the tests check it.

Runs of one configuration (env, world, algorithm, budget) are one row: their seeds, the median
and range of their success, and each seed's success with its interval, as the RL evaluation
literature asks (Agarwal et al. 2021): one seed is one draw of a distribution. A configuration
is a published result only with enough seeds (:func:`enough_seeds`: five, or three where a run
costs :data:`LONG_RUN_S` or more); the others are listed apart, as single draws.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["LONG_RUN_S", "RECORD_KEYS", "RESULTS_FILE", "TABLE_MARKERS", "check_record", "enough_seeds",
           "kernels", "learner_table", "load_records", "render_tables", "replace_block",
           "success_difference"]

RESULTS_FILE = Path("results/learners.json")
"""The results file, from the repository root."""
RECORD_KEYS = ("env", "base_model", "algo", "seed", "timesteps", "commit", "train_command",
               "evaluate_command", "success_rate", "success_ci95", "wall_time_s")
"""Keys every record has (a public contract); records may carry more (``method``, ``note``)."""

LONG_RUN_S = 1800.0
"""A configuration whose runs take this long (median wall time, s) needs three seeds, not five."""

TABLE_MARKERS = ("<!-- learners table: generated from results/learners.json -->",
                 "<!-- end of learners table -->")


def check_record(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` if it has every key of :data:`RECORD_KEYS` with a sane value.

    Raises
    ------
    ValueError
        Naming the missing key or the bad value.
    """
    missing = [k for k in RECORD_KEYS if k not in record]
    if missing:
        raise ValueError(f"learner record {record.get('env')!r} seed {record.get('seed')!r} lacks "
                         f"{missing}")
    lo, hi = record["success_ci95"]
    if not 0.0 <= lo <= record["success_rate"] <= hi <= 1.0:
        raise ValueError(f"learner record {record['env']} seed {record['seed']}: success "
                         f"{record['success_rate']} outside its interval [{lo}, {hi}]")
    if not re.fullmatch(r"[0-9a-f]{7,40}", str(record["commit"])):
        raise ValueError(f"learner record {record['env']} seed {record['seed']}: commit "
                         f"{record['commit']!r} is not a git hash")
    return record


def load_records(path: str | Path) -> list[dict[str, Any]]:
    """The checked records of a results file."""
    data = json.loads(Path(path).read_text())
    return [check_record(r) for r in data["records"]]


def kernels(record: dict[str, Any]) -> str:
    """The CPU kernels a run trained with: ``MKL_CBWR=...`` where pinned, else ``unpinned``
    (runs from before :mod:`purl_gym_agents.common.numerics`, reproducible on their machine only)."""
    pinned = (record.get("numerics") or {}).get("MKL_CBWR")
    return f"MKL_CBWR={pinned}" if pinned else "unpinned"


def _configuration(record: dict[str, Any]) -> tuple:
    return (record["env"], record["base_model"], record.get("method", record["algo"]),
            kernels(record), record["timesteps"])


def _percent(value: float) -> str:
    return f"{100 * value:.0f} %"


def _span(values: Sequence[float], show: Callable[[float], str]) -> str:
    """``min-max`` of ``values`` as ``show`` writes them, one value where they agree."""
    lo, hi = show(min(values)), show(max(values))
    return lo if lo == hi else f"{lo}-{hi}"


def enough_seeds(runs: Sequence[dict[str, Any]]) -> bool:
    """Whether the runs of one configuration are a result: at least five seeds, or three where
    the median run takes :data:`LONG_RUN_S` or more."""
    seeds = len({r["seed"] for r in runs})
    long = float(np.median([r["wall_time_s"] for r in runs])) >= LONG_RUN_S
    return seeds >= 5 or (long and seeds >= 3)


def _rows(groups: dict[tuple, list[dict[str, Any]]]) -> list[str]:
    lines = ["| env | world | method | kernels | steps | seeds | median (min-max) | each seed: "
             "success (95 % CI) | wall time per run | commit | training command (first seed) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (env, world, method, kernel, steps), runs in groups.items():
        runs = sorted(runs, key=lambda r: r["seed"])
        rates = [r["success_rate"] for r in runs]
        each = "; ".join(f"{r['seed']}: {_percent(r['success_rate'])} "
                         f"({100 * r['success_ci95'][0]:.0f}-{100 * r['success_ci95'][1]:.0f})"
                         for r in runs)
        walls = [r["wall_time_s"] for r in runs]
        commits = ", ".join(sorted({r["commit"][:7] for r in runs}))
        budget = f"{steps:,}".replace(",", " ")
        lines.append(
            f"| {env} | {world} | {method} | {kernel} | {budget} | {len(runs)} | "
            f"{_percent(float(np.median(rates)))} ({_span(rates, _percent)}) | "
            f"{each} | {_span(walls, lambda v: f'{v:.0f} s')} | {commits} | "
            f"`{runs[0]['train_command']}` |")
    return lines


def _label(configuration: tuple) -> str:
    _, world, method, kernel, steps = configuration
    budget = f"{steps:,}".replace(",", " ")
    return f"{method} {budget} steps ({world}, {kernel})"


def _comparisons(results: dict[tuple, list[dict[str, Any]]]) -> list[str]:
    """One line per pair of results of one env: the difference of their seeds' mean success
    with its bootstrap interval (:func:`success_difference`)."""
    lines = []
    keys = list(results)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            if a[0] != b[0]:
                continue
            diff, (lo, hi) = success_difference([r["success_rate"] for r in results[a]],
                                                [r["success_rate"] for r in results[b]])
            lines.append(f"- {a[0]}: {_label(a)} minus {_label(b)}: {100 * diff:+.0f} points "
                         f"(95 % bootstrap interval over seeds {100 * lo:+.0f} to {100 * hi:+.0f})")
    return ["", "Differences between results (mean success over seeds):", "", *lines] \
        if lines else []


def learner_table(records: Iterable[dict[str, Any]]) -> str:
    """The Markdown tables: one row per configuration, its seeds and their spread; the
    configurations with :func:`enough_seeds` first, the others under a heading of their own."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for record in records:
        groups.setdefault(_configuration(record), []).append(record)
    results = {k: v for k, v in groups.items() if enough_seeds(v)}
    draws = {k: v for k, v in groups.items() if k not in results}
    lines = _rows(results) if results else ["(No configuration has enough seeds yet.)"]
    lines += _comparisons(results)
    if draws:
        lines += ["", "Runs with too few seeds to be a result (single draws of a distribution, "
                  "kept for the record):", "", *_rows(draws)]
    return "\n".join(lines)


def replace_block(page: str, markers: tuple[str, str], text: str) -> str:
    """``page`` with the text between the ``markers`` (begin, end) replaced by ``text``.

    Raises
    ------
    ValueError
        If the page has not exactly one block.
    """
    begin, end = markers
    if page.count(begin) != 1 or page.count(end) != 1:
        raise ValueError(f"the page needs exactly one {begin!r} ... {end!r} block")
    head, rest = page.split(begin)
    _, tail = rest.split(end)
    return f"{head}{begin}\n{text}\n{end}{tail}"


def render_tables(page: str, records: Sequence[dict[str, Any]]) -> str:
    """``page`` with the text between :data:`TABLE_MARKERS` replaced by the generated table."""
    return replace_block(page, TABLE_MARKERS, learner_table(records))


def success_difference(a: Sequence[float], b: Sequence[float], samples: int = 10_000,
                       seed: int = 0) -> tuple[float, tuple[float, float]]:
    """Mean success of the seeds ``a`` minus that of ``b``, with a 95 % percentile-bootstrap
    interval (seeds resampled within each method)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.size < 2 or b.size < 2:
        raise ValueError("an interval on a difference needs at least two seeds per method")
    rng = np.random.default_rng(seed)
    diffs = (rng.choice(a, (samples, a.size)).mean(1) - rng.choice(b, (samples, b.size)).mean(1))
    lo, hi = np.percentile(diffs, [2.5, 97.5])
    return float(a.mean() - b.mean()), (float(lo), float(hi))
