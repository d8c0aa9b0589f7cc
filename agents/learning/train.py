"""Training stable-baselines3 agents on the purl-gym environments.

A run is planned first (:func:`plan_training`: every argument checked, the hyperparameters
resolved, the learner chosen; nothing built) and then run into its run directory
(:func:`run_training`, the files of :mod:`purl_gym_agents.common.run_directory`);
:func:`train` does both. The hyperparameters come from ``agents/hyperparams/<algo>.yml``
(:mod:`~purl_gym_agents.learning.hyperparams`).
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

import purl_gym
from purl_gym.files import atomic_path
from purl_gym_agents.common.numerics import numerics_record, pin_numerics
from purl_gym_agents.common.rollout import run_episodes
from purl_gym_agents.common.run_directory import (
    EVALUATION_SEED,
    FINAL_EVALUATION_SEED,
    MODEL_FILE,
    TENSORBOARD_DIR,
    TrainResult,
    empty_run_directory,
    library_versions,
    write_config,
)
from purl_gym_agents.learning.callbacks import ProgressBar, RunEvaluation
from purl_gym_agents.learning.checkpoint import ResumeCheckpoint, capture, read_checkpoint, restore
from purl_gym_agents.learning.demonstrations import add_demonstrations
from purl_gym_agents.learning.hyperparams import (
    DEMO_RATIO,
    check_train_arguments,
    load_hyperparams,
    set_demonstration_buffer,
    set_replay_buffer,
    yaml_ready,
)
from purl_gym_agents.learning.learners import make_learner, resolve_learner
from purl_gym_agents.learning.registry import algorithm, training_config
from purl_gym_agents.learning.residual import ResidualPlannerEnv, zero_residual
from purl_gym_agents.learning.resumable_env import resumable_vec_env

__all__ = ["VEC_ENVS", "TrainingPlan", "evaluate_model", "plan_training", "resume_training",
           "run_training", "train"]

VEC_ENVS = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
"""The vectorised envs a run steps in: in-process, or one process per environment."""


@dataclass(frozen=True)
class TrainingPlan:
    """One checked training run, ready to build: what :func:`run_training` needs.

    ``params`` are the algorithm's constructor arguments (``policy`` and the replay buffer
    included); ``learner`` is ``"jax"`` or ``"torch"``.
    """

    env_id: str
    algo: str
    seed: int
    timesteps: int
    n_envs: int
    her: bool
    env_kwargs: dict[str, Any]
    params: dict[str, Any]
    learner: str
    vec_env: str = "dummy"
    torch_threads: int = 1
    eval_freq: int = 5_000
    eval_episodes: int = 20
    checkpoint_freq: int = 25_000
    demonstrations: int = 0
    demo_ratio: float | None = None
    residual_scale: float | None = None
    residual_penalty: float = 0.0
    progress: bool = True

    def for_seed(self, seed: int) -> TrainingPlan:
        """The same run with another seed (and no progress bar: one of several)."""
        return dataclasses.replace(self, seed=seed, progress=False)

    def config(self) -> dict[str, Any]:
        """The run's ``config.yml`` record, before training adds to it."""
        params = dict(self.params)
        policy = params.pop("policy")
        saved = {"env_id": self.env_id, "algo": self.algo, "seed": self.seed,
                 "timesteps": self.timesteps, "n_envs": self.n_envs, "her": self.her,
                 "env_kwargs": self.env_kwargs, "torch_threads": self.torch_threads,
                 "demonstrations": self.demonstrations, "demo_ratio": self.demo_ratio,
                 "backend": self.learner, "vec_env": self.vec_env, "eval_freq": self.eval_freq,
                 "eval_episodes": self.eval_episodes, "checkpoint_freq": self.checkpoint_freq,
                 "hyperparams": yaml_ready(params), "policy": policy,
                 "versions": library_versions(), "numerics": numerics_record()}
        if self.residual_scale is not None:
            saved["residual_scale"] = self.residual_scale
            saved["residual_penalty"] = self.residual_penalty
        return saved


