"""Pickling and deep copies of an environment whose PyBullet world cannot be copied.

A copy is made anew from the constructor's keyword arguments and replays the episode so far:
its start (episode and randomisation draws, with the RNG as it was after the draws, and the
episode's disturbance schedule) and every action since. The simulation is deterministic, so
the copy is in the same state, bit for bit.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["restore", "snapshot"]


def _generator(bit_generator_state: dict) -> np.random.Generator:
    rng = np.random.Generator(np.random.PCG64())
    rng.bit_generator.state = bit_generator_state
    return rng


def snapshot(env: Any) -> dict[str, Any]:
    """What rebuilds ``env``: its keyword arguments, RNG states, episode start and actions."""
    rng = env._np_random
    return {"kwargs": env._init_kwargs,
            "rng_state": None if rng is None else rng.bit_generator.state,
            "rng_seed": env._np_random_seed, "episode": env._episode, "draws": env._draws,
            "rng_after_draws": env._rng_after_draws, "actions": list(env._actions),
            "disturbances": env.disturbances.snapshot()}


def restore(env: Any, state: dict[str, Any], init: Callable[..., None]) -> None:
    """Rebuild ``env`` from :func:`snapshot` with the constructor ``init`` and replay."""
    init(env, **state["kwargs"])
    if state["episode"] is not None:
        env._np_random = _generator(state["rng_after_draws"])
        env._rng_after_draws = copy.deepcopy(state["rng_after_draws"])
        env._start(state["episode"], state["draws"])
        env.disturbances.restore(state["disturbances"])  # the replay meets the same events
        env._first_observation()
        for action in state["actions"]:
            env.step(action)
    if state["rng_state"] is not None:
        env._np_random = _generator(state["rng_state"])
    env._np_random_seed = state["rng_seed"]
