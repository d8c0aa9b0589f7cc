"""The paper's two-phase scheme evaluated afresh from every observation.

:func:`closed_scheme` builds the scheme (:class:`~purl_gym_agents.pipeline.TwoPhaseScheme`)
at the measured state and takes its first command: farther than the hand-over distance it is
phase 1 (the posture law towards the goal point, the arm and the lift standing or already
taking the posture planned for the hand-over ahead); inside it the
planner fixes the final configuration from the measured state, the posture law drives the
platform to the planned pose and the lift and the arm track the plan; within ``near`` of the
planned pose the arm closes the loop on the observed tool point. Planning at every step from
the observed state replaces the staged scheme's stored hand-over state and its re-planning;
the direction of the drive in comes from the observed speed.
"""

from __future__ import annotations

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym_agents.control.planner import PlanResult
from purl_gym_agents.control.two_phase import SchemeConfig, TwoPhaseScheme
from purl_gym_agents.policies.planner import Body, Command, Measured
from purl_gym_agents.policies.planner.scheme import Planner

__all__ = ["UNDER_WAY_SPEED", "closed_scheme", "handover_pose"]

UNDER_WAY_SPEED = 0.03
"""Platform speed (m/s) above which a drive counts as under way: a platform backing up
faster than this keeps backing up (the observed speed is the hysteresis of the
bidirectional posture law's direction, which a scheme built afresh would otherwise choose
from the goal's bearing alone, flipping where the goal lies abeam)."""


def closed_scheme(body: Body, goal: np.ndarray, m: Measured, config: SchemeConfig,
                  planner: Planner, opening: float | None, elevation: float | None = None,
                  roll: float | None = None, near: float = 0.1, near_heading: float = 0.2,
                  posture_ahead: bool = False) -> tuple[Command, PlanResult | None]:
    """The scheme's command for the measured state, and the plan it made (``None`` in phase 1).

    Parameters
    ----------
    body
        The lift and arm feedback of the robot.
    goal
        The tool point's goal (m).
    m
        The measured state of this step.
    config
        The scheme's settings; its ``handover_speed`` must be ``None`` (a scheme built afresh
        has no hand-over to wait at).
    planner
        The hand-over planner, called with the measured pose and arm.
    opening
        Finger opening to keep (``None``: closed).
    elevation, roll
        Approach elevation and roll the arm holds while it closes on the tool point.
    near, near_heading
        Within this distance (m) and heading error (rad) of the planned pose the arm closes the
        loop on the observed tool point.
    posture_ahead
        In phase 1 the lift and the arm already take the posture of the plan from the pose
        where the hand-over will be (:func:`handover_pose`), instead of standing: the lift is
        the slowest joint (0.25 m/s on ``purl2``) and the arm needs a second or more for a
        new goal behind the platform. Where that plan fails, the lift alone brings the tool to
        the goal's height.
    """
    arm = np.clip(m.arm, body.lower[1:], body.upper[1:])
    scheme = TwoPhaseScheme(goal, body.params, config, planner)
    scheme.reset(m.pose, arm, backwards=m.speed < -UNDER_WAY_SPEED)
    cmd = scheme.step(m.pose, arm, m.speed)
    plan = scheme.plan_result
    if cmd.phase == "failed":
        return Command(opening=opening), plan
    if cmd.phase == "approach":
        lift, ahead = m.pose[2], m.arm  # the paper's phase 1: the lift and the arm stand
        if posture_ahead:
            lift += float(goal[2] - m.ee[2])
            coming = planner(handover_pose(scheme, m), arm)
            if coming.converged:
                lift, ahead = coming.platform[2], coming.arm
        lift_rate, rates = body.track(m, lift, ahead)
        return Command(cmd.nu, cmd.omega, lift_rate, rates, opening), plan
    heading_error = abs(float(wrap_angle(scheme.posture_goal[2] - m.pose[3])))
    posture = np.array([plan.platform[2], *plan.arm])
    if cmd.phase == "done" or (cmd.e < near and heading_error < near_heading):
        lift, rates = body.reach(m, np.asarray(goal, float) - m.ee, elevation, roll, posture)
    else:
        lift, rates = body.track(m, posture[0], posture[1:])
    return Command(cmd.nu, cmd.omega, lift, rates, opening), plan


def handover_pose(scheme: TwoPhaseScheme, m: Measured) -> np.ndarray:
    """The platform pose ``(x, y, z, theta)`` where phase 1 of ``scheme`` will hand over: the
    hand-over distance short of the goal on the line from the platform, facing the goal, the
    lift where it is."""
    bearing = float(scheme.approach_goal[2])
    back = scheme.handover_distance * np.array([np.cos(bearing), np.sin(bearing)])
    return np.array([*(scheme.goal[:2] - back), m.pose[2], bearing])
