"""Residual reinforcement learning on the paper's planner (``purl-gym train --algo residual``).

The learner does not act alone: at every step the planner policy
(:class:`~purl_gym_agents.policies.planner.PlannerPolicy`) proposes its action ``a_p`` from the
observation, and the learner's action ``r`` in ``[-1, 1]^8`` sets a gain on each of its
motion commands (platform, lift, arm; the gripper command stays the planner's)::

    a[:8] = clip(a_p[:8] * (1 + scale * r), -1, 1),   a[8] = a_p[8],   0 < scale < 1

a multiplicative form of residual policy learning (Silver, Allen, Tenenbaum and Kaelbling
2018; Johannink et al. 2019 add ``r`` instead). The learner sees the observation and the
planner's action, so the staged plan the planner follows, which a memoryless clone cannot see
(:mod:`purl_gym_agents.learning.dagger`), reaches it through ``a_p``. An additive correction moves the
point where the planner's feedback laws come to rest (a constant ``r`` against a proportional
law leaves a steady offset, and the first trained learners here stalled short of the goal that
way); a gain in ``[1 - scale, 1 + scale]`` keeps every rest point and the sign of every
feedback, so the learner changes how fast the planner converges, not where to. A learner
whose ``r`` is zero is the planner; training starts there (:func:`zero_residual`).

Training pays an action cost ``penalty * mean(r^2)`` each step (``info["residual_cost"]``,
subtracted from the reward and from ``compute_reward``): where the sparse reward says nothing
(success lies beyond the discount horizon for most of a Carry or PickAndPlace episode) the
critic's noise alone would move the gains, and without the cost the first learners here drifted
to half the planner's forward speed and timed out. The cost is on the scale of the task's
reward (-1 a step until success): ``agents/hyperparams/residual.yml``'s penalty 4 makes one
gain at its bound cost half a step's reward, every gain there four steps' worth, so a gain
leaves 1 only where that pays.

:class:`ResidualPlannerEnv` is the environment the learner trains in (SAC, without HER: the
planner's action depends on the desired goal, so a relabelled goal would not match the stored
action); :class:`ResidualPolicy` runs a trained learner with its planner behind SB3's
``predict``, so ``evaluate`` and ``benchmark`` load it as ``residual:PATH`` or ``model:PATH``.
Both build their actions with one :class:`ResidualPlanner`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from purl_gym_agents.policies.planner import PlannerPolicy

__all__ = ["PLANNER_ACTION", "ResidualPlanner", "ResidualPlannerEnv", "ResidualPolicy",
           "zero_residual"]

PLANNER_ACTION = "planner_action"
"""The key of the planner's action in the learner's dict observation."""


class ResidualPlanner:
    """The planner's action for an observation, and the env action of a correction to it.

    Parameters
    ----------
    env
        The unwrapped :class:`~purl_gym.envs.PurlEnv` the actions are for.
    scale
        The largest change of a gain, in ``(0, 1)``: gains lie in ``[1 - scale, 1 + scale]``.

    Raises
    ------
    ValueError
        If ``scale`` is out of range or ``env`` is not a PURL-II task environment.
    """

    def __init__(self, env: Any, scale: float) -> None:
        if not 0.0 < float(scale) < 1.0:
            raise ValueError(f"residual scale must be in (0, 1), got {scale!r}")
        self.scale = float(scale)
        self.planner = PlannerPolicy(env)
        space = env.action_space
        self.low, self.high = space.low, space.high
        self.dtype = space.dtype
        self.gains = space.shape[0] - 1
        """Entries the learner sets a gain on: all but the last, the gripper's."""

    def base(self, observation: dict[str, np.ndarray], episode_start: Any = None) -> np.ndarray:
        """The planner's action (a batch of them for a batch of observations)."""
        action, _ = self.planner.predict(observation, episode_start=episode_start)
        return np.asarray(action, dtype=self.dtype)

    def action(self, base: np.ndarray, residual: np.ndarray) -> np.ndarray:
        """The env action of ``residual`` (in ``[-1, 1]``, clipped there) on ``base``."""
        gain = 1.0 + self.scale * np.clip(residual, -1.0, 1.0)
        gain = np.concatenate([gain, np.ones_like(gain[..., :1])], axis=-1)
        return np.clip(base * gain, self.low, self.high).astype(self.dtype)

    @staticmethod
    def augment(observation: dict[str, np.ndarray], base: np.ndarray) -> dict[str, np.ndarray]:
        """The learner's observation: the env's, plus the planner's action."""
        return {**observation, PLANNER_ACTION: base}


