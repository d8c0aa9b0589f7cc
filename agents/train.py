"""Training stable-baselines3 agents on the purl-gym environments.

Hyperparameters live in versioned YAML files, ``agents/hyperparams/<algo>.yml``, one section
per environment id, in rl-baselines3-zoo's format (``policy_kwargs`` and
``replay_buffer_kwargs`` as ``"dict(...)"`` strings, ``n_timesteps``, ``n_envs``,
``env_kwargs``), so the zoo can load them too. :func:`train` runs one configuration and
writes, under its output directory::

    config.yml          the exact configuration used (hyperparameters, seeds, versions)
    model.zip           the final SB3 model
    checkpoints/        periodic checkpoints
    eval/               evaluations.npz (rewards, lengths, successes) and best_model.zip
    tb/                 TensorBoard logs
    result.json         final success rate, timesteps, wall time
"""

from __future__ import annotations

import copy
import importlib
import json
import time
from dataclasses import asdict, dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from purl_gym_agents.numerics import numerics_record, pin_numerics

__all__ = ["ALGORITHMS", "DEMO_RATIO", "IMITATION", "TrainResult", "add_demonstrations",
           "check_train_arguments", "empty_run_directory", "library_versions", "load_hyperparams",
           "parse_zoo_value", "set_demonstration_buffer", "set_replay_buffer", "train",
           "uses_her", "yaml_ready"]

ALGORITHMS = ("sac", "td3", "ddpg", "ppo", "tqc", "residual")
"""The algorithms :func:`train` runs: stable-baselines3's, sb3-contrib's TQC, and ``residual``,
SAC learning a correction to the planner's action (:mod:`purl_gym_agents.residual`)."""
RESIDUAL = "residual"
RESIDUAL_KEYS = ("residual_scale", "residual_penalty")
"""Keys of a ``residual.yml`` section beyond SAC's: the largest change of a gain on the
planner's commands (gains in ``[1 - residual_scale, 1 + residual_scale]``), and the weight of
the action cost ``mean(r^2)`` (:class:`~purl_gym_agents.residual.ResidualPlannerEnv`)."""
DEMO_RATIO = "demo_ratio"
"""Key of an off-policy section (or ``--demo-ratio``): keep the ``--demos`` episodes in a buffer
of their own and draw this share of every minibatch from it
(:class:`~purl_gym_agents.demo_replay.DemonstrationReplayBuffer`; HER only)."""
IMITATION = "bc"
"""Behaviour cloning and DAgger from the planner (:mod:`purl_gym_agents.dagger`), whose
hyperparameters live beside the SB3 ones, in ``agents/hyperparams/bc.yml``."""
_CLASSES = {"purl_gym_agents.features": ("EgocentricGoalExtractor", "PlannerActionExtractor",
                                          "StandardisedEgocentricExtractor")}
"""The classes a hyperparameter expression may name, by module. The files name them as
``importlib.import_module('purl_gym_agents.features').EgocentricGoalExtractor``, an expression
rl-baselines3-zoo evaluates as it stands (its ``eval`` sees ``importlib``); the bare class
name is read too, for files meant only for ``purl-gym train``."""
OFF_POLICY = ("sac", "td3", "ddpg", "tqc", "residual")
ZOO_KEYS = ("policy", "n_timesteps", "n_envs", "env_kwargs", "normalize")
"""Keys of a zoo section that are not arguments of the algorithm's constructor."""
# Keys whose values the zoo writes as Python expressions.
_EXPRESSION_KEYS = ("policy_kwargs", "replay_buffer_kwargs", "action_noise_kwargs")


@dataclass
class TrainResult:
    """Outcome of one training run."""

    env_id: str
    algo: str
    seed: int
    timesteps: int
    wall_time_s: float
    success_rate: float
    eval_episodes: int
    model_path: str

    def save(self, out: Path) -> None:
        """Write the run's ``result.json``."""
        (out / "result.json").write_text(json.dumps(asdict(self), indent=2))


def empty_run_directory(out_dir: str | Path) -> Path:
    """``out_dir`` as a path, if it is missing or an empty directory (a run directory holds
    one run).

    Raises
    ------
    FileExistsError
        If it is a file or a directory that is not empty.
    """
    out = Path(out_dir)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise FileExistsError(f"{out} is not an empty directory: a run directory holds one run")
    return out


