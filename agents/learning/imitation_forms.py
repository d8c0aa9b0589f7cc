"""The policy forms ``purl-gym train --algo bc`` fits, and the recipe keys of ``bc.yml``.

* ``history: 1, chunk: 1`` (the default): the actor of a stable-baselines3 SAC model, saved as
  its ``model.zip`` (loads as ``bc:PATH``; reinforcement learning can start from it).
* ``history > 1`` or ``chunk > 1``: a :class:`~purl_gym_agents.learning.action_chunks.ChunkedActor`
  on the last ``history`` observations predicting ``chunk`` actions, executed with temporal
  ensembling; saved as ``model.pt`` (its ``state_dict``, shape and features extractor), loaded
  by :func:`load_chunked` (``bc:PATH`` and ``model:PATH`` in ``evaluate`` and ``benchmark``).

Both fit the expert's labels with the loss ``loss`` and the step weights ``near_goal_weight``
(:mod:`~purl_gym_agents.learning.imitation`).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from purl_gym.files import atomic_path
from purl_gym_agents.common.rollout import run_episodes
from purl_gym_agents.common.run_directory import CHUNKED_MODEL_FILE, MODEL_FILE
from purl_gym_agents.learning import features
from purl_gym_agents.learning.action_chunks import ChunkedActor, ChunkedPolicy, windows
from purl_gym_agents.learning.experts import EXPERTS
from purl_gym_agents.learning.features import StandardisedEgocentricExtractor
from purl_gym_agents.learning.imitation import LOSSES, Demonstrations, fit, fit_actor, goal_weights
from purl_gym_agents.learning.registry import IMITATION, algorithm
from purl_gym_agents.learning.train import evaluate_model

__all__ = ["RECIPE_DEFAULTS", "check_recipe", "load_chunked", "make_learner",
           "recipe_name"]

RECIPE_DEFAULTS: dict[str, Any] = {"expert": "planner", "loss": "mse", "near_goal_weight": 0.0,
                                   "history": 1, "chunk": 1, "ensemble_decay": 0.01,
                                   "dagger_beta": 0.0, "rate_twins": 0}
"""The optional keys of a ``bc.yml`` section and their defaults."""
MAX_HISTORY, MAX_CHUNK, MAX_RATE_TWINS = 4, 16, 4
DEFAULT_NET_ARCH = [256, 256]
"""The hidden layers of the history and chunk form where ``policy_kwargs`` names none, and
the network a recipe name leaves unsaid."""


def check_recipe(params: dict[str, Any]) -> None:
    """Check the recipe keys of a ``bc.yml`` section (absent ones take their defaults).

    Raises
    ------
    ValueError
        Naming the key and what it takes.
    """
    recipe = {**RECIPE_DEFAULTS, **params}
    for key, names in (("expert", EXPERTS), ("loss", LOSSES)):
        if recipe[key] not in names:
            raise ValueError(f"bc hyperparameter {key} must be one of {sorted(names)}, "
                             f"got {recipe[key]!r}")
    for key, low, high in (("history", 1, MAX_HISTORY), ("chunk", 1, MAX_CHUNK),
                           ("rate_twins", 0, MAX_RATE_TWINS)):
        value = recipe[key]
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ValueError(f"bc hyperparameter {key} must be an integer in [{low}, {high}], "
                             f"got {value!r}")
    for key in ("near_goal_weight", "ensemble_decay"):
        value = recipe[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
            raise ValueError(f"bc hyperparameter {key} must be a number >= 0, got {value!r}")
    if recipe["rate_twins"] and (recipe["expert"] != "feedback-planner" or recipe["history"] > 1
                  or recipe["chunk"] > 1):
        raise ValueError("bc hyperparameter rate_twins needs expert feedback-planner (a twin's "
                         "label is the expert's at an observation no episode met) and history "
                         "and chunk 1 (a twin follows no step)")
    beta = recipe["dagger_beta"]
    if isinstance(beta, bool) or not isinstance(beta, int | float) or not 0 <= beta < 1:
        raise ValueError(f"bc hyperparameter dagger_beta must be a number in [0, 1), "
                         f"got {beta!r}")


def recipe_name(params: dict[str, Any]) -> str:
    """What tells one imitation recipe from another in a results table: the expert, the
    features extractor, the loss, and the network, the form and fine-tuning where they are not
    the defaults (``, feedback-planner, RobotFrameExtractor, l1, chunk 4``; a ``net_arch``
    other than [256, 256] as ``net 512x512x512``); empty for a section without an ``expert``
    key (written before the recipe keys existed)."""
    if "expert" not in params:
        return ""
    kwargs = params.get("policy_kwargs") or {}
    extractor = kwargs.get("features_extractor_class", "")
    parts = [params["expert"], getattr(extractor, "__name__", str(extractor)), params["loss"]]
    net = list(kwargs.get("net_arch", DEFAULT_NET_ARCH))
    if net != DEFAULT_NET_ARCH:
        parts.append("net " + "x".join(str(width) for width in net))
    parts += [f"{key} {params[key]}" for key in ("history", "chunk") if params.get(key, 1) > 1]
    if params.get("near_goal_weight"):
        parts.append(f"near-goal weight {params['near_goal_weight']:g}")
    if params.get("dagger_beta"):
        parts.append(f"beta {params['dagger_beta']:g}^i")
    if params.get("rate_twins"):
        parts.append(f"{params['rate_twins']} rate twins")
    if params.get("finetune_steps"):
        parts.append(f"+{params['finetune_steps']} {params['finetune_algo']} steps")
    return "".join(f", {p}" for p in parts if p)


class _SacClone:
    """The memoryless form: a SAC model's actor."""

    def __init__(self, env: gym.Env, params: dict[str, Any], seed: int) -> None:
        spec = algorithm(IMITATION)
        self.model = spec.model_class()(spec.policy, env, buffer_size=1, seed=seed, device="cpu",
                                        policy_kwargs=copy.deepcopy(params.get("policy_kwargs")))
        self.policy, self.actor = self.model, self.model.policy.actor
        self.extractor = self.actor.features_extractor

    def fit(self, data: Demonstrations, optimizer: Any, params: dict[str, Any],
            rng: np.random.Generator) -> float:
        return fit_actor(self.actor, optimizer, data, params["epochs"], params["batch_size"], rng,
                         params["loss"], goal_weights(data, params["near_goal_weight"]))

    def save(self, out: Path) -> Path:
        with atomic_path(out / MODEL_FILE) as tmp:
            self.model.save(tmp)
        return out / MODEL_FILE

    def success(self, path: Path, env_id: str, make_env: Any, episodes: int, seed: int,
                env_kwargs: dict[str, Any]) -> float:
        return evaluate_model(path, env_id, episodes, seed, env_kwargs)