class ResidualPlannerEnv(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """A purl-gym env whose action sets gains on the planner's (see the module docstring).

    The observation is the env's dict plus ``planner_action`` (the planner's action for it);
    the action space is ``[-1, 1]^(n-1)``, a gain per motion command; flags are the env's,
    the reward is the env's less the action cost ``penalty * mean(r^2)``, which ``info``
    carries as ``residual_cost`` so ``compute_reward`` gives the same reward.

    Raises
    ------
    ValueError
        On a scale outside ``(0, 1)`` or a negative penalty.
    """

    def __init__(self, env: gym.Env, scale: float, penalty: float = 0.0) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, scale=scale, penalty=penalty)
        gym.Wrapper.__init__(self, env)
        if not float(penalty) >= 0.0:
            raise ValueError(f"residual penalty must be >= 0, got {penalty!r}")
        self.penalty = float(penalty)
        self.residual = ResidualPlanner(env.unwrapped, scale)
        inner = env.action_space
        self.action_space = gym.spaces.Box(-1.0, 1.0, (self.residual.gains,), inner.dtype)
        self.observation_space = gym.spaces.Dict(
            {**env.observation_space.spaces,
             PLANNER_ACTION: gym.spaces.Box(inner.low, inner.high, inner.shape, inner.dtype)})
        self._base: np.ndarray | None = None

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._base = self.residual.base(obs, episode_start=True)
        return self.residual.augment(obs, self._base), info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Any) -> np.ndarray:
        """The env's reward of the goals less each step's action cost (vectorised: ``info``
        one dict, or one per row)."""
        reward = self.env.unwrapped.compute_reward(achieved_goal, desired_goal, info)
        cost = info.get("residual_cost", 0.0) if isinstance(info, dict) else \
            np.array([i.get("residual_cost", 0.0) for i in info])
        return reward - cost

    def step(self, action: np.ndarray):
        if self._base is None:
            raise RuntimeError("ResidualPlannerEnv.step before reset")
        obs, reward, terminated, truncated, info = self.env.step(
            self.residual.action(self._base, action))
        cost = self.penalty * float(np.mean(np.square(np.clip(action, -1.0, 1.0))))
        self._base = self.residual.base(obs)
        return (self.residual.augment(obs, self._base), float(reward) - cost, terminated,
                truncated, {**info, "residual_cost": cost})


class ResidualPolicy:
    """A trained residual learner and its planner, with SB3's ``predict``.

    ``model`` is the SB3 model trained in :class:`ResidualPlannerEnv`; ``env`` the unwrapped
    env it acts in, ``scale`` the correction scale it was trained with.
    """

    def __init__(self, model: Any, env: Any, scale: float) -> None:
        self.model = model
        self.residual = ResidualPlanner(env, scale)

    def predict(self, observation: dict[str, np.ndarray], state: Any = None,
                episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The env action for ``observation`` (or a batch): the planner's plus the correction."""
        base = self.residual.base(observation, episode_start=episode_start)
        residual, _ = self.model.predict(self.residual.augment(observation, base),
                                         deterministic=deterministic)
        return self.residual.action(base, residual), state


def zero_residual(model: Any) -> None:
    """Set the mean layer of a SAC actor to zero, so the untrained learner's deterministic
    action is zero (every gain 1) and it acts as the planner (its exploration noise stays)."""
    import torch

    with torch.no_grad():
        model.actor.mu.weight.zero_()
        model.actor.mu.bias.zero_()