def library_versions() -> dict[str, str]:
    """The versions a run's ``config.yml`` records: purl-gym and every library its numbers
    depend on (stable-baselines3, sb3-contrib, torch, numpy, gymnasium, pybullet)."""
    from importlib.metadata import version

    import purl_gym

    return {"purl-gym": purl_gym.__version__,
            **{name: version(name) for name in ("stable-baselines3", "sb3-contrib", "torch",
                                                 "numpy", "gymnasium", "pybullet")}}


DEMONSTRATION_SEED = 50_000
"""Episode ``i`` of the demonstrations is reset with ``seed + DEMONSTRATION_SEED + i``: apart
from the training episodes (``seed``, ...) and the evaluations (``seed + 10_000``, ...)."""


class _ReplayRecorder:
    """Writes one policy's episodes into an off-policy model's replay buffer (one env)."""

    def __init__(self, buffer: Any) -> None:
        self.buffer = buffer

    def reset(self, obs: dict[str, np.ndarray]) -> None:
        self.obs = obs

    def step(self, action: np.ndarray, obs: dict[str, np.ndarray], reward: float,
             terminated: bool, truncated: bool, info: dict[str, Any]) -> None:
        def one(o: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
            return {k: np.asarray(v)[None] for k, v in o.items()}

        # as SB3 stores its own steps: a time-limit end is not a terminal state
        info = {**info, "TimeLimit.truncated": bool(truncated and not terminated)}
        self.buffer.add(one(self.obs), one(obs), np.asarray(action)[None],
                        np.array([reward], dtype=np.float32),
                        np.array([terminated or truncated]), [info])
        self.obs = obs


def add_demonstrations(model: Any, env_id: str, episodes: int, seed: int,
                       env_kwargs: dict[str, Any] | None = None) -> float:
    """Put ``episodes`` episodes of the paper's planner policy into ``model``'s replay buffer
    (its ``demonstrations`` where it has them).

    The episodes are reset with seeds ``seed + DEMONSTRATION_SEED + i`` in an env made with
    ``env_kwargs``; they count neither as training steps nor towards ``learning_starts``.
    Returns the planner's success rate on them.
    """
    import gymnasium as gym

    from purl_gym_agents.policies import load_policy
    from purl_gym_agents.rollout import run_episodes

    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    if not hasattr(model, "replay_buffer"):
        raise ValueError("demonstrations need an off-policy algorithm with a replay buffer")
    # a DemonstrationReplayBuffer keeps them apart from the learner's steps
    buffer = getattr(model.replay_buffer, "demonstrations", model.replay_buffer)
    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        policy = load_policy("planner", env)
    except BaseException:
        env.close()
        raise
    records = run_episodes(policy, lambda: env, episodes, seed + DEMONSTRATION_SEED,
                           progress=False, recorder=_ReplayRecorder(buffer))
    return float(np.mean([r.success for r in records]))


def _allowed_class(node: Any) -> Any:
    """The class of an ``importlib.import_module('MODULE').NAME`` node, if it is allowed."""
    import ast

    if not (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Call)):
        return None
    call = node.value
    if not (ast.unparse(call.func) == "importlib.import_module" and len(call.args) == 1
            and not call.keywords and isinstance(call.args[0], ast.Constant)):
        return None
    module = call.args[0].value
    if node.attr not in _CLASSES.get(module, ()):
        return None
    return getattr(importlib.import_module(module), node.attr)


def _resolve(node: Any, text: str) -> Any:
    """The value of one expression node of a hyperparameter string."""
    import ast

    cls = _allowed_class(node)
    if cls is not None:
        return cls
    for module, names in _CLASSES.items():  # the bare name, as files written for train alone have
        if isinstance(node, ast.Name) and node.id in names:
            return getattr(importlib.import_module(module), node.id)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" \
            and not node.args and all(k.arg for k in node.keywords):
        return {k.arg: _resolve(k.value, text) for k in node.keywords}
    if isinstance(node, ast.List | ast.Tuple):
        items = [_resolve(e, text) for e in node.elts]
        return items if isinstance(node, ast.List) else tuple(items)
    if isinstance(node, ast.Dict) and None not in node.keys:
        return {_resolve(k, text): _resolve(v, text) for k, v in zip(node.keys, node.values,
                                                                     strict=True)}
    if isinstance(node, ast.Constant | ast.UnaryOp):
        try:
            return ast.literal_eval(node)
        except ValueError:
            pass
    allowed = [f"importlib.import_module({m!r}).{c}" for m, cs in _CLASSES.items() for c in cs]
    raise ValueError(f"hyperparameter {text!r}: {ast.unparse(node)!r} is not allowed; only "
                     f"literals, lists, dict(key=value, ...) and the classes {allowed}")


