"""The journal of a benchmark: what a killed run had finished, so that ``--resume`` reruns
only the rest.

A benchmark's output directory holds ``journal/``: ``arguments.json``, the arguments that
decide the results (written before any episode runs), and one ``chunk-*.json`` per finished
chunk of episodes, with its cell and its episode records, written atomically as each chunk
finishes (:func:`purl_gym.files.write_text`): a kill at any point leaves whole entries only.
Resuming reads the entries back, refuses other arguments (naming them) and runs only the
episodes no entry holds. The journal stays after the run: ``--resume`` of a finished run
finds it complete.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import astuple
from pathlib import Path
from typing import Any

from purl_gym.files import write_text

__all__ = ["ARGUMENTS_FILE", "JOURNAL_DIR", "Journal", "check_same_arguments", "pending_chunks",
           "stored_arguments"]

JOURNAL_DIR = "journal"
"""The journal's directory inside a benchmark's output directory."""
ARGUMENTS_FILE = "arguments.json"
"""The arguments of the run, by command-line option, in the journal's directory."""


def stored_arguments(out: str | Path) -> dict[str, Any]:
    """The arguments of the benchmark run in ``out``, by command-line option.

    Raises
    ------
    ValueError
        If ``out`` holds no journal, so there is no run to resume there.
    """
    path = Path(out) / JOURNAL_DIR / ARGUMENTS_FILE
    if not path.is_file():
        raise ValueError(f"--resume {out}: no benchmark to resume there ({path} is missing); "
                         "start one with --out")
    return json.loads(path.read_text())


def check_same_arguments(stored: dict[str, Any], given: dict[str, Any], run: str) -> None:
    """Refuse ``given`` arguments that differ from the ``stored`` ones of ``run`` (the words
    that name it in the error), naming each option with both values.

    Raises
    ------
    ValueError
        If any option differs.
    """
    differ = [f"{option} {_shown(stored.get(option))} (given {_shown(value)})"
              for option, value in given.items() if stored.get(option) != value]
    if differ:
        raise ValueError(f"{run} was started with "
                         f"{'; '.join(differ)}; resume it with its own arguments, or start "
                         "another run")


def _shown(value: Any) -> str:
    """An option's value as it is typed on the command line."""
    if isinstance(value, list):
        return ",".join(map(str, value)) or "(none)"
    return str(value)


class Journal:
    """The finished chunks of a benchmark run in ``out`` (see the module docstring).

    Parameters
    ----------
    out
        The run's output directory.
    arguments
        The arguments that decide the results, by command-line option (JSON values).
    resume
        Continue the run in ``out``: its stored arguments must equal ``arguments``. Without
        it, ``out`` is a new run's (empty) directory and the arguments are stored.

    Raises
    ------
    ValueError
        On ``resume``, if ``out`` holds no journal or its arguments differ.
    """

    def __init__(self, out: str | Path, arguments: dict[str, Any], resume: bool) -> None:
        self.directory = Path(out) / JOURNAL_DIR
        if resume:
            check_same_arguments(stored_arguments(out), arguments, f"--resume {out}: the run there")
        else:
            self.directory.mkdir(parents=True, exist_ok=True)
            write_text(self.directory / ARGUMENTS_FILE, json.dumps(arguments, indent=2))

    def records(self) -> dict[tuple, dict[int, dict[str, Any]]]:
        """The episode records of the finished chunks: cell (as a tuple of its fields) ->
        episode index -> record."""
        done: dict[tuple, dict[int, dict[str, Any]]] = {}
        for path in sorted(self.directory.glob("chunk-*.json")):
            entry = json.loads(path.read_text())
            rows = done.setdefault(tuple(entry["cell"]), {})
            rows.update((row["episode"], row) for row in entry["records"])
        return done

    def record(self, cell: Any, rows: Sequence[dict[str, Any]]) -> None:
        """Store the records of one finished chunk of ``cell`` (a dataclass)."""
        key = json.dumps([astuple(cell), [row["episode"] for row in rows]])
        name = f"chunk-{hashlib.sha256(key.encode()).hexdigest()[:16]}.json"
        write_text(self.directory / name, json.dumps({"cell": astuple(cell), "records": rows}))


def pending_chunks(jobs: Sequence[tuple[Any, list[int], int]],
                   done: dict[tuple, dict[int, dict[str, Any]]]) -> list[tuple[Any, list[int], int]]:
    """The parts of ``jobs`` (cell, seeds, first episode) whose episodes ``done`` lacks, each
    a contiguous run of episodes (a chunk is split where a journal written with another
    chunk size holds some of its episodes)."""
    pending = []
    for cell, seeds, first in jobs:
        have = done.get(astuple(cell), {})
        run: list[int] = []
        for k, seed in enumerate(seeds):
            if first + k not in have:
                run.append(seed)
                continue
            if run:
                pending.append((cell, run, first + k - len(run)))
            run = []
        if run:
            pending.append((cell, run, first + len(seeds) - len(run)))
    return pending
