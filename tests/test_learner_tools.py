"""Hyperparameter files, policy specs and the statistics of the benchmark (no env needed)."""

from __future__ import annotations

from importlib import resources

import pytest
import yaml

from purl_gym_agents.common.rollout import EpisodeRecord, summarize
from purl_gym_agents.experiments.benchmark import _chunks
from purl_gym_agents.learning.hyperparams import load_hyperparams, parse_zoo_value
from purl_gym_agents.learning.registry import TRAINED
from purl_gym_agents.loading.policies import parse_policy_spec


def record(success: bool, steps_to_success: int | None = None, **kw) -> EpisodeRecord:
    base = dict(episode=0, seed=0, success=success, success_once=success, steps=10,
                steps_to_success=steps_to_success, final_distance=0.1, path_length=1.0,
                joint_displacement_cost=2.0, energy=0.5, compute_time_per_action=1e-3,
                episode_return=-3.0, physics_failure=False)
    base.update(kw)
    return EpisodeRecord(**base)


def test_zoo_expressions_parse_and_cannot_run_code():
    assert parse_zoo_value("dict(net_arch=[256, 256], n=3)") == {"net_arch": [256, 256], "n": 3}
    for bad in ("__import__('os').system('true')", "dict(**{'a': open})", "print(1)",
                "dict(1)"):
        with pytest.raises(ValueError):
            parse_zoo_value(bad)


@pytest.mark.parametrize("algo", TRAINED)
def test_every_hyperparameter_section_loads(algo):
    table = yaml.safe_load(resources.files("purl_gym_agents").joinpath(f"hyperparams/{algo}.yml").read_text())
    assert table, f"{algo}.yml is empty"
    for env_id in table:
        params = load_hyperparams(env_id, algo)
        assert params["policy"] == "MultiInputPolicy"
        assert params["n_timesteps"] > 0
        if "replay_buffer_kwargs" in params:
            assert isinstance(params["replay_buffer_kwargs"], dict)


def test_hyperparameters_reject_unknown_algorithm_and_env():
    with pytest.raises(ValueError, match="unknown algorithm"):
        load_hyperparams("PurlReach-v0", "a2c")
    with pytest.raises(ValueError, match="no sac hyperparameters"):
        load_hyperparams("PurlFly-v0", "sac")


def test_policy_specs_are_checked(tmp_path):
    assert parse_policy_spec("planner") == ("planner", None)
    with pytest.raises(ValueError, match="unknown policy"):
        parse_policy_spec("greedy")
    with pytest.raises(ValueError, match="needs a path"):
        parse_policy_spec("sac")
    with pytest.raises(ValueError, match="takes no path"):
        parse_policy_spec("random:x")
    with pytest.raises(FileNotFoundError):
        parse_policy_spec(f"sac:{tmp_path / 'missing.zip'}")


def test_wilson_interval_and_means():
    summary = summarize([record(True, 5)] * 8 + [record(False)] * 2)
    assert summary["success_rate"] == 0.8
    lo, hi = summary["success_ci95"]
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    assert summary["steps_to_success"] == 5.0
    none = summarize([record(False)] * 4)
    assert none["success_ci95"][0] == 0.0 and none["steps_to_success"] is None
    with pytest.raises(ValueError):
        summarize([])


def test_episode_chunks_cover_every_seed_once():
    chunks = _chunks(episodes=10, seed=100, workers=3)
    seeds = [s for chunk, _ in chunks for s in chunk]
    assert seeds == list(range(100, 110))
    assert [first for _, first in chunks] == [0, 4, 8]


def test_one_rounding_rule_for_the_tables():
    from purl_gym_agents.common.rollout import format_metric

    assert format_metric("success_rate", 1.0) == format_metric("success_once_rate", 1.0) == "1.000"
    assert format_metric("success_ci95", 0.4385) == "0.439"
    assert [format_metric("energy", v) for v in (18.0, 3.4312, 1246.3, 0.00021093)] == \
        ["18.00", "3.431", "1246", "0.0002109"]
    assert format_metric("steps_to_success", None) == "-"
