"""``purl-gym train --resume``: a run killed (SIGKILL) at seeded points and resumed ends as the
uninterrupted run does, bit for bit, and no kill leaves a truncated file.

Each command trains a tiny run uninterrupted once (the reference), then again in a child
process killed at a seeded delay after its k-th checkpoint appears (k and the delay drawn from
a seeded generator), and resumes it with ``purl-gym train --resume DIR``. The default suite
kills the torch SAC + HER, DAgger, residual, fine-tuned and two-worker ``--vec-env subproc``
runs once each (some 30 s of CPU each); ``-m slow`` kills every command (the JAX learner and
the demonstration buffer too) at 20 points.
"""

from __future__ import annotations

import csv
import io
import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml

pytest.importorskip("stable_baselines3")

TINY_SAC = {"PurlReach-v0": {
    "policy": "MultiInputPolicy", "buffer_size": 2000, "batch_size": 32, "gamma": 0.98,
    "learning_rate": 1e-3, "learning_starts": 260, "tau": 0.05,
    "replay_buffer_class": "HerReplayBuffer",
    "replay_buffer_kwargs": "dict(goal_selection_strategy='future', n_sampled_goal=4)",
    "policy_kwargs": "dict(features_extractor_class=importlib.import_module("
                     "'purl_gym_agents.learning.features').EgocentricGoalExtractor, "
                     "net_arch=[16, 16])",
    "env_kwargs": {"base_model": "kinematic", "control_type": "twist"}}}
TINY_BC = {"PurlReach-v0": {
    "demonstrations": 2, "dagger_rounds": 4, "dagger_episodes": 1, "epochs": 2,
    "batch_size": 64, "learning_rate": 1e-3,
    "policy_kwargs": "dict(features_extractor_class=importlib.import_module("
                     "'purl_gym_agents.learning.features').StandardisedEgocentricExtractor, "
                     "net_arch=[16, 16])",
    "env_kwargs": {"base_model": "kinematic", "control_type": "twist"}}}
TINY_FINETUNE = {"PurlReach-v0": {**TINY_BC["PurlReach-v0"], "dagger_rounds": 1,
                                   "finetune_steps": 300, "finetune_algo": "sac",
                                   "finetune_warmup": 100, "finetune_demos": 1}}
TINY_RESIDUAL = {"PurlReach-v0": {
    "policy": "MultiInputPolicy", "residual_scale": 0.5, "residual_penalty": 4.0,
    "buffer_size": 2000, "batch_size": 32, "gamma": 0.99, "learning_rate": 1e-3,
    "learning_starts": 150, "tau": 0.05,
    "policy_kwargs": "dict(features_extractor_class=importlib.import_module("
                     "'purl_gym_agents.learning.features').PlannerActionExtractor, "
                     "net_arch=[16, 16])",
    "env_kwargs": {"base_model": "kinematic", "control_type": "twist"}}}
TINY_SUBPROC = {"PurlReach-v0": {**TINY_SAC["PurlReach-v0"], "learning_starts": 320}}
"""Two envs in worker processes: the first episodes (150 steps) end at step 300."""
BUDGET = ["--timesteps", "500", "--eval-freq", "200", "--checkpoint-freq", "100"]
RL = [*BUDGET, "--her"]
COMMANDS = {
    "sac-her": (TINY_SAC, ["--algo", "sac", "--learner", "torch", *RL]),
    "jax": (TINY_SAC, ["--algo", "sac", "--learner", "jax", *RL]),
    "demos": (TINY_SAC, ["--algo", "sac", "--learner", "torch", "--demos", "2",
                         "--demo-ratio", "0.5", *RL]),
    "dagger": (TINY_BC, ["--algo", "bc"]),
    "residual": (TINY_RESIDUAL, ["--algo", "residual", *BUDGET]),
    "subproc": (TINY_SUBPROC, ["--algo", "sac", "--learner", "torch", "--vec-env", "subproc",
                               "--n-envs", "2", "--timesteps", "600", *RL[2:]]),
    "finetune": (TINY_FINETUNE, ["--algo", "bc"]),
}
CHECKPOINTS = {"sac-her": 6, "jax": 6, "demos": 6, "dagger": 5, "residual": 6, "subproc": 6,
               "finetune": 8}
