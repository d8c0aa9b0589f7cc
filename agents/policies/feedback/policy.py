"""The feedback planner as a policy with stable-baselines3's ``predict``."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.envs import PurlEnv, split_observation
from purl_gym.parameters import RobotParameters
from purl_gym_agents.policies.feedback.laws import LAWS
from purl_gym_agents.policies.planner import Body, Command, measure

__all__ = ["FeedbackPlannerPolicy", "finger_rate"]


def finger_rate(observation: Mapping[str, np.ndarray], task: str) -> float:
    """The observed finger opening rate of one unbatched observation, which the laws read
    beside the measured state (:data:`~.laws.LAWS`)."""
    return float(split_observation(observation["observation"], task)["gripper_velocity"][0])


class FeedbackPlannerPolicy:
    """The paper's planner and posture law closed on the observation: every action is a
    function of the observation it answers alone (no episode state, no phase memory).

    Parameters
    ----------
    env
        The unwrapped :class:`~purl_gym.envs.PurlEnv` the policy will act in; only its static
        configuration is read (``task_name``, ``params``, ``control_dt`` and
        ``action_from_command``), as by :class:`~purl_gym_agents.policies.planner.PlannerPolicy`.

    Raises
    ------
    ValueError
        If ``env`` is not a PURL-II task environment.
    """

    def __init__(self, env: Any) -> None:
        if not isinstance(env, PurlEnv):
            raise ValueError(f"the feedback planner drives the PURL-II task environments "
                             f"(PurlEnv), got {type(env).__name__}")
        self.task: str = env.task_name
        self.params: RobotParameters = env.params
        self._action = env.action_from_command
        self.body = Body(self.params, env.control_dt)
        self._law = LAWS[self.task]

    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | Sequence[bool] | bool | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for one observation, or a batch of them (a leading batch axis);
        ``state``, ``episode_start`` and ``deterministic`` have no effect (``state`` is passed
        through).

        A ``ValueError`` answers anything but the env's dict observation.
        """
        rows, batched = _rows(observation)
        actions = np.stack([self._act(row) for row in rows])
        return (actions if batched else actions[0]), state

    def _act(self, one: Mapping[str, np.ndarray]) -> np.ndarray:
        """The action for one unbatched observation."""
        return self._to_action(self._law(self.body, measure(one, self.task),
                                         finger_rate(one, self.task)))

    def _to_action(self, cmd: Command) -> np.ndarray:
        return self._action(cmd.nu, cmd.omega, cmd.lift_rate, cmd.arm_rates, cmd.opening)


def _rows(observation: Any) -> tuple[list[dict[str, np.ndarray]], bool]:
    """The unbatched observations of ``observation`` (one, or one per row of a batch), and
    whether it was a batch."""
    if not isinstance(observation, Mapping) or "observation" not in observation:
        raise ValueError(f"the feedback planner acts on the env's dict observation, got "
                         f"{type(observation).__name__}")
    arrays = {k: np.asarray(v) for k, v in observation.items()}
    batched = arrays["observation"].ndim == 2
    if not batched:
        return [arrays], False
    return [{k: v[i] for k, v in arrays.items()} for i in range(len(arrays["observation"]))], True
