"""Bad invocations of every subcommand end in one line and a non-zero exit, changing nothing.

Each row of :data:`BAD` is one user mistake. The command runs in-process through
``purl_gym.cli.main``; the test checks the exit status, that stderr is one ``purl-gym:``
line with no traceback, that the line names the mistake (:data:`NAMED`: the argument or the
value given, and the limit or the valid values) and that no file under the working directory
changed. The checks run before the expensive part, so every row takes at most seconds.
"""

from __future__ import annotations

import json
import math
import os
import stat
from pathlib import Path

import pytest

import purl_gym
from purl_gym.cli import COMMANDS, build_parser, main
from purl_gym.commands.arguments import MAX_COUNT, SEED_LIMIT
from purl_gym_agents.learning.registry import ALGORITHMS

ZIP = "not-a-model.zip"
FILE = "a-file"
BAD_YAML = "bad.yml"
UNKNOWN_KEY_YAML = "unknown.yml"
BAD_CONFIG_DIR = "badrun"

BAD: list[tuple[str, list[str]]] = [
    # (what is wrong, argv)
    ("curves of a directory that is no run", ["curves", "--runs", FILE, "--out", "c"]),
    ("curves threshold that is no success rate", ["curves", "--runs", FILE, "--out", "c",
                                                  "--threshold", "nan"]),
    ("curves threshold that is no number", ["curves", "--runs", FILE, "--out", "c",
                                            "--threshold", "half"]),
    ("bench train zero steps", ["bench", "train", "--env", "PurlReach-v0", "--algo", "sac",
                                "--steps", "0"]),
    ("bench train of a bandit", ["bench", "train", "--env", "MKMotionPattern-v0", "--algo", "sac"]),
    ("results table without a results file", ["results", "table", "--file", "none.json"]),
    ("results robustness from a directory with no benchmark", ["results", "robustness",
                                                               "--from", "nowhere"]),
    ("results record of a missing run", ["results", "record", "--run", "nowhere",
                                         "--train-command", "purl-gym train"]),
    ("results record of a run with a bad config", ["results", "record", "--run", BAD_CONFIG_DIR,
                                                   "--train-command", "purl-gym train"]),
    ("reproduce learners without records", ["reproduce", "learners", "--env", "PurlReach-v0",
                                            "--out", "r", "--file", "none.json"]),
    ("reproduce learners zero budget", ["reproduce", "learners", "--env", "PurlReach-v0",
                                        "--budget", "0", "--out", "r"]),
    ("unknown id", ["evaluate", "--policy", "planner", "--env", "NoSuch-v0", "--episodes", "1"]),
    ("bandit id", ["evaluate", "--policy", "planner", "--env", "MKMotionPattern-v0"]),
    ("zero episodes", ["evaluate", "--policy", "random", "--env", "PurlReach-v0", "--episodes", "0"]),
    ("negative seed", ["evaluate", "--policy", "random", "--env", "PurlReach-v0", "--seed", "-1"]),
    ("episodes not a number", ["evaluate", "--policy", "random", "--env", "PurlReach-v0",
                               "--episodes", "many"]),
    ("zero time limit", ["evaluate", "--policy", "random", "--env", "PurlReach-v0",
                         "--max-episode-steps", "0"]),
    ("zip not a model", ["evaluate", "--model", f"sac:{ZIP}", "--env", "PurlReach-v0"]),
    ("missing model", ["evaluate", "--model", "sac:nowhere.zip", "--env", "PurlReach-v0"]),
    ("config.yml unknown algo", ["evaluate", "--model", f"{BAD_CONFIG_DIR}/model.zip",
                                 "--env", "PurlReach-v0"]),
    ("train out is a file", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--out", FILE]),
    ("train out inside a file", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                 "--out", f"{FILE}/run"]),
    ("train bandit id", ["train", "--env", "MKMotionPattern-v0", "--algo", "sac", "--out", "r"]),
    ("train eval-freq 0", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--out", "r",
                           "--eval-freq", "0"]),
    ("train eval-episodes 0", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--out", "r",
                               "--eval-episodes", "0"]),
    ("train malformed yaml", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--out", "r",
                              "--hyperparams", BAD_YAML]),
    ("train unknown hyperparameter", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                      "--out", "r", "--hyperparams", UNKNOWN_KEY_YAML]),
    ("train missing yaml", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--out", "r",
                            "--hyperparams", "nowhere.yml"]),
    ("train her with ppo", ["train", "--env", "PurlReachDense-v0", "--algo", "ppo", "--her",
                            "--out", "r"]),
    ("train bc with an RL budget", ["train", "--env", "PurlReach-v0", "--algo", "bc",
                                    "--timesteps", "1000", "--out", "r"]),
    ("train bc with her", ["train", "--env", "PurlReach-v0", "--algo", "bc", "--her",
                           "--out", "r"]),
    ("train bc zero demos", ["train", "--env", "PurlReach-v0", "--algo", "bc", "--demos", "0",
                             "--out", "r"]),
    ("train bc unknown hyperparameter", ["train", "--env", "PurlReach-v0", "--algo", "bc",
                                         "--out", "r", "--hyperparams", UNKNOWN_KEY_YAML]),
    ("train residual with her", ["train", "--env", "PurlCarry-v0", "--algo", "residual", "--her",
                                 "--out", "r"]),
    ("train residual with demos", ["train", "--env", "PurlCarry-v0", "--algo", "residual",
                                   "--demos", "3", "--out", "r"]),
    ("train residual on jax", ["train", "--env", "PurlCarry-v0", "--algo", "residual",
                               "--learner", "jax", "--out", "r"]),
    ("train demo ratio without demos", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                        "--her", "--demo-ratio", "0.5", "--out", "r"]),
    ("train demo ratio without her", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                      "--no-her", "--demos", "2", "--demo-ratio", "0.5",
                                      "--out", "r"]),
    ("train demo ratio of 1", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--demos", "2",
                               "--demo-ratio", "1", "--out", "r"]),
    ("train demo ratio on jax", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--demos",
                                 "2", "--demo-ratio", "0.5", "--learner", "jax", "--out", "r"]),
    ("train repeated seeds", ["train", "--env", "PurlReach-v0", "--algo", "sac", "--seeds", "1,1",
                              "--out", "r"]),
    ("train workers without seeds", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                     "--workers", "2", "--out", "r"]),
    ("train bc with seeds", ["train", "--env", "PurlReach-v0", "--algo", "bc", "--seeds", "0,1",
                             "--out", "r"]),
    ("train seeds on a silent ray", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                     "--seeds", "0,1", "--backend", "ray", "--address",
                                     "127.0.0.1:9", "--out", "r"]),
    ("dagger rounds with sac", ["train", "--env", "PurlReach-v0", "--algo", "sac",
                                "--dagger-rounds", "2", "--out", "r"]),
    ("benchmark out is a file", ["benchmark", "--envs", "PurlReach-v0", "--policies", "random",
                                 "--out", FILE]),
    ("benchmark unknown id", ["benchmark", "--envs", "Nope-v0", "--policies", "random",
                              "--out", "b"]),
    ("benchmark bad policy", ["benchmark", "--envs", "PurlReach-v0", "--policies", "human",
                              "--out", "b"]),
    ("benchmark policy twice", ["benchmark", "--envs", "PurlReach-v0", "--policies",
                                "random,planner,random", "--out", "b"]),
    ("benchmark env twice", ["benchmark", "--envs", "PurlReach-v0,PurlReach-v0", "--policies",
                             "random", "--out", "b"]),
    ("benchmark bad base model", ["benchmark", "--envs", "PurlReach-v0", "--policies", "random",
                                  "--base-models", "legs", "--out", "b"]),
    ("benchmark zero workers", ["benchmark", "--envs", "PurlReach-v0", "--policies", "random",
                                "--workers", "0", "--out", "b"]),
    ("benchmark ray address silent", ["benchmark", "--envs", "PurlReach-v0", "--policies",
                                      "random", "--backend", "ray", "--address",
                                      "127.0.0.1:9", "--out", "b"]),
    ("benchmark ray address malformed", ["benchmark", "--envs", "PurlReach-v0", "--policies",
                                         "random", "--backend", "ray", "--address", "nohost",
                                         "--out", "b"]),
    ("demo out is a file", ["demo", "--out", FILE]),
    ("demo out inside a file", ["demo", "--out", f"{FILE}/demo"]),
    ("figures out is a file", ["figures", "--out", FILE]),
    ("collect unknown id", ["collect", "--env", "Nope-v0", "--dataset", "d"]),
    ("collect bandit id", ["collect", "--env", "MKMotionPattern-v0", "--dataset", "d"]),
    ("collect bad name", ["collect", "--env", "PurlReach-v0", "--dataset", "Bad Name",
                          "--data-path", "m"]),
    ("collect zero episodes", ["collect", "--env", "PurlReach-v0", "--dataset", "d",
                               "--episodes", "0"]),
    ("collect data path a file", ["collect", "--env", "PurlReach-v0", "--dataset", "d",
                                  "--data-path", FILE]),
    ("list unknown id", ["list", "--ids", "Nope-v0"]),
    ("info unknown geometry", ["info", "--geometry", "nope"]),
    ("measures bad controls", ["measures", "--system", "mk", "--controls", "a,b"]),
    ("measures zero steps", ["measures", "--system", "mk", "--steps", "0"]),
    ("measures negative harmonics", ["measures", "--system", "mk", "--harmonics", "-1"]),
    ("plan zero iterations", ["plan", "--max-iter", "0"]),
    ("bench env zero steps", ["bench", "env", "--steps", "0"]),
    ("bench env too few steps", ["bench", "env", "--steps", "9"]),
    ("bench kinematics zero batch", ["bench", "kinematics", "--batch", "0"]),
    ("bench soak unknown id", ["bench", "soak", "--steps", "10", "--envs", "Nope-v0"]),
    ("bench soak base model twice", ["bench", "soak", "--steps", "10", "--base-models",
                                     "wheels,wheels"]),
    ("bench soak warm-up past steps", ["bench", "soak", "--steps", "100", "--warm-up", "100"]),
    ("bench soak one cycle", ["bench", "soak", "--cycles", "1"]),
    ("bench measures zero repeats", ["bench", "measures", "--repeats", "0"]),
    ("bench measures zero horizon", ["bench", "measures", "--mk-horizon", "0"]),
    ("bench measures nan horizon", ["bench", "measures", "--mk-horizon", "nan"]),
    ("wheeled-jack zero horizon", ["reproduce", "wheeled-jack", "--horizon", "0"]),
    ("bench planner zero repeat", ["bench", "planner", "--repeat", "0"]),
    ("reproduce mk-tables zero grid", ["reproduce", "mk-tables", "--grid", "0"]),
    ("reproduce mk-tables horizons no numbers", ["reproduce", "mk-tables", "--horizons", "a"]),
    ("reproduce mk-tables no such row", ["reproduce", "mk-tables", "--tables", "1",
                                         "--horizons", "99"]),
    ("reproduce wheeled-jack zero states", ["reproduce", "wheeled-jack", "--states", "0"]),
    ("reproduce scenarios unknown", ["reproduce", "scenarios", "--only", "fig99"]),
    ("demo unknown scenario", ["demo", "--scenario", "exp9"]),
    ("unknown option", ["evaluate", "--policy", "random", "--env", "PurlReach-v0", "--fast"]),
]


