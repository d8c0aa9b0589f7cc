"""The algorithm registry is the one place that names an algorithm, and what it says holds."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from purl_gym_agents.learning.registry import ALGORITHMS, IMITATION, OFF_POLICY, TRAINED, algorithm

REPO = Path(__file__).resolve().parents[1]
REGISTRY = REPO / "agents" / "learning" / "registry.py"


def _name_literals(path: Path) -> list[str]:
    """``file:line 'name'`` of every string constant of ``path`` that is an algorithm's name."""
    tree = ast.parse(path.read_text())
    return [f"{path}:{node.lineno} {node.value!r}" for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and node.value in ALGORITHMS]


def test_an_algorithm_is_named_in_the_registry_alone() -> None:
    sources = [p for folder in ("agents", "purl_gym") for p in sorted((REPO / folder).rglob("*.py"))
               if p != REGISTRY]
    assert len(sources) > 100
    assert [hit for p in sources for hit in _name_literals(p)] == []


def test_the_check_sees_a_name_written_elsewhere(tmp_path: Path) -> None:
    stray = tmp_path / "stray.py"
    stray.write_text(f"ALGO = {next(iter(ALGORITHMS))!r}\n")
    assert len(_name_literals(stray)) == 1


def test_every_algorithm_has_its_file_and_class() -> None:
    for name, spec in ALGORITHMS.items():
        assert (REPO / "agents" / "hyperparams" / spec.hyperparams).is_file(), name
        assert hasattr(spec.model_class(), "load"), name
    assert IMITATION not in TRAINED and set(OFF_POLICY) < set(TRAINED)
    with pytest.raises(ValueError, match="unknown algorithm 'a2c'"):
        algorithm("a2c")
