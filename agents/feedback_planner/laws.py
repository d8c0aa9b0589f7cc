"""The feedback law of each task: the command for one measured state, with no memory.

``navigate``
    The posture law (31)-(36) to the goal posture (a fresh
    :class:`~purl_gym_agents.planner_policy.stages.Regulate`).
``reach``
    The paper's scheme from the observed state (:func:`.closed_scheme`).

Carry and PickAndPlace have no feedback law yet (their staged phases, grasp point, table face
and route are not yet re-derived from the observation).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from purl_gym_agents.feedback_planner.closed_scheme import closed_scheme
from purl_gym_agents.pipeline import SchemeConfig
from purl_gym_agents.planner_policy import TUNING, Body, Command, Measured
from purl_gym_agents.planner_policy.reach import robust_planner
from purl_gym_agents.planner_policy.stages import Regulate

__all__ = ["LAWS", "navigate_law", "reach_law"]

REACH = SchemeConfig(gains=TUNING.gains, solver="fast",
                     approach_deceleration=TUNING.deceleration, turn_limit=TUNING.turn_limit,
                     position_tolerance=0.05, heading_tolerance=0.08, turn_radius=0.05)
"""The Reach scheme: the staged one's settings, without the wait at the hand-over."""


def navigate_law(body: Body, m: Measured, gripper_rate: float) -> Command:
    """The posture law to the goal posture ``(x, y, cos theta, sin theta)``."""
    g = m.goal
    cmd, _ = Regulate((g[0], g[1], math.atan2(g[3], g[2])), body, 0.01, 0.03, None,
                      final=True).act(m)
    return cmd


def reach_law(body: Body, m: Measured, gripper_rate: float) -> Command:
    """The paper's scheme to the goal point from the measured state."""
    cmd, _ = closed_scheme(body, m.goal, m, REACH, robust_planner(m.goal, body.params),
                           m.gripper, near=0.1, near_heading=0.2)
    return cmd


Law = Callable[[Body, Measured, float], Command]
"""A task's feedback law: ``(body, measured state, finger opening rate) -> command``."""

LAWS: dict[str, Law] = {"navigate": navigate_law, "reach": reach_law}
"""The law of each task, by the env's ``task_name``."""
