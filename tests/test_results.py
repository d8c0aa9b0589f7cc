"""The learner results file, the tables generated from it, and the commands around it."""

from __future__ import annotations

import json
import shlex
from pathlib import Path

import numpy as np
import pytest

from purl_gym.cli import main
from purl_gym_agents.experiments.recording import method_name
from purl_gym_agents.experiments.rerun import cheapest_record, retrain_command, with_option
from purl_gym_agents.experiments.results import (
    RECORD_KEYS,
    check_record,
    enough_seeds,
    learner_table,
    load_records,
    render_tables,
    success_difference,
)
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.train import train

REPO = Path(__file__).resolve().parents[1]


def test_the_page_shows_the_file():
    """docs/learners.md's learner table is exactly the one made from results/learners.json."""
    records = load_records(REPO / "results" / "learners.json")
    page = (REPO / "docs" / "learners.md").read_text()
    assert render_tables(page, records) == page, "run purl-gym results table --write"
    assert all(set(RECORD_KEYS) <= set(r) for r in records)


def _record(env="PurlReach-v0", seed=0, rate=0.5, wall=100.0, steps=1000):
    return {"env": env, "base_model": "kinematic", "algo": "sac", "seed": seed, "timesteps": steps,
            "commit": "abc1234", "train_command": f"purl-gym train --env {env} --seed {seed} --out r",
            "evaluate_command": f"purl-gym evaluate --model r/model.zip --env {env}",
            "success_rate": rate, "success_ci95": [max(rate - 0.1, 0), min(rate + 0.1, 1)],
            "wall_time_s": wall}


def test_a_row_per_configuration_with_its_seeds_and_spread():
    table = learner_table([_record(seed=s, rate=r, wall=2000.0)
                           for s, r in ((2, 0.9), (0, 0.5), (1, 0.7))]
                          + [_record(env="PurlNavigate-v0", rate=0.2, steps=50_000)])
    results, draws = table.split("too few seeds")
    rows = [line for line in results.splitlines() if line.startswith("| Purl")]
    assert len(rows) == 1
    assert "| 3 | 70 % (50 %-90 %) | 0: 50 % (40-60); 1: 70 % (60-80); 2: 90 % (80-100) |" in rows[0]
    assert "| 50 000 | 1 | 20 % (20 %) |" in draws


def test_results_of_one_env_are_compared_by_an_interval_on_the_difference():
    short = [_record(seed=s, rate=0.9 + 0.02 * s, wall=600.0) for s in range(5)]
    long = [_record(seed=s, rate=0.5 + 0.05 * s, wall=2000.0, steps=200_000) for s in range(3)]
    table = learner_table(short + long)
    line = next(x for x in table.splitlines() if x.startswith("- PurlReach-v0"))
    diff, (lo, hi) = success_difference([r["success_rate"] for r in short],
                                        [r["success_rate"] for r in long])
    assert f"{100 * diff:+.0f} points" in line and f"{100 * lo:+.0f} to {100 * hi:+.0f}" in line
    assert "sac 1 000 steps (kinematic, unpinned) minus sac 200 000 steps" in line


def test_a_result_needs_five_seeds_or_three_long_runs():
    short = [_record(seed=s, wall=600.0) for s in range(5)]
    long = [_record(seed=s, wall=1800.0) for s in range(3)]
    assert enough_seeds(short) and not enough_seeds(short[:4])
    assert enough_seeds(long) and not enough_seeds(long[:2])
    assert not enough_seeds([_record(seed=0, wall=600.0)] * 5)  # one seed five times is one
    assert learner_table(short[:4]).startswith("(No configuration has enough seeds yet.)")


@pytest.mark.parametrize(("change", "match"), [
    ({"commit": "HEAD"}, "not a git hash"),
    ({"success_rate": 0.95}, "outside its interval"),
])
def test_bad_records_are_refused(change, match):
    with pytest.raises(ValueError, match=match):
        check_record({**_record(), **change})
    broken = _record()
    del broken["wall_time_s"]
    with pytest.raises(ValueError, match="wall_time_s"):
        check_record(broken)


def test_the_method_names_demonstrations_and_their_buffer():
    """Runs with demonstrations are their own configurations, not plain SAC + HER."""
    assert method_name({"algo": "sac", "her": True, "demonstrations": 0}) == "sac+her"
    assert method_name({"algo": "tqc", "her": True, "demonstrations": 50}) == "tqc+her+50 demos"
    assert method_name({"algo": "sac", "her": True, "demonstrations": 50, "demo_ratio": 0.5}) \
        == "sac+her+50 demos at 0.5"
    assert method_name({"algo": "bc", "method": "bc+dagger"}) == "bc+dagger"
    # the JAX learner's runs are a configuration of their own too
    assert method_name({"algo": "sac", "her": True, "backend": "jax"}) == "sac+her, jax"
    assert method_name({"algo": "sac", "her": True, "backend": "torch"}) == "sac+her"


