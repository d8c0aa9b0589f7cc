"""Which learner trains: the fast JAX pipeline or stock stable-baselines3 with torch.

Two back ends take the same zoo-format hyperparameters (:mod:`purl_gym_agents.train`):

``torch``
    stock stable-baselines3 and ``HerReplayBuffer``: the reference path.
``jax``
    :class:`purl_gym_agents.jax_sac.EgocentricSAC` (sbx) with
    :class:`purl_gym_agents.her_replay.ColumnarHerReplayBuffer`, taking ``UPDATE_EVERY``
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

__all__ = ["BACKENDS", "FAST_EXTRA", "UPDATE_EVERY", "fast_applies", "make_learner", "resolve_backend"]

BACKENDS = ("auto", "jax", "torch")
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
    from stable_baselines3 import HerReplayBuffer

    from purl_gym_agents.features import EgocentricGoalExtractor

    kwargs = params.get("policy_kwargs") or {}
    buffer = params.get("replay_buffer_class")
    return (algo == "sac" and params.get("policy", "MultiInputPolicy") == "MultiInputPolicy"
            and buffer in (None, "HerReplayBuffer", HerReplayBuffer)
            and not params.get("demo_ratio")
            and kwargs.get("features_extractor_class") is EgocentricGoalExtractor
            and "activation_fn" not in kwargs
            and not params.get("use_sde") and not params.get("optimize_memory_usage"))


def resolve_backend(backend: str, algo: str, params: dict[str, Any]) -> str:
    """``"jax"`` or ``"torch"`` for a requested ``backend`` (one of :data:`BACKENDS`).

    Raises
    ------
    ValueError
        On an unknown back end, or ``"jax"`` for a configuration it does not implement.
    RuntimeError
        For ``"jax"`` without the ``fast`` extra installed, naming what is missing.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "torch":
        return "torch"
    applies = fast_applies(algo, params)
    missing = _missing_fast_modules()
    if backend == "auto":
        return "jax" if applies and not missing else "torch"
    if not applies:
        raise ValueError(f"the jax backend trains SAC with EgocentricGoalExtractor features, "
                         f"ReLU networks and SB3's own replay buffers only (no demo_ratio), "
                         f"not this {algo!r} "
                         f"configuration; use backend 'torch'")
    if missing:
        raise RuntimeError(f"the jax backend needs the optional extra purl-gym[fast] "
                           f"(missing: {', '.join(missing)}); install it with {FAST_EXTRA}, "
                           f"or train with backend 'torch'")
    return "jax"


def _jax_params(params: dict[str, Any]) -> dict[str, Any]:
    """The hyperparameters for :class:`~purl_gym_agents.jax_sac.EgocentricSAC`."""
    from stable_baselines3 import HerReplayBuffer

    from purl_gym_agents.her_replay import ColumnarHerReplayBuffer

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


def make_learner(algo: str, backend: str, env: Any, seed: int, params: dict[str, Any],
                 tensorboard_log: str | None = None) -> Any:
    """An untrained model of ``algo`` on ``env`` with ``params`` (``policy`` included).

    ``backend`` is ``"jax"`` or ``"torch"`` (:func:`resolve_backend`); ``params`` is not
    changed.
    """
    params = dict(params)
    policy = params.pop("policy", "MultiInputPolicy")
    if backend == "torch":
        from purl_gym_agents.policies import sb3_class

        return sb3_class(algo)(policy, env, seed=seed, verbose=0,
                               tensorboard_log=tensorboard_log, **params)
    os.environ.setdefault("XLA_FLAGS", _SINGLE_THREAD_XLA)
    from purl_gym_agents.jax_sac import EgocentricSAC

    return EgocentricSAC(policy, env, seed=seed, verbose=0, tensorboard_log=tensorboard_log,
                         **_jax_params(params))
