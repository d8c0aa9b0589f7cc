"""The disturbance table: made from benchmark reports, shown on its pages exactly as the
summary file says."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from purl_gym.cli import main
from purl_gym_agents.experiments.robustness import (
    PAGES,
    ROBUSTNESS_FILE,
    render_robustness,
    robustness_table,
    summary_of,
)

REPO = Path(__file__).resolve().parents[1]


def test_the_pages_show_the_summary_file():
    summary = json.loads((REPO / ROBUSTNESS_FILE).read_text())
    for page in PAGES:
        text = (REPO / page).read_text()
        assert render_robustness(text, summary) == text, "run purl-gym results robustness --write"


def _cell(policy, disturbance="", rate=1.0, events=None, env="PurlCarry-v0", base="kinematic"):
    return {"env": env, "base_model": base, "policy": policy, "disturbance": disturbance,
            "episodes": 2, "success_rate": rate, "success_ci95": [rate / 2, 1.0],
            "physics_failures": 0, "disturbance_events": events or [[], []]}


def _report(cells, command="purl-gym benchmark --envs PurlCarry-v0 ... --out r"):
    return {"command": command, "commit": "0123456789abcdef", "seed": 3, "episodes": 2,
            "wall_time_s": 120.0, "results": cells}


DROPPED = [[{"name": "cube-drop", "step": 40, "scheduled": 30, "skipped": False}],
           [{"name": "cube-drop", "step": 200, "scheduled": 50, "skipped": True}]]


def test_a_row_per_world_and_disturbance_a_column_per_policy():
    report = _report([
        _cell("random", rate=0.0), _cell("planner"), _cell("planner", "cube-drop", 0.5, DROPPED),
        _cell("pretrained:PurlCarry-v0/wheels", rate=0.5),  # trained in the other world
        _cell("pretrained:PurlCarry-v0/wheels", rate=0.5, base="wheels"),
        _cell("pretrained:PurlCarry-v0", "cube-drop", 0.0, DROPPED),
        _cell("planner-residual:PurlCarry-v0/wheels", rate=0.75, base="wheels")])
    table = robustness_table(summary_of([report]))
    rows = [line for line in table.splitlines() if line.startswith("| `")]
    assert "| planner | feedback-planner | pretrained | planner-residual | random |" in table
    assert rows == [
        "| `PurlCarry-v0` | kinematic | none | 100 % (50-100) | - | - | - | 0 % (0-100) |",
        "| `PurlCarry-v0` | kinematic | cube-drop | 50 % (25-100), 1 without | - | "
        "0 % (0-100), 1 without | - | - |",
        "| `PurlCarry-v0` | wheels | none | - | - | 50 % (25-100) | 75 % (38-100) | - |"]
    assert "2 episodes per cell (seeds 3-4), commit 0123456" in table
    assert "purl-gym benchmark --envs PurlCarry-v0 ... --out r" in table


def test_a_cell_in_two_reports_is_refused():
    with pytest.raises(ValueError, match="more than one benchmark report"):
        summary_of([_report([_cell("planner")]), _report([_cell("planner")])])


def test_write_then_check_from_benchmark_runs(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "benchmark.json").write_text(json.dumps(_report([_cell("planner")])))
    page = tmp_path / "page.md"
    page.write_text("x\n<!-- robustness table: generated from results/robustness.json -->\nold\n"
                    "<!-- end of robustness table -->\ny\n")
    file = tmp_path / "robustness.json"
    argv = ["results", "robustness", "--file", str(file), "--page", str(page)]
    assert main([*argv, "--check"]) == 2  # no summary file yet
    assert "--file: no file" in capsys.readouterr().err
    assert main([*argv, "--from", str(run), "--write"]) == 0
    assert json.loads(file.read_text())["cells"][0]["policy"] == "planner"
    assert main([*argv, "--check"]) == 0
    assert "| `PurlCarry-v0` | kinematic | none | 100 % (50-100) |" in page.read_text()
    page.write_text(page.read_text().replace("100 % (50-100)", "99 %"))
    assert main([*argv, "--check"]) == 2
    assert "differs" in capsys.readouterr().err


def test_from_a_directory_without_a_report_is_one_line(tmp_path, capsys):
    assert main(["results", "robustness", "--from", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--from: no benchmark report" in err and len(err.strip().splitlines()) == 1