TASK_IDS = str(tuple(i for i in purl_gym.ENV_IDS if i.startswith("Purl")))
"""The ids a rollout command runs, as the messages list them."""


def _count(option: str) -> tuple[str, ...]:
    """What a refused count of 0 names: the option, its range and the value given."""
    return (f"argument {option}:", f"[1, {MAX_COUNT}]", "got 0")


NAMED: dict[str, tuple[str, ...]] = {
    # what is wrong -> the words its one-line error must hold (argument or value, limit or choices)
    "curves of a directory that is no run": (FILE, "config.yml"),
    "curves threshold that is no success rate": ("argument --threshold:", "[0, 1]", "got nan"),
    "curves threshold that is no number": ("argument --threshold:", "a number", "'half'"),
    "bench train zero steps": ("--steps", ">= 10", "got 0"),
    "bench train of a bandit": ("MKMotionPattern-v0", TASK_IDS),
    "results table without a results file": ("--file", "none.json"),
    "results robustness from a directory with no benchmark": ("--from", "nowhere", "benchmark.json"),
    "results record of a missing run": ("--run", "nowhere/config.yml"),
    "results record of a run with a bad config": ("--run", f"{BAD_CONFIG_DIR}/result.json"),
    "reproduce learners without records": ("--file", "none.json"),
    "reproduce learners zero budget": _count("--budget"),
    "unknown id": ("'NoSuch-v0'", TASK_IDS),
    "bandit id": ("MKMotionPattern-v0", TASK_IDS),
    "zero episodes": _count("--episodes"),
    "negative seed": ("argument --seed:", f"[0, {SEED_LIMIT}]", "got -1"),
    "episodes not a number": ("argument --episodes:", "integer", "'many'"),
    "zero time limit": ("argument --max-episode-steps:", "[1,", "got 0"),
    "zip not a model": (ZIP, "not a saved SB3 model"),
    "missing model": ("nowhere.zip", "no saved model"),
    "config.yml unknown algo": (f"{BAD_CONFIG_DIR}/config.yml", "'a2c'",
                                str(tuple(ALGORITHMS))),
    "train out is a file": (f"--out {FILE}", "is a file, not a directory"),
    "train out inside a file": (f"--out {FILE}/run", f"{FILE} is a file"),
    "train bandit id": ("MKMotionPattern-v0", TASK_IDS),
    "train eval-freq 0": _count("--eval-freq"),
    "train eval-episodes 0": _count("--eval-episodes"),
    "train malformed yaml": (BAD_YAML, "not valid YAML", "line 2"),
    "train unknown hyperparameter": ("['learnin_rate']", "'learning_rate'"),
    "train missing yaml": ("--hyperparams nowhere.yml", "no such file"),
    "train her with ppo": ("--her", "'ppo'", "('sac', 'td3', 'ddpg', 'tqc', 'residual')"),
    "train bc with an RL budget": ("--timesteps", "--algo bc", "--demos"),
    "train bc with her": ("--her", "--algo bc"),
    "train bc zero demos": ("--demos", "at least 1", "got 0"),
    "train bc unknown hyperparameter": ("['learnin_rate']", "'learning_rate'"),
    "train residual with her": ("--algo residual", "HER"),
    "train residual with demos": ("--algo residual", "--demos"),
    "train residual on jax": ("jax", "'residual'", "'torch'"),
    "train demo ratio without demos": ("demo_ratio", "--demos N (N >= 1)"),
    "train demo ratio without her": ("demo_ratio", "(--her)"),
    "train demo ratio of 1": ("demo_ratio", "(0, 1)", "got 1.0"),
    "train demo ratio on jax": ("jax", "demo_ratio", "'torch'"),
    "train repeated seeds": ("argument --seeds:", "distinct", "'1,1'"),
    "train workers without seeds": ("--workers", "--seeds"),
    "train bc with seeds": ("--seeds", "--algo bc"),
    "train seeds on a silent ray": ("127.0.0.1:9", "within 10 s"),
    "dagger rounds with sac": ("--dagger-rounds", "--algo bc"),
    "benchmark out is a file": (f"--out {FILE}", "is a file, not a directory"),
    "benchmark unknown id": ("'Nope-v0'", TASK_IDS),
    "benchmark bad policy": ("'human'", "random, planner, feedback-planner, sac:PATH"),
    "benchmark policy twice": ("--policies name 'random' more than once",),
    "benchmark env twice": ("--envs name 'PurlReach-v0' more than once",),
    "benchmark bad base model": ("['legs']", "'kinematic' and/or 'wheels'"),
    "benchmark zero workers": ("argument --workers:", "[1, 256]", "got 0"),
    "benchmark ray address silent": ("127.0.0.1:9", "within 10 s"),
    "benchmark ray address malformed": ("Ray address", "HOST:PORT", "'nohost'"),
    "demo out is a file": (f"--out {FILE}", "is a file, not a directory"),
    "demo out inside a file": (f"--out {FILE}/demo", f"{FILE} is a file"),
    "figures out is a file": (f"--out {FILE}", "is a file, not a directory"),
    "collect unknown id": ("'Nope-v0'", TASK_IDS),
    "collect bandit id": ("MKMotionPattern-v0", TASK_IDS),
    "collect bad name": ("dataset name", "lower-case letters, digits", "'Bad Name'"),
    "collect zero episodes": _count("--episodes"),
    "collect data path a file": (f"--data-path {FILE}", "is a file, not a directory"),
    "list unknown id": ("['Nope-v0']", "'PurlReach-v0'", "'MKMotionPattern-v0'"),
    "info unknown geometry": ("argument --geometry:", "'nope'", "'purl2', 'paper-sim'"),
    "measures bad controls": ("--controls", "comma-separated numbers", "'a,b'"),
    "measures zero steps": _count("--steps"),
    "measures negative harmonics": ("--harmonics", ">= 0", "got -1"),
    "plan zero iterations": _count("--max-iter"),
    "bench env zero steps": ("argument --steps:", f"[10, {MAX_COUNT}]", "got 0"),
    "bench env too few steps": ("argument --steps:", f"[10, {MAX_COUNT}]", "got 9"),
    "bench kinematics zero batch": _count("--batch"),
    "bench soak unknown id": ("['Nope-v0']", str(list(purl_gym.ENV_IDS))),
    "bench soak base model twice": ("--base-models names 'wheels' more than once",),
    "bench soak warm-up past steps": ("--warm-up", "below --steps (100)", "got 100"),
    "bench soak one cycle": ("argument --cycles:", "[2, 10000]", "got 1"),
    "bench measures zero repeats": _count("--repeats"),
    "bench measures zero horizon": ("--mk-horizon", "> 0"),
    "wheeled-jack zero horizon": ("argument --horizon:", "finite number > 0", "got 0"),
    "bench measures nan horizon": ("--mk-horizon", "> 0"),
    "bench planner zero repeat": _count("--repeat"),
    "reproduce mk-tables zero grid": _count("--grid"),
    "reproduce mk-tables horizons no numbers": ("--horizons", "list of numbers", "got 'a'"),
    "reproduce mk-tables no such row": ("--tables", "--horizons", "no table row"),
    "reproduce wheeled-jack zero states": _count("--states"),
    "reproduce scenarios unknown": ("argument --only:", "'fig99'",
                                    "'fig10', 'fig11', 'fig12', 'exp1', 'exp2'"),
    "demo unknown scenario": ("argument --scenario:", "'exp9'", "'exp1', 'exp2'"),
    "unknown option": ("unrecognized arguments: --fast",),
}


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A working directory with the files the bad invocations point at."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    (tmp_path / FILE).write_text("a file, not a directory\n")
    (tmp_path / ZIP).write_bytes(b"PK\x03\x04 not really a zip")
    (tmp_path / BAD_YAML).write_text("PurlReach-v0: [unclosed\n  policy: {\n")
    (tmp_path / UNKNOWN_KEY_YAML).write_text("PurlReach-v0:\n  learnin_rate: 0.001\n")
    (tmp_path / BAD_CONFIG_DIR).mkdir()
    (tmp_path / BAD_CONFIG_DIR / "model.zip").write_bytes(b"PK")
    (tmp_path / BAD_CONFIG_DIR / "config.yml").write_text("algo: a2c\nenv_kwargs: {}\n")
    return tmp_path


