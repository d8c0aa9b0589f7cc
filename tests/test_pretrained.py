"""The models shipped with the package (purl_gym_agents.loading.pretrained, pretrained:ID[/WORLD])."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest
import yaml

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.cli import main
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.learning.registry import training_config
from purl_gym_agents.loading.policies import load_policy, parse_policy_spec
from purl_gym_agents.loading.pretrained import pretrained_model, pretrained_names

REQUIRED = ("PurlReach-v0/kinematic", "PurlNavigate-v0/kinematic", "PurlCarry-v0/kinematic",
            "PurlPickAndPlace-v0/kinematic", "PurlCarry-v0/wheels", "PurlPickAndPlace-v0/wheels")
"""The shipped models docs/learners.md lists: one for every task, and the wheeled tasks that
carry the cube."""


def test_the_models_the_docs_list_are_shipped() -> None:
    assert set(REQUIRED) <= set(pretrained_names())


@pytest.mark.parametrize("name", pretrained_names())
def test_each_shipped_model_names_its_world_and_run_and_acts(name: str) -> None:
    env_id, world = name.split("/")
    path = pretrained_model(name)
    config = training_config(path)
    assert config["env_id"] == env_id and config["env_kwargs"]["base_model"] == world
    assert (path.parent / "source.yml").is_file()
    source = yaml.safe_load((path.parent / "source.yml").read_text())
    assert {"commit", "train_command", "seed", "success_rate"} <= set(source)
    env = gym.make(env_id, **config["env_kwargs"])
    policy = load_policy(f"pretrained:{name}", env)
    record = run_episode(policy, env, seed=0)
    env.close()
    assert record.steps > 0


def test_an_id_alone_means_the_kinematic_model_and_unknown_names_list_the_shipped() -> None:
    assert parse_policy_spec("pretrained:PurlCarry-v0") == \
        ("model", pretrained_model("PurlCarry-v0/kinematic"))
    for bad in ("Nope-v0", "PurlCarry-v0/moon", "", "PurlCarry-v0/wheels/x"):
        with pytest.raises(ValueError, match=r"shipped: .*PurlCarry-v0/kinematic"):
            parse_policy_spec(f"pretrained:{bad}")


def test_evaluate_runs_a_shipped_model_in_its_training_world(capsys) -> None:
    assert main(["evaluate", "--model", "pretrained:PurlCarry-v0/wheels", "--env",
                 "PurlCarry-v0", "--episodes", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["base_model"] == "wheels" and report["episodes"] == 1


@pytest.mark.slow
@pytest.mark.parametrize("name", pretrained_names())
def test_each_shipped_model_scores_its_recorded_success(name: str) -> None:
    """100 seeded episodes, as the record's evaluation command ran them."""
    from purl_gym_agents.common.rollout import run_episodes

    path = pretrained_model(name)
    source = yaml.safe_load((path.parent / "source.yml").read_text())
    config = training_config(path)
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"pretrained:{name}", env)
    records = run_episodes(policy, lambda: env, 100, 0, progress=False)
    assert sum(r.success for r in records) / 100 == pytest.approx(source["success_rate"])
