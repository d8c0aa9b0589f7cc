"""The module paths that models saved by purl-gym 0.1.0 name.

A saved SB3 model pickles the classes of its ``policy_kwargs`` and replay buffer by module
path. purl-gym 0.1.0 kept its learning modules flat (``purl_gym_agents.features``,
``purl_gym_agents.her_replay`` ...); they now live in :mod:`purl_gym_agents.learning`.
:func:`load_saved` loads such a model: each old path the load asks for stands for its current
module while it runs, so a run trained before the move loads and acts as it did; outside the
load, the old names do not exist.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from typing import TypeVar

__all__ = ["RENAMED", "load_saved"]

RENAMED = {
    "purl_gym_agents.features": "purl_gym_agents.learning.features",
    "purl_gym_agents.her_replay": "purl_gym_agents.learning.her_replay",
    "purl_gym_agents.demo_replay": "purl_gym_agents.learning.demo_replay",
    "purl_gym_agents.residual": "purl_gym_agents.learning.residual",
    "purl_gym_agents.jax_sac": "purl_gym_agents.learning.jax_sac",
}
"""Old module path -> the module that holds its classes now."""

T = TypeVar("T")


def load_saved(load: Callable[[], T]) -> T:
    """``load()``, with each module of :data:`RENAMED` that it fails to import standing for
    its current module until ``load`` returns (or fails for another reason)."""
    added: list[str] = []
    try:
        while True:
            try:
                return load()
            except ModuleNotFoundError as exc:
                if exc.name not in RENAMED or exc.name in sys.modules:
                    raise
                sys.modules[exc.name] = importlib.import_module(RENAMED[exc.name])
                added.append(exc.name)
    finally:
        for old in added:
            sys.modules.pop(old, None)
