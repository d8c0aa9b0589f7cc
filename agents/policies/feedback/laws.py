"""The feedback law of each task: the command for one measured state, with no memory.

``navigate``
    The posture law (31)-(36) to the goal posture (a fresh
    :class:`~purl_gym_agents.policies.planner.stages.Regulate`).
``reach``
    The paper's scheme from the observed state (:func:`.closed_scheme`).

Carry and PickAndPlace have no feedback law yet (their staged phases, grasp point, table face
and route are not yet re-derived from the observation).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve
from purl_gym_agents.control.two_phase import SchemeConfig
from purl_gym_agents.policies.feedback.closed_scheme import closed_scheme
from purl_gym_agents.policies.planner import TUNING, Body, Command, Measured
from purl_gym_agents.policies.planner.reach import robust_planner
from purl_gym_agents.policies.planner.stages import Regulate

__all__ = ["LAWS", "arm_reach", "navigate_law", "reach_law"]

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
    """The paper's scheme to the goal point from the measured state; where the lift and the
    arm alone reach the goal (the planner with the platform held, :func:`arm_reach`), the
    platform stands and the arm closes on the goal (standing keeps the goal within reach:
    the hysteresis of the hand-over)."""
    posture = arm_reach(body, m)
    if posture is not None:
        lift, rates = body.reach(m, m.goal - m.ee, posture=posture)
        return Command(0.0, 0.0, lift, rates, m.gripper)
    cmd, _ = closed_scheme(body, m.goal, m, REACH, robust_planner(m.goal, body.params),
                           m.gripper, near=0.1, near_heading=0.2, lift_ahead=True)
    return cmd


HELD_PLATFORM = 1e4
"""Weight of the platform's x, y and heading in the arm-only plan of :func:`arm_reach`."""


def arm_reach(body: Body, m: Measured) -> np.ndarray | None:
    """Lift and arm ``(z, q1..q5)`` that put the tool on the goal with the platform where it
    stands (the cost (29) with the platform held by :data:`HELD_PLATFORM`), or ``None`` where
    the goal lies out of their reach (the plan moves the platform by more than 1 cm or
    0.02 rad) or the goal is farther than the arm's reach."""
    p = body.params
    if math.dist(m.pose[:2], m.goal[:2]) > p.arm_reach + 0.1:
        return None
    try:
        problem = PlanProblem(m.pose, np.clip(m.arm, *p.arm_limits), m.goal, p,
                              weights=(HELD_PLATFORM, HELD_PLATFORM, 1.0, HELD_PLATFORM))
    except ValueError:
        return None
    plan = solve(problem, "fast")
    moved = plan.platform - m.pose
    if not plan.converged or math.hypot(moved[0], moved[1]) > 0.01 or abs(moved[3]) > 0.02:
        return None
    return np.array([plan.platform[2], *plan.arm])


Law = Callable[[Body, Measured, float], Command]
"""A task's feedback law: ``(body, measured state, finger opening rate) -> command``."""

LAWS: dict[str, Law] = {"navigate": navigate_law, "reach": reach_law}
"""The law of each task, by the env's ``task_name``."""
