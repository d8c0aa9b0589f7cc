"""Trained models shipped with the package, loadable by name.

``pretrained:ID[/WORLD]``
    the best planner-free learner of the task and world: its actions come from its network
    alone (``purl_gym_agents/pretrained/<ID>/<WORLD>/``);
``planner-residual:ID[/WORLD]``
    a residual learner, which runs the planner at every step and sets gains on its commands
    (``purl_gym_agents/pretrained/planner-residual/<ID>/<WORLD>/``).

Each is the run directory that ``purl-gym train`` wrote, cut to what loading needs:
``model.zip`` and the ``config.yml`` of its training (algorithm, world, control type,
hyperparameters, commit), with a ``source.yml`` that names the run, its seed, commit, training
and evaluation commands and the success they recorded. ``WORLD`` is the world it was trained
in, ``kinematic`` unless named.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from purl_gym_agents.common.run_directory import MODEL_FILE

__all__ = ["DEFAULT_WORLD", "SHIPPED_KINDS", "pretrained_model", "pretrained_names"]

DEFAULT_WORLD = "kinematic"
SHIPPED_KINDS = {"pretrained": "", "planner-residual": "planner-residual"}
"""The spec kinds of shipped models and the folder of each under ``pretrained/``."""


def _root(kind: str) -> Path:
    return Path(str(resources.files("purl_gym_agents").joinpath("pretrained"))) / SHIPPED_KINDS[kind]


def pretrained_names(kind: str = "pretrained") -> list[str]:
    """The names ``ID/WORLD`` of the shipped models of ``kind`` (a key of
    :data:`SHIPPED_KINDS`), sorted."""
    root = _root(kind)
    return sorted(f"{m.parent.parent.name}/{m.parent.name}" for m in root.glob(f"*/*/{MODEL_FILE}"))


def pretrained_model(name: str, kind: str = "pretrained") -> Path:
    """The ``model.zip`` of the shipped model ``name`` (``ID`` or ``ID/WORLD``) of ``kind``.

    Raises
    ------
    ValueError
        If no model of that name is shipped (the message lists those that are, of both kinds).
    """
    env_id, _, world = name.partition("/")
    path = _root(kind) / env_id / (world or DEFAULT_WORLD) / MODEL_FILE
    if env_id and "/" not in world and path.is_file():
        return path
    full = f"{env_id}/{world or DEFAULT_WORLD}"
    elsewhere = [f"{k}:{name}" for k in SHIPPED_KINDS if k != kind and full in pretrained_names(k)]
    hint = f"; it is shipped as {elsewhere[0]}" if elsewhere else ""
    shipped = "; ".join(f"{k}: {', '.join(pretrained_names(k)) or 'none'}" for k in SHIPPED_KINDS)
    raise ValueError(f"no {kind} model {name!r}{hint}; shipped, {shipped} (ID alone means "
                     f"ID/{DEFAULT_WORLD}; pretrained models need no planner, planner-residual "
                     "ones run it)")