def _check_run_options(env_id: str, vec_env: str, eval_freq: int, eval_episodes: int,
                       checkpoint_freq: int) -> None:
    """The options :func:`check_train_arguments` does not see (``ValueError`` if wrong)."""
    if env_id not in purl_gym.ENV_IDS:
        raise ValueError(f"unknown environment id {env_id!r}; expected one of {purl_gym.ENV_IDS}")
    if vec_env not in VEC_ENVS:
        raise ValueError(f"vec_env must be 'dummy' or 'subproc', got {vec_env!r}")
    if eval_freq < 1 or eval_episodes < 1 or checkpoint_freq < 1:
        raise ValueError("eval_freq, eval_episodes and checkpoint_freq must be positive")


def plan_training(env_id: str, algo: str, timesteps: int | None = None, seed: int = 0,
                  her: bool | None = None, n_envs: int | None = None,
                  hyperparams: dict[str, Any] | None = None,
                  env_kwargs: dict[str, Any] | None = None, demonstrations: int = 0,
                  learner: str = "auto", vec_env: str = "dummy", torch_threads: int = 1,
                  eval_freq: int = 5_000, eval_episodes: int = 20, checkpoint_freq: int = 25_000,
                  progress: bool = True) -> TrainingPlan:
    """Check a training run and resolve its configuration, building nothing.

    Parameters
    ----------
    env_id
        A purl-gym id (``purl_gym.ENV_IDS``).
    algo
        One of :data:`~purl_gym_agents.learning.registry.TRAINED` (``residual``: SAC on a
        correction to the planner's action, :mod:`purl_gym_agents.learning.residual`; without
        HER).
    timesteps
        Training budget; default the file's ``n_timesteps``.
    her
        Use ``HerReplayBuffer`` (off-policy algorithms on goal environments). ``None`` takes
        the file's choice.
    n_envs
        Parallel environments (default the file's ``n_envs``, else 1).
    hyperparams, env_kwargs
        A zoo section instead of the shipped file's, and env arguments over its ``env_kwargs``.
    demonstrations
        Episodes of the paper's planner policy put into the replay buffer before learning
        (:func:`~purl_gym_agents.learning.demonstrations.add_demonstrations`; off-policy
        algorithms only); with a ``demo_ratio`` in the hyperparameters, into a buffer of their
        own that supplies that share of every minibatch
        (:mod:`purl_gym_agents.learning.demo_replay`).
    learner
        ``"torch"`` (stock SB3, the reference), ``"jax"`` (the fast learner) or ``"auto"``
        (the default: the JAX learner where it applies and is installed, else torch):
        :mod:`purl_gym_agents.learning.learners`; ``config.yml`` records which one trained.
    vec_env
        ``"dummy"`` (in-process) or ``"subproc"`` (one process per environment).
    torch_threads
        Torch intra-op threads; 1 by default, since two threads on a two-core machine made
        SAC many times slower whenever anything else ran.

    Raises
    ------
    ValueError
        On an unknown id or algorithm, a hyperparameter or option out of place or range
        (:func:`~purl_gym_agents.learning.hyperparams.check_train_arguments`), or a learner
        that does not apply (:func:`~purl_gym_agents.learning.learners.resolve_learner`).
    """
    _check_run_options(env_id, vec_env, eval_freq, eval_episodes, checkpoint_freq)
    # A deep copy: SB3 writes into policy_kwargs, which must not leak into the caller's dict.
    params = copy.deepcopy(hyperparams) if hyperparams is not None else \
        load_hyperparams(env_id, algo)
    check_train_arguments(algo, params, her, demonstrations)
    params.pop("normalize", None)
    budget = int(timesteps if timesteps is not None else params.pop("n_timesteps", 100_000))
    params.pop("n_timesteps", None)
    n_envs = int(n_envs if n_envs is not None else params.pop("n_envs", 1))
    params.pop("n_envs", None)
    kwargs = {**params.pop("env_kwargs", {}), **(env_kwargs or {})}
    if budget < 1 or n_envs < 1:
        raise ValueError("timesteps and n_envs must be positive")
    residual = {"residual_scale": params.pop("residual_scale", None),
                "residual_penalty": params.pop("residual_penalty", 0.0)}
    demo_ratio = params.pop(DEMO_RATIO, None)
    her = set_replay_buffer(params, her) if not algorithm(algo).residual else False
    if demo_ratio is not None:
        set_demonstration_buffer(params, demo_ratio, demonstrations,
                                 gym.spec(env_id).max_episode_steps)
    params = {"policy": params.pop("policy", algorithm(algo).policy), **params}
    return TrainingPlan(env_id, algo, seed, budget, n_envs, her, kwargs, params,
                        resolve_learner(learner, algo, params), vec_env, torch_threads,
                        eval_freq, eval_episodes, checkpoint_freq, demonstrations, demo_ratio,
                        **residual, progress=progress)


