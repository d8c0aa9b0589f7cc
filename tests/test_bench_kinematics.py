"""``purl-gym bench kinematics`` (purl_gym.benchmarks.kinematics): its per-configuration
arithmetic on a clock that ticks once per reading, and a real small run's report, table and
JSON agreeing with each other.

No bound is put on a timing (the CPU is shared): the fake clock makes every timed loop last
exactly one second, so the reported microseconds follow from the loop counts alone.
"""

from __future__ import annotations

import json
import types

import pytest

from purl_gym.benchmarks import kinematics as bench_kinematics
from purl_gym.cli import main


def _run(capsys, *argv: str) -> tuple[dict, list[str]]:
    assert main(["bench", "kinematics", *argv, "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    return json.loads(lines[-1]), lines[:-1]


def test_per_configuration_times_follow_the_loop_counts(monkeypatch, capsys):
    ticks = iter(range(10**6))
    monkeypatch.setattr(bench_kinematics, "time",
                        types.SimpleNamespace(perf_counter=lambda: float(next(ticks))))
    out, _ = _run(capsys, "--repeats", "1", "--batch", "4")
    assert set(out) == {"single", "batch4"}
    # single: 2000 calls per timed loop -> 1 s / 2000 = 500 us, for both.
    assert out["single"] == {"analytic_us": 500.0, "pybullet_us": 500.0, "speedup": 1.0}
    # batch of 4: analytic 20 batch calls per loop, PyBullet one pass over the 4 configurations.
    assert out["batch4"]["analytic_us"] == pytest.approx(1e6 / 20 / 4)
    assert out["batch4"]["pybullet_us"] == pytest.approx(1e6 / 4)
    assert out["batch4"]["speedup"] == pytest.approx(20.0)


def test_a_small_run_reports_the_same_numbers_in_its_table_and_json(capsys):
    out, table = _run(capsys, "--repeats", "1", "--batch", "8")
    assert set(out) == {"single", "batch8"}
    assert table[0].split() == ["case", "analytic", "us", "pybullet", "us", "speed-up"]
    for line, (case, row) in zip(table[1:3], out.items(), strict=True):
        assert row["analytic_us"] > 0 and row["pybullet_us"] > 0
        assert row["speedup"] == pytest.approx(row["pybullet_us"] / row["analytic_us"], rel=1e-12)
        assert line.split() == [case, f"{row['analytic_us']:.2f}", f"{row['pybullet_us']:.2f}",
                                f"{row['speedup']:.1f}x"]
    assert table[3].startswith("(per configuration")
