"""``purl-gym demo``: the paper's experiment in PurlCarry-v0, ours beside the paper's numbers."""

from __future__ import annotations

import argparse
import json

import imageio.v3 as iio
import pytest

from purl_gym.commands import demo as demo_command
from purl_gym.scenarios import get_scenario
from purl_gym_agents.papers import demo


def _run(argv: list[str]) -> dict:
    parser = argparse.ArgumentParser()
    demo_command.configure(parser)
    return demo_command.run(parser.parse_args(argv))


def test_demo_writes_the_gif_and_the_strip_and_prints_the_comparison(tmp_path, capsys):
    result = _run(["--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert result["success"] and result["scenario"] == "exp1"
    assert max(abs(v) for v in result["error"]) < 0.05
    gif, strip = tmp_path / "demo_exp1.gif", tmp_path / "demo_exp1_strip.png"
    assert result["gif"] == str(gif) and result["strip"] == str(strip)
    assert str(gif) in out and str(strip) in out
    frames = iio.imread(gif, index=None)
    assert frames.shape[1:3] == (demo.FRAME_SIZE[1], demo.FRAME_SIZE[0])
    assert len(frames) > 20 and gif.stat().st_size < 2e6
    assert iio.imread(strip).shape[1] > demo.STRIP_FRAMES * demo.FRAME_SIZE[0]
    # ours beside the paper's reported numbers
    reported = get_scenario("exp1").reported
    rows = {name: (ours, paper) for name, ours, paper in result["comparison"]}
    assert rows["final point of action (m)"][1] == "(1.20, 1.50, 0.80)"
    assert rows["final heading (deg)"][1] == f"{reported['heading_deg']:.2f}"
    assert rows["wheel distances right, left (m)"][1] == "(1.9, 1.2)"  # labels swapped to ours
    for name, (ours, paper) in rows.items():
        assert name in out and ours in out and paper in out
    json.dumps(result)  # the CLI's --json prints it


def test_demo_exp2_with_the_wheeled_base(tmp_path):
    result = _run(["--scenario", "exp2", "--base-model", "wheels", "--out", str(tmp_path)])
    assert result["success"] and result["base_model"] == "wheels"
    rows = {name: paper for name, _, paper in result["comparison"]}
    assert rows["final point of action (m)"] == "(2.72, 2.85, 0.43)"
    assert rows["error (m)"] == "0.33" and rows["final heading (deg)"] == "-"
    assert (tmp_path / "demo_exp2.gif").is_file() and (tmp_path / "demo_exp2_strip.png").is_file()


def test_render_needs_a_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="display"):
        demo.run_demo("exp1", render=True)


def test_bad_arguments_raise_value_error():
    with pytest.raises(ValueError, match="scenario"):
        demo.run_demo("exp3")
    with pytest.raises(ValueError, match="frame_every"):
        demo.run_demo("exp1", frame_every=0)