def test_render_needs_its_markers():
    with pytest.raises(ValueError, match="exactly one"):
        render_tables("# no table here\n", [_record()])


def test_difference_interval():
    diff, (lo, hi) = success_difference([0.9, 0.95, 1.0], [0.5, 0.6, 0.55])
    assert diff == pytest.approx(0.4) and 0.3 < lo < diff < hi < 0.5
    _, (lo, hi) = success_difference([0.5, 0.9], [0.5, 0.9])
    assert lo < 0 < hi  # no difference: the interval covers 0
    with pytest.raises(ValueError, match=r"^an interval on a difference needs at least two seeds "
                                         r"per method$"):
        success_difference([1.0], [0.5, 0.6])


def test_a_lone_result_has_no_section_of_differences():
    table = learner_table([_record(seed=s, wall=600.0) for s in range(5)])
    assert table.count("| PurlReach-v0 |") == 1 and "Differences" not in table


def test_the_cheapest_record_and_its_commands():
    records = [_record(seed=0, wall=300), _record(seed=1, wall=100), _record(env="PurlNavigate-v0")]
    assert cheapest_record(records, "PurlReach-v0")["seed"] == 1
    pinned = {**_record(seed=2, wall=900), "numerics": {"MKL_CBWR": "AVX2"}}
    assert cheapest_record([*records, pinned], "PurlReach-v0")["seed"] == 2  # repeats elsewhere
    with pytest.raises(ValueError, match="recorded envs: PurlNavigate-v0, PurlReach-v0"):
        cheapest_record(records, "PurlCarry-v0")
    tokens = shlex.split(records[1]["train_command"])
    assert with_option(tokens, "--out", "new")[-2:] == ["--out", "new"]
    assert with_option(tokens, "--timesteps", "5")[-2:] == ["--timesteps", "5"]
    # a rerun trains with the record's learner: torch where the record predates the field
    rerun = retrain_command(records[1], "new", 5, overwrite=True)
    assert rerun[rerun.index("--learner") + 1] == "torch" and rerun[-1] == "--overwrite"
    assert rerun[rerun.index("--out") + 1] == "new" and rerun[rerun.index("--timesteps") + 1] == "5"
    jax_rerun = retrain_command({**records[1], "learner": "jax"}, "new", None, overwrite=False)
    assert jax_rerun[jax_rerun.index("--learner") + 1] == "jax" and "--timesteps" not in jax_rerun