"""Checkpoints a run writes: at steps 0, 100, ..., 500 (none at the end), one per round, or
one per round and per fine-tuning stage (the warm-up and 5 blocks)."""
CHECKPOINT = Path("checkpoints") / "checkpoint.pkl"


def _command(name: str, out: Path, hyperparams: Path) -> list[str]:
    section, options = COMMANDS[name]
    hyperparams.write_text(yaml.safe_dump(section))
    return [sys.executable, "-m", "purl_gym.cli", "train", "--env", "PurlReach-v0",
            "--seed", "1", "--eval-episodes", "1", "--hyperparams", str(hyperparams),
            "--out", str(out), *options]


def _run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, timeout=900,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-3000:]


def _killed(command: list[str], out: Path, k: int, delay: float) -> None:
    """Run ``command`` and SIGKILL it ``delay`` seconds after its ``k``-th checkpoint appears."""
    child = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             env={**os.environ, "OMP_NUM_THREADS": "1"})
    seen, last = 0, None
    try:
        while child.poll() is None and seen < k:
            path = out / CHECKPOINT
            stamp = path.stat().st_mtime_ns if path.exists() else None
            if stamp is not None and stamp != last:
                seen, last = seen + 1, stamp
            time.sleep(0.01)
        time.sleep(delay)
        child.send_signal(signal.SIGKILL)
    finally:
        child.wait()
    assert child.returncode == -signal.SIGKILL, "the run ended before it was killed"


def _whole(out: Path) -> None:
    """Every file of the run directory reads whole (hidden temporaries and TensorBoard's
    append-only event files aside)."""
    for path in out.rglob("*"):
        if path.is_dir() or path.name.startswith(".") or "tb" in path.relative_to(out).parts:
            continue
        if path.suffix == ".zip":
            with zipfile.ZipFile(path) as z:
                assert z.testzip() is None, path
        elif path.suffix == ".npz":
            dict(np.load(path))
        elif path.suffix == ".pkl":
            with path.open("rb") as f:
                pickle.load(f)
        elif path.suffix == ".yml":
            assert isinstance(yaml.safe_load(path.read_text()), dict), path
        elif path.suffix == ".json":
            json.loads(path.read_text())
        elif path.suffix == ".csv":
            rows = list(csv.reader(io.StringIO(path.read_text())))
            assert rows[0] == ["timesteps", "wall_time_s"]
            assert all(len(r) == 2 and float(r[1]) >= 0 for r in rows[1:]), path


def _weights(out: Path) -> dict[str, torch.Tensor]:
    with zipfile.ZipFile(out / "model.zip") as z:
        return torch.load(io.BytesIO(z.read("policy.pth")), weights_only=True)


def _wall_steps(out: Path) -> list[int]:
    with (out / "eval" / "wall_time.csv").open() as f:
        return [int(r["timesteps"]) for r in csv.DictReader(f)]


def _same_run(reference: Path, resumed: Path) -> None:
    a, b = _weights(reference), _weights(resumed)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    ea, eb = np.load(reference / "eval" / "evaluations.npz"), np.load(resumed / "eval" / "evaluations.npz")
    assert ea.files == eb.files and all(np.array_equal(ea[k], eb[k]) for k in ea.files)
    assert _wall_steps(resumed) == _wall_steps(reference) == ea["timesteps"].tolist()
    assert json.loads((resumed / "result.json").read_text())["success_rate"] == \
        json.loads((reference / "result.json").read_text())["success_rate"]


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """The uninterrupted run of each command, made when first asked for."""
    made: dict[str, Path] = {}

    def reference(name: str) -> Path:
        if name not in made:
            root = tmp_path_factory.mktemp(f"reference-{name}")
            _run(_command(name, root / "run", root / "hyperparams.yml"))
            made[name] = root / "run"
        return made[name]

    return reference


def _kill_and_resume(name: str, point: int, references, tmp_path: Path) -> None:
    rng = np.random.default_rng([27, point, len(name)])
    k = int(rng.integers(1, CHECKPOINTS[name]))
    delay = float(rng.uniform(0.0, 0.3))
    out = tmp_path / "run"
    _killed(_command(name, out, tmp_path / "hyperparams.yml"), out, k, delay)
    _whole(out)
    _run([sys.executable, "-m", "purl_gym.cli", "train", "--resume", str(out)])
    _whole(out)
    _same_run(references(name), out)


