"""Learning curves from training runs: the wall-time log, the loader and the PNG command."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest
import yaml

from purl_gym.cli import main
from purl_gym_agents.experiments.curves import load_curve
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.train import train


def _fake_run(path, env_id, successes, wall=True):
    (path / "eval").mkdir(parents=True)
    (path / "config.yml").write_text(yaml.safe_dump({"env_id": env_id}))
    steps = np.arange(1, len(successes) + 1) * 1000
    np.savez(path / "eval" / "evaluations.npz", timesteps=steps,
             successes=np.array(successes, dtype=float)[:, None].repeat(4, axis=1) >= 0.5)
    if wall:
        with (path / "eval" / "wall_time.csv").open("w") as f:
            f.write("timesteps,wall_time_s\n" + "".join(f"{s},{s / 100}\n" for s in steps))
    return path


def test_training_logs_the_wall_time_of_each_evaluation(tmp_path):
    params = load_hyperparams("PurlReach-v0", "sac")
    params = {**params, "buffer_size": 2000, "batch_size": 32, "learning_starts": 260,
              "policy_kwargs": {**params["policy_kwargs"], "net_arch": [32, 32]}}
    out = tmp_path / "run"
    train("PurlReach-v0", "sac", out, timesteps=320, seed=0, her=True, eval_freq=160,
          eval_episodes=1, checkpoint_freq=10_000, hyperparams=params, progress=False)
    with (out / "eval" / "wall_time.csv").open() as f:
        rows = list(csv.DictReader(f))
    evaluations = np.load(out / "eval" / "evaluations.npz")
    assert [int(r["timesteps"]) for r in rows] == evaluations["timesteps"].tolist()
    times = [float(r["wall_time_s"]) for r in rows]
    assert all(t > 0 for t in times) and times == sorted(times)
    curve = load_curve(out)
    assert curve.env_id == "PurlReach-v0" and np.all(np.isfinite(curve.wall_time_s))


def test_curves_command_writes_one_png_per_env(tmp_path, capsys):
    runs = [_fake_run(tmp_path / f"reach-{s}", "PurlReach-v0", [0, 0.25 * s, 1]) for s in range(3)]
    runs.append(_fake_run(tmp_path / "nav", "PurlNavigate-v0", [0, 1], wall=False))
    argv = ["curves", "--runs", *map(str, runs), "--out", str(tmp_path / "png"), "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert set(out["written"]) == {"PurlReach-v0", "PurlNavigate-v0"}
    for path in out["written"].values():
        assert open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    nav = next(r for r in out["runs"] if r["env"] == "PurlNavigate-v0")
    assert nav["wall_time_s"] == [None, None] and nav["success"] == [0.0, 1.0]
    assert main(argv) == 2  # the PNGs exist: refused without --overwrite
    assert "--overwrite" in capsys.readouterr().err
    assert main([*argv, "--overwrite"]) == 0


def test_curves_compares_two_sets_of_runs_and_reports_the_first_evaluation_at_a_threshold(
        tmp_path, capsys):
    fast = [_fake_run(tmp_path / f"fast-{s}", "PurlReach-v0", [0, 1, 1][: 3 - s] + [1] * s)
            for s in range(2)]
    stock = [_fake_run(tmp_path / "stock", "PurlReach-v0", [0, 0, 0])]
    argv = ["curves", "--runs", *map(str, fast), "--label", "fast", "--compare", str(stock[0]),
            "--compare-label", "stock", "--threshold", "0.9", "--out", str(tmp_path / "png"),
            "--json"]
    assert main(argv) == 0
    text = capsys.readouterr().out
    out = json.loads(text.strip().splitlines()[-1])
    assert "PurlReach-v0, stock: 1 runs" in text and "not reached" in text
    first = {r["run"]: r["first_at_threshold"] for r in out["runs"]}
    assert first[str(fast[0])] == {"timesteps": 2000, "wall_time_s": 20.0}
    assert first[str(stock[0])] is None
    assert [r["group"] for r in out["runs"]] == ["runs", "runs", "compare"]
    with pytest.raises(SystemExit):
        main([*argv[:-1], "--threshold", "1.5", "--overwrite"])
    assert "--threshold: must be in [0, 1], got 1.5" in capsys.readouterr().err


def test_a_directory_without_evaluations_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no config\.yml"):
        load_curve(tmp_path)
