"""Every tuning constant of the planner policy, in one frozen :class:`PlannerTuning`.

The stages, the table geometry and the task scripts read the default instance :data:`TUNING`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from purl_gym_agents.control.posture import BRISK_GAINS, PostureGains

__all__ = ["GAINS", "TUNING", "PlannerTuning"]


@dataclass(frozen=True)
class PlannerTuning:
    """Gains, tolerances, heights and margins of the planner policy (SI units, rad).

    Attributes
    ----------
    gains
        Posture-law gains of every drive (the recommended poles, three times as fast).
    joint_gain
        Lift and arm rate per unit error from their references (1/s).
    turn_limit
        Largest yaw rate of the Reach scheme (rad/s): the posture law asks for up to 4 rad/s to
        remove a small lateral offset, which a wheeled platform overshoots into a spin.
    deceleration
        Deceleration planned for the approach to a hand-over (m/s^2); the wheeled platform
        brakes at about 2 m/s^2 before its wheels slip.
    tool_gain
        Tool-point rate per unit error in the closed-loop tool stages (1/s).
    damping
        Damping of the least-squares tool correction (m).
    top_down
        Approach elevation of grasps and placements: the tool points straight down.
    grasp_elevations
        Approach elevations of a grasp, in order: straight down, else tilted 10 deg outwards
        where the lift's lowest stop leaves the vertical arm short of the pick table's
        worst-case reach (the tool gains ``d5 sin 10 deg``; the finger pads tilt by at most
        7 deg).
    pre_height
        Height of the pre-place point above the place point (m).
    pre_grasp
        Height of the pre-grasp point above the grasp point (m): the open fingertips 2.5 cm
        above the cube's top.
    grasp_clearance
        Height of the fingertips above the pick table when the gripper closes (m).
    place_drop
        Height of the cube's bottom above the stand when the gripper opens (m).
    retreat
        How far the open gripper withdraws upwards after the release (m).
    pick_table_spread
        How far the pick table's centre may lie from the cube (m), per axis (task docstring).
    lead_ins
        Distances of the staging pose behind a table pose, along its heading, tried in turn
        (m): the first that leaves room to turn on the spot there is used.
    exit
        Distance driven straight along the table after a grasp, before turning away (m).
    lift_off
        How far the lift raises the grasped cube off its table (m).
    stretch
        Largest shoulder-to-wrist distance of a task posture, as a fraction of ``a2 + a3``.
    grasp_shift
        The tool closes on the cube this far short of its centre, towards the platform, along
        the fingers' width (m): the pads (3 cm wide) still cover 2.5 cm of the cube's 4 cm
        faces, and the platform stands that much further from the pick table, whose centre is
        not observed.
    carry_turn_rate
        Largest yaw rate of the transit legs while the gripper holds the cube (rad/s).
    carry_acceleration
        Largest forward acceleration of the transit legs while the gripper holds the cube
        (m/s^2); the yaw acceleration gives the same at the arm's reach.
    drive_in_tolerance
        Position tolerance and turn radius of the final drive beside a table (m): the arm
        closes the last centimetres on the observed tool point.
    replan_distance
        Growth of the distance to the planned platform pose over its lowest value that
        triggers a re-plan (m).
    replans
        Re-plans allowed per scheme.
    settled
        Platform speed below which a move counts as finished (m/s).
    settled_yaw
        Platform yaw rate below which a move counts as finished (rad/s).
    point_tolerance
        Arrival tolerance of the straight transit legs (m).
    clearance
        Margin between the chassis footprint and a table (m).
    heading_stiffness
        Factor on ``w_theta`` of (30) in the hand-over plan beside a table: the heading stays
        square to the table.
    posture_stiffness
        ``W_t`` of q2..q5 in the hand-over plan beside a table: the arm keeps the top-down task
        posture, the TOMM reference.
    waist_stiffness
        ``W_t`` of q1 in the hand-over plan beside a table: turning the waist instead of
        driving the last centimetres swings the platform towards the table (by
        ``rho (1 - cos dq1)``).
    """

    gains: PostureGains = BRISK_GAINS
    joint_gain: float = 5.0
    turn_limit: float = 2.5
    deceleration: float = 1.5
    tool_gain: float = 6.0
    damping: float = 0.02
    top_down: float = -math.pi / 2
    grasp_elevations: tuple[float, ...] = (-math.pi / 2, math.radians(-80.0))
    pre_height: float = 0.04
    pre_grasp: float = 0.06
    grasp_clearance: float = 0.005
    place_drop: float = 0.004
    retreat: float = 0.12
    pick_table_spread: float = 0.07
    lead_ins: tuple[float, ...] = (0.35, 0.45, 0.55, 0.65)
    exit: float = 0.6
    lift_off: float = 0.1
    stretch: float = 0.99
    grasp_shift: float = 0.01
    carry_turn_rate: float = 2.5
    carry_acceleration: float = 2.0
    drive_in_tolerance: float = 0.02
    replan_distance: float = 0.1
    replans: int = 3
    settled: float = 0.06
    settled_yaw: float = 0.15
    point_tolerance: float = 0.03
    clearance: float = 0.025
    heading_stiffness: float = 100.0
    posture_stiffness: float = 100.0
    waist_stiffness: float = 10.0


TUNING = PlannerTuning()
"""The tuning the planner policy runs with."""

GAINS = TUNING.gains
"""Posture-law gains of every drive, :attr:`PlannerTuning.gains` of :data:`TUNING`."""
