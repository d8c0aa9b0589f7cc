"""What the feedback planner reads off one observation: where the cube is with respect to the
fingers, the tables and the target, and which phase of the task that makes.

Every predicate is a function of the measured state alone
(:class:`~purl_gym_agents.policies.planner.Measured`); where a phase must not flip back on
noise, the hysteresis comes from an observed quantity (the finger opening and its rate, the
lift height, the arm posture, the height of the cube or the tool on its way down), never from
a stored one.

After the grasp the pick table is no longer observed (its centre never is, only the cube on
it); the law does not need it: the exit drives along it while the lift raises the cube, and
the lift height, not a stored table, says when the exit is over (:data:`ObjectPhase.EXIT`),
after which the cube rides above every table.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from purl_gym.parameters import RobotParameters
from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE
from purl_gym_agents.policies.feedback.closed_scheme import UNDER_WAY_SPEED
from purl_gym_agents.policies.planner import TUNING, Measured, finger_roll
from purl_gym_agents.policies.planner.routing import nearest_heading
from purl_gym_agents.policies.planner.script import up
from purl_gym_agents.policies.planner.tables import chassis_half_width

__all__ = ["NEAR_TARGET", "ObjectPhase", "grasp_elevation", "grasp_point", "object_phase", "quarter_heading",
           "transit_high"]

NEAR_TARGET = 0.68
"""Horizontal distance of the cube from the target (m) inside which the arm takes the place
posture; outside it a cube just grasped from a table is carried high (the pick table is at
least 0.8 m from the target, and no staging pose lies further than 0.65 m)."""
LOWER_RADIUS = 0.025
"""Horizontal distance of a held cube from the target (m) within which it is lowered onto the
stand (the descent corrects the offset of the cube in the fingers); twice that once the cube
is on its way down (below the pre-place height: the observed height is the hysteresis that
keeps a cube swaying in the fingers of the wheeled platform on its way down)."""
DESCEND_RADIUS = 0.012
"""Horizontal distance of the tool point from the grasp point (m) within which the open
fingers descend onto the cube; twice that once below the pre-grasp height (the hysteresis of
the descent)."""
CLOSING_ERROR = 0.012
"""Largest distance of the tool point from the grasp point (m) at which closing fingers go on
closing, and at which they close, level with the grasp point, where the lift stands at its
lower stop (the arm at the grasp elevation it arrived with then stops short of the grasp
point, 6-7 mm off on a low pick table, and the descent would wait there for the rest of the
episode)."""
LOWERING_RATE = 0.01
"""Lift speed (m/s) downwards above which a held cube is being lowered towards the target,
not lifted off the pick table: the exit raises the lift, and the drive in that follows it
lowers the lift while the arm leaves the grasp posture."""
RISING_RATE = 0.02
"""Lift speed (m/s) upwards above which the exit is under way (the exit's lift rises faster
than this until it is within 4 mm of the carrying height)."""
STANDING_YAW_RATE = 0.1
"""Largest yaw rate (rad/s) of a platform that stands (with its speed below
:data:`~purl_gym_agents.policies.feedback.closed_scheme.UNDER_WAY_SPEED`)."""


def _lifting(m: Measured) -> bool:
    """Whether the exit is under way (the lift rising) or may start (the platform standing,
    the lift not coming down): the observed lift speed and platform twist are the hysteresis
    between the exit and the transport, whose turns on the spot swing a cube grasped near the
    target across :data:`NEAR_TARGET` and whose drive in lowers the lift."""
    standing = abs(m.speed) < UNDER_WAY_SPEED and abs(m.yaw_rate) < STANDING_YAW_RATE
    return m.lift_rate > RISING_RATE or (standing and m.lift_rate > -LOWERING_RATE)


_LIFT_MARGIN = 0.05
"""The carrying lift height lies this far below the lift's upper stop (m)."""


