"""Planner demonstrations kept apart from the learner's own steps, sampled at a fixed ratio.

RLPD (Ball, Smith, Kostrikov and Levine 2023) draws every minibatch half from the offline data
and half from the online replay, so the demonstrations keep their weight however much the
learner has collected. :class:`DemonstrationReplayBuffer` does the same for HER: it is the
learner's ``HerReplayBuffer`` with a second one, ``demonstrations``, that
``purl-gym train --demos N --demo-ratio R`` fills with N planner episodes before learning; each
minibatch then takes ``round(R * batch_size)`` transitions from the demonstrations (relabelled
within their own episodes) and the rest from the learner's steps, in that order.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples

__all__ = ["DemonstrationReplayBuffer"]


class DemonstrationReplayBuffer(HerReplayBuffer):
    """``HerReplayBuffer`` whose minibatches take a fixed share from a buffer of demonstrations.

    Parameters
    ----------
    demo_ratio
        The share of every minibatch drawn from ``demonstrations``, in (0, 1).
    demo_buffer_size
        Capacity of ``demonstrations`` in transitions (default ``buffer_size``).
    *args, **kwargs
        ``HerReplayBuffer``'s; ``demonstrations`` takes the same ones with one env.
    """

    def __init__(self, *args: Any, demo_ratio: float = 0.5, demo_buffer_size: int | None = None,
                 **kwargs: Any) -> None:
        if not 0.0 < demo_ratio < 1.0:
            raise ValueError(f"demo_ratio must be in (0, 1), got {demo_ratio!r}")
        super().__init__(*args, **kwargs)
        self.demo_ratio = demo_ratio
        # the demonstrations are recorded one episode at a time, in one env
        self.demonstrations = HerReplayBuffer(
            demo_buffer_size or self.buffer_size, self.observation_space, self.action_space,
            env=self.env, device=self.device, n_envs=1,
            handle_timeout_termination=self.handle_timeout_termination,
            n_sampled_goal=self.n_sampled_goal,
            goal_selection_strategy=self.goal_selection_strategy,
            copy_info_dict=self.copy_info_dict)

    def sample(self, batch_size: int, env: Any = None) -> DictReplayBufferSamples:  # type: ignore[override]
        """``batch_size`` transitions: the learner's first, then ``round(demo_ratio *
        batch_size)`` demonstrations.

        Raises
        ------
        RuntimeError
            If ``demonstrations`` holds no complete episode.
        """
        if not self.demonstrations.ep_length.any():
            raise RuntimeError("the demonstration buffer holds no complete episode: fill "
                               ".demonstrations first (purl-gym train --demos N)")
        n_demo = round(self.demo_ratio * batch_size)
        own = super().sample(batch_size - n_demo, env)
        return _concatenate(own, self.demonstrations.sample(n_demo, env))


def _concatenate(first: DictReplayBufferSamples,
                 second: DictReplayBufferSamples) -> DictReplayBufferSamples:
    """Two minibatches as one, ``first``'s rows first."""
    def join(a: Any, b: Any) -> Any:
        if a is None:
            return None
        if isinstance(a, dict):
            return {key: th.cat((a[key], b[key])) for key in a}
        return th.cat((a, b))

    return DictReplayBufferSamples(*(join(a, b) for a, b in zip(first, second, strict=True)))
