"""The table move re-derived from every observation: choose the side, route, drive in.

:class:`FeedbackTableMove` is the staged :class:`~purl_gym_agents.policies.planner.TableMove`
built afresh at each step. Its task posture is the one with the shortest way from the
platform's position (:func:`to_go`: route length and turns, none of it read from the heading
or the speed, so that turning on the spot or driving along the chosen route keeps the
choice), built at the exact quarter headings; a platform already driving in along the lane of
a posture (between its staging pose and its table pose, square to the table, moving or not
turning on the spot) keeps that posture: the lane is what the observation shows of the staged
move's hand-over. Phase 1 drives the first leg of the route from where the platform stands
(without stopping to turn when it already drives along the leg: the observed speed is the
hysteresis); the arm stands during a first turn and takes the task posture on the way, or (a
cube just grasped from a table, ``high_lift``) rides at the carrying height over every table.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from typing import TypeVar

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.two_phase import SchemeConfig
from purl_gym_agents.policies.feedback.closed_scheme import UNDER_WAY_SPEED, closed_scheme
from purl_gym_agents.policies.planner import TUNING, Command, Measured, TableMove, route_clear
from purl_gym_agents.policies.planner.routing import nearest_heading
from purl_gym_agents.policies.planner.stages import CarryCaps, Regulate, Stage
from purl_gym_agents.policies.planner.table_move import Candidate, Placement

__all__ = ["OBSERVED_CAPS", "FeedbackTableMove", "on_lane", "swing_capped", "to_go", "to_go_bound"]

LANE_WIDTH = 0.1
"""Largest sideways offset of the platform from a drive-in lane (m), and how far behind its
staging pose the lane starts: the staging turn arrives within 0.06 m, and the drive in may
swerve."""
LANE_HEADING = 0.4
"""Largest heading error on a drive-in lane (rad): the staging turn arrives within 0.03, and
the posture law turns the platform on the way in."""


UNDER_WAY_HEADING = 0.2
"""Largest heading error (rad) from its leg at which a drive under way keeps driving."""


def _under_way(m: Measured, turn: Regulate) -> bool:
    """Whether the platform already drives along the leg that the turn on the spot ``turn``
    starts: moving (the observed speed above :data:`UNDER_WAY_SPEED`) and heading within
    :data:`UNDER_WAY_HEADING` of the leg. The first turn's tolerance (0.15 rad) holds for a
    standing platform only, and the observed speed is its hysteresis: a drive that strays
    from the bearing is corrected by the posture law on the way, not by stopping to turn."""
    return (abs(m.speed) > UNDER_WAY_SPEED
            and abs(float(wrap_angle(turn.goal[2] - m.pose[3]))) < UNDER_WAY_HEADING)


LANE_YAW_RATE = 1.0
"""Largest yaw rate (rad/s) of a platform that counts as driving in along a lane: one that
turns on the spot at a staging pose sweeps across the lanes of the other postures."""


def _lane_position(m: Measured, cand: Placement) -> bool:
    """Whether the platform's position lies in ``cand``'s drive-in lane: from its staging
    pose to its table pose (and 0.1 m beyond), within :data:`LANE_WIDTH` aside."""
    theta = float(cand.pose[3])
    c, s = math.cos(theta), math.sin(theta)
    dx, dy = m.pose[0] - cand.staging[0], m.pose[1] - cand.staging[1]
    along, aside = dx * c + dy * s, -dx * s + dy * c
    length = math.dist(cand.pose[:2], cand.staging[:2])
    return abs(aside) < LANE_WIDTH and -LANE_WIDTH < along < length + 0.1


def on_lane(m: Measured, cand: Placement) -> bool:
    """Whether the platform drives in along ``cand``'s lane: in it
    (:func:`_lane_position`), square to the table within :data:`LANE_HEADING`, and moving
    (:data:`UNDER_WAY_SPEED`) or not turning on the spot (:data:`LANE_YAW_RATE`)."""
    return (abs(float(wrap_angle(float(cand.pose[3]) - m.pose[3]))) < LANE_HEADING
            and (abs(m.speed) > UNDER_WAY_SPEED or abs(m.yaw_rate) < LANE_YAW_RATE)
            and _lane_position(m, cand))


OBSERVED_CAPS = CarryCaps(compound=False, turn_floor=1.0)
"""The carrying caps of legs built afresh from every observation: grown from the measured
rates alone (the staged planner's caps), the yaw-rate cap stalled the wheeled platform's turns
on the spot at the staging pose (a turn commanded at 0.15 rad/s that the wheels' friction
held at 0.02 rad/s for 100 steps), and where both caps bound, their product held the
platform at the speed it crept at; so the yaw-rate cap grows from 1 rad/s at least and the
tighter cap alone scales the twist."""


def swing_capped(omega: float, waist_rate: float) -> float:
    """The waist rate ``q1`` (rad/s) that keeps the held cube's yaw rate about the platform's
    axis, ``omega + q1``, within :attr:`~purl_gym_agents.policies.planner.PlannerTuning.carry_turn_rate`
    (the cap of the platform's own yaw rate while carrying): a platform turning on the spot at
    that cap with the arm swinging the same way into its place posture shook the cube out of
    the fingers. The waist never turns against its reference because of the cap."""
    cap = TUNING.carry_turn_rate
    return float(np.clip(waist_rate, min(0.0, -cap - omega), max(0.0, cap - omega)))


NEAR_STAGING = 0.3
"""Distance from a staging pose (m) within which the way there is the straight line."""
TURN_COST = 0.3
"""Cost to go of a turn on the spot, per radian, in metres of straight driving."""


def _turn(bearing: float, heading: float) -> float:
    """The turn on the spot (rad) between a straight leg at ``bearing``, driven forwards or
    backwards, and ``heading``: at most a quarter turn."""
    error = abs(float(wrap_angle(heading - bearing)))
    return min(error, math.pi - error)


def to_go(m: Measured, cand: Candidate) -> float:
    """The way from the platform's position to ``cand``'s table pose (m): the length of its
    route and drive in, plus :data:`TURN_COST` per radian of the turns on the spot between
    the legs and into the staging heading.

    It reads the platform's position alone, not its heading or speed: turning on the spot
    leaves every way unchanged, and driving along a route shortens the chosen posture's way
    by the distance driven and no other's by more (the triangle inequality), so a choice
    holds while the platform follows it."""
    points = [np.asarray(m.pose[:2], float), *cand.route]
    cost, bearing = 0.0, None
    for a, b in itertools.pairwise(points):
        if math.dist(a, b) > 0.1:
            leg = math.atan2(b[1] - a[1], b[0] - a[0])
            cost += math.dist(a, b) + (0.0 if bearing is None else TURN_COST * _turn(leg, bearing))
            bearing = leg
    cost += math.dist(cand.staging[:2], cand.pose[:2])
    if bearing is not None:
        cost += TURN_COST * _turn(bearing, float(cand.staging[2]))
    return cost


PlacementT = TypeVar("PlacementT", bound=Placement)


def to_go_bound(m: Measured, place: Placement) -> float:
    """The least :func:`to_go` of any way to ``place``: the straight distance to its staging
    point less the two legs of a detour that :func:`to_go` leaves out (0.1 m at most each),
    no turns, and the drive in."""
    return (max(0.0, math.dist(m.pose[:2], place.staging[:2]) - 0.2)
            + math.dist(place.staging[:2], place.pose[:2]) - 1e-9)


def _turned_to(cand: PlacementT, heading: float) -> PlacementT:
    """``cand`` with its headings shifted by whole turns to lie within half a turn of
    ``heading``."""
    turn = nearest_heading(float(cand.pose[3]), heading) - float(cand.pose[3])
    return replace(cand, pose=cand.pose + np.array([0.0, 0.0, 0.0, turn]),
                   staging=cand.staging + np.array([0.0, 0.0, turn]))


def _face(cand: Candidate) -> tuple[int, float]:
    """A fixed order of the task postures (heading quarter, arm side): the last tie-break."""
    quarter = round(float(cand.pose[3]) / (math.pi / 2)) % 4
    return quarter, float(np.sign(cand.arm[0]))


DRIVE_IN = SchemeConfig(gains=TUNING.gains, handover_distance=math.inf, solver="fast",
                        position_tolerance=TUNING.drive_in_tolerance, heading_tolerance=0.02,
                        turn_radius=TUNING.drive_in_tolerance, bidirectional=True,
                        turn_limit=1.0)
"""The drive-in scheme: plans at once, from the measured state, and backs up to a pose that
lies behind."""


class FeedbackTableMove(TableMove):
    """The table move from the measured state alone (arguments of
    :class:`~purl_gym_agents.policies.planner.TableMove`; ``high_lift``: the lift height
    at which the arm rides with its posture kept during phase 1, or ``None``; ``cube_at``:
    where the held cube goes, or ``None``: the drive in closes the cube, not the tool point,
    on it, through the observed offset of the cube from the tool point)."""

    carry_caps = OBSERVED_CAPS

    def __init__(self, *args, high_lift: float | None = None,
                 cube_at: np.ndarray | None = None, **kwargs) -> None:
        self.high_lift, self.cube_at = high_lift, cube_at
        super().__init__(*args, **kwargs)

    def _choose(self, m: Measured) -> Candidate | None:
        """The task posture with the shortest way from the platform's position
        (:func:`to_go`), those without a clear way last; a posture whose drive-in lane the
        platform is on keeps it. The postures are built at the headings ``k pi / 2`` exactly
        (a side posture's chassis touches its table's clearance margin, so a heading that
        differs in its last bit may move it across) and then turned by whole turns to the
        platform's heading.

        A posture whose straight way is blocked gets its detour only while the least way a
        detour could have (:func:`to_go_bound`) is shorter than the best way found: the
        choice is the one that the detours of all eight would give."""
        p, heading = self.body.params, float(m.pose[3])
        try:  # the staged refusal of a goal height no lift height and arm posture reaches
            PlanProblem(m.pose, np.clip(m.arm, *p.arm_limits), self.tool, p)
        except ValueError:
            return None
        places = [place for k in range(4) for side in (1, -1)
                  if (place := self._placement(k * math.pi / 2, side)) is not None]
        pool = [q for q in places if on_lane(m, _turned_to(q, heading))] or places
        here, ways, blocked = m.pose[:2], [], []
        for q in pool:
            if self.ways.line(here, q.staging[:2]):
                ways.append(_turned_to(self._way(m, q, [q.staging[:2]]), heading))
            elif math.dist(here, q.staging[:2]) < NEAR_STAGING:  # straight in, detour or not
                ways.append(_turned_to(self._way(m, q, None), heading))
            else:
                blocked.append(q)

        def key(c: Candidate) -> tuple[bool, float, tuple[int, float]]:
            return c.rank == 3, to_go(m, c), _face(c)

        best = min(ways, key=key, default=None)
        for bound, q in sorted(((to_go_bound(m, q), q) for q in blocked), key=lambda b: b[0]):
            if best is not None and best.rank != 3 and bound > to_go(m, best):
                break  # no detour from here on can be shorter
            cand = _turned_to(self._way(m, q, self.ways.route(here, q.staging[:2])), heading)
            best = cand if best is None or key(cand) < key(best) else best
        return best

    def _way(self, m: Measured, place: Placement, route: list[np.ndarray] | None
             ) -> Candidate:
        """The staged way, with a straight way to a staging pose the platform stands within
        :data:`NEAR_STAGING` of: the corridor tested from the platform's own position touches
        the table it is about to drive beside."""
        cand = super()._way(m, place, route)
        if cand.rank >= 2 and math.dist(m.pose[:2], cand.staging[:2]) < NEAR_STAGING:
            return replace(cand, rank=0, route=[cand.staging[:2]])
        return cand

    def _phase_one(self, m: Measured, cand: Candidate, opening: float | None, carrying: bool
                   ) -> list[Stage]:
        """The staged phase 1 without a first turn that a drive under way does not need
        (:func:`_under_way`), and within 0.1 m of the staging point (where the staged route
        has no leg left) a straight drive onto it, backwards if it lies behind: from outside
        the staging turn's radius, and inside it while the platform still moves (the observed
        speed is the hysteresis that keeps a standing platform turning there)."""
        legs = super()._phase_one(m, cand, opening, carrying)
        if len(legs) > 1 and _under_way(m, legs[0]):
            legs.pop(0)
        tolerance = TUNING.point_tolerance
        gap = math.dist(m.pose[:2], cand.staging[:2])
        if tolerance < gap <= 0.1 and (gap > 2 * tolerance or abs(m.speed) > UNDER_WAY_SPEED):
            bearing = math.atan2(cand.staging[1] - m.pose[1], cand.staging[0] - m.pose[0])
            reverse = abs(float(wrap_angle(bearing - m.pose[3]))) > math.pi / 2
            heading = nearest_heading(bearing + math.pi if reverse else bearing, m.pose[3])
            legs.insert(-1, Regulate((*cand.staging[:2], heading), self.body, tolerance, math.pi,
                                     opening, reverse=reverse, carrying=carrying,
                                     caps=self.carry_caps))
        return legs

    def act(self, m: Measured) -> tuple[Command, bool]:
        cand = self.candidate
        if cand is None:  # no admissible posture: hold still
            return Command(opening=self.opening), False
        if on_lane(m, cand):
            return self._drive_in_command(m), False
        for leg in self.legs:
            cmd, arrived = leg.act(m)
            if not arrived:
                break
        else:  # at the staging pose
            return self._drive_in_command(m), False
        turning = leg is self.legs[0] and len(self.legs) > 1 \
            and math.dist(leg.goal[:2], m.pose[:2]) < 1e-9  # the route's first turn
        blocked = not route_clear(m.pose, m.pose, self.ways.above, self.ways.sweep)
        if self.high_lift is not None:
            lift, arm = self.high_lift, m.arm
        elif turning or blocked:  # the first turn, or over a table
            lift, arm = m.pose[2], m.arm
        else:
            lift, arm = cand.lift, cand.arm
        cmd.lift_rate, cmd.arm_rates = self.body.track(m, lift, arm)
        if self.carrying:
            cmd.arm_rates[0] = swing_capped(cmd.omega, float(cmd.arm_rates[0]))
        return cmd, False

    def _drive_in_command(self, m: Measured) -> Command:
        """Phase 2: the scheme plans from the measured state and drives in; the arm closes on
        the tool point (the held cube on ``cube_at``) with the posture's elevation and roll."""
        cand = self.candidate
        if self.cube_at is not None:
            self.tool = self.cube_at - m.cube_offset
        cmd, _ = closed_scheme(self.body, self.tool, m, DRIVE_IN, self._planner, self.opening,
                               cand.elevation, cand.arm[4], near=0.05, near_heading=0.1)
        return cmd
