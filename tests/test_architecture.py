"""The architecture's contracts (pyproject's ``[tool.importlinter]``) hold, and catch a break.

docs/architecture.md explains the layers; here import-linter checks them on the source tree,
and once more on a copy with one upward import added, which must fail.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PACKAGES = {"purl_gym": "purl_gym", "agents": "purl_gym_agents"}  # folder -> import name


def _lint(root: Path) -> subprocess.CompletedProcess:
    """``lint-imports`` on the packages laid out under ``root`` (their import names)."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    code = "import sys; from importlinter.cli import lint_imports_command; sys.exit(lint_imports_command())"
    return subprocess.run([sys.executable, "-c", code, "--no-cache"], cwd=root, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture
def source_copy(tmp_path: Path) -> Path:
    for folder, name in PACKAGES.items():
        shutil.copytree(REPO / folder, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.yml"))
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_contracts_hold(source_copy: Path) -> None:
    result = _lint(source_copy)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "0 broken" in result.stdout


@pytest.mark.parametrize(("module", "line", "contract"), [
    ("purl_gym/sim.py", "import purl_gym.envs", "Dependencies point only downward"),
    ("purl_gym/tasks/reach.py", "import pybullet", "Only the simulation module imports PyBullet"),
    ("purl_gym_agents/common/rollout.py", "import purl_gym.commands.evaluate",
     "Dependencies point only downward"),
    ("purl_gym_agents/control/planner.py", "import purl_gym_agents.learning.train",
     "Inside purl_gym_agents, dependencies point only downward"),
])
def test_a_breaking_import_is_caught(source_copy: Path, module: str, line: str, contract: str) -> None:
    path = source_copy / module
    path.write_text(path.read_text() + f"\n{line}  # breaks the architecture\n")
    result = _lint(source_copy)
    assert result.returncode != 0
    assert f"{contract} BROKEN" in result.stdout, result.stdout
