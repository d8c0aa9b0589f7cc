"""The calling convention every policy shares: stable-baselines3's ``predict``.

Every policy, trained or not, is called as::

    action, state = policy.predict(observation, state=None, episode_start=None,
                                   deterministic=True)

so evaluation and the benchmark run the paper's planner and the learners through one loop
(:mod:`~purl_gym_agents.common.rollout`).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

__all__ = ["Policy"]


@runtime_checkable
class Policy(Protocol):
    """Anything with stable-baselines3's ``predict``: the built-in policies and saved SB3 models.

    ``isinstance(obj, Policy)`` checks only that ``obj`` has a ``predict`` method.
    """

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for ``observation`` (or a batch of them) and the next recurrent state."""
        ...
