"""Policies from short spec strings, all behind stable-baselines3's ``predict``
(:class:`~purl_gym_agents.common.policy.Policy`). :func:`load_policy` builds one:

``random``
    uniform random actions (seeded);
``planner``
    the PURL-II paper's two-phase scheme (:mod:`purl_gym_agents.policies.planner`);
``feedback-planner``
    the same planner and posture law closed on the observation, memoryless
    (:mod:`purl_gym_agents.policies.feedback`);
``ALGO:PATH``, ALGO ``sac``, ``td3``, ``ddpg``, ``ppo`` or ``tqc``
    a saved model of that algorithm (:data:`~purl_gym_agents.learning.registry.ALGORITHMS`;
    ``tqc``: sb3-contrib's TQC); ``model:PATH`` reads the algorithm from the ``config.yml``
    that :func:`purl_gym_agents.learning.train.train` wrote beside it;
``bc:PATH``
    a planner clone of :func:`purl_gym_agents.learning.dagger.imitate` (an SB3 SAC model, or
    the ``model.pt`` of its history and chunk form);
``residual:PATH``
    a learned correction on the planner's action (:mod:`purl_gym_agents.learning.residual`),
    with the scale its ``config.yml`` records;
``pretrained:ID[/WORLD]``
    the planner-free model shipped with the package for the task, trained in ``WORLD``
    (default ``kinematic``; :mod:`purl_gym_agents.loading.pretrained`);
``planner-residual:ID[/WORLD]``
    a shipped residual model, which runs the planner at every step.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from purl_gym_agents.common.policy import Policy
from purl_gym_agents.common.run_directory import CHUNKED_MODEL_FILE
from purl_gym_agents.learning.registry import ALGORITHMS, IMITATION, training_config
from purl_gym_agents.loading.pretrained import SHIPPED_KINDS, pretrained_model
from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy
from purl_gym_agents.policies.planner import PlannerPolicy
from purl_gym_agents.policies.random import RandomPolicy

__all__ = ["BUILT_IN", "POLICY_KINDS", "TRAINED_WITH", "load_policy", "parse_policy_spec",
           "policy_env_kwargs"]

BUILT_IN = ("random", "planner", "feedback-planner")
"""The policies that need no model."""
POLICY_KINDS = (*BUILT_IN, *ALGORITHMS, "model", *SHIPPED_KINDS)
"""What a spec may start with: a built-in policy, an algorithm of saved models, ``model``
(the algorithm its ``config.yml`` names) or a kind of shipped model (``pretrained``,
``planner-residual``)."""


def parse_policy_spec(spec: str) -> tuple[str, Path | None]:
    """Split a policy spec into its kind and model path, checking both; a shipped model
    (``pretrained:NAME``, ``planner-residual:NAME``) is returned as ``("model", its path)``.

    Raises
    ------
    ValueError
        On an unknown kind, a missing or superfluous path, an unknown pretrained name.
    FileNotFoundError
        If a model path does not exist.
    """
    kind, _, arg = spec.partition(":")
    if kind not in POLICY_KINDS:
        kinds = [*BUILT_IN, *(f"{k}:PATH" for k in (*ALGORITHMS, "model")),
                 *(f"{k}:ID[/WORLD]" for k in SHIPPED_KINDS)]
        raise ValueError(f"unknown policy {spec!r}; expected one of {', '.join(kinds)}")
    if kind in SHIPPED_KINDS:
        return "model", pretrained_model(arg, kind)
    needs_path = kind not in BUILT_IN
    if needs_path and not arg:
        raise ValueError(f"policy {kind!r} needs a path: {kind}:PATH")
    if not needs_path and arg:
        raise ValueError(f"policy {kind!r} takes no path, got {spec!r}")
    if needs_path and not Path(arg).is_file():
        raise FileNotFoundError(f"no saved model at {arg} (policy {spec!r})")
    return kind, Path(arg) if needs_path else None


TRAINED_WITH = ("control_type", "base_model")
"""The env arguments a trained model runs with unless told otherwise (:func:`policy_env_kwargs`)."""


def policy_env_kwargs(spec: str) -> dict[str, Any]:
    """The env arguments a policy runs with by default: a trained model's ``control_type`` and
    world (``base_model``), as its ``config.yml`` records them.

    A model acts in the action space it was trained in (twist or joint commands), and is
    evaluated in the world it learned in unless the caller overrides it (the benchmark runs
    every policy in both worlds); the built-in policies work with either and need nothing.
    """
    _, path = parse_policy_spec(spec)
    config = training_config(path) if path is not None else None
    trained = (config or {}).get("env_kwargs", {})
    return {k: trained[k] for k in TRAINED_WITH if trained.get(k)}


def _model_policy(kind: str, path: Path, env: gym.Env) -> Policy:
    """The saved model at ``path`` of algorithm ``kind`` (``model``: as its config says)."""
    if kind == "model":
        config = training_config(path)
        if config is None:
            raise FileNotFoundError(f"model:{path} needs the config.yml written beside "
                                    "it by purl-gym train; name the algorithm instead, "
                                    "e.g. sac:PATH")
        kind = config["algo"]
    if kind == IMITATION and path.name == CHUNKED_MODEL_FILE:
        from purl_gym_agents.learning.imitation_forms import load_chunked  # torch: train extra

        return load_chunked(path, env)
    return ALGORITHMS[kind].load(path, env)


def load_policy(spec: str, env: gym.Env | str, seed: int | None = None) -> Policy:
    """Build a policy from ``spec`` (see the module docstring) for ``env``.

    Parameters
    ----------
    env
        The environment (or its id) the policy will act in; model-based policies read the
        robot parameters and action scaling from its unwrapped instance.

    Raises
    ------
    ValueError
        On an unknown policy kind or a malformed spec.
    """
    kind, path = parse_policy_spec(spec)
    made = gym.make(env) if isinstance(env, str) else None
    target = made or env
    try:
        if path is not None:
            return _model_policy(kind, path, target)
        if kind == "random":
            return RandomPolicy(target.action_space, seed)
        if kind == "feedback-planner":
            return FeedbackPlannerPolicy(target.unwrapped)
        return PlannerPolicy(target.unwrapped)
    finally:
        if made is not None:
            made.close()