@pytest.mark.parametrize(("name", "point"), [
    ("sac-her", 0), ("dagger", 0), ("residual", 0), ("subproc", 0),
    ("finetune", 1),  # killed after the 4th checkpoint: resumes inside the fine-tuning
])
def test_a_killed_run_resumes_to_the_uninterrupted_result(name, point, references, tmp_path):
    _kill_and_resume(name, point, references, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("point", range(20))
@pytest.mark.parametrize("name", list(COMMANDS))
def test_twenty_kill_points_resume_to_the_uninterrupted_result(name, point, references, tmp_path):
    _kill_and_resume(name, point, references, tmp_path)


def _fake_run(out: Path) -> Path:
    """A run directory with a config.yml and a checkpoint file (the options are checked
    against config.yml before the checkpoint is read)."""
    (out / "checkpoints").mkdir(parents=True)
    (out / CHECKPOINT).write_bytes(b"")
    (out / "config.yml").write_text(yaml.safe_dump({
        "env_id": "PurlReach-v0", "algo": "sac", "seed": 1, "timesteps": 500, "her": True,
        "n_envs": 1, "eval_freq": 200, "backend": "torch",
        "env_kwargs": {"base_model": "kinematic"}}))
    return out


@pytest.mark.parametrize(("options", "named"), [
    (["--timesteps", "900"], "--timesteps 900 contradicts"),
    (["--no-her"], "--no-her contradicts"),
    (["--seed", "0"], "--seed 0 contradicts"),
    (["--learner", "jax"], "--learner jax contradicts"),
    (["--base-model", "wheels"], "--base-model wheels contradicts"),
    (["--dagger-rounds", "2"], "--dagger-rounds 2 does not apply"),
    (["--out", "elsewhere"], "--out does not apply with --resume"),
    (["--overwrite"], "--overwrite does not apply with --resume"),
])
def test_resume_refuses_options_that_contradict_the_run(tmp_path, capsys, options, named):
    from purl_gym.cli import main

    out = _fake_run(tmp_path / "run")
    assert main(["train", "--resume", str(out), *options]) == 2
    error = capsys.readouterr().err.strip()
    assert named in error and len(error.splitlines()) == 1


def test_resume_refuses_a_directory_without_a_checkpoint(tmp_path, capsys):
    from purl_gym.cli import main

    assert main(["train", "--resume", str(tmp_path)]) == 2
    error = capsys.readouterr().err.strip()
    assert "no checkpoint" in error and len(error.splitlines()) == 1
    assert main(["train", "--algo", "sac"]) == 2
    assert "missing --env, --out (required unless --resume DIR)" in capsys.readouterr().err


def test_resume_with_the_run_s_own_options_reaches_the_checkpoint(tmp_path, capsys):
    from purl_gym.cli import main

    out = _fake_run(tmp_path / "run")  # agreeing options pass; the empty checkpoint does not
    assert main(["train", "--resume", str(out), "--timesteps", "500", "--her", "--seed", "1",
                 "--learner", "auto", "--env", "PurlReach-v0"]) == 2
    assert "not a checkpoint" in capsys.readouterr().err


def test_the_library_refuses_to_resume_a_run_with_other_arguments(references):
    from purl_gym_agents.learning.dagger import imitate
    from purl_gym_agents.learning.hyperparams import load_hyperparams
    from purl_gym_agents.learning.train import train

    run = references("sac-her")
    params = load_hyperparams("PurlReach-v0", "sac", run.parent / "hyperparams.yml")
    with pytest.raises(ValueError, match="timesteps 900 contradicts the run's 500"):
        train("PurlReach-v0", "sac", run, resume=True, timesteps=900, seed=1, her=True,
              hyperparams=params, learner="torch", eval_freq=200, eval_episodes=1,
              checkpoint_freq=100, progress=False)
    run = references("dagger")
    params = load_hyperparams("PurlReach-v0", "bc", run.parent / "hyperparams.yml")
    with pytest.raises(ValueError, match="seed 2 contradicts the run's 1"):
        imitate("PurlReach-v0", run, params, seed=2, eval_episodes=1, progress=False,
                resume=True)
