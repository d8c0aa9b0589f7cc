"""A recorded training run, run again from its own commands (``purl-gym reproduce learners``).

The record's training and evaluation command lines (:mod:`~purl_gym_agents.experiments.results`)
are run as they were recorded, each in a ``purl-gym`` process of its own, with the new output
directory, the learner that trained it and, if asked, another budget; their reports are
passed through and their JSON results compared with the record's.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

from purl_gym_agents.common.run_directory import MODEL_FILE
from purl_gym_agents.experiments.results import kernels

__all__ = ["cheapest_record", "comparison_rows", "evaluate_command", "rerun",
           "retrain_command", "run_recorded", "with_option"]


def cheapest_record(records: list[dict], env: str) -> dict:
    """The record of ``env`` with the shortest wall time (then the smallest budget), among the
    runs with pinned kernels if there are any: only those are expected to repeat elsewhere."""
    mine = [r for r in records if r["env"] == env]
    if not mine:
        known = sorted({r["env"] for r in records})
        raise ValueError(f"no recorded run of {env!r}; recorded envs: {', '.join(known)}")
    pinned = [r for r in mine if kernels(r) != "unpinned"]
    return min(pinned or mine, key=lambda r: (r["wall_time_s"], r["timesteps"]))


def with_option(tokens: list[str], name: str, value: str) -> list[str]:
    """``tokens`` with option ``name`` set to ``value`` (replaced, or appended)."""
    if name in tokens:
        i = tokens.index(name)
        return [*tokens[:i + 1], value, *tokens[i + 2:]]
    return [*tokens, name, value]


def retrain_command(record: dict, out: str, budget: int | None, overwrite: bool) -> list[str]:
    """The record's ``purl-gym train`` command as tokens, writing to ``out``, with the learner
    that trained it (``torch`` for records from before the JAX learner was the default) and,
    if given, ``budget`` steps."""
    tokens = with_option(shlex.split(record["train_command"]), "--out", out)
    tokens = with_option(tokens, "--learner", record.get("learner", "torch"))
    if budget is not None:
        tokens = with_option(tokens, "--timesteps", str(budget))
    return [*tokens, "--overwrite"] if overwrite else tokens


def evaluate_command(record: dict, out: Path) -> list[str]:
    """The record's ``purl-gym evaluate`` command as tokens, on the model written to ``out``."""
    return with_option(shlex.split(record["evaluate_command"]), "--model", str(out / MODEL_FILE))


def run_recorded(tokens: list[str]) -> dict[str, Any]:
    """Run the ``purl-gym`` command line ``tokens`` in a process of its own, its report passed
    through to stdout; its ``--json`` result.

    Raises
    ------
    ValueError
        If the command fails (with its one-line error).
    """
    done = subprocess.run([sys.executable, "-m", "purl_gym.cli", *tokens[1:], "--json"],
                          stdout=subprocess.PIPE, text=True)
    lines = done.stdout.rstrip("\n").splitlines()
    if done.returncode != 0 or not lines:
        raise ValueError(f"{shlex.join(tokens)} failed with status {done.returncode}")
    if lines[:-1]:
        print("\n".join(lines[:-1]), flush=True)
    return json.loads(lines[-1])


def comparison_rows(record: dict, ours: dict) -> list[tuple[str, str, str]]:
    """The printed comparison (what, recorded, ours) of ``record`` and the ``ours`` of
    :func:`rerun`."""
    def success(result: dict) -> str:
        lo, hi = result["success_ci95"]
        return f"{100 * result['success_rate']:.0f} % ({100 * lo:.0f}-{100 * hi:.0f})"

    return [("", "recorded", "ours"),
            ("steps", f"{record['timesteps']}", f"{ours['timesteps']}"),
            ("success", success(record), success(ours)),
            ("wall time", f"{record['wall_time_s']:.0f} s", f"{ours['wall_time_s']:.0f} s"),
            ("commit", record["commit"], "this checkout"),
            ("kernels", kernels(record), "pinned by the command line")]


def rerun(record: dict, out: Path, budget: int | None, overwrite: bool) -> dict[str, Any]:
    """Train and evaluate ``record``'s run again into ``out`` (see the module docstring);
    the ``--json`` result of ``reproduce learners`` less its printed rows."""
    train_tokens = retrain_command(record, str(out), budget, overwrite)
    print("training:  " + shlex.join(train_tokens), flush=True)
    trained = run_recorded(train_tokens)
    model = evaluate_command(record, out)
    print("evaluating: " + shlex.join(model), flush=True)
    ours = run_recorded(model)
    return {"env": record["env"], "record": record,
            "like_for_like": budget is None or budget == record["timesteps"],
            "ours": {"timesteps": trained["timesteps"], "wall_time_s": trained["wall_time_s"],
                     "success_rate": ours["success_rate"], "success_ci95": ours["success_ci95"]},
            "train_command": shlex.join(train_tokens), "evaluate_command": shlex.join(model)}
