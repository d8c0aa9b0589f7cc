"""Trained models shipped with the package, loadable by name: ``pretrained:ID[/WORLD]``.

Each lives in ``purl_gym_agents/pretrained/<ID>/<WORLD>/`` as the run directory that
``purl-gym train`` wrote, cut to what loading needs: ``model.zip`` and the ``config.yml`` of its
training (algorithm, world, control type, hyperparameters, commit), with a ``source.yml`` that
names the run, its seed, commit, training and evaluation commands and the success they
recorded. ``WORLD`` is the world it was trained in, ``kinematic`` unless named.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from purl_gym_agents.common.run_directory import MODEL_FILE

__all__ = ["DEFAULT_WORLD", "pretrained_model", "pretrained_names"]

DEFAULT_WORLD = "kinematic"


def _root() -> Path:
    return Path(str(resources.files("purl_gym_agents").joinpath("pretrained")))


def pretrained_names() -> list[str]:
    """The names ``ID/WORLD`` of the shipped models, sorted."""
    root = _root()
    return sorted(f"{m.parent.parent.name}/{m.parent.name}" for m in root.glob(f"*/*/{MODEL_FILE}"))


def pretrained_model(name: str) -> Path:
    """The ``model.zip`` of the shipped model ``name`` (``ID`` or ``ID/WORLD``).

    Raises
    ------
    ValueError
        If no model of that name is shipped (the message lists those that are).
    """
    env_id, _, world = name.partition("/")
    path = _root() / env_id / (world or DEFAULT_WORLD) / MODEL_FILE
    if not env_id or "/" in world or not path.is_file():
        raise ValueError(f"no pretrained model {name!r}; shipped: "
                         f"{', '.join(pretrained_names()) or 'none'} (ID alone means "
                         f"ID/{DEFAULT_WORLD})")
    return path