def _env_wrapper(plan: TrainingPlan) -> Any:
    """The ``wrapper_class`` of the run's envs: the residual learner's, or none."""
    if plan.residual_scale is None:
        return None
    return partial(ResidualPlannerEnv, scale=plan.residual_scale, penalty=plan.residual_penalty)


def _callbacks(plan: TrainingPlan, model: Any, eval_env: VecEnv, out: Path,
               recorded: TrainingPlan) -> tuple[CallbackList, RunEvaluation, ResumeCheckpoint]:
    """Periodic evaluation (with its wall clock), checkpoints, and the progress bar."""
    evaluation = RunEvaluation(eval_env, plan.eval_episodes, max(plan.eval_freq // plan.n_envs, 1),
                               out)

    def state() -> dict[str, Any]:
        return capture(model, eval_env, {"evaluation": evaluation.state(),
                                         "checkpoint": checkpoint.last}, {"plan": recorded})

    checkpoint = ResumeCheckpoint(plan.checkpoint_freq, out, state)
    callbacks: list[BaseCallback] = [evaluation, checkpoint]
    if plan.progress:
        callbacks.append(ProgressBar(plan.timesteps))
    return CallbackList(callbacks), evaluation, checkpoint


def _checked_checkpoint(plan: TrainingPlan, out: Path) -> dict[str, Any]:
    """The checkpoint of the run in ``out``, if it is one of ``plan`` (``ValueError`` naming
    the first argument that differs, or if there is none)."""
    state = read_checkpoint(out)
    if state["kind"] != "rl":
        raise ValueError(f"--resume {out}: the run there is not a reinforcement-learning run")
    saved: TrainingPlan = state["plan"]
    for name in (f.name for f in dataclasses.fields(TrainingPlan) if f.name != "progress"):
        if getattr(plan, name) != getattr(saved, name):
            raise ValueError(f"--resume {out}: {name} {getattr(plan, name)!r} contradicts the "
                             f"run's {getattr(saved, name)!r} (its config.yml)")
    return state


def run_training(plan: TrainingPlan, out_dir: str | Path, resume: bool = False) -> TrainResult:
    """Train the planned run and save everything under ``out_dir`` (missing or empty).

    With ``resume``, continue the run of ``plan`` in ``out_dir`` from its checkpoint
    (:mod:`~purl_gym_agents.learning.checkpoint`): it ends with the weights, evaluations and
    wall-time rows the run would have had uninterrupted, on the same machine and libraries.

    Notes
    -----
    The reproducible kernels (:func:`~purl_gym_agents.common.numerics.pin_numerics`) are put
    in force where unset; they only act if no torch computation ran in this process before.

    Raises
    ------
    ValueError
        With ``resume``, if ``out_dir`` holds no checkpoint or one of another run.
    """
    out = Path(out_dir)
    state = _checked_checkpoint(plan, out) if resume else None
    return _run(plan, out, state)


def resume_training(out_dir: str | Path) -> TrainResult:
    """Continue the run in ``out_dir`` from its checkpoint, with the plan it started with."""
    out = Path(out_dir)
    state = read_checkpoint(out)
    return _run(state["plan"], out, state)


def _run(plan: TrainingPlan, out: Path, state: dict[str, Any] | None) -> TrainResult:
    """A fresh run (``state`` None: ``out`` must be missing or empty) or a resumed one."""
    pin_numerics()
    if state is None:
        empty_run_directory(out)
    recorded = copy.deepcopy(plan)  # as planned: SB3 writes into the policy_kwargs it is given
    torch.set_num_threads(plan.torch_threads)
    out.mkdir(parents=True, exist_ok=True)
    wrapper = _env_wrapper(plan)
    env = resumable_vec_env(plan.env_id, plan.n_envs, plan.seed, plan.env_kwargs,
                            VEC_ENVS[plan.vec_env], wrapper)
    eval_env = resumable_vec_env(plan.env_id, 1, plan.seed + EVALUATION_SEED, plan.env_kwargs,
                                 VEC_ENVS[plan.vec_env], wrapper)  # SB3 warns on two kinds
    try:
        model = make_learner(plan.algo, plan.learner, env, plan.seed, plan.params,
                             str(out / TENSORBOARD_DIR))
        if state is None:
            _start(plan, model, out)
        callbacks, evaluation, checkpoint = _callbacks(plan, model, eval_env, out, recorded)
        if state is not None:
            evaluation.restore(state["callbacks"]["evaluation"])
            checkpoint.last = state["callbacks"]["checkpoint"]
            restore(model, eval_env, state)
        model.learn(total_timesteps=plan.timesteps - model.num_timesteps, callback=callbacks,
                    tb_log_name=f"{plan.algo}_{plan.seed}", reset_num_timesteps=state is None)
        wall = evaluation.elapsed()
        with atomic_path(out / MODEL_FILE) as tmp:
            model.save(tmp)
    finally:
        env.close()
        eval_env.close()
    success = evaluate_model(out / MODEL_FILE, plan.env_id, plan.eval_episodes,
                             plan.seed + FINAL_EVALUATION_SEED, plan.env_kwargs)
    result = TrainResult(plan.env_id, plan.algo, plan.seed, plan.timesteps, wall, success,
                         plan.eval_episodes, str(out / MODEL_FILE))
    result.save(out)
    return result


def _start(plan: TrainingPlan, model: Any, out: Path) -> None:
    """A fresh run's start: the residual learner's zero correction, the demonstrations, and
    ``config.yml``."""
    saved = plan.config()
    if plan.residual_scale is not None:
        zero_residual(model)
    if plan.demonstrations:
        saved["demonstration_success"] = add_demonstrations(
            model, plan.env_id, plan.demonstrations, plan.seed, plan.env_kwargs)
    write_config(out, saved)


def train(env_id: str, algo: str, out_dir: str | Path, resume: bool = False,
          **arguments: Any) -> TrainResult:
    """Train one SB3 agent and save everything under ``out_dir`` (missing or empty: a run
    directory holds one run); ``arguments`` are those of :func:`plan_training`. With
    ``resume``, continue the run in ``out_dir`` from its checkpoint instead
    (:func:`run_training`); the arguments must be those it started with."""
    return run_training(plan_training(env_id, algo, **arguments), out_dir, resume)


def evaluate_model(model_path: str | Path, env_id: str, episodes: int, seed: int,
                   env_kwargs: dict[str, Any] | None = None) -> float:
    """Success rate of a saved model of a training run over ``episodes`` seeded episodes
    (deterministic), in the env made with ``env_kwargs`` (the policy is built for that env: a
    residual learner's planner converts its commands in the env's control type)."""
    model_path = Path(model_path)
    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        config = training_config(model_path)
        if config is None:
            raise FileNotFoundError(f"{model_path}: no config.yml of its run beside it")
        policy = algorithm(config["algo"]).load(model_path, env)
    except BaseException:
        env.close()
        raise
    records = run_episodes(policy, lambda: env, episodes, seed, progress=False)
    return float(np.mean([r.success for r in records]))
