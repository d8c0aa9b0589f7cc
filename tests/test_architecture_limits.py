"""Size limits of the library code: no module over 600 lines, no function over 80 lines.

Read with ``ast`` from the source files, so a limit holds for code that is never imported in
the test run too; both packages, the command line included. Complexity has its own gate:
ruff's C901 (``pyproject.toml``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("purl_gym", "agents")
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80


def library_modules() -> list[Path]:
    """The Python files of :data:`PACKAGES`."""
    return sorted(path for package in PACKAGES for path in (ROOT / package).rglob("*.py"))


def long_functions(source: str, limit: int) -> list[tuple[str, int]]:
    """``(qualified name, lines)`` of every function in ``source`` longer than ``limit`` lines,
    counted from its ``def`` line (after decorators) to its last line, docstring included."""
    found = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            name = f"{prefix}{getattr(child, 'name', '')}"
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                length = child.end_lineno - child.lineno + 1
                if length > limit:
                    found.append((name, length))
                visit(child, f"{name}.")
            elif isinstance(child, ast.ClassDef):
                visit(child, f"{name}.")
            else:
                visit(child, prefix)

    visit(ast.parse(source), "")
    return found


def test_the_function_measure_counts_the_whole_body():
    source = "class A:\n    def f(self):\n" + "        x = 1\n" * 80 + "\ndef g():\n    pass\n"
    assert long_functions(source, 80) == [("A.f", 81)]
    assert long_functions(source, 81) == []


def test_library_modules_are_found():
    names = {path.relative_to(ROOT).as_posix() for path in library_modules()}
    assert {"purl_gym/envs/core.py", "purl_gym/cli.py", "purl_gym/commands/train.py",
            "agents/control/planner.py", "agents/learning/train.py"} <= names


@pytest.mark.parametrize("path", library_modules(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_module_and_function_sizes(path):
    source = path.read_text()
    lines = source.count("\n") + (not source.endswith("\n") and bool(source))
    assert lines <= MAX_MODULE_LINES, f"{lines} lines, limit {MAX_MODULE_LINES}"
    too_long = long_functions(source, MAX_FUNCTION_LINES)
    assert not too_long, f"functions over {MAX_FUNCTION_LINES} lines: {too_long}"