def _tree(root: Path) -> dict[str, tuple[int, int]]:
    return {str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in root.rglob("*")}


def _one_line_error(capsys: pytest.CaptureFixture, code: int) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    err = [line for line in err if not line.startswith("pybullet build time")]
    assert code != 0
    assert "Traceback" not in "\n".join(err)
    assert len(err) == 1 or err[0].startswith("usage:"), err
    assert err[-1].startswith("purl-gym"), err
    return err[-1]


@pytest.mark.parametrize(("what", "argv"), BAD, ids=[b[0] for b in BAD])
def test_bad_invocation_is_one_line_and_changes_nothing(what, argv, workdir, capsys):
    before = _tree(workdir)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors
        code = exc.code
    error = _one_line_error(capsys, code)
    missing = [words for words in NAMED[what] if words not in error]
    assert not missing, (what, missing, error)
    assert _tree(workdir) == before, what


def test_every_bad_invocation_says_what_its_error_names():
    assert set(NAMED) == {what for what, _ in BAD}


def test_every_subcommand_has_a_bad_invocation():
    tried = {tuple(w for w in argv[:2] if not w.startswith("-")) for _, argv in BAD}
    for words in COMMANDS:
        assert any(t[: len(words)] == words for t in tried), words


@pytest.fixture
def read_only_dir(workdir):
    """A directory this process cannot write in: a mode-0500 one, or for root (who writes
    anywhere the mode allows) a path on the read-only sysfs."""
    if os.name != "posix":
        pytest.skip("POSIX permissions")
    if os.geteuid() != 0:
        locked = workdir / "locked"
        locked.mkdir()
        locked.chmod(stat.S_IRUSR | stat.S_IXUSR)
        yield locked
        locked.chmod(stat.S_IRWXU)
    elif os.path.isdir("/sys/kernel"):
        yield Path("/sys/kernel")
    else:
        pytest.skip("root without a read-only filesystem to write to")


