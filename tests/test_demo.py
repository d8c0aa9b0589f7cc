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
    assert iio.imread(strip).shape[:2] == (demo.FRAME_SIZE[1] + 28, demo.STRIP_FRAMES * demo.FRAME_SIZE[0])
    assert "replacing" not in out and result["replaced"] == []
    # ours beside the paper's reported numbers
    reported = get_scenario("exp1").reported
    rows = {name: (ours, paper) for name, ours, paper in result["comparison"]}
    assert rows["final point of action (m)"][1] == "(1.20, 1.50, 0.80)"
    assert rows["final heading (deg)"][1] == f"{reported['heading_deg']:.2f}"
    assert rows["wheel distances right, left (m)"][1] == "(1.9, 1.2)"  # labels swapped to ours
    for name, (ours, paper) in rows.items():
        assert name in out and ours in out and paper in out
    json.dumps(result)  # the CLI's --json prints it


def test_a_second_run_replaces_the_demo_s_own_images_and_says_so(tmp_path, capsys):
    _run(["--out", str(tmp_path)])
    capsys.readouterr()
    result = _run(["--out", str(tmp_path)])
    assert "replacing the demo's earlier images" in capsys.readouterr().out
    assert sorted(result["replaced"]) == sorted(str(tmp_path / n) for n in demo.image_names("exp1"))
    # an image changed since (the user's now) is refused, as is a file the demo did not write
    strip = tmp_path / "demo_exp1_strip.png"
    strip.write_bytes(strip.read_bytes() + b"edited")
    with pytest.raises(ValueError, match=r"earlier run .*demo_exp1_strip\.png.*--overwrite"):
        _run(["--out", str(tmp_path)])
    assert strip.read_bytes().endswith(b"edited")
    other = tmp_path / "mine"
    (other / "demo_exp2.gif").parent.mkdir()
    (other / "demo_exp2.gif").write_bytes(b"a user's file")
    with pytest.raises(ValueError, match=r"demo_exp2\.gif"):
        _run(["--scenario", "exp2", "--out", str(other)])
    assert demo.own_files(other, "exp2") == []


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
