"""Which learner trains: the fast JAX pipeline or stock stable-baselines3 with torch.

Two learners take the same zoo-format hyperparameters (:mod:`purl_gym_agents.learning.train`):

``torch``
    stock stable-baselines3 and ``HerReplayBuffer``: the reference path.
``jax``
    :class:`purl_gym_agents.learning.jax_sac.EgocentricSAC` (sbx) with
    :class:`purl_gym_agents.learning.her_replay.ColumnarHerReplayBuffer`, taking ``UPDATE_EVERY``
    gradient steps in one compiled call every ``UPDATE_EVERY`` environment steps (the same
    number of updates per step as the file's ``train_freq=1, gradient_steps=1``), started
    from stock SB3's weights for the seed. XLA computes one call's updates on one thread of
    its own while the environment steps on the Python thread, so a run keeps two cores busy.
    SAC with ``EgocentricGoalExtractor`` and ReLU networks only; needs the extra
    ``purl-gym[fast]``.

``auto`` (``purl-gym train``'s default) picks ``jax`` where it applies and the extra is
installed, else ``torch``: on PurlReach-v0 the two learn alike against environment steps
(three seeds each, docs/learners.md), and the JAX learner takes 3-4x the steps per second.
"""

from __future__ import annotations

import importlib.util
import os
from typing import Any

from stable_baselines3 import HerReplayBuffer

from purl_gym_agents.learning.features import EgocentricGoalExtractor
from purl_gym_agents.learning.her_replay import ColumnarHerReplayBuffer
from purl_gym_agents.learning.registry import LEARNERS, algorithm

__all__ = ["FAST_EXTRA", "UPDATE_EVERY", "fast_applies", "make_learner", "resolve_learner"]

FAST_EXTRA = "pip install 'purl-gym[fast]'"
UPDATE_EVERY = 8
"""Environment steps between the compiled calls of the JAX learner, and gradient steps per call."""
_FAST_MODULES = ("jax", "flax", "optax", "sbx")
_SINGLE_THREAD_XLA = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def _missing_fast_modules() -> list[str]:
    return [name for name in _FAST_MODULES if importlib.util.find_spec(name) is None]


def fast_applies(algo: str, params: dict[str, Any]) -> bool:
    """Whether the JAX learner implements this configuration: SAC with a ``MultiInputPolicy``
    on ``EgocentricGoalExtractor`` features and ReLU networks, SB3's own replay buffers (no
    demonstration buffer) and no options outside sbx's ``SAC``."""
    kwargs = params.get("policy_kwargs") or {}
    buffer = params.get("replay_buffer_class")
    spec = algorithm(algo)
    return (spec.jax and params.get("policy", spec.policy) == "MultiInputPolicy"
            and buffer in (None, "HerReplayBuffer", HerReplayBuffer)
            and not params.get("demo_ratio")
            and kwargs.get("features_extractor_class") is EgocentricGoalExtractor
            and "activation_fn" not in kwargs
            and not params.get("use_sde") and not params.get("optimize_memory_usage"))


def resolve_learner(learner: str, algo: str, params: dict[str, Any]) -> str:
    """``"jax"`` or ``"torch"`` for a requested ``learner`` (one of :data:`LEARNERS`).

    Raises
    ------
    ValueError
        On an unknown back end, or ``"jax"`` for a configuration it does not implement.
    RuntimeError
        For ``"jax"`` without the ``fast`` extra installed, naming what is missing.
    """
    if learner not in LEARNERS:
        raise ValueError(f"learner must be one of {LEARNERS}, got {learner!r}")
    if learner == "torch":
        return "torch"
    applies = fast_applies(algo, params)
    missing = _missing_fast_modules()
    if learner == "auto":
        return "jax" if applies and not missing else "torch"
    if not applies:
        raise ValueError(f"the jax learner trains SAC with EgocentricGoalExtractor features, "
                         f"ReLU networks and SB3's own replay buffers only (no demo_ratio), "
                         f"not this {algo!r} "
                         f"configuration; use learner 'torch'")
    if missing:
        raise RuntimeError(f"the jax learner needs the optional extra purl-gym[fast] "
                           f"(missing: {', '.join(missing)}); install it with {FAST_EXTRA}, "
                           f"or train with learner 'torch'")
    return "jax"


def _jax_params(params: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameters for :class:`~purl_gym_agents.learning.jax_sac.EgocentricSAC`."""
    out = dict(params)
    torch_kwargs = dict(out.pop("policy_kwargs", None) or {})
    # the features are built into the JAX networks; torch's optimiser options do not apply
    out["policy_kwargs"] = {k: v for k, v in torch_kwargs.items()
                            if k not in ("features_extractor_class", "optimizer_kwargs")}
    out["torch_policy_kwargs"] = torch_kwargs
    if out.get("replay_buffer_class") in (HerReplayBuffer, "HerReplayBuffer"):
        out["replay_buffer_class"] = ColumnarHerReplayBuffer
    if "train_freq" not in out and "gradient_steps" not in out:
        out["train_freq"] = out["gradient_steps"] = UPDATE_EVERY
    return out


def make_learner(algo: str, learner: str, env: Any, seed: int, params: dict[str, Any],
                 tensorboard_log: str | None = None) -> Any:
    """An untrained model of ``algo`` on ``env`` with ``params`` (``policy`` included).

    ``learner`` is ``"jax"`` or ``"torch"`` (:func:`resolve_learner`); ``params`` is not
    changed.
    """
    params = dict(params)
    policy = params.pop("policy", algorithm(algo).policy)
    if learner == "torch":
        return algorithm(algo).model_class()(policy, env, seed=seed, verbose=0,
                               tensorboard_log=tensorboard_log, **params)
    os.environ.setdefault("XLA_FLAGS", _SINGLE_THREAD_XLA)
    from purl_gym_agents.learning.jax_sac import EgocentricSAC

    return EgocentricSAC(policy, env, seed=seed, verbose=0, tensorboard_log=tensorboard_log,
                         **_jax_params(params))