def test_read_only_out_is_refused(read_only_dir, capsys):
    for argv in (["train", "--env", "PurlReach-v0", "--algo", "sac", "--out"],
                 ["benchmark", "--envs", "PurlReach-v0", "--policies", "random", "--out"],
                 ["demo", "--out"], ["figures", "--out"]):
        error = _one_line_error(capsys, main([*argv, str(read_only_dir / "purl-gym-run")]))
        assert "not writable" in error, (argv, error)


def test_non_empty_out_is_refused_and_overwrite_replaces_only_a_run(workdir, capsys):
    run = workdir / "run"
    run.mkdir()
    (run / "config.yml").write_text("earlier: run\n")
    argv = ["benchmark", "--envs", "PurlReach-v0", "--policies", "random", "--episodes", "1",
            "--base-models", "kinematic", "--out", "run"]
    # a training run's directory is not a benchmark's: refused with and without --overwrite
    assert "earlier run" in _one_line_error(capsys, main(argv))
    assert "no benchmark.json" in _one_line_error(capsys, main([*argv, "--overwrite"]))
    assert (run / "config.yml").read_text() == "earlier: run\n"
    (run / "config.yml").unlink()
    assert main([*argv, "--json"]) == 0
    first = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert "earlier run" in _one_line_error(capsys, main(argv))
    (run / "stray.txt").write_text("from an earlier run\n")
    assert main([*argv, "--overwrite", "--json"]) == 0
    second = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert not (run / "stray.txt").exists()
    def measured(report: dict) -> list[dict]:  # the compute time is a wall-clock reading
        return [{k: v for k, v in r.items() if k != "compute_time_per_action_ms"}
                for r in report["results"]]

    assert measured(first) == measured(second)


