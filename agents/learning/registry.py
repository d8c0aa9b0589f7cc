"""The learning algorithms, one :class:`Algorithm` each: the one place that names them.

Training (:mod:`~purl_gym_agents.learning.train`, :mod:`~purl_gym_agents.learning.dagger`),
loading (``ALGO:PATH`` and ``model:PATH`` policies), the benchmark, the results file and the
command line's choices all read :data:`ALGORITHMS`. Adding an algorithm is one entry here (and
its ``agents/hyperparams/<name>.yml``): its name, the class that saves and loads its models,
whether it learns off-policy (replay buffer, HER, demonstrations), the hyperparameter keys of
its own, and how a saved model of it becomes a policy.
"""

from __future__ import annotations

import importlib
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym

from purl_gym_agents.common import run_directory
from purl_gym_agents.common.policy import Policy
from purl_gym_agents.learning.residual import ResidualPlannerEnv, ResidualPolicy
from purl_gym_agents.learning.saved_paths import load_saved

__all__ = ["ALGORITHMS", "IMITATION", "LEARNERS", "OFF_POLICY", "TRAINED", "Algorithm",
           "algorithm", "training_config"]


@dataclass(frozen=True)
class Algorithm:
    """One learning algorithm.

    Attributes
    ----------
    name
        Its ``--algo`` and policy-spec name (``sac`` for ``sac:PATH``).
    library, class_name
        The module and class that save and load its models (a ``bc`` model is a SAC actor).
    summary
        What it is, for listings.
    off_policy
        It learns from a replay buffer: HER, demonstrations and ``demo_ratio`` apply.
    own_keys
        Hyperparameter keys of its own beyond the class's constructor and the zoo's keys.
    residual
        It learns a correction to the planner's action
        (:mod:`~purl_gym_agents.learning.residual`): trained without HER, from a zero residual.
    imitation
        It is trained by imitating the planner (:mod:`~purl_gym_agents.learning.dagger`),
        not by :func:`~purl_gym_agents.learning.train.train`.
    jax
        The JAX learner (:mod:`~purl_gym_agents.learning.learners`) implements it.
    policy
        The SB3 policy it is built with unless the hyperparameters name another.
    """

    name: str
    library: str
    class_name: str
    summary: str
    off_policy: bool = True
    own_keys: tuple[str, ...] = ("demo_ratio",)
    residual: bool = False
    imitation: bool = False
    jax: bool = False
    policy: str = "MultiInputPolicy"

    @property
    def hyperparams(self) -> str:
        """Its hyperparameter file, in the package's ``hyperparams/``."""
        return f"{self.name}.yml"

    def model_class(self) -> type:
        """The class that saves and loads its models (imports the train extra)."""
        return getattr(importlib.import_module(self.library), self.class_name)

    def load(self, path: Path, env: gym.Env) -> Policy:
        """The policy of the model saved at ``path``, acting in ``env``.

        Raises
        ------
        ValueError
            If the file is not a model of this algorithm, its spaces do not match ``env``'s,
            or (a residual learner) no ``config.yml`` of its run lies beside it.
        """
        if not self.residual:
            # HER models need an env with compute_reward to rebuild their replay buffer.
            return self._model(path, env)
        config = training_config(path) or {}
        scale = config.get("residual_scale")
        if config.get("algo") != self.name or not isinstance(scale, int | float):
            raise ValueError(f"{self.name}:{path} needs the config.yml of its purl-gym train "
                             f"--algo {self.name} run beside it (it records the residual_scale)")
        return ResidualPolicy(self._model(path, ResidualPlannerEnv(env, scale)), env.unwrapped,
                              scale)

    def _model(self, path: Path, env: gym.Env) -> Any:
        """The saved model at ``path``, its spaces checked against ``env``'s."""
        if not zipfile.is_zipfile(path):
            raise ValueError(f"{path} is not a saved SB3 model (not a zip archive)")
        try:
            # a model saved by purl-gym 0.1.0 names the old module paths (saved_paths)
            return load_saved(lambda: self.model_class().load(str(path), env=env, device="cpu"))
        except (zipfile.BadZipFile, KeyError, EOFError, RuntimeError, TypeError) as exc:
            raise ValueError(f"{path} is not a readable {self.name.upper()} model "
                             f"({type(exc).__name__}: {' '.join(str(exc).split())})") from None


_SB3 = "stable_baselines3"
ALGORITHMS: dict[str, Algorithm] = {a.name: a for a in (
    Algorithm("sac", _SB3, "SAC", "soft actor-critic", jax=True),
    Algorithm("td3", _SB3, "TD3", "twin delayed DDPG"),
    Algorithm("ddpg", _SB3, "DDPG", "deep deterministic policy gradient"),
    Algorithm("ppo", _SB3, "PPO", "proximal policy optimisation (for the Dense twins)",
              off_policy=False, own_keys=()),
    Algorithm("tqc", "sb3_contrib", "TQC", "sb3-contrib's truncated quantile critics"),
    Algorithm("residual", _SB3, "SAC", "SAC learning a correction to the planner's action",
              own_keys=("residual_scale", "residual_penalty"), residual=True),
    Algorithm("bc", _SB3, "SAC", "behaviour cloning + DAgger from the planner",
              own_keys=(), imitation=True),
)}
"""Every algorithm, by name, in the order the command line lists them."""
TRAINED = tuple(name for name, a in ALGORITHMS.items() if not a.imitation)
"""The algorithms :func:`~purl_gym_agents.learning.train.train` runs."""
OFF_POLICY = tuple(name for name in TRAINED if ALGORITHMS[name].off_policy)
"""The algorithms that learn from a replay buffer."""
IMITATION = next(name for name, a in ALGORITHMS.items() if a.imitation)
"""The imitation algorithm (:mod:`~purl_gym_agents.learning.dagger`)."""
LEARNERS = ("auto", "jax", "torch")
"""The learners that train an algorithm (``--learner``): the JAX one where it implements the
configuration and is installed, the JAX one (:attr:`Algorithm.jax`), stock SB3 in torch
(:mod:`~purl_gym_agents.learning.learners`)."""


def algorithm(name: str) -> Algorithm:
    """The algorithm called ``name``.

    Raises
    ------
    ValueError
        If there is none (the message lists them).
    """
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; expected one of {tuple(ALGORITHMS)}")
    return ALGORITHMS[name]


def training_config(path: Path) -> dict[str, Any] | None:
    """The ``config.yml`` of the run that saved the model at ``path``
    (:func:`purl_gym_agents.common.run_directory.training_config`, its algorithm one of
    :data:`ALGORITHMS`); None when there is none."""
    return run_directory.training_config(path, ALGORITHMS)