class _Chunked:
    """The history and action-chunk form (:mod:`~purl_gym_agents.learning.action_chunks`)."""

    def __init__(self, env: gym.Env, params: dict[str, Any], seed: int) -> None:
        torch.manual_seed(seed)
        kwargs = dict(params.get("policy_kwargs") or {})
        extractor_class = kwargs.get("features_extractor_class", StandardisedEgocentricExtractor)
        self.extractor = extractor_class(env.observation_space)
        self.net_arch = list(kwargs.get("net_arch", DEFAULT_NET_ARCH))
        self.actor = ChunkedActor(self.extractor, env.action_space.shape[0], params["history"],
                                  params["chunk"], self.net_arch)
        self.policy = ChunkedPolicy(self.actor, params["ensemble_decay"])

    def fit(self, data: Demonstrations, optimizer: Any, params: dict[str, Any],
            rng: np.random.Generator) -> float:
        inputs, targets, mask = windows(data, params["history"], params["chunk"])
        weights = goal_weights(data, params["near_goal_weight"])[:, None] * mask
        frames = data.tensors()
        return fit(lambda index: self.actor({k: v[inputs[index]] for k, v in frames.items()}),
                   torch.as_tensor(data.actions[targets]), torch.as_tensor(weights, dtype=torch.float32),
                   optimizer, params["epochs"], params["batch_size"], rng, params["loss"])

    def save(self, out: Path) -> Path:
        with atomic_path(out / CHUNKED_MODEL_FILE) as tmp:
            torch.save({"history": self.actor.history, "chunk": self.actor.chunk,
                        "decay": self.policy.decay, "net_arch": self.net_arch,
                        "extractor": type(self.extractor).__name__,
                        "state_dict": self.actor.state_dict()}, tmp)
        return out / CHUNKED_MODEL_FILE

    def success(self, path: Path, env_id: str, make_env: Any, episodes: int, seed: int,
                env_kwargs: dict[str, Any]) -> float:
        records = run_episodes(self.policy, make_env, episodes, seed, progress=False)
        return float(np.mean([r.success for r in records]))


def load_chunked(path: Path, env: gym.Env) -> ChunkedPolicy:
    """The history and chunk form saved at ``path`` (a ``model.pt``), for ``env``'s spaces.

    Raises
    ------
    ValueError
        If the file is not such a model.
    """
    try:
        saved = torch.load(path, weights_only=True)
        extractor = getattr(features, saved["extractor"])
        if not (isinstance(extractor, type)
                and issubclass(extractor, StandardisedEgocentricExtractor)):
            raise TypeError(saved["extractor"])
        actor = ChunkedActor(extractor(env.observation_space), env.action_space.shape[0],
                             saved["history"], saved["chunk"], saved["net_arch"])
        actor.load_state_dict(saved["state_dict"])
    except (KeyError, TypeError, AttributeError, RuntimeError, EOFError) as exc:
        raise ValueError(f"{path} is not a bc history/chunk model ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())})") from None
    return ChunkedPolicy(actor, saved["decay"])


def make_learner(env: gym.Env, params: dict[str, Any], seed: int) -> _SacClone | _Chunked:
    """The untrained learner of the form ``params`` names, for ``env``'s spaces: an object
    with ``policy`` (acts through ``predict``), ``actor`` (the module fitted), ``extractor``
    (standardised once on round 0's data), ``fit``, ``save`` and ``success``."""
    if params["history"] == 1 and params["chunk"] == 1:
        return _SacClone(env, params, seed)
    return _Chunked(env, params, seed)
