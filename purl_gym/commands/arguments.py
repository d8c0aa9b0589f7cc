"""Argument types and checks the command modules share.

The checks run before a command's expensive part: a count that cannot be run, an output
directory that cannot be written or that holds an earlier run, fail at once with a one-line
message (``purl-gym: error: ...``) and a non-zero exit, before any episode or training step.
"""

from __future__ import annotations

import argparse
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

__all__ = ["MAX_COUNT", "SEED_LIMIT", "bounded_int", "existing_file", "name_list",
           "output_files", "positive_number", "purl_env_id", "run_directory", "seed",
           "seed_list", "unit_interval", "writable_directory"]

MAX_COUNT = 10_000_000
"""Largest count (episodes, steps, workers ...) a command accepts: beyond it a run would not
end in any sensible time, so it is refused instead of started."""


def bounded_int(low: int, high: int = MAX_COUNT) -> Callable[[str], int]:
    """An argparse ``type``: an integer in ``[low, high]``, refused with the limits named."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in [{low}, {high}], got {value}")
        return value

    parse.__name__ = "int"  # argparse names the type in its messages
    return parse


def unit_interval(text: str) -> float:
    """An argparse ``type``: a number in ``[0, 1]`` (a success rate, a fraction)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 <= value <= 1.0:  # NaN fails this too
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text}")
    return value


unit_interval.__name__ = "number"  # argparse names the type in its messages


def name_list(text: str) -> list[str]:
    """An argparse ``type``: comma-separated names (ids, policy specs, disturbances), each
    stripped of spaces; an empty list is refused."""
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise argparse.ArgumentTypeError("expected a comma-separated list")
    return items


def positive_number(text: str) -> float:
    """An argparse ``type``: a finite number above 0 (a horizon, a duration)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0.0 < value < math.inf:  # NaN fails this too
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


positive_number.__name__ = "number"


SEED_LIMIT = 2**31 - 1
"""Largest seed: episode ``i`` is reset with ``seed + i``, and numpy takes seeds below 2**32."""


def seed(text: str) -> int:
    """An argparse ``type``: a seed in ``[0, SEED_LIMIT]``."""
    return bounded_int(0, SEED_LIMIT)(text)


def seed_list(text: str) -> list[int]:
    """An argparse ``type``: distinct comma-separated seeds, e.g. ``0,1,2``."""
    seeds = [seed(part.strip()) for part in text.split(",")]
    if len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"seeds must be distinct, got {text!r}")
    return seeds


def purl_env_id(env_id: str, command: str) -> str:
    """``env_id`` if it is one of the PURL-II task ids the command can run.

    Raises
    ------
    ValueError
        On an unknown id, or ``MKMotionPattern-v0`` (a one-step bandit with no robot episode:
        no policy, rollout or dataset applies to it).
    """
    import purl_gym

    runnable = tuple(i for i in purl_gym.ENV_IDS if i.startswith("Purl"))
    if env_id in runnable:
        return env_id
    if env_id in purl_gym.ENV_IDS:
        raise ValueError(f"{command} runs the PURL-II task ids {runnable}; {env_id} is a one-step "
                         "bandit of the MK robot's motion patterns (use it through gym.make, or "
                         "purl-gym reproduce mk-tables)")
    raise ValueError(f"unknown environment id {env_id!r}; expected one of {runnable}")


def writable_directory(path: str | Path, option: str = "--out") -> Path:
    """Create ``path`` (and its parents) if missing and check a file can be written in it;
    ``option`` is the command-line option that gave ``path`` (named in the error).

    Raises
    ------
    ValueError
        If ``path`` or a folder above it is a file, or the directory cannot be written.
    """
    out = Path(path)
    for parent in (out, *out.parents):
        if parent.exists() and not parent.is_dir():
            raise ValueError(f"{option} {out}: {parent} is a file, not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as exc:
        raise ValueError(f"{option} {out} is not writable ({exc.strerror or exc})") from None
    return out


def existing_file(path: str | Path, option: str, what: str = "") -> Path:
    """``path`` if it is a file, else a one-line error naming ``option`` and the missing file.

    ``what`` says what the file is (``"a purl-gym train run has one"``), appended in brackets.

    Raises
    ------
    ValueError
        If ``path`` is not an existing file.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{option}: no file {path}" + (f" ({what})" if what else ""))
    return path


def _remove(paths: Iterable[Path]) -> None:
    for target in paths:
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        else:
            os.remove(target)


def _earlier_run(out: Path, names: list[str]) -> str:
    shown = ", ".join(sorted(names)[:4]) + (", ..." if len(names) > 4 else "")
    return f"--out {out} already holds an earlier run ({shown})"


def run_directory(path: str | Path, marker: str | tuple[str, ...],
                  overwrite: bool = False) -> Path:
    """A writable, empty directory for a run that owns all of it (train, benchmark).

    A non-empty directory is refused; with ``overwrite`` it is emptied first, but only when
    it holds an earlier run (its ``marker`` file, e.g. ``config.yml``, or one of several
    names): a directory of other files is never emptied.

    Raises
    ------
    ValueError
        As :func:`writable_directory`, or if the directory is not empty and may not be
        emptied.
    """
    out = writable_directory(path)
    names = [p.name for p in out.iterdir()]
    if not names:
        return out
    if not overwrite:
        raise ValueError(f"{_earlier_run(out, names)}; pass --overwrite to replace it, or "
                         "choose another directory")
    markers = (marker,) if isinstance(marker, str) else marker
    if not set(markers) & set(names):
        raise ValueError(f"--out {out} is not empty and holds no earlier run (no "
                         f"{' or '.join(markers)}); "
                         "--overwrite empties only a run directory: choose another directory")
    _remove(out / n for n in names)
    return out


def output_files(path: str | Path, names: Iterable[str], overwrite: bool = False) -> Path:
    """A writable directory in which the files ``names`` do not exist yet (demo).

    Other files in the directory are left alone; ``overwrite`` removes the existing
    ``names`` first.

    Raises
    ------
    ValueError
        As :func:`writable_directory`, or if one of ``names`` exists and ``overwrite`` is false.
    """
    out = writable_directory(path)
    found = [n for n in names if (out / n).exists()]
    if found and not overwrite:
        raise ValueError(f"{_earlier_run(out, found)}; pass --overwrite to replace it")
    _remove(out / n for n in found)
    return out
