"""The models shipped with the package (purl_gym_agents.loading.pretrained, pretrained:ID[/WORLD])."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest
import yaml

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.cli import main
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.posture import PostureRegulator
from purl_gym_agents.learning.registry import ALGORITHMS, training_config
from purl_gym_agents.loading.policies import load_policy, parse_policy_spec
from purl_gym_agents.loading.pretrained import pretrained_model, pretrained_names
from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy
from purl_gym_agents.policies.planner import PlannerPolicy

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


def _runs_the_planner(name: str) -> bool:
    return ALGORITHMS[training_config(pretrained_model(name))["algo"]].residual


@pytest.fixture
def planner_raises(monkeypatch):
    """Every way into the planners raises: both planner policies, the plan problem (29) that
    every optimal configuration is solved from, and the Lyapunov posture law."""
    def refuse(*args, **kwargs):
        raise AssertionError("the planner was called")

    for owner, name in ((PlannerPolicy, "predict"), (FeedbackPlannerPolicy, "predict"),
                        (PlanProblem, "__init__"), (PostureRegulator, "__call__")):
        monkeypatch.setattr(owner, name, refuse)


@pytest.mark.parametrize("name", [n for n in pretrained_names() if not _runs_the_planner(n)])
def test_a_planner_free_model_acts_with_the_planner_made_to_raise(name, planner_raises) -> None:
    config = training_config(pretrained_model(name))
    env = gym.make(config["env_id"], **config["env_kwargs"])
    record = run_episode(load_policy(f"pretrained:{name}", env), env, seed=0)
    env.close()
    assert record.steps > 0


def test_a_residual_model_runs_the_planner_and_so_raises(planner_raises) -> None:
    """The check above can fail: a model that runs the planner trips it at its first action."""
    name = next(n for n in pretrained_names() if _runs_the_planner(n))
    config = training_config(pretrained_model(name))
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"pretrained:{name}", env)
    with pytest.raises(AssertionError, match="the planner was called"):
        run_episode(policy, env, seed=0)
    env.close()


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
