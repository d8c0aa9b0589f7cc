"""The scheme with the tables taken into account: choose the side, stage, plan, drive in.

The platform must stand beside the table, square to its faces, with the tool reaching sideways
and pointing down (tilted by 10 deg where the lift's lowest stop leaves a vertical arm short).
Among the eight such task postures (four faces, two headings) the admissible one of least cost
(29) with the weights (30) is chosen (:class:`Candidate`): its chassis footprint clears every
table and there is a clear way to it (:class:`~purl_gym_agents.policies.planner.routing.Ways`).
Phase 1 turns towards and drives in straight lines to a staging pose behind the task posture
(through one waypoint when a table is in the way, backwards when that needs less turning) while
the arm takes the task posture; at the staging pose (the hand-over) the planner fixes the final
configuration from the measured state, with the task posture as the reference of the paper's
TOMM variant and stiff weights that keep the clearance; phase 2 drives straight in, and the
arm closes the last centimetres on the observed tool point or cube.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from purl_gym.kinematics import arm_position, wrap_angle
from purl_gym.metrics.mobility import mobility_weights
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import PlanResult, solve
from purl_gym_agents.control.two_phase import SchemeConfig
from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.postures import finger_roll, task_posture
from purl_gym_agents.policies.planner.routing import Ways, nearest_heading, straight_legs
from purl_gym_agents.policies.planner.scheme import Scheme
from purl_gym_agents.policies.planner.stages import STAGED_CAPS, CarryCaps, Regulate, Stage
from purl_gym_agents.policies.planner.tables import (
    Table,
    chassis_half_width,
    footprint_clear,
    route_clear,
)
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Candidate", "Placement", "TableMove"]


@dataclass(frozen=True)
class Placement:
    """A task posture beside a table: final platform pose, lift, arm and staging pose."""

    pose: np.ndarray
    lift: float
    arm: np.ndarray
    staging: np.ndarray
    shift: np.ndarray
    """Offset of the tool point from the move's point (the grasp shift, zero otherwise)."""
    elevation: float
    """Approach elevation of the tool (rad)."""


@dataclass(frozen=True)
class Candidate(Placement):
    """A :class:`Placement` and the way there from the state the move started in."""

    rank: int
    """0: a straight line with at most a quarter turn at the staging pose; 1: with a longer
    turn; 2: a detour through one waypoint; 3: no clear way."""
    route: list[np.ndarray]
    """Points the platform drives through in straight lines, the staging point last."""