def parse_zoo_value(text: str) -> Any:
    """Evaluate a zoo-style ``"dict(net_arch=[256, 256], ...)"`` string.

    Only literals, lists, tuples, ``dict(key=value, ...)`` and the allowed classes
    (``importlib.import_module('purl_gym_agents.features').EgocentricGoalExtractor``) are read,
    without ``eval``, so a hyperparameter file cannot run code.

    Raises
    ------
    ValueError
        On anything else, or text that is not an expression.
    """
    import ast

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as exc:
        raise ValueError(f"hyperparameter {text!r} is not a Python expression ({exc.msg})") from None
    return _resolve(tree.body, text)


def yaml_ready(value: Any) -> Any:
    """``value`` with every class replaced by its name, so it can be written as YAML."""
    if isinstance(value, type):
        return value.__name__
    if isinstance(value, dict):
        return {k: yaml_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [yaml_ready(v) for v in value]
    return value


def load_hyperparams(env_id: str, algo: str, path: str | Path | None = None) -> dict[str, Any]:
    """Read the hyperparameters of ``algo`` for ``env_id``.

    Parameters
    ----------
    path
        A zoo-format YAML file; default ``agents/hyperparams/<algo>.yml`` shipped with the
        package.

    Raises
    ------
    ValueError
        If the algorithm is unknown or the file has no section for ``env_id``.
    """
    import yaml

    if algo not in (*ALGORITHMS, IMITATION):
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {(*ALGORITHMS, IMITATION)}")
    source = Path(path) if path else \
        resources.files("purl_gym_agents").joinpath(f"hyperparams/{algo}.yml")
    if path and not source.is_file():
        raise FileNotFoundError(f"--hyperparams {path}: no such file")
    try:
        table = yaml.safe_load(source.read_text()) or {}
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise ValueError(f"{source} is not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(table, dict):
        raise ValueError(f"{source} must map environment ids to sections, got a "
                         f"{type(table).__name__}")
    if env_id not in table:
        raise ValueError(f"no {algo} hyperparameters for {env_id!r} in {source}; sections: "
                         f"{sorted(map(str, table))}")
    if not isinstance(table[env_id], dict):
        raise ValueError(f"section {env_id} of {source} must be a mapping of hyperparameters")
    params = dict(table[env_id])
    for key in _EXPRESSION_KEYS:
        if isinstance(params.get(key), str):
            params[key] = parse_zoo_value(params[key])
    return params


def check_train_arguments(algo: str, params: dict[str, Any], her: bool | None = None,
                          demonstrations: int = 0) -> None:
    """Check what :func:`train` will build, before anything is built.

    Raises
    ------
    ValueError
        On an unknown algorithm, a hyperparameter the algorithm does not take (named), a
        non-mapping ``env_kwargs``, HER or demonstrations with an on-policy algorithm, or
        a negative number of demonstrations.
    """
    import inspect

    from purl_gym_agents.policies import sb3_class

    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {ALGORITHMS}")
    cls = sb3_class(algo)
    own = RESIDUAL_KEYS if algo == RESIDUAL else (DEMO_RATIO,) if algo in OFF_POLICY else ()
    accepted = set(inspect.signature(cls).parameters) - {"env", "self"}
    unknown = sorted(set(params) - accepted - set(ZOO_KEYS) - set(own))
    if unknown:
        raise ValueError(f"unknown {algo} hyperparameters {unknown}; {cls.__name__} takes "
                         f"{sorted(accepted - {'policy'})}, the zoo keys {list(ZOO_KEYS)}"
                         + (f" and {list(own)}" if own else ""))
    if algo == RESIDUAL:
        _check_residual(params, her, demonstrations)
    if not isinstance(params.get("env_kwargs", {}), dict):
        raise ValueError(f"env_kwargs must be a mapping, got {params['env_kwargs']!r}")
    if her and algo not in OFF_POLICY:
        raise ValueError(f"--her needs an off-policy algorithm {OFF_POLICY}, got {algo!r}")
    if demonstrations < 0 or (demonstrations and algo not in OFF_POLICY):
        raise ValueError(f"demonstrations must be >= 0, and need an off-policy algorithm "
                         f"{OFF_POLICY}; got {demonstrations} for {algo!r}")
    if params.get(DEMO_RATIO) is not None:
        _check_demo_ratio(params, her, demonstrations)


def _check_fraction(name: str, value: Any) -> None:
    """Raise ``ValueError`` unless the hyperparameter ``name`` is a number in (0, 1)."""
    if not isinstance(value, int | float) or isinstance(value, bool) or not 0.0 < value < 1.0:
        raise ValueError(f"{name} must be a number in (0, 1), got {value!r}")


def _check_demo_ratio(params: dict[str, Any], her: bool | None, demonstrations: int) -> None:
    """The demonstration buffer's conditions (see :func:`check_train_arguments`)."""
    _check_fraction(DEMO_RATIO, params[DEMO_RATIO])
    if demonstrations < 1:
        raise ValueError("demo_ratio draws a share of every minibatch from the planner's "
                         "demonstrations: give --demos N (N >= 1)")
    if not uses_her(params, her):
        raise ValueError("demo_ratio keeps the demonstrations in a HER buffer of their own: "
                         "train with HER (--her)")


def _check_residual(params: dict[str, Any], her: bool | None, demonstrations: int) -> None:
    """The residual learner's own conditions (see :func:`check_train_arguments`)."""
    _check_fraction("residual_scale", params.get("residual_scale"))
    penalty = params.get("residual_penalty", 0.0)
    if not isinstance(penalty, int | float) or isinstance(penalty, bool) or not penalty >= 0:
        raise ValueError(f"residual_penalty must be a number >= 0, got {penalty!r}")
    if her or params.get("replay_buffer_class") is not None:
        raise ValueError("--algo residual learns without HER: the planner's action in its "
                         "observation depends on the desired goal, so a relabelled goal would "
                         "not match the stored transition")
    if demonstrations:
        raise ValueError("--algo residual starts from the planner itself (a zero correction); "
                         "--demos does not apply")


def _progress_callback(total: int):
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class TqdmCallback(BaseCallback):
        """A tqdm bar over environment steps."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, unit="step", desc="training", dynamic_ncols=True)

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return TqdmCallback()


def uses_her(params: dict[str, Any], her: bool | None) -> bool:
    """Whether a run of ``params`` uses HER: as ``her`` says, or for ``None`` as the file does."""
    from stable_baselines3 import HerReplayBuffer

    return params.get("replay_buffer_class") in ("HerReplayBuffer", HerReplayBuffer) \
        if her is None else her


def set_replay_buffer(params: dict[str, Any], her: bool | None) -> bool:
    """Set ``params``' replay buffer in place: ``HerReplayBuffer`` where ``her`` (or, for
    ``None``, the file) asks for it, with future goal sampling of 4 goals unless the file says
    otherwise; else the plain buffer. Returns whether HER is used."""
    from stable_baselines3 import HerReplayBuffer

    her = uses_her(params, her)
    if her:
        params["replay_buffer_class"] = HerReplayBuffer
        params.setdefault("replay_buffer_kwargs", {"goal_selection_strategy": "future",
                                                   "n_sampled_goal": 4})
    else:
        params.pop("replay_buffer_class", None)
        params.pop("replay_buffer_kwargs", None)
    return her


def set_demonstration_buffer(params: dict[str, Any], ratio: float, demonstrations: int,
                             episode_steps: int) -> None:
    """Make ``params``' HER buffer a
    :class:`~purl_gym_agents.demo_replay.DemonstrationReplayBuffer` drawing ``ratio`` of every
    minibatch from ``demonstrations`` episodes of up to ``episode_steps`` steps."""
    from purl_gym_agents.demo_replay import DemonstrationReplayBuffer

    params["replay_buffer_class"] = DemonstrationReplayBuffer
    params["replay_buffer_kwargs"] = {**params.get("replay_buffer_kwargs", {}),
                                      "demo_ratio": ratio,
                                      "demo_buffer_size": demonstrations * episode_steps}


def residual_wrapper(scale: float, penalty: float):
    """The ``wrapper_class`` that turns a purl-gym env into the residual learner's
    (:class:`~purl_gym_agents.residual.ResidualPlannerEnv` with ``scale`` and ``penalty``)."""
    from functools import partial

    from purl_gym_agents.residual import ResidualPlannerEnv

    return partial(ResidualPlannerEnv, scale=scale, penalty=penalty)


def train(
    env_id: str,
    algo: str,
    out_dir: str | Path,
    timesteps: int | None = None,
    seed: int = 0,
    her: bool | None = None,
    n_envs: int | None = None,
    torch_threads: int = 1,
    eval_freq: int = 5_000,
    eval_episodes: int = 20,
    checkpoint_freq: int = 25_000,
    hyperparams: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
    vec_env: str = "dummy",
    demonstrations: int = 0,
    backend: str = "auto",
) -> TrainResult:
    """Train one SB3 agent and save everything under ``out_dir``.

    Parameters
    ----------
    env_id
        A purl-gym id (``purl_gym.ENV_IDS``).
    out_dir
        The run's directory, missing or empty (a run directory holds one run).
    algo
        ``sac``, ``td3``, ``ddpg``, ``ppo`` or ``residual`` (SAC on a correction to the
        planner's action, :mod:`purl_gym_agents.residual`; without HER).
    timesteps
        Training budget; default the file's ``n_timesteps``.
    her
        Use ``HerReplayBuffer`` (off-policy algorithms on goal environments). ``None`` takes
        the file's choice.
    n_envs
        Parallel environments (default the file's ``n_envs``, else 1).
    torch_threads
        Torch intra-op threads; 1 by default, since two threads on a two-core machine made
        SAC many times slower whenever anything else ran.
    vec_env
        ``"dummy"`` (in-process) or ``"subproc"`` (one process per environment).
    demonstrations
        Episodes of the paper's planner policy put into the replay buffer before learning
        (:func:`add_demonstrations`; off-policy algorithms only); with a ``demo_ratio`` in
        the hyperparameters, into a buffer of their own that supplies that share of every
        minibatch (:mod:`purl_gym_agents.demo_replay`).
    backend
        ``"torch"`` (stock SB3, the reference), ``"jax"`` (the fast learner) or ``"auto"``
        (the default: the JAX learner where it applies and is installed, else torch):
        :mod:`purl_gym_agents.learners`; ``config.yml`` records which one trained.

    Notes
    -----
    The reproducible kernels (:func:`~purl_gym_agents.numerics.pin_numerics`) are put in force
    where unset; they only act if no torch computation ran in this process before.
    """
    pin_numerics()
    import torch
    import yaml
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    import purl_gym
    from purl_gym_agents.curves import WallClock
    from purl_gym_agents.learners import make_learner, resolve_backend

    if env_id not in purl_gym.ENV_IDS:
        raise ValueError(f"unknown environment id {env_id!r}; expected one of {purl_gym.ENV_IDS}")
    if vec_env not in ("dummy", "subproc"):
        raise ValueError(f"vec_env must be 'dummy' or 'subproc', got {vec_env!r}")
    if eval_freq < 1 or eval_episodes < 1 or checkpoint_freq < 1:
        raise ValueError("eval_freq, eval_episodes and checkpoint_freq must be positive")
    out = empty_run_directory(out_dir)
    # A deep copy: SB3 writes into policy_kwargs, which must not leak into the caller's dict.
    params = copy.deepcopy(hyperparams) if hyperparams is not None else \
        load_hyperparams(env_id, algo)
    check_train_arguments(algo, params, her, demonstrations)
    torch.set_num_threads(torch_threads)
    params.pop("normalize", None)
    budget = int(timesteps if timesteps is not None else params.pop("n_timesteps", 100_000))
    params.pop("n_timesteps", None)
    n_envs = int(n_envs if n_envs is not None else params.pop("n_envs", 1))
    params.pop("n_envs", None)
    kwargs = {**params.pop("env_kwargs", {}), **(env_kwargs or {})}
    if budget < 1 or n_envs < 1:
        raise ValueError("timesteps and n_envs must be positive")
    residual_scale = params.pop("residual_scale", None)
    residual_penalty = params.pop("residual_penalty", 0.0)
    demo_ratio = params.pop(DEMO_RATIO, None)
    her = set_replay_buffer(params, her) if residual_scale is None else False
    if demo_ratio is not None:
        import gymnasium as gym

        set_demonstration_buffer(params, demo_ratio, demonstrations,
                                 gym.spec(env_id).max_episode_steps)
    wrapper = None if residual_scale is None else \
        residual_wrapper(residual_scale, residual_penalty)
    out.mkdir(parents=True, exist_ok=True)
    vec_cls = SubprocVecEnv if vec_env == "subproc" else DummyVecEnv
    env = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=kwargs, vec_env_cls=vec_cls,
                       wrapper_class=wrapper)
    eval_env = make_vec_env(env_id, n_envs=1, seed=seed + 10_000, env_kwargs=kwargs,
                            wrapper_class=wrapper)
    policy = params.pop("policy", "MultiInputPolicy")
    learner = resolve_backend(backend, algo, {"policy": policy, **params})
    model = make_learner(algo, learner, env, seed, {"policy": policy, **params}, str(out / "tb"))
    saved = {"env_id": env_id, "algo": algo, "seed": seed, "timesteps": budget, "n_envs": n_envs,
             "her": her, "env_kwargs": kwargs, "torch_threads": torch_threads,
             "demonstrations": demonstrations, "demo_ratio": demo_ratio, "backend": learner,
             "hyperparams": yaml_ready(params),
             "policy": policy, "versions": library_versions(), "numerics": numerics_record()}
    if residual_scale is not None:
        from purl_gym_agents.residual import zero_residual

        zero_residual(model)
        saved["residual_scale"] = residual_scale
        saved["residual_penalty"] = residual_penalty
    if demonstrations:
        saved["demonstration_success"] = add_demonstrations(model, env_id, demonstrations, seed,
                                                            kwargs)
    (out / "config.yml").write_text(yaml.safe_dump(saved, sort_keys=False))
    callbacks = [
        EvalCallback(eval_env, n_eval_episodes=eval_episodes,
                     eval_freq=max(eval_freq // n_envs, 1), log_path=str(out / "eval"),
                     best_model_save_path=str(out / "eval"), deterministic=True, verbose=0,
                     callback_after_eval=WallClock(out / "eval" / "wall_time.csv")),
        CheckpointCallback(save_freq=max(checkpoint_freq // n_envs, 1),
                           save_path=str(out / "checkpoints"), name_prefix=algo),
    ]
    if progress:
        callbacks.append(_progress_callback(budget))
    start = time.perf_counter()
    try:
        model.learn(total_timesteps=budget, callback=CallbackList(callbacks),
                    tb_log_name=f"{algo}_{seed}")
        wall = time.perf_counter() - start
        model.save(out / "model.zip")
    finally:
        env.close()
        eval_env.close()
    success = evaluate_model(out / "model.zip", env_id, eval_episodes, seed + 20_000, kwargs)
    result = TrainResult(env_id, algo, seed, budget, wall, success, eval_episodes,
                         str(out / "model.zip"))
    result.save(out)
    return result


def evaluate_model(model_path: str | Path, env_id: str, episodes: int, seed: int,
                   env_kwargs: dict[str, Any] | None = None) -> float:
    """Success rate of a saved SB3 model over ``episodes`` seeded episodes (deterministic),
    in the env made with ``env_kwargs`` (the policy is built for that env: a residual learner's
    planner converts its commands in the env's control type)."""
    import gymnasium as gym

    from purl_gym_agents.policies import load_policy
    from purl_gym_agents.rollout import run_episodes

    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        policy = load_policy(f"model:{model_path}", env)
    except BaseException:
        env.close()
        raise
    records = run_episodes(policy, lambda: env, episodes, seed, progress=False)
    return float(np.mean([r.success for r in records]))
