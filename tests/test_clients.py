"""The clients users bring: rl-baselines3-zoo on the shipped hyperparameter files, Minari on
a collected dataset, and the benchmark's plots with long labels."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _zoo(module: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    """``python -m rl_zoo3.MODULE ARGS`` as docs/learners.md runs it (the installed package)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", f"rl_zoo3.{module}", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.zoo
@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_rl_zoo_trains_from_the_installed_file_and_keeps_the_whole_env_kwargs(algo, tmp_path):
    pytest.importorskip("rl_zoo3")
    import importlib.resources

    import yaml

    env_id = "PurlReach-v0" if algo == "sac" else "PurlReachDense-v0"
    conf = importlib.resources.files("purl_gym_agents") / "hyperparams" / f"{algo}.yml"
    result = _zoo("train", "--algo", algo, "--env", env_id, "--gym-packages", "purl_gym",
                  "--conf-file", str(conf), "--env-kwargs", "base_model:'wheels'", "control_type:'twist'",
                  "-n", "64", "--eval-freq", "-1", "--seed", "0", "-f", "logs", cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]
    run = tmp_path / "logs" / algo / f"{env_id}_1"
    assert (run / f"{env_id}.zip").is_file()
    used = dict(yaml.load((run / env_id / "config.yml").read_text(), Loader=yaml.UnsafeLoader))
    assert used["env_kwargs"] == {"base_model": "wheels", "control_type": "twist"}
    result = _zoo("enjoy", "--algo", algo, "--env", env_id, "--gym-packages", "purl_gym", "-f", "logs",
                  "--exp-id", "1", "-n", "20", "--no-render", cwd=tmp_path)
    assert result.returncode == 0, result.stderr[-2000:]


def test_shipped_files_read_the_same_in_purl_gym_train():
    import yaml

    from purl_gym_agents.learning.features import EgocentricGoalExtractor, PlannerActionExtractor
    from purl_gym_agents.learning.hyperparams import check_train_arguments, load_hyperparams
    from purl_gym_agents.learning.registry import TRAINED

    for algo in TRAINED:
        table = yaml.safe_load((REPO / f"agents/hyperparams/{algo}.yml").read_text())
        # the residual learner also sees the planner's action
        features = PlannerActionExtractor if algo == "residual" else EgocentricGoalExtractor
        for env_id in table:
            params = load_hyperparams(env_id, algo)
            check_train_arguments(algo, params)
            assert params["policy_kwargs"]["features_extractor_class"] is features


def test_hyperparameter_strings_cannot_run_code():
    from purl_gym_agents.learning.hyperparams import parse_zoo_value

    for text in ("__import__('os').system('true')", "importlib.import_module('os').system",
                 "dict(a=open('x'))", "[x for x in ()]", "dict(**{})"):
        with pytest.raises(ValueError):
            parse_zoo_value(text)


def test_minari_recovers_the_recorded_env_and_its_infos(tmp_path):
    pytest.importorskip("minari")
    from purl_gym_agents.experiments.collect import collect_dataset

    dataset = collect_dataset("random", "PurlReach-v0", 1, "wheels-round-trip", seed=3,
                              env_kwargs={"base_model": "wheels"}, data_path=tmp_path,
                              progress=False)
    assert dataset.spec.env_spec.kwargs["base_model"] == "wheels"
    env = dataset.recover_environment()
    try:
        assert env.unwrapped.base_model == "wheels"
    finally:
        env.close()
    episode = next(dataset.iterate_episodes())
    steps = len(episode.actions)
    assert episode.infos["is_success"].shape == (steps + 1,)
    assert episode.infos["distance"].shape == (steps + 1,)
    assert set(episode.infos["reward_terms"]) == {"success"}
    # the text infos as Minari's DataCollector keeps them, and what the dataset needs
    assert episode.infos["physics_failure_reason"].tolist() == [b""] * (steps + 1)
    assert "scenario" not in episode.infos
    import purl_gym

    assert dataset.storage.metadata["requirements"] == [f"purl-gym=={purl_gym.__version__}"]


def test_benchmark_plots_keep_long_labels_apart(tmp_path):
    from purl_gym_agents.common.rollout import EpisodeRecord
    from purl_gym_agents.experiments.benchmark import LABEL_WIDTH, Cell, cell_label, write_outputs

    long = "sac:/a/very/long/path/to/some/experiment/directory/model.zip"
    label = cell_label(Cell("PurlPickAndPlaceDense-v0", "kinematic", long))
    assert all(len(line) <= LABEL_WIDTH for line in label.splitlines())
    assert label.splitlines()[1].startswith("sac:/") and label.endswith("model.zip")
    record = EpisodeRecord(0, 0, False, False, 10, None, 1.0, 1.0, 1.0, 1.0, 1e-3, 0.0, False)
    results = {Cell("PurlReach-v0", "kinematic", f"{long}{i}"): [record] for i in range(12)}
    report = write_outputs(results, tmp_path, {})
    assert (tmp_path / "success_rates.png").stat().st_size > 0
    assert report["results"][0]["success_rate"] == 0.0
