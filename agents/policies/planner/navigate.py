"""The Navigate task's script: the posture law to the goal posture."""

from __future__ import annotations

import math

from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.script import TaskScript
from purl_gym_agents.policies.planner.stages import Regulate

__all__ = ["NavigateScript"]


class NavigateScript(TaskScript):
    """The Lyapunov posture law (31)-(36) with wheel-limit scaling to the goal posture
    ``(x, y, cos theta, sin theta)``
    (:class:`~purl_gym_agents.control.posture.PostureRegulator`)."""

    def start(self, m: Measured) -> None:
        g = m.goal
        self.stages.append(Regulate((g[0], g[1], math.atan2(g[3], g[2])), self.body, 0.01, 0.03,
                                    None, final=True))
