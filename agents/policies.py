"""Policies behind one calling convention, stable-baselines3's ``predict``.

Every policy, trained or not, is called as::

    action, state = policy.predict(observation, state=None, episode_start=None,
                                   deterministic=True)

so evaluation and the benchmark run the paper's planner and the learners through the same
loop. :func:`load_policy` builds one from a short spec string:

``random``
    uniform random actions (seeded);
``planner``
    the PURL-II paper's two-phase scheme (:mod:`purl_gym_agents.planner_policy`);
``feedback-planner``
    the same planner and posture law closed on the observation, memoryless
    (:mod:`purl_gym_agents.feedback_planner`);
``sac:PATH``, ``td3:PATH``, ``ddpg:PATH``, ``ppo:PATH``, ``tqc:PATH``
    a saved SB3 model (``tqc``: sb3-contrib's TQC); ``model:PATH`` reads the algorithm from
    the ``config.yml`` that :func:`purl_gym_agents.train.train` wrote beside it;
``bc:PATH``
    a planner clone of :func:`purl_gym_agents.dagger.imitate` (an SB3 SAC model);
``residual:PATH``
    a learned correction on the planner's action (:mod:`purl_gym_agents.residual`), with the
    scale its ``config.yml`` records;
``pretrained:ID[/WORLD]``
    a model shipped with the package (:mod:`purl_gym_agents.pretrained`), trained in ``WORLD``
    (default ``kinematic``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np

__all__ = ["POLICY_KINDS", "TRAINED_WITH", "Policy", "RandomPolicy", "load_policy", "parse_policy_spec",
           "policy_env_kwargs", "sb3_class", "training_config"]

POLICY_KINDS = ("random", "planner", "feedback-planner", "sac", "td3", "ddpg", "ppo", "tqc", "bc",
                "residual", "model", "pretrained")
_SB3_CLASS = {"bc": "SAC", "residual": "SAC"}
"""The SB3 class of a kind whose name is not one (a bc model is a SAC actor, a residual
learner a SAC model)."""
_CONTRIB = ("tqc",)
"""The kinds whose class is sb3-contrib's, not stable-baselines3's."""
_BUILT_IN = ("random", "planner", "feedback-planner")
"""The kinds that need no saved model."""


def sb3_class(kind: str) -> type:
    """The stable-baselines3 class (sb3-contrib's for ``tqc``) that saves and loads models of
    ``kind``: ``SAC`` for ``sac``, ``bc`` and ``residual``, ``TQC`` for ``tqc``, ..."""
    if kind in _CONTRIB:
        import sb3_contrib as library
    else:
        import stable_baselines3 as library
    return getattr(library, _SB3_CLASS.get(kind, kind.upper()))


@runtime_checkable
class Policy(Protocol):
    """Anything with stable-baselines3's ``predict``: the built-in policies and saved SB3 models.

    ``isinstance(obj, Policy)`` checks only that ``obj`` has a ``predict`` method.
    """

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for ``observation`` (or a batch of them) and the next recurrent state."""
        ...


class RandomPolicy:
    """Uniform random actions from the action space, seeded for reproducible benchmarks.

    :func:`purl_gym_agents.rollout.run_episode` reseeds it with each episode's seed
    (:meth:`seed_episode`), so its actions do not depend on how episodes are spread over
    workers.
    """

    def __init__(self, action_space: gym.spaces.Box, seed: int | None = None) -> None:
        self.action_space = action_space
        self.rng = np.random.default_rng(seed)

    def seed_episode(self, seed: int) -> None:
        """Restart the action stream for the episode reset with ``seed``."""
        self.rng = np.random.default_rng(seed)

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        low, high = self.action_space.low, self.action_space.high
        return self.rng.uniform(low, high).astype(self.action_space.dtype), None


def _sb3_model(algo: str, path: Path, env: gym.Env):
    """The SB3 model saved at ``path``.

    Raises
    ------
    ValueError
        If the file is not an SB3 model of ``algo``, or its spaces do not match ``env``'s.
    """
    import zipfile

    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a saved SB3 model (not a zip archive)")
    try:
        return sb3_class(algo).load(str(path), env=env, device="cpu")
    except (zipfile.BadZipFile, KeyError, EOFError, RuntimeError, TypeError) as exc:
        raise ValueError(f"{path} is not a readable {algo.upper()} model "
                         f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None


def parse_policy_spec(spec: str) -> tuple[str, Path | None]:
    """Split a policy spec into its kind and model path, checking both; a shipped model
    (``pretrained:NAME``) is returned as ``("model", its path)``.

    Raises
    ------
    ValueError
        On an unknown kind, a missing or superfluous path, an unknown pretrained name.
    FileNotFoundError
        If a model path does not exist.
    """
    kind, _, arg = spec.partition(":")
    if kind not in POLICY_KINDS:
        raise ValueError(f"unknown policy {spec!r}; expected one of random, planner, "
                         "feedback-planner, sac:PATH, td3:PATH, ddpg:PATH, ppo:PATH, tqc:PATH, "
                         "bc:PATH, residual:PATH, model:PATH, pretrained:ID[/WORLD]")
    if kind == "pretrained":
        from purl_gym_agents.pretrained import pretrained_model

        return "model", pretrained_model(arg)
    needs_path = kind not in _BUILT_IN
    if needs_path and not arg:
        raise ValueError(f"policy {kind!r} needs a path: {kind}:PATH")
    if not needs_path and arg:
        raise ValueError(f"policy {kind!r} takes no path, got {spec!r}")
    if needs_path and not Path(arg).is_file():
        raise FileNotFoundError(f"no saved model at {arg} (policy {spec!r})")
    return kind, Path(arg) if needs_path else None


def training_config(path: Path) -> dict[str, Any] | None:
    """The ``config.yml`` that :func:`purl_gym_agents.train.train` wrote for a model saved at ``path``.

    The final model lies beside it, checkpoints and the best model one folder further down;
    None when there is none.
    """
    import yaml

    for folder in (path.parent, path.parent.parent):
        config = folder / "config.yml"
        if config.is_file():
            try:
                loaded = yaml.safe_load(config.read_text())
            except (yaml.YAMLError, UnicodeDecodeError) as exc:
                raise ValueError(f"{config} is not valid YAML: {' '.join(str(exc).split())}") \
                    from None
            return _checked_config(loaded, config)
    return None


_ALGOS = tuple(k for k in POLICY_KINDS if k not in (*_BUILT_IN, "model", "pretrained"))


def _checked_config(config: Any, where: Path) -> dict[str, Any]:
    """A training ``config.yml`` checked for what loading a model reads from it.

    Raises
    ------
    ValueError
        If it is not a mapping, names an unknown algorithm, or has ``env_kwargs`` that are
        not a mapping or name keyword arguments the environments do not take.
    """
    import inspect

    from purl_gym.envs import PurlEnv

    if not isinstance(config, dict):
        raise ValueError(f"{where} is not a training configuration (a mapping)")
    if config.get("algo") not in _ALGOS:
        raise ValueError(f"{where}: unknown algo {config.get('algo')!r}; expected one of {_ALGOS}")
    env_kwargs = config.get("env_kwargs", {})
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"{where}: env_kwargs must be a mapping, got {env_kwargs!r}")
    accepted = set(inspect.signature(PurlEnv).parameters) - {"task"}
    unknown = sorted(set(env_kwargs) - accepted)
    if unknown:
        raise ValueError(f"{where}: unknown env_kwargs {unknown}; the environments take "
                         f"{sorted(accepted)}")
    return config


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


def _residual_policy(path: Path, env: gym.Env) -> Policy:
    """The residual learner saved at ``path`` with its planner, at its recorded scale.

    Raises
    ------
    ValueError
        If no ``config.yml`` of a residual run lies beside the model.
    """
    from purl_gym_agents.residual import ResidualPlannerEnv, ResidualPolicy

    config = training_config(path) or {}
    scale = config.get("residual_scale")
    if config.get("algo") != "residual" or not isinstance(scale, int | float):
        raise ValueError(f"residual:{path} needs the config.yml of its purl-gym train --algo "
                         "residual run beside it (it records the residual_scale)")
    wrapped = ResidualPlannerEnv(env, scale)
    return ResidualPolicy(_sb3_model("residual", path, wrapped), env.unwrapped, scale)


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
            if kind == "model":
                config = training_config(path)
                if config is None:
                    raise FileNotFoundError(f"model:{path} needs the config.yml written beside "
                                            "it by purl-gym train; name the algorithm instead, "
                                            "e.g. sac:PATH")
                kind = config["algo"]
            if kind == "residual":
                return _residual_policy(path, target)
            # HER models need an env with compute_reward to rebuild their replay buffer.
            return _sb3_model(kind, path, target)
        if kind == "random":
            return RandomPolicy(target.action_space, seed)
        if kind == "feedback-planner":
            from purl_gym_agents.feedback_planner import FeedbackPlannerPolicy

            return FeedbackPlannerPolicy(target.unwrapped)
        from purl_gym_agents.planner_policy import PlannerPolicy

        return PlannerPolicy(target.unwrapped)
    finally:
        if made is not None:
            made.close()
