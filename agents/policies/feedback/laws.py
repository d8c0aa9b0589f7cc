"""The feedback law of each task: the command for one measured state, with no memory.

``navigate``
    The posture law (31)-(36) to the goal posture (a fresh
    :class:`~purl_gym_agents.policies.planner.stages.Regulate`).
``reach``
    The paper's scheme from the observed state (:func:`.closed_scheme`).
``carry``, ``pick_and_place``
    One law for both (a Carry cube that left the hand is picked up again): the phase the
    observation shows (:func:`.observed.object_phase`) picks the staged planner's stage for
    it, built at the measured state: a table move above the cube, the descent square to its
    faces, closing, opening after closing on nothing, the exit along the pick table while the
    lift raises the cube, a table move above the target, the descent onto the stand, the
    release and the withdrawal. Everything is read from the observation: a target that moves
    is followed, a cube shifted on its table or dropped anywhere it can be reached is
    approached where it now lies.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve
from purl_gym_agents.control.two_phase import SchemeConfig
from purl_gym_agents.policies.feedback.closed_scheme import UNDER_WAY_SPEED, closed_scheme
from purl_gym_agents.policies.feedback.observed import (
    NEAR_TARGET,
    ObjectPhase,
    carry_lift,
    grasp_elevation,
    grasp_point,
    object_phase,
    quarter_heading,
    transit_high,
)
from purl_gym_agents.policies.feedback.table_move import OBSERVED_CAPS, FeedbackTableMove
from purl_gym_agents.policies.planner import TUNING, Body, Command, Measured
from purl_gym_agents.policies.planner.reach import RobustPlanner
from purl_gym_agents.policies.planner.script import up
from purl_gym_agents.policies.planner.stages import (
    Gripper,
    Hold,
    Posture,
    Regulate,
    Stage,
    Together,
    ToolMove,
)
from purl_gym_agents.policies.planner.tables import chassis_half_width, table_under

__all__ = ["APPROACH_RANGE", "EXIT_LOOKAHEAD", "LAWS", "arm_reach", "exit_drives", "navigate_law",
           "object_law", "reach_law"]

EXIT_LOOKAHEAD = 0.12
"""How far ahead of the platform the exit along the pick table aims (m): the posture law
drives at ``gamma`` times this (0.36 m/s) while the lift raises the cube."""

HELD_OFFSET = 0.012
"""Height of a held cube's centre above the tool point that the place posture is planned for
(m): 1.5 cm after a grasp from a table, 1.2 to 2 cm in Carry's starts; the lower the offset,
the higher the posture and the longer its reach."""

STAND_SLACK = 0.002
"""How far beyond the chassis' clearance margin from the stand the place posture reaches (m)."""

APPROACH_RANGE = 1.0
"""How far ahead the Reach drive steers (m, :attr:`SchemeConfig.approach_range`): a goal
moved 2-3 m behind a platform under way was reached on a wide arc that the time left did not
finish (1.0 m: 96 % of the kinematic ``goal-move`` episodes of seeds 0-99; 0.6 m: 95 %)."""

REACH = SchemeConfig(gains=TUNING.gains, solver="fast",
                     approach_deceleration=TUNING.deceleration, turn_limit=TUNING.turn_limit,
                     position_tolerance=0.05, heading_tolerance=0.08, turn_radius=0.05,
                     approach_range=APPROACH_RANGE)
"""The Reach scheme: the staged one's settings, without the wait at the hand-over, steering
within :data:`APPROACH_RANGE`."""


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
    cmd, _ = closed_scheme(body, m.goal, m, REACH, RobustPlanner(m.goal, body.params),
                           m.gripper, near=0.1, near_heading=0.2, posture_ahead=True)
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


OPEN_RISE = 0.05
"""How far above its height the lift is sent while the fingers open again (m): fingers
pressed part-closed against a table on the way to the cube stayed jammed there, the platform
standing, for the rest of the episode."""

SQUARE_HEADING = 0.1
"""Largest heading error (rad) from the nearest quarter heading that a standing platform is
turned back from; farther off it stands at the heading it has."""


def _standing(stage: Stage, m: Measured) -> Stage:
    """``stage`` holding the platform at the nearest quarter heading (its stand's reference),
    or at the heading it has where that lies farther than :data:`SQUARE_HEADING` from it: a
    drive in can end off the quarter headings (its plan from the measured state, or the wheels'
    slip), and turning back there while the fingers lower the cube onto the stand or close on it
    swung it away."""
    theta = float(m.pose[3])
    square = quarter_heading(theta)
    stage.stand.heading = square if abs(float(wrap_angle(square - theta))) < SQUARE_HEADING else theta
    return stage


def _approach(body: Body, m: Measured) -> Stage:
    """The table move above the cube (the staged grasp approach)."""
    spread, p = TUNING.pick_table_spread, body.params
    grasp = m.cube - up(CUBE_SIZE / 2 - TUNING.grasp_clearance)
    return FeedbackTableMove(body, grasp + up(TUNING.pre_grasp), m,
                             [table_under(m.cube), table_under(m.goal)], 2 * p.finger_travel,
                             cube_yaw=m.cube_yaw,
                             reach=chassis_half_width(p) + TABLE_SIZE / 2 + spread,
                             low=grasp[2], spread=spread, elevations=TUNING.grasp_elevations)


