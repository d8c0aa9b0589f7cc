"""``purl-gym plan``, ``purl-gym bench planner`` and ``purl-gym figures``."""

from __future__ import annotations

import json
import sys
import types

import pytest

from purl_gym.cli import main
from purl_gym.scenarios import get_scenario
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve


def run_json(capsys: pytest.CaptureFixture, *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def fig11_identity_iterations() -> int:
    """The gradient method's iteration count on Fig. 11 with W = I, from the library: the
    commands report the solver's count (tests/test_planner.py pins it to the spec's table)."""
    s = get_scenario("fig11")
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          weights="identity", lift_limits=False)
    return solve(problem, "gradient").iterations


def test_plan_defaults_are_fig11_with_the_mobility_weights(capsys):
    out = run_json(capsys, "plan")
    for key in ("platform", "arm", "converged", "iterations", "cost"):
        assert key in out
    assert out["converged"] is True
    assert out["platform"] == pytest.approx([0.055, -0.572, 0.943, 45.31], abs=5e-3)
    assert out["arm"][:3] == pytest.approx([3.31, 33.87, 87.07], abs=5e-3)
    assert out["weights_m"] == pytest.approx([0.345, 0.331, 1.06, 1.0], abs=5e-3)


def test_plan_with_explicit_weights_reproduces_the_spec(capsys):
    out = run_json(capsys, "plan", "--weights=1,1,1,1", "--no-lift-limits")
    assert out["iterations"] == fig11_identity_iterations()
    assert out["platform"] == pytest.approx([-0.198, -0.558, 0.876, 41.72], abs=5e-3)
    assert out["cost"] == pytest.approx(1.5805, abs=5e-5)
    for solver in ("fast", "scipy"):
        other = run_json(capsys, "plan", "--weights=1,1,1,1", "--no-lift-limits", "--solver", solver)
        assert other["platform"] == pytest.approx(out["platform"], abs=1e-5)
        assert other["arm"] == pytest.approx(out["arm"], abs=1e-4)


def test_plan_reference_arm_and_purl2(capsys):
    tomm = run_json(capsys, "plan", "--weights=0.38881,0.25693,3.53335,1.00692", "--no-lift-limits",
                    "--reference-arm=0,45,90")
    assert tomm["platform"] == pytest.approx([-0.077, -0.421, 1.186, 50.30], abs=5e-3)
    exp1 = run_json(capsys, "plan", "--geometry", "purl2", "--platform=0.8135,1.1106,1.1695,70.111",
                    "--arm=18,60,90,0,0", "--goal=1,1.5,0.5", "--solver", "fast")
    assert exp1["planned_joints"] == 5 and exp1["converged"]
    assert exp1["platform"] == pytest.approx([0.952, 1.210, 0.599, 66.35], abs=5e-3)
    assert exp1["lift_violation"] == pytest.approx(1e-3, abs=2e-4)


def test_plan_prints_a_readable_report(capsys):
    assert main(["plan", "--weights=1,1,1,1", "--no-lift-limits"]) == 0
    out = capsys.readouterr().out
    assert "platform  (-0.1977, -0.5577, 0.8761, 41.72 deg)" in out
    assert f"{fig11_identity_iterations()} iterations" in out and "converged True" in out


@pytest.mark.parametrize("argv, message", [
    (["--goal=1,1,nan"], "finite"),
    (["--goal=1,0.5,9"], "cannot be reached"),
    (["--geometry", "purl2", "--arm=18,200,90"], "outside the joint limits"),
    (["--weights=1,-1,1,1"], "weights"),
])
def test_plan_bad_input_is_a_clear_error(capsys, argv, message):
    assert main(["plan", *argv]) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["--arm=1,2"], ["--platform=1,2,x,4"], ["--solver", "newton"]])
def test_plan_malformed_arguments_exit_2(argv):
    with pytest.raises(SystemExit) as info:
        main(["plan", *argv])
    assert info.value.code == 2


def test_bench_planner_one_run(capsys):
    out = run_json(capsys, "bench", "planner", "--repeat", "1")
    assert set(out["problems"]) == {"fig11", "exp1"}
    for rows in out["problems"].values():
        assert set(rows) == {"gradient", "fast", "scipy", "minimize L-BFGS-B", "minimize BFGS"}
        for row in rows.values():
            assert row["max_deviation_deg"] < 1e-3  # every solver lands on the same optimum
            assert row["gradient_norm"] < 1e-6
            assert row["median_ms"] > 0
        assert rows["fast"]["time_vs_fast"] == 1.0
    assert out["problems"]["fig11"]["gradient"]["iterations"] == fig11_identity_iterations()
    assert set(out["target_met"]) == set(out["speedups"])
    assert set(out["feedback_planner_ms_per_action"]) == {"PurlReach-v0", "PurlNavigate-v0",
                                                          "PurlCarry-v0", "PurlPickAndPlace-v0"}
    assert all(ms > 0 for ms in out["feedback_planner_ms_per_action"].values())
    assert out["feedback_planner_episode_ms_per_action"].keys() == \
        out["feedback_planner_ms_per_action"].keys()
    corridor = out["corridor_tests"]
    assert corridor["agree"] and corridor["calls"] > 1000 and corridor["speedup"] > 0


def test_figures_writes_pngs(tmp_path, capsys, monkeypatch):
    import purl_gym.commands.figures as command

    monkeypatch.setattr(command, "PROVIDERS", ("purl_gym_agents.papers.figures",))  # the others test theirs
    out = run_json(capsys, "figures", "--out", str(tmp_path))
    paths = out["written"]["purl_gym_agents.papers.figures"]
    assert len(paths) == 5
    for path in paths:
        with open(path, "rb") as f:
            assert f.read(8) == b"\x89PNG\r\n\x1a\n"


def test_figures_isolates_a_failing_provider(tmp_path, capsys, monkeypatch):
    import purl_gym.commands.figures as command

    good = types.ModuleType("fake_good_provider")

    def make_figures(out_dir):
        path = out_dir / "tiny.png"
        path.write_bytes(b"\x89PNG\r\n\x1a\n")
        return [path]

    good.make_figures = make_figures
    monkeypatch.setitem(sys.modules, "fake_good_provider", good)
    monkeypatch.setattr(command, "PROVIDERS", ("no_such_provider_module", "fake_good_provider"))
    out = run_json(capsys, "figures", "--out", str(tmp_path))
    assert out["written"] == {"fake_good_provider": [str(tmp_path / "tiny.png")]}
    assert "no_such_provider_module" in out["errors"]
    monkeypatch.setattr(command, "PROVIDERS", ("no_such_provider_module",))
    assert main(["figures", "--out", str(tmp_path)]) == 2
