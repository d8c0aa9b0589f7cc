"""``purl-gym reproduce scenarios --only exp1 exp2``: the experiments' rows against the geometry
of the two-phase scheme, and the paper's side of the report against the scenario data.

The figure rows are checked in tests/test_scenarios_reproduce.py; the experiments' numbers are
pinned there to the spec's table. Here: what must hold of any correct run, from the purl2
geometry and the differential drive alone.
"""

from __future__ import annotations

import json
import math

import pytest

from purl_gym.cli import main
from purl_gym.parameters import get_parameters
from purl_gym.scenarios import get_scenario

P = get_parameters("purl2")


@pytest.fixture(scope="module")
def report():
    import io
    from contextlib import redirect_stdout

    buffer = io.StringIO()
    with redirect_stdout(buffer):
        assert main(["reproduce", "scenarios", "--only", "exp1", "exp2", "--json"]) == 0
    lines = buffer.getvalue().strip().splitlines()
    return json.loads(lines[-1]), "\n".join(lines[:-1])


def _as_json(value):
    return json.loads(json.dumps(value))


@pytest.mark.parametrize("name", ["exp1", "exp2"])
def test_each_experiment_hands_over_plans_and_ends_on_the_goal(report, name):
    data, _ = report
    scenario = get_scenario(name)
    goal = scenario.goal
    assert data[name]["paper"] == _as_json(dict(scenario.reported))
    variants = data[name]["variants"]
    assert len(variants) == (2 if name == "exp1" else 1)
    for row in variants:
        h = row["handover"]
        # Phase 1 ends once the platform is within 0.8 of the arm's reach of the goal
        # (docs/papers/purl2.md §6), sampled every control period: just inside that circle.
        e = math.hypot(goal[0] - h[0], goal[1] - h[1])
        assert 0.8 * P.arm_reach - 0.01 < e < 0.8 * P.arm_reach
        # The differential drive's odometry: the heading turns by (s_r - s_l) / (2 l) (eq. 26b),
        # from 0 at the start; each wheel rolls at least as far as the chord (eq. 26a).
        s1, s2 = row["wheels_phase1"], row["wheels_phase2"]
        turn1 = math.degrees((s1[0] - s1[1]) / (2 * P.half_track))
        assert row["heading_after_phase1"] == pytest.approx(turn1, abs=1e-6)
        assert h[3] == pytest.approx(turn1, abs=1e-6)
        assert row["heading_change_phase2"] == pytest.approx(
            math.degrees((s2[0] - s2[1]) / (2 * P.half_track)), abs=1e-6)
        assert (s1[0] + s1[1]) / 2 >= math.hypot(h[0], h[1]) - 1e-9  # started at the origin
        plan = row["plan"]
        assert plan["variant"] == row["variant"] and plan["converged"] and plan["monotone"]
        assert plan["cost"] < plan["initial_cost"]
        # The plan takes the lift to its lower stop (0.6 m), past it by the penalty's ~1 mm.
        assert P.lift_range[0] - 2e-3 < plan["platform"][2] < P.lift_range[0]
        assert row["success"] and row["final_error"] < 1e-6
        assert row["duration"] > row["handover_time"] > 0


def test_the_printout_shows_the_same_rows_and_the_reasons(report):
    data, text = report
    for name in ("exp1", "exp2"):
        assert data[name]["explanation"] in text
        for row in data[name]["variants"]:
            assert f"  {row['variant']}\n" in text + "\n"
            assert f"hand-over at {row['handover_time']:.3f} s" in text
            assert f"{row['plan']['iterations']} iterations" in text
            assert f"final point-of-action error {row['final_error']:.1e} m" in text
    assert "left and right swapped" in data["exp1"]["explanation"]
    assert "paper: reached (2.72, 2.85, 0.43) (error 0.33 m)" in text