class ObjectPhase(enum.Enum):
    """The phase of Carry and PickAndPlace, as the observation shows it."""

    APPROACH = "approach"
    """The cube lies free: a table move above it (the grasp point 6 cm up)."""
    DESCEND = "descend"
    """The open fingers stand above the cube: descend square to its faces."""
    CLOSE = "close"
    """The cube is between the fingers: close them."""
    OPEN = "open"
    """The fingers closed on nothing (or lost the cube): open them."""
    EXIT = "exit"
    """Just grasped from a table: drive along it while the lift raises the cube."""
    TRANSPORT = "transport"
    """Held: a table move to above the target."""
    LOWER = "lower"
    """Held above the target: lower the cube onto the stand."""
    RELEASE = "release"
    """On the target: open the fingers, then withdraw upwards."""


def quarter_heading(theta: float) -> float:
    """The multiple of a quarter turn nearest to ``theta`` (every table posture is square to
    the axis-aligned tables, so a standing platform holds this heading)."""
    return nearest_heading(round(theta / (math.pi / 2)) * math.pi / 2, theta)


def grasp_point(m: Measured) -> np.ndarray:
    """Where the tool point closes on the cube: above the table by
    :attr:`~purl_gym_agents.policies.planner.PlannerTuning.grasp_clearance`, shifted towards the
    platform along the fingers' width by the grasp shift, for the arm's observed bearing."""
    beta = float(m.pose[3] + m.arm[0])
    roll = finger_roll(beta, m.cube_yaw)
    shift = -TUNING.grasp_shift * np.array([math.cos(beta - roll), math.sin(beta - roll), 0.0])
    return m.cube - up(CUBE_SIZE / 2 - TUNING.grasp_clearance) + shift


def grasp_elevation(m: Measured) -> float:
    """The grasp elevation (:attr:`~purl_gym_agents.policies.planner.PlannerTuning.grasp_elevations`)
    nearest to the arm's observed one: the drive in brings the arm to its posture's elevation,
    and the descent keeps it."""
    return min(TUNING.grasp_elevations, key=lambda e: abs(e - m.elevation))


def held(m: Measured) -> bool:
    """Whether the fingers are closed on the cube: blocked at its width, the cube at the tool."""
    return (0.5 * CUBE_SIZE < m.gripper < CUBE_SIZE + 0.008
            and float(np.linalg.norm(m.cube_offset)) < 0.035)


PLACE_RADIUS = 0.015
"""Horizontal distance of a held cube from the target (m) within which it is let go."""
LEFT_RADIUS = 0.035
"""Horizontal distance of a cube let go from the target (m) within which it stays where it
is (the episode's success radius is 0.05 m): the open gripper withdraws instead of picking
it up again."""


def placed(m: Measured, params: RobotParameters) -> bool:
    """Whether the cube rests on the target (or is about to be let go just above it): within
    :data:`PLACE_RADIUS` while the fingers still hold it, :data:`LEFT_RADIUS` once they have
    opened (the finger opening is the hysteresis of the release)."""
    rise = float(m.cube[2] - m.goal[2])
    opened = m.gripper > 0.9 * 2 * params.finger_travel
    return (math.dist(m.cube[:2], m.goal[:2]) < (LEFT_RADIUS if opened else PLACE_RADIUS)
            and -0.01 < rise < TUNING.place_drop + 0.005)


TILT_MATCH = 0.01
"""Largest difference (rad) of the arm's elevation from the tilted grasp elevation at which
it holds a grasp's posture (the descent keeps the elevation the arm arrived with)."""


