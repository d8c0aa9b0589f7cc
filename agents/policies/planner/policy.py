"""The planner policy: SB3's ``predict`` over one task script per episode."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from purl_gym.envs import PurlEnv
from purl_gym.parameters import RobotParameters
from purl_gym_agents.control.planner import PlanResult
from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.carry import CarryScript
from purl_gym_agents.policies.planner.measured import measure
from purl_gym_agents.policies.planner.navigate import NavigateScript
from purl_gym_agents.policies.planner.pick_and_place import PickAndPlaceScript
from purl_gym_agents.policies.planner.reach import ReachScript
from purl_gym_agents.policies.planner.script import TaskScript

__all__ = ["SCRIPTS", "PlannerPolicy"]

SCRIPTS: dict[str, type[TaskScript]] = {
    "navigate": NavigateScript,
    "reach": ReachScript,
    "carry": CarryScript,
    "pick_and_place": PickAndPlaceScript,
}
"""The script of each task, by the env's ``task_name``."""


class PlannerPolicy:
    """The paper's planner scheme as a policy with SB3's ``predict`` convention.

    Parameters
    ----------
    env
        The unwrapped :class:`~purl_gym.envs.PurlEnv` the policy will act in. Only its static
        configuration is read (``task_name``, ``params``, ``control_type`` and
        ``action_from_command``); it may be closed afterwards.

    Raises
    ------
    ValueError
        If ``env`` is not a PURL-II task environment.
    """

    def __init__(self, env: Any) -> None:
        if not isinstance(env, PurlEnv):
            raise ValueError(f"the planner policy drives the PURL-II task environments "
                             f"(PurlEnv), got {type(env).__name__}")
        self.task: str = env.task_name
        self.params: RobotParameters = env.params
        self.control_type: str = env.control_type
        self._action = env.action_from_command
        self.body = Body(self.params, env.control_dt)
        self._episodes: list[TaskScript | None] = []

    @property
    def last_plan(self) -> PlanResult | None:
        """The planner's latest result in the current episode (of the first observation, for a
        batch), or ``None`` before the episode's first plan or before the first step."""
        episode = self._episodes[0] if self._episodes else None
        return None if episode is None else episode.last_plan

    # ------------------------------------------------------------------ SB3 interface
    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | Sequence[bool] | bool | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for one observation, or a batch of them (a leading batch axis).

        ``episode_start`` (one flag per observation) starts a new episode; without it a new
        episode is detected by a changed ``desired_goal``. ``state`` is passed through (the
        policy keeps its per-episode phase internally); ``deterministic`` has no effect.

        Raises
        ------
        ValueError
            On an observation that is not the task's dict observation.
        """
        if not isinstance(observation, Mapping):
            raise ValueError(f"observation must be the env's dict observation, got "
                             f"{type(observation).__name__}")
        obs = {k: np.asarray(v) for k, v in observation.items()}
        batched = obs["observation"].ndim == 2
        rows = obs["observation"].shape[0] if batched else 1
        starts = np.broadcast_to(np.asarray(False if episode_start is None else episode_start,
                                            dtype=bool).reshape(-1), (rows,))
        if len(self._episodes) != rows:
            self._episodes = [None] * rows
        actions = []
        for i in range(rows):
            one = {k: v[i] for k, v in obs.items()} if batched else obs
            m = measure(one, self.task)
            episode = self._episodes[i]
            if starts[i] or episode is None or not np.array_equal(episode.goal, m.goal):
                episode = self._episodes[i] = SCRIPTS[self.task](self.body, m)
            actions.append(self._to_action(episode.act(m)))
        return (np.stack(actions) if batched else actions[0]), state

    def reset(self) -> None:
        """Forget every episode in progress."""
        self._episodes = []

    def _to_action(self, cmd: Command) -> np.ndarray:
        return self._action(cmd.nu, cmd.omega, cmd.lift_rate, cmd.arm_rates, cmd.opening)
