"""The phase machine of one episode: a queue of stages that a task script builds as it goes."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from purl_gym_agents.control.planner import PlanResult
from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.stages import Hold, Stage

__all__ = ["TaskScript", "up"]

class TaskScript(ABC):
    """The phase machine of one episode of a task: a queue of stages built as the episode goes.

    A script queues its first stages in :meth:`start` and, whenever the queue has run empty,
    more in :meth:`advance` (by default: hold still).

    Parameters
    ----------
    body
        Feedback helper of the robot.
    m
        The measured state at the episode's first step.

    Attributes
    ----------
    stages
        The queue; the first stage is active.
    log
        Names of the completed stages, in order.
    """

    def __init__(self, body: Body, m: Measured) -> None:
        self.body, self.params = body, body.params
        self.goal = m.goal.copy()
        self.open = 2 * self.params.finger_travel
        self.stages: list[Stage] = []
        self._last_plan: PlanResult | None = None
        self.start(m)

    @abstractmethod
    def start(self, m: Measured) -> None:
        """Queue the first stages of the episode."""

    def advance(self, m: Measured) -> None:
        """Queue the next stages once the queue has run empty: hold still."""
        self.hold(m)

    def hold(self, m: Measured) -> None:
        """Hold everything still, the gripper open if it is open."""
        self.stages.append(Hold(None if m.gripper < 0.5 * self.open else self.open))

    @property
    def last_plan(self) -> PlanResult | None:
        """The planner's latest result in this episode, ``None`` before the first plan."""
        return self._last_plan

    def act(self, m: Measured) -> Command:
        """The command for the measured state, from the active stage (and those it hands to)."""
        for _ in range(8):  # a completed stage hands the same observation to the next
            stage = self.stages[0]
            cmd, complete = stage.act(m)
            if stage.plan is not None:
                self._last_plan = stage.plan
            if not complete:
                return cmd
            self.stages.pop(0)
            if not self.stages:
                self.advance(m)
        return cmd


def up(height: float) -> np.ndarray:
    """The vector ``height`` m straight up."""
    return np.array([0.0, 0.0, height])