def test_collect_refuses_an_existing_dataset_before_any_episode(workdir, capsys, monkeypatch):
    from purl_gym_agents.common import rollout

    argv = ["collect", "--policy", "random", "--env", "PurlReach-v0", "--episodes", "1",
            "--dataset", "twice", "--data-path", "m"]
    assert main(argv) == 0
    capsys.readouterr()

    def no_episodes(*args, **kwargs):
        raise AssertionError("an episode ran")

    monkeypatch.setattr(rollout, "run_episode", no_episodes)
    assert "exists already" in _one_line_error(capsys, main(argv))


def test_evaluate_model_planner_points_to_policy_planner(workdir, capsys):
    err = _one_line_error(capsys, main(["evaluate", "--model", "planner", "--env", "PurlReach-v0"]))
    assert "use --policy planner" in err


def test_demo_refuses_images_it_did_not_write(workdir, capsys):
    out = workdir / "demo"
    out.mkdir()
    (out / "demo_exp1.gif").write_bytes(b"GIF89a")
    assert "--overwrite" in _one_line_error(capsys, main(["demo", "--out", "demo"]))
    assert (out / "demo_exp1.gif").read_bytes() == b"GIF89a"


def _strict(text: str) -> dict:
    def refuse(constant: str) -> None:
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def test_json_is_strict_and_undefined_values_say_why(capsys):
    # the MK robot's admittance at a singular configuration has an infinite condition number
    assert main(["measures", "--system", "mk", "--json"]) == 0
    report = _strict(capsys.readouterr().out.strip().splitlines()[-1])
    assert isinstance(report, dict)
    from purl_gym_agents.common.rollout import strict_json

    text = strict_json({"kappa": math.inf, "rows": [1.0, math.nan], "fine": 2.0})
    assert _strict(text) == {"kappa": None, "rows": [1.0, None], "fine": 2.0,
                             "undefined": {"/kappa": "Infinity", "/rows/1": "NaN"}}


def test_every_option_says_what_it_is_and_its_default():
    import argparse

    from purl_gym.cli import HelpFormatter

    for words in COMMANDS:
        parser = build_parser(list(words))
        for word in words:
            parser = next(a for a in parser._actions
                          if isinstance(a, argparse._SubParsersAction)).choices[word]
        formatter = HelpFormatter("purl-gym")
        for action in parser._actions:
            if not action.option_strings or isinstance(action, argparse._HelpAction):
                continue
            text = formatter._get_help_string(action)
            assert text, (words, action.option_strings)
            assert action.required or action.nargs == 0 or "default" in text.lower(), \
                (words, action.option_strings, text)


def test_internal_errors_are_one_line(monkeypatch, capsys):
    from purl_gym.commands import info

    def broken(args):
        raise ZeroDivisionError("boom")

    monkeypatch.delenv("PURL_GYM_TRACEBACK", raising=False)
    monkeypatch.setattr(info, "run", broken)
    assert main(["info"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("purl-gym: internal error: ZeroDivisionError")
