"""The benchmark's disturbance axis as one table: success without and with each disturbance,
per task, world and policy, generated from benchmark runs.

:func:`summary_of` collects the cells of benchmark reports (``benchmark.json``, written by
``purl-gym benchmark --disturbance ...``) with the commands, commits and wall times that made
them; :data:`ROBUSTNESS_FILE` holds that summary. :func:`robustness_table` makes the table
from it, which :func:`render_robustness` writes between :data:`TABLE_MARKERS` in a page
(docs/robustness.md and the README), so pages and file cannot disagree:
``purl-gym results robustness --check`` and the tests check it.

A column per policy of :data:`POLICY_COLUMNS`: ``planner``, ``feedback-planner``,
``pretrained`` (the shipped planner-free learner, ``pretrained:ID[/WORLD]``),
``planner-residual`` (the shipped residual learner, which runs the planner,
``planner-residual:ID[/WORLD]``), each shipped model shown in the world it was trained in only,
and ``random``; ``-`` where a cell was not run.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from purl_gym.envs.disturbances import DISTURBANCES
from purl_gym_agents.experiments.benchmark import REPORT_FILE
from purl_gym_agents.experiments.results import replace_block
from purl_gym_agents.loading.pretrained import DEFAULT_WORLD, SHIPPED_KINDS

__all__ = ["PAGES", "POLICY_COLUMNS", "ROBUSTNESS_FILE", "TABLE_MARKERS", "load_report",
           "render_robustness", "robustness_table", "summary_of"]

ROBUSTNESS_FILE = Path("results/robustness.json")
"""The summary file, from the repository root."""
PAGES = (Path("docs/robustness.md"), Path("README.md"))
"""The pages that show the table."""
TABLE_MARKERS = ("<!-- robustness table: generated from results/robustness.json -->",
                 "<!-- end of robustness table -->")
POLICY_COLUMNS = ("planner", "feedback-planner", *SHIPPED_KINDS, "random")
"""The table's policy columns, in order."""


def load_report(path: str | Path) -> dict[str, Any]:
    """The report of a benchmark run: its ``benchmark.json``, or the file itself.

    Raises
    ------
    ValueError
        If there is no such report, or it has no disturbance events (a benchmark report from
        before they were recorded).
    """
    path = Path(path)
    file = path / REPORT_FILE if path.is_dir() else path
    if not file.is_file():
        raise ValueError(f"--from: no benchmark report {file} (purl-gym benchmark --out DIR "
                         f"writes DIR/{REPORT_FILE})")
    report = json.loads(file.read_text())
    if not all("disturbance_events" in cell for cell in report.get("results", [None])):
        raise ValueError(f"--from: {file} is no benchmark report with disturbance events")
    return report


def _skipped(events: Sequence[Sequence[dict[str, Any]]]) -> int:
    """Episodes in which the cell's disturbance did not happen (skipped, or never reached)."""
    return sum(1 for episode in events if not episode or any(e.get("skipped") for e in episode))


def summary_of(reports: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The summary of benchmark ``reports``: each run's command, commit, seed, episodes and
    wall time, and every cell's success with its interval, physics failures and the episodes
    whose disturbance did not happen (``skipped``).

    Raises
    ------
    ValueError
        If a cell (env, world, policy, disturbance) is in more than one report.
    """
    runs, cells, seen = [], [], set()
    for report in reports:
        runs.append({key: report.get(key) for key in
                     ("command", "commit", "seed", "episodes", "wall_time_s")})
        for r in report["results"]:
            key = (r["env"], r["base_model"], r["policy"], r["disturbance"])
            if key in seen:
                raise ValueError(f"--from: the cell {key} is in more than one benchmark report")
            seen.add(key)
            cells.append({"env": r["env"], "base_model": r["base_model"], "policy": r["policy"],
                          "disturbance": r["disturbance"], "episodes": r["episodes"],
                          "success_rate": r["success_rate"], "success_ci95": r["success_ci95"],
                          "physics_failures": r["physics_failures"],
                          "skipped": _skipped(r["disturbance_events"]) if r["disturbance"] else 0})
    return {"runs": runs, "cells": cells}


def column_of(policy: str) -> tuple[str, str | None]:
    """The table column of a policy spec, and the world a shipped learner was trained in."""
    kind, _, rest = policy.partition(":")
    if kind in SHIPPED_KINDS:
        return kind, rest.partition("/")[2] or DEFAULT_WORLD
    return policy, None


def _text(cell: dict[str, Any]) -> str:
    lo, hi = cell["success_ci95"]
    text = f"{100 * cell['success_rate']:.0f} % ({100 * lo:.0f}-{100 * hi:.0f})"
    if cell["skipped"]:
        text += f", {cell['skipped']} without"
    if cell["physics_failures"]:
        text += f", {cell['physics_failures']} failed"
    return text


def _rows(cells: Sequence[dict[str, Any]]) -> list[str]:
    """A row per (env, world, disturbance), undisturbed first, the disturbances in order."""
    table: dict[tuple[str, str, str], dict[str, str]] = {}
    for cell in cells:
        column, world = column_of(cell["policy"])
        if column in POLICY_COLUMNS and world in (None, cell["base_model"]):
            key = (cell["env"], cell["base_model"], cell["disturbance"])
            table.setdefault(key, {})[column] = _text(cell)
    order = ("", *DISTURBANCES)
    envs = list(dict.fromkeys(cell["env"] for cell in cells))
    keys = sorted(table, key=lambda k: (envs.index(k[0]), k[1] != "kinematic", order.index(k[2])))
    return [f"| `{env}` | {world} | {disturbance or 'none'} | "
            + " | ".join(table[env, world, disturbance].get(c, "-") for c in POLICY_COLUMNS) + " |"
            for env, world, disturbance in keys]


def robustness_table(summary: dict[str, Any]) -> str:
    """The Markdown table of a summary, with the episodes behind it and the commands that
    made it."""
    runs = summary["runs"]
    episodes = sorted({(r["episodes"], r["seed"]) for r in runs})
    commits = sorted({(r["commit"] or "unknown")[:7] for r in runs})
    lines = ["Success at the end of the episode with its 95 % Wilson interval, "
             + "; ".join(f"{n} episodes per cell (seeds {s}-{s + n - 1})" for n, s in episodes)
             + f", commit {', '.join(commits)}; \"k without\": episodes in which the "
             "disturbance did not happen (`skipped` in `info`), \"k failed\": physics failures; "
             "`-`: not run.", "",
             "| env | world | disturbance | " + " | ".join(POLICY_COLUMNS) + " |",
             "|---|---|---|" + "---|" * len(POLICY_COLUMNS),
             *_rows(summary["cells"]), "",
             f"Made by (wall time {sum(r['wall_time_s'] or 0.0 for r in runs) / 60:.0f} min "
             "together), then `purl-gym results robustness --from DIR... --write`:", "",
             "```text", *(r["command"] for r in runs), "```"]
    return "\n".join(lines)


def render_robustness(page: str, summary: dict[str, Any]) -> str:
    """``page`` with the text between :data:`TABLE_MARKERS` replaced by the table."""
    return replace_block(page, TABLE_MARKERS, robustness_table(summary))
