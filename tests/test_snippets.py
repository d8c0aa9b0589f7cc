"""Every code block of README.md and docs/ runs on its own, as a reader would copy it.

* A ```` ```python ```` block runs alone in a fresh interpreter, unless the line before it is
  ``<!-- not-runnable: REASON -->``.
* A shell block (```` ```bash ````, ```` ```sh ````) runs alone in ``bash -euo pipefail``
  when the line before it is ``<!-- runnable -->`` (``<!-- runnable: zoo -->``: only where
  rl_zoo3 is installed, under the ``zoo`` marker); every other shell block says why it is not
  run, ``<!-- not-runnable: REASON -->``.
* Any other block (```` ```text ````, ```` ```yaml ```` ...) is shown, not run.

Each block runs in an empty temporary directory with ``OMP_NUM_THREADS=1``, the interpreter's
``bin/`` first on ``PATH`` and a timeout of :data:`TIMEOUT` seconds.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import pathlib
import re
import subprocess
import sys
import textwrap

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
TIMEOUT = 240
"""Seconds a block may run."""
SHELLS = ("bash", "sh", "shell")
_FENCE = re.compile(r"^(?P<indent>[ \t]*)```(?P<lang>[\w-]*)\s*$")
_MARKER = re.compile(r"^\s*<!--\s*(?P<kind>runnable|not-runnable)(?::\s*(?P<note>.*?))?\s*-->\s*$")


@dataclasses.dataclass(frozen=True)
class Block:
    """One fenced code block: where it is, its language, its marker and its dedented code."""

    path: str
    line: int
    lang: str
    marker: str | None
    note: str
    code: str

    @property
    def runs(self) -> bool:
        """Whether the collector runs it (see the module docstring)."""
        if self.lang == "python":
            return self.marker != "not-runnable"
        return self.lang in SHELLS and self.marker == "runnable"


def blocks_of(path: pathlib.Path, root: pathlib.Path = ROOT) -> list[Block]:
    """The fenced code blocks of a Markdown file (named relative to ``root``), with the marker
    on the line before each."""
    lines = path.read_text().splitlines()
    found, n = [], 0
    while n < len(lines):
        fence = _FENCE.match(lines[n])
        if not fence or not fence["lang"]:
            n += 1
            continue
        end = next(k for k in range(n + 1, len(lines)) if lines[k].strip() == "```")
        before = next((lines[k] for k in range(n - 1, -1, -1) if lines[k].strip()), "")
        marker = _MARKER.match(before)
        found.append(Block(str(path.relative_to(root)), n + 1, fence["lang"],
                           marker["kind"] if marker else None,
                           (marker["note"] or "") if marker else "",
                           textwrap.dedent("\n".join(lines[n + 1:end])) + "\n"))
        n = end + 1
    return found


def documents() -> list[pathlib.Path]:
    """README.md and every Markdown page under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


BLOCKS = [b for doc in documents() for b in blocks_of(doc)]


def _param(block: Block) -> object:
    marks = [pytest.mark.zoo] if block.note == "zoo" else []
    return pytest.param(block, id=f"{block.path}:{block.line}", marks=marks)


@pytest.mark.parametrize("block", [_param(b) for b in BLOCKS if b.runs])
def test_block_runs_alone(block: Block, tmp_path: pathlib.Path) -> None:
    if block.note == "zoo" and importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed (pip install 'purl-gym[zoo]')")
    bindir = str(pathlib.Path(sys.executable).parent)
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg",
           "PATH": bindir + os.pathsep + os.environ.get("PATH", "")}
    env.pop("PYTHONPATH", None)
    command = [sys.executable, "-c", block.code] if block.lang == "python" else \
        ["bash", "-euo", "pipefail", "-c", block.code]
    result = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True,
                            timeout=TIMEOUT)
    assert result.returncode == 0, \
        f"{block.path}:{block.line} failed:\n{block.code}\n{result.stdout[-3000:]}{result.stderr[-3000:]}"


def test_every_shell_block_says_whether_it_runs() -> None:
    unmarked = [f"{b.path}:{b.line}" for b in BLOCKS if b.lang in SHELLS and b.marker is None]
    assert not unmarked, f"shell blocks without <!-- runnable --> or <!-- not-runnable: ... -->: {unmarked}"
    unexplained = [f"{b.path}:{b.line}" for b in BLOCKS if b.marker == "not-runnable" and not b.note]
    assert not unexplained, f"<!-- not-runnable --> without its reason: {unexplained}"


def test_the_collector_reads_markers_indentation_and_languages(tmp_path: pathlib.Path) -> None:
    page = tmp_path / "page.md"
    page.write_text("* an item:\n\n  ```python\n  x = 1\n  ```\n\n"
                    "<!-- runnable -->\n```bash\necho hi\n```\n\n"
                    "<!-- not-runnable: too long -->\n```python\nrun_for_hours()\n```\n\n"
                    "```text\nout\n```\n")
    found = blocks_of(page, tmp_path)
    assert [(b.lang, b.marker, b.runs, b.code) for b in found] == [
        ("python", None, True, "x = 1\n"), ("bash", "runnable", True, "echo hi\n"),
        ("python", "not-runnable", False, "run_for_hours()\n"), ("text", None, False, "out\n")]
    assert found[2].note == "too long"
    assert len([b for b in BLOCKS if b.runs]) >= 7  # the collector finds the pages' blocks