def _exit_way(m: Measured) -> tuple[float, np.ndarray, bool]:
    """The exit's heading (the nearest quarter heading), its step of :data:`EXIT_LOOKAHEAD`
    along it (m, backwards where the exit reverses), and whether it drives forwards: when the
    target lies ahead, or as the platform already drives (the observed speed keeps the
    direction: a target abeam would otherwise flip it at every step)."""
    theta = quarter_heading(float(m.pose[3]))
    heading = np.array([math.cos(theta), math.sin(theta)])
    if abs(m.speed) > UNDER_WAY_SPEED:
        ahead = m.speed > 0
    else:
        ahead = float((m.goal[:2] - m.pose[:2]) @ heading) >= 0
    return theta, (1.0 if ahead else -1.0) * EXIT_LOOKAHEAD * heading, ahead


def _clears_target(m: Measured, step: np.ndarray) -> bool:
    """Whether the cube moved by ``step`` stays farther than :data:`~.observed.NEAR_TARGET`
    from the target."""
    return math.dist(m.cube[:2] + step, m.goal[:2]) > NEAR_TARGET


def exit_drives(m: Measured) -> bool:
    """Whether the exit drives while the lift rises: while the cube, :data:`EXIT_LOOKAHEAD`
    further along the exit's way (where the exit aims), stays farther than
    :data:`~.observed.NEAR_TARGET` from the target; else the platform stands while the lift
    rises. An exit that drove the cube across that distance handed over to the transport,
    whose first turn on the spot swung the cube back out and the exit on again, for the rest
    of the episode (a cube picked up again from a stand near the target)."""
    return _clears_target(m, _exit_way(m)[1])


def _exit(body: Body, m: Measured) -> Stage:
    """Along the pick table (:func:`_exit_way`) while the lift rises; where the exit may not
    drive (:func:`exit_drives`) the platform stands while the lift rises."""
    lift = Posture(body, carry_lift(body.params), m.arm, None)
    theta, step, ahead = _exit_way(m)
    if not _clears_target(m, step):
        return lift
    aim = (*(m.pose[:2] + step), theta)
    return Together(Regulate(aim, body, 0.0, 0.0, None, reverse=not ahead, carrying=True,
                             caps=OBSERVED_CAPS), lift)


def _transport(body: Body, m: Measured) -> Stage:
    """The table move that brings the held cube above the target, for a cube held
    :data:`HELD_OFFSET` above the tool point (the table posture must not change with how the
    cube sits in the fingers; the drive in closes the observed cube on the pre-place point,
    the descent onto the stand corrects the rest). The tool reaches
    :data:`STAND_SLACK` beyond the staged reach: the staged one puts the chassis exactly at
    the clearance margin of a stand centred under the tool, where rounding decides the
    footprint test."""
    high = carry_lift(body.params) if transit_high(m, body.params) else None
    place = m.goal - up(HELD_OFFSET)
    reach = chassis_half_width(body.params) + TABLE_SIZE / 2 + TUNING.clearance + STAND_SLACK
    return FeedbackTableMove(body, place + up(TUNING.pre_height), m, [table_under(m.goal)],
                             None, reach=reach, low=place[2], carrying=True, high_lift=high,
                             cube_at=m.goal + up(TUNING.pre_height))


def _object_stage(body: Body, m: Measured, phase: ObjectPhase) -> Stage:
    opened = 2 * body.params.finger_travel
    if phase is ObjectPhase.APPROACH:
        return _approach(body, m)
    if phase is ObjectPhase.DESCEND:
        return _standing(ToolMove(body, grasp_point(m), opened, grasp_elevation(m), align=True),
                         m)
    if phase is ObjectPhase.CLOSE:
        return _standing(Gripper(None, 1), m)
    if phase is ObjectPhase.OPEN:  # the lift rises while the fingers open: it frees jammed ones
        return _standing(Posture(body, m.pose[2] + OPEN_RISE, m.arm, opened), m)
    if phase is ObjectPhase.EXIT:
        return _exit(body, m)
    if phase is ObjectPhase.TRANSPORT:
        return _transport(body, m)
    if phase is ObjectPhase.LOWER:
        return _standing(ToolMove(body, m.goal + up(TUNING.place_drop), None, track_cube=True), m)
    if m.gripper < 0.9 * opened:  # on the target: let go
        return _standing(Hold(opened), m)
    return _standing(ToolMove(body, m.cube + up(TUNING.retreat - CUBE_SIZE / 2), opened), m)


def object_law(body: Body, m: Measured, gripper_rate: float) -> Command:
    """Carry and PickAndPlace: the stage of the observed phase, built at the measured state."""
    cmd, _ = _object_stage(body, m, object_phase(m, body.params, gripper_rate)).act(m)
    return cmd


Law = Callable[[Body, Measured, float], Command]
"""A task's feedback law: ``(body, measured state, finger opening rate) -> command``."""

LAWS: dict[str, Law] = {"navigate": navigate_law, "reach": reach_law, "carry": object_law,
                        "pick_and_place": object_law}
"""The law of each task, by the env's ``task_name``."""