def grasp_posture(m: Measured, params: RobotParameters) -> bool:
    """Whether the arm keeps the posture of a grasp from a table: reaching sideways, the tool
    pointing down, farther out than any place posture (a grasp reaches over the pick table's
    whole spread, :attr:`~purl_gym_agents.policies.planner.PlannerTuning.pick_table_spread`; a
    place posture only :attr:`~purl_gym_agents.policies.planner.PlannerTuning.clearance` past
    the stand's centre), or at the tilted grasp elevation (the last of
    :attr:`~purl_gym_agents.policies.planner.PlannerTuning.grasp_elevations`, within
    :data:`TILT_MATCH`) at any reach: a grasp takes it only where straight down does not
    reach a low top, and reaches less far there; a place posture points straight down."""
    reach = chassis_half_width(params) + TABLE_SIZE / 2 \
        + (TUNING.clearance + TUNING.pick_table_spread) / 2
    tilted = abs(m.elevation - TUNING.grasp_elevations[-1]) < TILT_MATCH
    return (abs(abs(float(m.arm[0])) - math.pi / 2) < 0.25
            and abs(m.elevation - TUNING.top_down) < 0.3
            and (math.dist(m.ee[:2], m.pose[:2]) > reach or tilted))


def carry_lift(params: RobotParameters) -> float:
    """The lift height at which a cube just grasped from a table is carried (m)."""
    return params.lift_range[1] - _LIFT_MARGIN


def transit_high(m: Measured, params: RobotParameters) -> bool:
    """Whether a held cube is carried high: grasped from a table (the arm in the grasp
    posture) and still far from the target, so the arm passes over every table."""
    return grasp_posture(m, params) and math.dist(m.cube[:2], m.goal[:2]) > NEAR_TARGET


def _held_phase(m: Measured, params: RobotParameters) -> ObjectPhase:
    rise = float(m.cube[2] - m.goal[2])
    radius = LOWER_RADIUS if rise > TUNING.pre_height - 0.01 else 2 * LOWER_RADIUS
    if math.dist(m.cube[:2], m.goal[:2]) < radius and -0.01 < rise < TUNING.pre_height + 0.02:
        return ObjectPhase.LOWER
    if transit_high(m, params) and m.pose[2] < carry_lift(params) - 0.01 and _lifting(m):
        return ObjectPhase.EXIT
    return ObjectPhase.TRANSPORT


def _at_lower_stop(m: Measured, params: RobotParameters) -> bool:
    """Whether the lift stands at its lower stop (within 2 mm)."""
    return m.pose[2] < params.lift_range[0] + 0.002


def _free_phase(m: Measured, params: RobotParameters, gripper_rate: float) -> ObjectPhase:
    grasp = grasp_point(m)
    error = float(np.linalg.norm(grasp - m.ee))
    if m.gripper < 0.9 * 2 * params.finger_travel:  # closing on the cube, or on nothing
        closing = gripper_rate < 1e-3 and m.gripper > 0.5 * CUBE_SIZE and error < CLOSING_ERROR
        return ObjectPhase.CLOSE if closing else ObjectPhase.OPEN
    if error < 0.005 or (_at_lower_stop(m, params) and error < CLOSING_ERROR
                         and abs(float(m.ee[2] - grasp[2])) < 0.003):
        return ObjectPhase.CLOSE  # at the grasp point, or level with it as near as the lift allows
    rise = float(m.ee[2] - grasp[2])
    radius = DESCEND_RADIUS if rise > TUNING.pre_grasp - 0.01 else 2 * DESCEND_RADIUS
    if math.dist(m.ee[:2], grasp[:2]) < radius and -0.01 < rise < TUNING.pre_grasp + 0.015:
        return ObjectPhase.DESCEND
    return ObjectPhase.APPROACH


def object_phase(m: Measured, params: RobotParameters, gripper_rate: float) -> ObjectPhase:
    """The phase of an object task that the measured state shows.

    Parameters
    ----------
    m
        The measured state (with the cube).
    params
        The robot parameters (the finger travel and the lift range).
    gripper_rate
        The observed finger opening rate (m/s): fingers that are opening after closing on
        nothing keep opening (the hysteresis of the grasp).
    """
    if placed(m, params):
        return ObjectPhase.RELEASE
    if held(m):
        return _held_phase(m, params)
    return _free_phase(m, params, gripper_rate)
