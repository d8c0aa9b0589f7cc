"""One training request, as ``purl-gym train`` takes it: checked once, then run.

:func:`launch` reads the hyperparameter file, checks every option against the algorithm
(imitation, reinforcement learning, several seeds), claims the output directory only then,
and runs: :func:`~purl_gym_agents.learning.dagger.imitate`,
:func:`~purl_gym_agents.learning.train.run_training` or
:func:`~purl_gym_agents.learning.seeds.train_seeds`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from purl_gym_agents.common.executors import check_executor
from purl_gym_agents.common.run_directory import (
    CHECKPOINT_FILE,
    CONFIG_FILE,
    SEEDS_FILE,
    TrainResult,
    read_config,
)
from purl_gym_agents.learning.dagger import check_imitation_arguments, imitate, resume_imitation
from purl_gym_agents.learning.hyperparams import DEMO_RATIO, load_hyperparams
from purl_gym_agents.learning.registry import IMITATION, algorithm
from purl_gym_agents.learning.request import RL_ONLY, ClaimOut, TrainRequest
from purl_gym_agents.learning.seeds import train_seeds
from purl_gym_agents.learning.train import plan_training, resume_training, run_training

__all__ = ["RECORDED", "launch", "resume"]

RECORDED = {"env": ("env_id",), "algo": ("algo",), "seed": ("seed",),
            "timesteps": ("timesteps",), "n_envs": ("n_envs",), "her": ("her",),
            "vec_env": ("vec_env",), "torch_threads": ("torch_threads",),
            "eval_freq": ("eval_freq",), "eval_episodes": ("eval_episodes",),
            "checkpoint_freq": ("checkpoint_freq",), "demo_ratio": ("demo_ratio",),
            "learner": ("backend",), "base_model": ("env_kwargs", "base_model"),
            "demos": ("demonstrations",), "dagger_rounds": ("hyperparams", "dagger_rounds")}
"""Where a run's ``config.yml`` records each option of ``purl-gym train`` (by its name,
``--n-envs``: ``n_envs``) that a resumed run is checked against (keys nested as the path says;
bc's ``demos`` under hyperparams)."""

def _section(request: TrainRequest) -> dict[str, Any]:
    """The request's hyperparameters: the file's section, in the requested world."""
    params = load_hyperparams(request.env_id, request.algo, request.hyperparams)
    if request.base_model and isinstance(params.get("env_kwargs", {}), dict):  # else: checked later
        params["env_kwargs"] = {**params.get("env_kwargs", {}), "base_model": request.base_model}
    if (request.workers, request.executor, request.address) != (None, "process", None) \
            and not request.seeds:
        raise ValueError("--workers, --backend and --address place the runs of --seeds")
    return params


def _imitate(request: TrainRequest, params: dict[str, Any], claim_out: ClaimOut) -> TrainResult:
    given = [f"--{k.replace('_', '-')}" for k, default in RL_ONLY.items()
             if getattr(request, k) != default]
    if given:
        raise ValueError(f"{', '.join(given)} do not apply to --algo {request.algo} (its budget "
                         "is --demos and --dagger-rounds)")
    if request.demos == 0:  # the clone's data: the expert's round-0 episodes
        raise ValueError(f"--demos must be at least 1 with --algo {request.algo} (the expert "
                         "episodes behaviour cloning fits), got 0")
    overrides = {"demonstrations": request.demos, "dagger_rounds": request.dagger_rounds}
    params = {**params, **{k: v for k, v in overrides.items() if v is not None}}
    check_imitation_arguments(params)
    return imitate(request.env_id, claim_out(CONFIG_FILE), params, seed=request.seed,
                   eval_episodes=request.eval_episodes, torch_threads=request.torch_threads)


def launch(request: TrainRequest, claim_out: ClaimOut) -> TrainResult | list[TrainResult]:
    """Check ``request``, claim its output directory, and train: one result, or one per seed
    of ``request.seeds``.

    Raises
    ------
    ValueError
        On an option that does not apply to the algorithm or is out of range, before the
        output directory is claimed.
    """
    params = _section(request)
    if algorithm(request.algo).imitation:
        return _imitate(request, params, claim_out)
    if request.dagger_rounds is not None:
        raise ValueError(f"--dagger-rounds is an option of --algo {IMITATION}")
    if request.demo_ratio is not None:
        params[DEMO_RATIO] = request.demo_ratio
    plan = plan_training(request.env_id, request.algo, request.timesteps, request.seed,
                         request.her, request.n_envs, params, demonstrations=request.demos or 0,
                         learner=request.learner, vec_env=request.vec_env,
                         torch_threads=request.torch_threads, eval_freq=request.eval_freq,
                         eval_episodes=request.eval_episodes,
                         checkpoint_freq=request.checkpoint_freq)
    if not request.seeds:
        return run_training(plan, claim_out(CONFIG_FILE))
    check_executor(request.executor, request.workers or 1, request.address)
    return train_seeds(plan, claim_out(SEEDS_FILE), request.seeds, request.executor,
                       request.workers, request.address)


def _recorded(config: dict[str, Any], name: str) -> tuple[bool, Any]:
    """Whether ``config`` records the option ``name``, and its value there."""
    path = RECORDED[name]
    if config.get("algo") == IMITATION and name == "demos":
        path = ("hyperparams", "demonstrations")
    value: Any = config
    for key in path:
        if not isinstance(value, dict) or key not in value:
            return False, None
        value = value[key]
    return True, value


def _option(name: str, value: Any) -> str:
    """An option as it is written on the command line."""
    if name == "her":
        return "--her" if value else "--no-her"
    return f"--{name.replace('_', '-')} {value}"


def resume(out: Path, given: dict[str, Any]) -> TrainResult:
    """Continue the run in ``out`` from its checkpoint; ``given`` are the options of the
    command line besides ``--resume`` (by name: ``--n-envs`` is ``n_envs``), each of which
    must be what the run's ``config.yml`` records.

    Raises
    ------
    ValueError
        On no checkpoint in ``out``, an option that contradicts the run's configuration or
        that a resumed run does not take, naming it.
    """
    if not (out / CHECKPOINT_FILE).is_file():
        raise ValueError(f"--resume {out}: no checkpoint ({CHECKPOINT_FILE}) to resume from")
    config = read_config(out / CONFIG_FILE)
    for name, value in given.items():
        if name not in RECORDED:
            raise ValueError(f"--{name.replace('_', '-')} does not apply with --resume (the run "
                             "continues as its config.yml says)")
        known, recorded = _recorded(config, name)
        if name == "learner" and value == "auto":
            continue
        if not known or recorded != value:
            raise ValueError(f"{_option(name, value)} contradicts the run in {out}: its "
                             f"config.yml has {name} {recorded!r}" if known else
                             f"{_option(name, value)} does not apply to the run in {out} "
                             f"(--algo {config.get('algo')})")
    if config.get("algo") == IMITATION:
        return resume_imitation(out)
    return resume_training(out)
