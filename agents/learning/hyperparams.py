"""The hyperparameter files: read, parsed without ``eval``, and checked before anything is built.

Hyperparameters live in versioned YAML files, ``agents/hyperparams/<algo>.yml``, one section
per environment id, in rl-baselines3-zoo's format (``policy_kwargs`` and
``replay_buffer_kwargs`` as ``"dict(...)"`` strings, ``n_timesteps``, ``n_envs``,
``env_kwargs``), so the zoo can load them too.
"""

from __future__ import annotations

import ast
import importlib
import inspect
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3 import HerReplayBuffer

from purl_gym_agents.learning.demo_replay import DemonstrationReplayBuffer
from purl_gym_agents.learning.registry import OFF_POLICY, TRAINED, algorithm

__all__ = ["DEMO_RATIO", "ZOO_KEYS", "check_train_arguments", "load_hyperparams",
           "parse_zoo_value", "set_demonstration_buffer", "set_replay_buffer", "uses_her",
           "yaml_ready"]

DEMO_RATIO = "demo_ratio"
"""Key of an off-policy section (or ``--demo-ratio``): keep the ``--demos`` episodes in a buffer
of their own and draw this share of every minibatch from it
(:class:`~purl_gym_agents.learning.demo_replay.DemonstrationReplayBuffer`; HER only)."""
_CLASSES = {"purl_gym_agents.learning.features": ("EgocentricGoalExtractor", "LiftStopExtractor",
                                                   "ObjectFrameExtractor", "PlannerActionExtractor",
                                                   "RobotFrameExtractor",
                                                   "StandardisedEgocentricExtractor")}
"""The classes a hyperparameter expression may name, by module. The files name them as
``importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor``, an
expression rl-baselines3-zoo evaluates as it stands (its ``eval`` sees ``importlib``); the bare
class name is read too, for files meant only for ``purl-gym train``."""
ZOO_KEYS = ("policy", "n_timesteps", "n_envs", "env_kwargs", "normalize")
"""Keys of a zoo section that are not arguments of the algorithm's constructor."""
_EXPRESSION_KEYS = ("policy_kwargs", "replay_buffer_kwargs", "action_noise_kwargs")
"""Keys whose values the zoo writes as Python expressions."""


def _allowed_class(node: Any) -> Any:
    """The class of an ``importlib.import_module('MODULE').NAME`` node, if it is allowed."""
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
    (``importlib.import_module('purl_gym_agents.learning.features').EgocentricGoalExtractor``) are read,
    without ``eval``, so a hyperparameter file cannot run code.

    Raises
    ------
    ValueError
        On anything else, or text that is not an expression.
    """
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
    spec = algorithm(algo)
    source = Path(path) if path else \
        resources.files("purl_gym_agents").joinpath("hyperparams", spec.hyperparams)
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
    spec = algorithm(algo)
    if spec.imitation:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {TRAINED}")
    cls = spec.model_class()
    own = spec.own_keys
    accepted = set(inspect.signature(cls).parameters) - {"env", "self"}
    unknown = sorted(set(params) - accepted - set(ZOO_KEYS) - set(own))
    if unknown:
        raise ValueError(f"unknown {algo} hyperparameters {unknown}; {cls.__name__} takes "
                         f"{sorted(accepted - {'policy'})}, the zoo keys {list(ZOO_KEYS)}"
                         + (f" and {list(own)}" if own else ""))
    if spec.residual:
        _check_residual(params, her, demonstrations)
    if not isinstance(params.get("env_kwargs", {}), dict):
        raise ValueError(f"env_kwargs must be a mapping, got {params['env_kwargs']!r}")
    if her and not spec.off_policy:
        raise ValueError(f"--her needs an off-policy algorithm {OFF_POLICY}, got {algo!r}")
    if demonstrations < 0 or (demonstrations and not spec.off_policy):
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


def uses_her(params: dict[str, Any], her: bool | None) -> bool:
    """Whether a run of ``params`` uses HER: as ``her`` says, or for ``None`` as the file does."""
    return params.get("replay_buffer_class") in ("HerReplayBuffer", HerReplayBuffer) \
        if her is None else her


def set_replay_buffer(params: dict[str, Any], her: bool | None) -> bool:
    """Set ``params``' replay buffer in place: ``HerReplayBuffer`` where ``her`` (or, for
    ``None``, the file) asks for it, with future goal sampling of 4 goals unless the file says
    otherwise; else the plain buffer. Returns whether HER is used."""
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
    :class:`~purl_gym_agents.learning.demo_replay.DemonstrationReplayBuffer` drawing ``ratio`` of every
    minibatch from ``demonstrations`` episodes of up to ``episode_steps`` steps."""
    params["replay_buffer_class"] = DemonstrationReplayBuffer
    params["replay_buffer_kwargs"] = {**params.get("replay_buffer_kwargs", {}),
                                      "demo_ratio": ratio,
                                      "demo_buffer_size": demonstrations * episode_steps}


