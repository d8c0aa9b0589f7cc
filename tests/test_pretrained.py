"""The models shipped with the package (purl_gym_agents.loading.pretrained):
planner-free as pretrained:ID[/WORLD], residual on the planner as planner-residual:ID[/WORLD]."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.cli import main
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.posture import PostureRegulator
from purl_gym_agents.learning.registry import ALGORITHMS, training_config
from purl_gym_agents.loading.policies import load_policy, parse_policy_spec
from purl_gym_agents.loading.pretrained import SHIPPED_KINDS, pretrained_model, pretrained_names
from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy
from purl_gym_agents.policies.planner import PlannerPolicy

REQUIRED = {"pretrained": ("PurlReach-v0/kinematic", "PurlReach-v0/wheels",
                           "PurlNavigate-v0/kinematic", "PurlNavigate-v0/wheels"),
            "planner-residual": ("PurlNavigate-v0/kinematic", "PurlCarry-v0/kinematic",
                                 "PurlCarry-v0/wheels", "PurlPickAndPlace-v0/kinematic",
                                 "PurlPickAndPlace-v0/wheels")}
"""The shipped models docs/learners.md lists: a planner-free learner of each task and world it
was learned in, and the residual learners, which run the planner."""
SHIPPED = [(kind, name) for kind in SHIPPED_KINDS for name in pretrained_names(kind)]


def test_the_models_the_docs_list_are_shipped() -> None:
    for kind, names in REQUIRED.items():
        assert set(names) <= set(pretrained_names(kind)), kind


@pytest.mark.parametrize(("kind", "name"), SHIPPED)
def test_each_shipped_model_names_its_world_and_run_and_acts(kind: str, name: str) -> None:
    env_id, world = name.split("/")
    path = pretrained_model(name, kind)
    config = training_config(path)
    assert config["env_id"] == env_id and config["env_kwargs"]["base_model"] == world
    assert (path.parent / "source.yml").is_file()
    source = yaml.safe_load((path.parent / "source.yml").read_text())
    assert {"commit", "train_command", "seed", "success_rate"} <= set(source)
    env = gym.make(env_id, **config["env_kwargs"])
    policy = load_policy(f"{kind}:{name}", env)
    record = run_episode(policy, env, seed=0)
    env.close()
    assert record.steps > 0


def _runs_the_planner(kind: str, name: str) -> bool:
    return ALGORITHMS[training_config(pretrained_model(name, kind))["algo"]].residual


@pytest.mark.parametrize(("kind", "name"), SHIPPED)
def test_the_name_says_whether_the_model_runs_the_planner(kind: str, name: str) -> None:
    assert _runs_the_planner(kind, name) == (kind == "planner-residual")


@pytest.fixture
def planner_raises(monkeypatch):
    """Every way into the planners raises: both planner policies, the plan problem (29) that
    every optimal configuration is solved from, and the Lyapunov posture law."""
    def refuse(*args, **kwargs):
        raise AssertionError("the planner was called")

    for owner, name in ((PlannerPolicy, "predict"), (FeedbackPlannerPolicy, "predict"),
                        (PlanProblem, "__init__"), (PostureRegulator, "__call__")):
        monkeypatch.setattr(owner, name, refuse)


@pytest.mark.parametrize("name", pretrained_names())
def test_a_planner_free_model_acts_with_the_planner_made_to_raise(name, planner_raises) -> None:
    config = training_config(pretrained_model(name))
    env = gym.make(config["env_id"], **config["env_kwargs"])
    record = run_episode(load_policy(f"pretrained:{name}", env), env, seed=0)
    env.close()
    assert record.steps > 0


@pytest.mark.parametrize("name", pretrained_names())
def test_a_planner_free_model_acts_through_the_sb3_class_its_config_names(name: str) -> None:
    """``ALGO.load(path).predict(obs, deterministic=True)``, with nothing of purl-gym's
    loading in between, gives the actions of ``pretrained:NAME``."""
    import importlib

    path = pretrained_model(name)
    config = training_config(path)
    library = "sb3_contrib" if config["algo"] == "tqc" else "stable_baselines3"
    model = getattr(importlib.import_module(library), config["algo"].upper()).load(path, device="cpu")
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"pretrained:{name}", env)
    obs, _ = env.reset(seed=1)
    for _ in range(20):
        action, _ = model.predict(obs, deterministic=True)
        np.testing.assert_array_equal(action, policy.predict(obs, deterministic=True)[0])
        obs, *_ = env.step(action)
    env.close()


def test_a_residual_model_runs_the_planner_and_so_raises(planner_raises) -> None:
    """The check above can fail: a model that runs the planner trips it at its first action."""
    name = pretrained_names("planner-residual")[0]
    config = training_config(pretrained_model(name, "planner-residual"))
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"planner-residual:{name}", env)
    with pytest.raises(AssertionError, match="the planner was called"):
        run_episode(policy, env, seed=0)
    env.close()


def test_an_id_alone_means_the_kinematic_model_and_unknown_names_list_the_shipped() -> None:
    assert parse_policy_spec("pretrained:PurlReach-v0") == \
        ("model", pretrained_model("PurlReach-v0/kinematic"))
    assert parse_policy_spec("planner-residual:PurlCarry-v0") == \
        ("model", pretrained_model("PurlCarry-v0/kinematic", "planner-residual"))
    listed = r"pretrained: .*PurlReach-v0/wheels.*; planner-residual: .*PurlCarry-v0/kinematic"
    for bad in ("Nope-v0", "PurlReach-v0/moon", "", "PurlReach-v0/wheels/x",
                "PurlCarry-v0", "planner-residual/PurlCarry-v0"):  # no planner-free Carry model
        with pytest.raises(ValueError, match=listed):
            parse_policy_spec(f"pretrained:{bad}")
    with pytest.raises(ValueError, match=listed):
        parse_policy_spec("planner-residual:PurlReach-v0")
    with pytest.raises(ValueError, match="it is shipped as planner-residual:PurlCarry-v0/wheels;"):
        parse_policy_spec("pretrained:PurlCarry-v0/wheels")


def test_evaluate_runs_a_shipped_model_in_its_training_world(capsys) -> None:
    assert main(["evaluate", "--model", "planner-residual:PurlCarry-v0/wheels", "--env",
                 "PurlCarry-v0", "--episodes", "1", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert report["base_model"] == "wheels" and report["episodes"] == 1


@pytest.mark.slow
@pytest.mark.parametrize(("kind", "name"), SHIPPED)
def test_each_shipped_model_scores_its_recorded_success(kind: str, name: str) -> None:
    """100 seeded episodes, as the record's evaluation command ran them."""
    from purl_gym_agents.common.rollout import run_episodes

    path = pretrained_model(name, kind)
    source = yaml.safe_load((path.parent / "source.yml").read_text())
    config = training_config(path)
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"{kind}:{name}", env)
    records = run_episodes(policy, lambda: env, 100, 0, progress=False)
    assert sum(r.success for r in records) / 100 == pytest.approx(source["success_rate"])