def test_reproduce_learners_reruns_the_cheapest_pinned_record_into_out(tmp_path, capsys):
    """The pinned record is rerun (not the cheaper unpinned one, whose command would fail),
    with --budget in place of its steps, evaluated by its own evaluate command on the new model;
    a second rerun into the same --out is refused without --overwrite."""
    train = ("purl-gym train --env PurlReach-v0 --algo sac --no-her --timesteps 60 "
             "--eval-freq 1000 --eval-episodes 1 --seed 3 --out old")
    pinned = {**_record(seed=3, wall=900.0, steps=60), "learner": "torch",
              "numerics": {"MKL_CBWR": "AVX2"}, "train_command": train,
              "evaluate_command": "purl-gym evaluate --model old/model.zip --env PurlReach-v0 "
                                  "--episodes 2 --seed 7"}
    unpinned = {**_record(seed=9, wall=1.0), "train_command": "purl-gym train --env NoSuch-v0"}
    file = tmp_path / "learners.json"
    file.write_text(json.dumps({"records": [unpinned, pinned]}))
    out = tmp_path / "new"
    argv = ["reproduce", "learners", "--env", "PurlReach-v0", "--budget", "40", "--out", str(out),
            "--file", str(file)]
    assert main([*argv, "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    report = json.loads(lines[-1])
    assert report["record"]["seed"] == 3 and report["like_for_like"] is False
    assert "PurlReach-v0, seed 3 (another budget: not a like-for-like comparison)" in lines
    tokens = shlex.split(report["train_command"])
    for option, value in (("--timesteps", "40"), ("--out", str(out)), ("--learner", "torch"),
                          ("--seed", "3")):
        assert tokens[tokens.index(option) + 1] == value
    assert report["ours"]["timesteps"] == 40 and (out / "model.zip").is_file()
    assert [line.split() for line in lines if line.split()[:1] == ["steps"]] == [["steps", "60", "40"]]
    # What it reports as ours is the record's evaluation of the new model, seed 7, 2 episodes.
    assert main(["evaluate", "--model", str(out / "model.zip"), "--env", "PurlReach-v0",
                 "--episodes", "2", "--seed", "7", "--json"]) == 0
    evaluated = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["ours"]["success_rate"] == evaluated["success_rate"]
    assert report["ours"]["success_ci95"] == evaluated["success_ci95"]
    model = (out / "model.zip").read_bytes()
    assert main(argv) == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (out / "model.zip").read_bytes() == model


def test_table_check_fails_on_a_stale_page(tmp_path, capsys):
    file = tmp_path / "learners.json"
    file.write_text(json.dumps({"records": [_record()]}))
    page = tmp_path / "page.md"
    page.write_text("x\n<!-- learners table: generated from results/learners.json -->\nold\n"
                    "<!-- end of learners table -->\n")
    argv = ["results", "table", "--file", str(file), "--page", str(page)]
    assert main([*argv, "--check"]) == 2
    assert "differs" in capsys.readouterr().err
    assert main([*argv, "--write"]) == 0 and main([*argv, "--check"]) == 0


def test_table_without_a_page_prints_the_file_s_table(tmp_path, capsys):
    records = [_record(seed=s, rate=r) for s, r in ((0, 0.5), (1, 0.7))]
    file = tmp_path / "learners.json"
    file.write_text(json.dumps({"records": records}))
    assert main(["results", "table", "--file", str(file), "--json"]) == 0
    *table, last = capsys.readouterr().out.strip().splitlines()
    assert json.loads(last) == {"records": 2}
    assert "\n".join(table) == learner_table(records).strip()


def test_record_appends_an_evaluated_run(tmp_path, monkeypatch, capsys):
    params = load_hyperparams("PurlReach-v0", "sac")
    params = {**params, "buffer_size": 2000, "batch_size": 32, "learning_starts": 260,
              "policy_kwargs": {**params["policy_kwargs"], "net_arch": [32, 32]}}
    monkeypatch.chdir(tmp_path)
    train("PurlReach-v0", "sac", "run", timesteps=300, seed=4, her=True, eval_freq=300,
          eval_episodes=1, checkpoint_freq=10_000, hyperparams=params, progress=False,
          learner="torch")
    command = "purl-gym train --env PurlReach-v0 --algo sac --her --seed 4 --learner torch --out run"
    assert main(["results", "record", "--run", "run", "--train-command", command, "--episodes",
                 "3", "--commit", "0123abc", "--file", "learners.json"]) == 0
    (record,) = load_records(tmp_path / "learners.json")
    assert record["seed"] == 4 and record["timesteps"] == 300 and record["method"] == "sac+her"
    assert record["learner"] == "torch"
    assert record["evaluate_command"].endswith("--episodes 3 --seed 0")
    assert record["numerics"]["MKL_CBWR"] == "AVX2"
    assert np.isclose(record["success_rate"] * 3, round(record["success_rate"] * 3))
    assert main(["results", "record", "--run", "run", "--train-command", command, "--episodes",
                 "3", "--commit", "0123abc", "--file", "learners.json", "--model", "best"]) == 0
    best = load_records(tmp_path / "learners.json")[1]
    assert best["method"] == "sac+her, best evaluation"
    assert best["evaluate_command"].startswith("purl-gym evaluate --model run/eval/best_model.zip")
    (tmp_path / "run" / "eval" / "best_model.zip").unlink()
    assert main(["results", "record", "--run", "run", "--train-command", command, "--commit",
                 "0123abc", "--file", "learners.json", "--model", "best"]) == 2
    assert "no best model" in capsys.readouterr().err
    assert len(load_records(tmp_path / "learners.json")) == 2


def test_recording_outside_a_git_checkout_asks_for_the_commit(tmp_path, monkeypatch, capsys):
    run = tmp_path / "run"
    run.mkdir()
    (run / "config.yml").write_text("env_id: PurlReach-v0\nalgo: sac\nseed: 0\ntimesteps: 10\n"
                                    "her: true\nenv_kwargs: {}\n")
    (run / "result.json").write_text('{"wall_time_s": 1.0}')
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    code = main(["results", "record", "--run", "run", "--train-command",
                 "purl-gym train --env PurlReach-v0 --algo sac --out run"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and err.startswith("purl-gym: error:") and "--commit" in err
    assert not (tmp_path / "results").exists()