class TableMove(Stage):
    """Bring the tool to a point above a table: choose the side, stage, plan, drive straight in.

    Parameters
    ----------
    body
        Feedback helper of the robot.
    tool
        Tool-point goal (m).
    m
        The measured state where the move starts.
    tables
        Known tables; the first is the one the tool works over, the others are obstacles.
    opening
        Finger opening to keep (``None``: closed).
    cube_yaw
        Yaw of a cube to grasp (the fingers are aligned with its faces), or ``None``.
    reach
        Preferred sideways reach of the tool from the yaw axis (m); default: the platform's
        half width plus the table's half side plus :attr:`PlannerTuning.clearance`.
    low
        Lowest tool height the posture will be lowered to after the move (m).
    spread
        How far the centre of the table the tool works over may lie from where ``tables``
        puts it (m, per axis; the pick table's is not observed): the drive and the turns keep
        clear of that zone.
    elevations
        Approach elevations of the tool, in order of preference; a posture uses the first
        that reaches ``reach``.
    carrying
        The gripper holds the cube: the transit limits its accelerations and yaw rate.
    """

    carry_caps: CarryCaps = STAGED_CAPS
    """How the legs cap their twist while carrying (:class:`~.stages.CarryCaps`)."""

    def __init__(self, body: Body, tool: np.ndarray, m: Measured,
                 tables: Sequence[Table], opening: float | None,
                 cube_yaw: float | None = None, reach: float | None = None,
                 low: float | None = None, spread: float = 0.0,
                 elevations: Sequence[float] = (TUNING.top_down,), carrying: bool = False) -> None:
        self.body, self.tool, self.opening = body, np.asarray(tool, float), opening
        self.tables, self.cube_yaw, self.low = list(tables), cube_yaw, low
        self.carrying = carrying
        self.spread, self.elevations = spread, tuple(elevations)
        p = body.params
        self.reach = (reach if reach is not None
                      else chassis_half_width(p) + tables[0].half + TUNING.clearance)
        self.ways = Ways(p, self.tables, self.tool, self.reach, self.spread, m)
        self.candidate = cand = self._choose(m)
        self.legs: list[Stage] = []
        self.shift = np.zeros(3) if cand is None else cand.shift
        self.tool = self.tool + self.shift
        if cand is not None:
            self.legs = self._phase_one(m, cand, opening, carrying)
        self._hold = np.array([m.pose[2], *m.arm])
        self._first_turn = True

    def _phase_one(self, m: Measured, cand: Candidate, opening: float | None, carrying: bool
                   ) -> list[Stage]:
        """Phase 1 of the scheme: for each point of the route turn towards it and drive there
        with the heading set to its bearing (a straight line); at the staging pose turn on the
        spot into its heading. The arm holds still during the first turn, then takes the task
        posture (in :meth:`act`).

        A turn's radius is twice the arrival tolerance of the drive before it, so that wheel
        slip while turning does not hand it back to the law.
        """
        tolerance, legs, caps = TUNING.point_tolerance, [], self.carry_caps
        for at, point, heading, reverse in straight_legs(m.pose, cand.route):
            legs += [Regulate((*at, heading), self.body, 2 * tolerance, 0.15, opening,
                              turn_radius=2 * tolerance, carrying=carrying,
                              caps=caps),
                     Regulate((*point, heading), self.body, tolerance, math.pi, opening,
                              reverse=reverse, carrying=carrying, caps=caps)]
        legs.append(Regulate(cand.staging, self.body, 2 * tolerance, 0.03, opening,
                             turn_radius=2 * tolerance, carrying=carrying,
                             caps=caps))
        return legs

    @property
    def inner(self) -> Stage | None:
        """The active leg: the drive to the staging point, the turn, then the scheme."""
        return self.legs[0] if self.legs else None

    @property
    def plan(self) -> PlanResult | None:
        """The hand-over plan of the scheme that drives in, once made."""
        inner = self.inner
        return None if inner is None else inner.plan

    def _choose(self, m: Measured) -> Candidate | None:
        """The admissible task posture of least cost (29) from the measured state.

        Candidates: square to the tables' faces (four headings) with the tool on the left or
        the right (:meth:`_candidate`). They are ranked by the way there (straight lines, turns
        on the spot between them, all clear by :class:`Ways`): best is the straight line with
        at most a quarter turn at the staging pose; then with a longer turn; then a detour
        through one waypoint; then no clear way. Within a rank the cost (29) with the weights
        (30) at the measured state decides.
        """
        p = self.body.params
        try:
            problem = PlanProblem(m.pose, np.clip(m.arm, *p.arm_limits), self.tool, p)
        except ValueError:  # a goal height no lift height and arm posture reaches
            return None
        candidates = [self._candidate(m, nearest_heading(k * math.pi / 2, m.pose[3]), side)
                      for k in range(4) for side in (1, -1)]

        def cost(c: Candidate) -> float:  # (29)
            return float(problem.cost(np.array([c.pose[3], *c.arm])))

        return min((c for c in candidates if c is not None), key=lambda c: (c.rank, cost(c)),
                   default=None)

    def _grasp_roll_and_shift(self, beta: float) -> tuple[float, np.ndarray]:
        """Roll of the fingers square to the cube's faces for an arm at world bearing ``beta``,
        and the grasp shift (:attr:`PlannerTuning.grasp_shift`); no roll or shift without a
        cube."""
        if self.cube_yaw is None:
            return 0.0, np.zeros(3)
        roll = finger_roll(beta, self.cube_yaw)
        # the pads' width direction (tool y, docs/papers/purl2.md §2.3 with psi = -pi/2), inwards
        return roll, -TUNING.grasp_shift * np.array([math.cos(beta - roll),
                                                      math.sin(beta - roll), 0.0])

    def _staging(self, xy: np.ndarray, theta: float) -> np.ndarray | None:
        """The staging pose behind ``xy`` at heading ``theta`` with the shortest lead-in that
        leaves room to turn on the spot, else ``None``."""
        c, s = math.cos(theta), math.sin(theta)
        for lead in TUNING.lead_ins:
            staging = np.array([xy[0] - lead * c, xy[1] - lead * s, theta])
            if footprint_clear(staging, self.body.params, self.ways.zones) \
                    and self.ways.turn(staging[:2]):
                return staging
        return None

    def _candidate(self, m: Measured, theta: float, side: int) -> Candidate | None:
        """The task posture at heading ``theta`` with the tool on the left (``side = 1``) or
        right (:meth:`_placement`) and its way (:meth:`_way`)."""
        place = self._placement(theta, side)
        return None if place is None else self._way(m, place, self.ways.route(
            m.pose[:2], place.staging[:2]))

    def _placement(self, theta: float, side: int) -> Placement | None:
        """The task posture at heading ``theta`` with the tool on the left (``side = 1``) or
        right: ``None`` where the arm cannot take it or the chassis would touch a table."""
        p = self.body.params
        c, s = math.cos(theta), math.sin(theta)
        roll, shift = self._grasp_roll_and_shift(theta + side * math.pi / 2)  # the arm's bearing
        tool = self.tool + shift
        posture = task_posture(tool[2], side, p, self.reach, roll, self.low, self.elevations)
        if posture is None:
            return None
        lift, arm, elevation = posture
        local = arm_position(arm, p)
        xy = tool[:2] - (c * local[0] - s * local[1], s * local[0] + c * local[1])  # (25)
        pose = np.array([*xy, lift, theta])
        if not footprint_clear(pose[[0, 1, 3]], p, self.tables):
            return None
        staging = self._staging(xy, theta)
        return None if staging is None else Placement(pose, lift, arm, staging, shift, elevation)

    def _way(self, m: Measured, place: Placement, route: list[np.ndarray] | None
             ) -> Candidate:
        """``place`` with the way there along ``route`` (``None``: no clear way) and its
        rank (:attr:`Candidate.rank`)."""
        staging = place.staging
        legs = straight_legs(m.pose, route or [staging[:2]])
        arrival = legs[-1][2] if legs else m.pose[3]  # heading at the staging point
        if route is None:
            rank, route = 3, [staging[:2]]
        elif len(route) > 1:
            rank = 2
        else:
            rank = 0 if abs(float(wrap_angle(place.pose[3] - arrival))) <= math.pi / 2 else 1
        return Candidate(**{f.name: getattr(place, f.name) for f in fields(place)},
                         rank=rank, route=route)

    def _planner(self, pose: np.ndarray, arm: np.ndarray) -> PlanResult:
        """The planner at the hand-over: (29) with the weights (30) and the task posture as the
        TOMM reference, stiff on the heading and the posture so the table stays clear."""
        p, cand = self.body.params, self.candidate
        ee_height = float(pose[2] + arm_position(arm, p)[2])
        w = mobility_weights(pose, self.tool, ee_height, 0.0, p)
        problem = PlanProblem(pose, np.clip(arm, *p.arm_limits), self.tool, p,
                              weights=(*w[:3], TUNING.heading_stiffness * w[3]),
                              reference_arm=cand.arm,
                              arm_weights=(TUNING.waist_stiffness, *[TUNING.posture_stiffness] * 4))
        return solve(problem, "fast")

    def act(self, m: Measured) -> tuple[Command, bool]:
        if not self.legs:  # no admissible posture: hold still
            return Command(opening=self.opening), False
        while self.legs and isinstance(self.legs[0], Regulate):  # staging, taking the posture
            leg = self.legs[0]
            cmd, arrived = leg.act(m)
            if self._first_turn or not route_clear(m.pose, m.pose, self.ways.above,
                                                   self.ways.sweep):
                lift, arm = self._hold[0], self._hold[1:]
            else:
                self.ways.above = []
                lift, arm = self.candidate.lift, self.candidate.arm
            cmd.lift_rate, cmd.arm_rates = self.body.track(m, lift, arm)
            if not arrived:
                return cmd, False
            self.legs.pop(0)
            self._first_turn = False
        if not self.legs:  # the hand-over: plan, then drive in
            self.legs = [self._drive_in(m)]
        return self.legs[0].act(m)

    def _drive_in(self, m: Measured) -> Scheme:
        """Phase 2 from the hand-over: the scheme plans from the measured state and drives
        straight in; the arm closes on the tool point with the candidate's elevation and roll."""
        tolerance = TUNING.drive_in_tolerance
        config = SchemeConfig(gains=TUNING.gains, handover_distance=math.inf, handover_speed=0.05,
                              solver="fast", position_tolerance=tolerance,
                              heading_tolerance=0.02, turn_radius=tolerance, bidirectional=True)
        return Scheme(self.body, self.tool, m, self.opening, config, self._planner,
                      self.candidate.elevation, self.candidate.arm[4], tolerance=0.01,
                      near=0.05, near_heading=0.1)
