"""The PURL-II paper's two-phase scheme as a policy for every purl-gym task.

:class:`PlannerPolicy` has stable-baselines3's calling convention,
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``,
so benchmarks run it through the same loop as the learners; a batch of observations (a
leading axis, as from a VecEnv) gives a batch of actions. It acts from the public observation
(:func:`purl_gym.envs.split_observation`) and reads, beyond it, only the environment's static
configuration at construction: the robot parameters (geometry and limits), the task name,
``control_dt`` and the action conversion of its ``control_type``; and the task geometry the
task docstrings state: the cube's size, the tables and stands as axis-aligned squares of
:data:`~purl_gym.tasks.base.TABLE_SIZE` whose top carries the cube, the target's stand centred
under the target, the pick table's centre within 0.07 m of the cube. It never touches the
simulation.

Each episode runs a small phase machine of *stages* (:class:`Stage`), closed on the
observation at every step:

``navigate``
    The Lyapunov posture law (31)-(36) with wheel-limit scaling to the goal posture
    (:class:`~purl_gym_agents.posture_controller.PostureRegulator`).
``reach``
    The paper's scheme (:class:`~purl_gym_agents.pipeline.TwoPhaseScheme`): the posture law drives to
    the goal point with the heading set to its bearing, slowing down so the platform stands
    at the hand-over (``e < 0.8 x reach``); the planner fixes the final configuration with the
    mobility weights (30); the platform drives there while the lift and the arm follow the
    plan. Near the end the arm closes the loop on the observed tool point.
``carry``
    A table move (below) to 4 cm above the target with the cube held, then the cube is
    lowered onto the stand by feedback on its observed position, released, and the open
    gripper withdraws upwards.
``pick_and_place``
    A table move to above the cube, a descent with the fingers square to the cube's faces,
    closing (again from the start when the fingers closed on nothing), backing out along the
    table while the lift raises the cube, a table move to above the target, and the Carry's
    placing.

A table move (:class:`TableMove`) is the scheme with the tables taken into account. The
platform must stand beside the table, square to its faces, with the tool reaching sideways and
pointing down (tilted by 10 deg where the lift's lowest stop leaves a vertical arm short).
Among the eight such task postures (four faces, two headings) the admissible one of least
cost (29) with the weights (30) is chosen: its chassis footprint clears every table and there
is a clear way to it (:class:`Ways`). Phase 1 turns towards and drives in straight lines to a
staging pose behind the task posture (through one waypoint when a table is in the way,
backwards when that needs less turning) while the arm takes the task posture; at the staging
pose (the hand-over) the planner fixes the final configuration from the measured state, with
the task posture as the reference of the paper's TOMM variant and stiff weights that keep the
clearance; phase 2 drives straight in, and the arm closes the last centimetres on the observed
tool point or cube.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

from purl_gym.kinematics import arm_inverse_kinematics, arm_position, whole_body_jacobian, wrap_angle
from purl_gym.metrics.mobility import mobility_weights
from purl_gym.parameters import RobotParameters
from purl_gym.tasks.base import CUBE_SIZE, TABLE_SIZE
from purl_gym_agents.pipeline import SchemeConfig, TwoPhaseScheme
from purl_gym_agents.planner import PlanProblem, PlanResult, solve
from purl_gym_agents.posture_controller import BRISK_GAINS, PostureRegulator

__all__ = [
    "Measured",
    "PlannerPolicy",
    "Stage",
    "Table",
    "TableMove",
    "footprint_clear",
    "measure",
    "side_posture",
]

GAINS = BRISK_GAINS
"""Posture-law gains of every drive (the recommended poles, three times as fast)."""
JOINT_GAIN = 5.0
"""Lift and arm rate per unit error from their references (1/s)."""
TURN_LIMIT = 2.5
"""Largest yaw rate of the Reach scheme (rad/s): the posture law asks for up to 4 rad/s to
remove a small lateral offset, which a wheeled platform overshoots into a spin."""
DECELERATION = 1.5
"""Deceleration planned for the approach to a hand-over (m/s^2); the wheeled platform brakes
at about 2 m/s^2 before its wheels slip."""
TOOL_GAIN = 6.0
"""Tool-point rate per unit error in the closed-loop tool stages (1/s)."""
DAMPING = 0.02
"""Damping of the least-squares tool correction (m)."""
TOP_DOWN = -math.pi / 2
"""Approach elevation of grasps and placements: the tool points straight down."""
GRASP_ELEVATIONS = (TOP_DOWN, math.radians(-80.0))
"""Approach elevations of a grasp, in order: straight down, else tilted 10 deg outwards where
the lift's lowest stop leaves the vertical arm short of the pick table's worst-case reach
(the tool gains ``d5 sin 10 deg``; the finger pads tilt by at most 7 deg)."""
PRE_HEIGHT = 0.04
"""Height of the pre-place point above the place point (m)."""
PRE_GRASP = 0.06
"""Height of the pre-grasp point above the grasp point (m): the open fingertips 2.5 cm above
the cube's top."""
GRASP_CLEARANCE = 0.005
"""Height of the fingertips above the pick table when the gripper closes (m)."""
PLACE_DROP = 0.004
"""Height of the cube's bottom above the stand when the gripper opens (m)."""
RETREAT = 0.12
"""How far the open gripper withdraws upwards after the release (m)."""
PICK_TABLE_SPREAD = 0.07
"""How far the pick table's centre may lie from the cube (m), per axis (task docstring)."""
LEAD_INS = (0.35, 0.45, 0.55, 0.65)
"""Distances of the staging pose behind a table pose, along its heading, tried in turn (m): the
first that leaves room to turn on the spot there is used."""
EXIT = 0.6
"""Distance driven straight along the table after a grasp, before turning away (m)."""
LIFT_OFF = 0.1
"""How far the lift raises the grasped cube off its table (m)."""
STRETCH = 0.99
"""Largest shoulder-to-wrist distance of a task posture, as a fraction of ``a2 + a3``."""
GRASP_SHIFT = 0.01
"""The tool closes on the cube this far short of its centre, towards the platform, along the
fingers' width (m): the pads (3 cm wide) still cover 2.5 cm of the cube's 4 cm faces, and the
platform stands that much further from the pick table, whose centre is not observed."""
CARRY_TURN_RATE = 2.5
"""Largest yaw rate of the transit legs while the gripper holds the cube (rad/s)."""
CARRY_ACCELERATION = 2.0
"""Largest forward acceleration of the transit legs while the gripper holds the cube (m/s^2);
the yaw acceleration gives the same at the arm's reach."""
DRIVE_IN_TOLERANCE = 0.02
"""Position tolerance and turn radius of the final drive beside a table (m): the arm closes the
last centimetres on the observed tool point."""
REPLAN_DISTANCE = 0.1
"""Growth of the distance to the planned platform pose over its lowest value that triggers a
re-plan (m)."""
REPLANS = 3
"""Re-plans allowed per scheme."""
SETTLED = 0.06
"""Platform speed below which a move counts as finished (m/s)."""
SETTLED_YAW = 0.15
"""Platform yaw rate below which a move counts as finished (rad/s)."""
POINT_TOLERANCE = 0.03
"""Arrival tolerance of the straight transit legs (m)."""
CLEARANCE = 0.025
"""Margin between the chassis footprint and a table (m)."""
HEADING_STIFFNESS = 100.0
"""Factor on ``w_theta`` of (30) in the hand-over plan beside a table: the heading stays
square to the table."""
POSTURE_STIFFNESS = 100.0
"""``W_t`` of q2..q5 in the hand-over plan beside a table: the arm keeps the top-down task
posture, the TOMM reference."""
WAIST_STIFFNESS = 10.0
"""``W_t`` of q1 in the hand-over plan beside a table: turning the waist instead of driving
the last centimetres swings the platform towards the table (by ``rho (1 - cos dq1)``)."""


# ---------------------------------------------------------------------- observation
@dataclass(frozen=True)
class Measured:
    """The state a policy step works from, read from one (unbatched) observation.

    Attributes
    ----------
    pose
        Platform ``(x, y, z, theta)``: yaw-axis position, lift height, heading.
    arm
        ``q1..q5`` (rad).
    speed, yaw_rate
        Forward speed ``nu`` (m/s) and yaw rate ``omega`` (rad/s) of the platform.
    gripper
        Finger opening (m).
    ee
        Tool point in the world (m).
    goal
        ``desired_goal``.
    cube, cube_yaw, cube_offset
        Cube centre, its yaw about the vertical (rad) and cube minus tool point (m); ``None``
        in tasks without the cube.
    """

    pose: np.ndarray
    arm: np.ndarray
    speed: float
    yaw_rate: float
    gripper: float
    ee: np.ndarray
    goal: np.ndarray
    cube: np.ndarray | None = None
    cube_yaw: float | None = None
    cube_offset: np.ndarray | None = None

    @property
    def elevation(self) -> float:
        """Approach elevation ``psi = q2 - q3 - q4`` (rad)."""
        return float(self.arm[1] - self.arm[2] - self.arm[3])


def measure(observation: Mapping[str, np.ndarray], task: str) -> Measured:
    """Read a :class:`Measured` state from one observation dict of ``task``.

    Raises
    ------
    ValueError
        On an unknown task, a missing key or an observation of the wrong size.
    """
    from purl_gym.envs import split_observation

    try:
        goal = np.asarray(observation["desired_goal"], dtype=float)
        f = split_observation(observation["observation"], task)
    except KeyError as exc:
        raise ValueError(f"the observation must be the env's dict with 'observation' and "
                         f"'desired_goal', missing {exc.args[0]!r}") from None
    c, s = (float(v) for v in f["heading_cos_sin"])
    (x, y), z = (float(v) for v in f["platform_position"]), float(f["lift_height"][0])
    kw: dict[str, Any] = {}
    if "object_position" in f:
        qx, qy, qz, qw = (float(v) for v in f["object_orientation"])
        kw = {"cube": f["object_position"].astype(float),
              "cube_yaw": math.atan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz)),
              "cube_offset": f["object_relative_position"].astype(float)}
    return Measured(pose=np.array([x, y, z, math.atan2(s, c)]),
                    arm=f["arm_position"].astype(float), speed=float(f["platform_velocity"][0]),
                    yaw_rate=float(f["platform_velocity"][2]),
                    gripper=float(f["gripper_opening"][0]),
                    ee=f["ee_position"].astype(float), goal=goal, **kw)


# ---------------------------------------------------------------------- commands
@dataclass
class Command:
    """A physical command (SI units): platform twist, lift and arm rates, finger opening."""

    nu: float = 0.0
    omega: float = 0.0
    lift_rate: float = 0.0
    arm_rates: np.ndarray = field(default_factory=lambda: np.zeros(5))
    opening: float | None = None


class Body:
    """Joint-space and tool-space feedback of the lift and the arm for one parameter set and
    control period ``dt`` (s)."""

    def __init__(self, params: RobotParameters, dt: float) -> None:
        self.params, self.dt = params, float(dt)
        self.limits = np.array([params.lift_speed_limit, *params.arm_velocity_limit])
        self.lower = np.array([params.lift_range[0], *params.arm_lower])
        self.upper = np.array([params.lift_range[1], *params.arm_upper])

    def _scaled(self, rates: np.ndarray) -> tuple[float, np.ndarray]:
        worst = float(np.max(np.abs(rates) / self.limits))
        if worst > 1.0:  # keep the direction of the joint motion
            rates = rates / worst
        return float(rates[0]), rates[1:]

    def track(self, m: Measured, lift: float, arm: np.ndarray) -> tuple[float, np.ndarray]:
        """Rates that move the lift and the arm to their references (P feedback, rate-limited)."""
        ref = np.clip(np.array([lift, *arm]), self.lower, self.upper)
        return self._scaled(JOINT_GAIN * (ref - np.array([m.pose[2], *m.arm])))

    def reach(self, m: Measured, error: np.ndarray, elevation: float | None = None,
              roll: float | None = None, posture: np.ndarray | None = None
              ) -> tuple[float, np.ndarray]:
        """Lift and arm rates that move the observed tool point by ``error`` (m).

        Damped least squares on the whole-body Jacobian (16)-(18) restricted to the lift and the
        arm (the platform stands), with optional rows that hold the approach elevation
        ``q2 - q3 - q4`` and the roll ``q5``; ``posture`` (lift, q1..q5) pulls the remaining
        freedom towards a reference.
        """
        jac = whole_body_jacobian(m.pose, m.arm, self.params)[:3][:, [2, 4, 5, 6, 7, 8]]
        rows, target = [jac], [TOOL_GAIN * np.asarray(error, float)]
        if elevation is not None:
            rows.append(np.array([[0.0, 0.0, 1.0, -1.0, -1.0, 0.0]]))
            target.append([TOOL_GAIN * float(wrap_angle(elevation - m.elevation))])
        if roll is not None:
            rows.append(np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]]))
            target.append([TOOL_GAIN * float(wrap_angle(roll - m.arm[4]))])
        a, b = np.vstack(rows), np.concatenate(target)
        q = np.array([m.pose[2], *m.arm])
        pull = (np.zeros(6) if posture is None
                else JOINT_GAIN * (np.asarray(posture, float) - q))
        free = np.ones(6, dtype=bool)
        for _ in range(6):  # drop the joints a limit blocks, and solve again
            af = a[:, free]
            pinv = af.T @ np.linalg.inv(af @ af.T + DAMPING**2 * np.eye(len(b)))
            rates = np.zeros(6)
            rates[free] = pinv @ b + (np.eye(int(free.sum())) - pinv @ af) @ pull[free]
            blocked = free & (((q <= self.lower + 1e-3) & (rates < 0))
                              | ((q >= self.upper - 1e-3) & (rates > 0)))
            if not blocked.any():
                break
            free &= ~blocked
        return self._scaled(rates)


# ---------------------------------------------------------------------- stages
class Stage(ABC):
    """One step of a task's phase machine: :meth:`act` gives the command and whether the stage
    is complete (then the next stage acts on the same observation)."""

    name = "stage"

    @abstractmethod
    def act(self, m: Measured) -> tuple[Command, bool]:
        """The command for the measured state, and whether the stage is complete."""


class Regulate(Stage):
    """Drive the platform to a posture with the posture law; lift and arm hold still.

    ``carrying``: the gripper holds the cube, swung round at the arm's reach, so the twist is
    capped at the measured speeds plus one step of :data:`CARRY_ACCELERATION` (the yaw rate
    at the same tangential acceleration at the arm's reach) and the yaw rate at
    :data:`CARRY_TURN_RATE`.
    """

    name = "regulate"

    def __init__(self, goal: Sequence[float], body: Body, position_tolerance: float,
                 heading_tolerance: float, opening: float | None, final: bool = False,
                 reverse: bool = False, turn_radius: float | None = None,
                 carrying: bool = False) -> None:
        self.goal, self.body = np.asarray(goal, dtype=float), body
        turn = position_tolerance / 2 if turn_radius is None else turn_radius
        self.regulator = PostureRegulator(GAINS, body.params, position_tolerance,
                                          heading_tolerance, turn)
        self.opening, self.final, self.reverse = opening, final, reverse
        self.carrying = carrying

    def act(self, m: Measured) -> tuple[Command, bool]:
        speed_limit = turn_limit = None
        if self.carrying:
            step = CARRY_ACCELERATION * self.body.dt
            speed_limit = abs(m.speed) + step
            turn_limit = min(CARRY_TURN_RATE,
                             abs(m.yaw_rate) + step / self.body.params.arm_reach)
        cmd = self.regulator(m.pose, self.goal, speed_limit, self.reverse, turn_limit)
        return Command(cmd.nu, cmd.omega, opening=self.opening), cmd.arrived and not self.final


class Scheme(Stage):
    """The paper's two-phase scheme to a tool goal, closed on the measured state.

    Every step the scheme gets the observed platform pose and arm: the posture law drives the
    platform, the lift and the arm track the scheme's references by feedback on their observed
    values. When the platform is within ``near`` (m) and ``near_heading`` (rad) of its plan,
    or has arrived, the arm instead closes the loop on the observed tool point (the platform never
    ends exactly on its plan when the wheels slip). If the tracking error grows (the distance
    ``e`` to the planned pose rises :data:`REPLAN_DISTANCE` above its lowest value; under the
    law ``edot = -gamma e cos(alpha)^2 <= 0``, eq. 31a with 35, so only slip or coasting make it
    grow), the final configuration is planned again from the measured state, at most
    :data:`REPLANS` times.
    """

    name = "scheme"

    def __init__(self, body: Body, goal: np.ndarray, m: Measured, opening: float | None,
                 config: SchemeConfig, planner: Any = None, elevation: float | None = None,
                 roll: float | None = None, tolerance: float = 0.01, near: float = 0.0,
                 near_heading: float = 0.0, final: bool = False) -> None:
        self.body, self.goal, self.opening = body, np.asarray(goal, float), opening
        self.config, self.planner = config, planner
        self.near, self.near_heading = near, near_heading
        self.elevation, self.roll, self.tolerance, self.final = elevation, roll, tolerance, final
        self.scheme = TwoPhaseScheme(self.goal, body.params, config, planner)
        self.scheme.reset(m.pose, self._arm(m))
        self.e_min, self.replans = math.inf, 0

    def _arm(self, m: Measured) -> np.ndarray:
        return np.clip(m.arm, self.body.lower[1:], self.body.upper[1:])

    def act(self, m: Measured) -> tuple[Command, bool]:
        cmd = self.scheme.step(m.pose, self._arm(m), m.speed)
        if cmd.phase == "converge":
            if cmd.e > self.e_min + REPLAN_DISTANCE and self.replans < REPLANS:
                self.replans += 1
                self.scheme = TwoPhaseScheme(self.goal, self.body.params,
                                             replace(self.config, handover_distance=math.inf),
                                             self.planner)
                self.scheme.reset(m.pose, self._arm(m))
                cmd = self.scheme.step(m.pose, self._arm(m), m.speed)
                self.e_min = math.inf
            self.e_min = min(self.e_min, cmd.e)
        error = self.goal - m.ee
        if cmd.phase == "failed":
            return Command(opening=self.opening), False
        heading_error = abs(float(wrap_angle(self.scheme.posture_goal[2] - m.pose[3]))) \
            if cmd.phase != "approach" else math.inf
        if cmd.phase == "done" or (cmd.e < self.near and heading_error < self.near_heading):
            # the platform is (nearly) there: close the loop on the observed tool point
            plan = self.scheme.plan_result
            lift, rates = self.body.reach(m, error, self.elevation, self.roll,
                                          np.array([plan.platform[2], *plan.arm]))
            done = (float(np.linalg.norm(error)) < self.tolerance and _settled(m)
                    and not self.final)
            return Command(cmd.nu, cmd.omega, lift, rates, self.opening), done
        lift, rates = self.body.track(m, cmd.lift, cmd.arm)
        return Command(cmd.nu, cmd.omega, lift, rates, self.opening), False


def _settled(m: Measured) -> bool:
    """Whether the platform has (nearly) stopped: forward speed and yaw rate both small."""
    return abs(m.speed) < SETTLED and abs(m.yaw_rate) < SETTLED_YAW


class Stand:
    """Keeps a standing platform's heading: ``omega = k (heading - theta)``, ``nu = 0``.

    With the wheeled base the arm's reaction turns a platform whose wheels merely stand
    still; the posture law cannot hold it there (its angles are undefined at ``e = 0``)."""

    def __init__(self) -> None:
        self.heading: float | None = None

    def omega(self, m: Measured) -> float:
        """The yaw rate that holds the heading the platform had at the first call."""
        if self.heading is None:
            self.heading = float(m.pose[3])
        return GAINS.k * float(wrap_angle(self.heading - m.pose[3]))


class ToolMove(Stage):
    """Move the tool point (or the held cube) to a point with the platform standing still."""

    name = "tool"

    def __init__(self, body: Body, target: np.ndarray, opening: float | None,
                 elevation: float | None = TOP_DOWN, align: bool = False,
                 tolerance: float = 0.005, track_cube: bool = False, max_steps: int = 75,
                 final: bool = False) -> None:
        self.body, self.target, self.opening = body, np.asarray(target, float), opening
        self.elevation, self.align, self.tolerance = elevation, align, tolerance
        self.track_cube, self.max_steps, self.final = track_cube, max_steps, final
        self.steps = 0
        self.stand = Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        point = m.cube if self.track_cube else m.ee
        error = self.target - point
        roll = None
        if self.align:  # fingers square to the cube's faces, from the measured arm bearing
            roll = m.arm[4] + finger_roll(m.pose[3] + m.arm[0] - m.arm[4], m.cube_yaw)
        lift, rates = self.body.reach(m, error, self.elevation, roll)
        self.steps += 1
        done = (float(np.linalg.norm(error)) < self.tolerance or self.steps >= self.max_steps)
        return Command(0.0, self.stand.omega(m), lift, rates, self.opening), done and not self.final


class Posture(Stage):
    """Move the lift and the arm to a joint-space posture (the platform's twist is zero)."""

    name = "posture"

    def __init__(self, body: Body, lift: float, arm: np.ndarray, opening: float | None,
                 tolerance: float = 0.01) -> None:
        self.body, self.lift, self.arm = body, float(lift), np.asarray(arm, float)
        self.opening, self.tolerance = opening, tolerance
        self.stand = Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        lift, rates = self.body.track(m, self.lift, self.arm)
        error = max(abs(self.lift - m.pose[2]), float(np.max(np.abs(self.arm - m.arm))))
        return Command(0.0, self.stand.omega(m), lift, rates, self.opening), error < self.tolerance


class Together(Stage):
    """Two stages at once: the platform twist of the first, the lift, arm and fingers of the
    second; complete when both are."""

    def __init__(self, platform: Stage, body: Stage) -> None:
        self.platform, self.body = platform, body
        self.name = f"{platform.name}+{body.name}"
        self.done = [False, False]

    def act(self, m: Measured) -> tuple[Command, bool]:
        drive, self.done[0] = self.platform.act(m)
        cmd, self.done[1] = self.body.act(m)
        cmd.nu, cmd.omega = drive.nu, drive.omega
        return cmd, all(self.done)


class Hold(Stage):
    """Everything holds still (the heading too) with a given finger opening; never completes."""

    name = "hold"

    def __init__(self, opening: float | None) -> None:
        self.opening, self.stand = opening, Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        return Command(omega=self.stand.omega(m), opening=self.opening), False


class Gripper(Stage):
    """Set the finger opening and wait while everything else holds still."""

    name = "gripper"

    def __init__(self, opening: float | None, steps: int) -> None:
        self.opening, self.steps, self.count = opening, steps, 0
        self.stand = Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        self.count += 1
        return Command(omega=self.stand.omega(m), opening=self.opening), self.count >= self.steps


# ---------------------------------------------------------------------- tables
class Table(NamedTuple):
    """An axis-aligned square table (or the zone where one may stand): centre ``x, y``, half
    side and top height (m)."""

    x: float
    y: float
    half: float
    top: float


def footprint_clear(pose: Sequence[float], params: RobotParameters, tables: Sequence[Table],
                    margin: float = CLEARANCE) -> bool:
    """Whether the chassis at ``pose`` (wheels included) clears every table.

    Separating-axis test of the footprint rectangle (half length, half width including the
    wheels, plus ``margin``) against each square.
    """
    x, y, theta = float(pose[0]), float(pose[1]), float(pose[-1])
    half = (params.platform_size[0] / 2 + margin, _half_width(params) + margin)
    c, s = math.cos(theta), math.sin(theta)
    for tx, ty, t_half, _ in tables:
        dx, dy = tx - x, ty - y
        separated = False
        for ux, uy, r_own in ((c, s, half[0]), (-s, c, half[1])):  # the footprint's axes
            r_table = t_half * (abs(ux) + abs(uy))
            separated |= abs(dx * ux + dy * uy) > r_own + r_table
        for ux, uy in ((1.0, 0.0), (0.0, 1.0)):  # the table's axes
            r_own = half[0] * abs(c * ux + s * uy) + half[1] * abs(-s * ux + c * uy)
            separated |= abs(dx * ux + dy * uy) > r_own + t_half
        if not separated:
            return False
    return True


def _half_width(params: RobotParameters) -> float:
    """Half the platform's width, the wheels (4 cm wide) included (m)."""
    return max(params.platform_size[1] / 2, params.half_track + 0.02)


def route_clear(start: Sequence[float], end: Sequence[float], tables: Sequence[Table],
                half_width: float) -> bool:
    """Whether a corridor of ``half_width`` around the segment ``start -> end`` misses every
    table (checked every 2 cm along the segment)."""
    a, b = np.asarray(start, float)[:2], np.asarray(end, float)[:2]
    points = a + np.linspace(0.0, 1.0, max(2, int(np.linalg.norm(b - a) / 0.02) + 1))[:, None] * (b - a)
    for tx, ty, half, _ in tables:
        outside = np.maximum(np.abs(points - (tx, ty)) - half, 0.0)
        if np.min(np.hypot(outside[:, 0], outside[:, 1])) < half_width:
            return False
    return True


def side_posture(tool: Sequence[float], side: int, params: RobotParameters, reach: float,
                 roll: float = 0.0, low: float | None = None, elevation: float = TOP_DOWN
                 ) -> tuple[float, np.ndarray] | None:
    """Lift height and arm that put the tool point at ``tool``'s height, ``reach`` m to the
    platform's left (``side = 1``) or right (``-1``), with the approach elevation
    ``elevation`` (default: pointing down); ``None`` if out of limits.

    The lift puts the wrist centre level with the shoulder, halfway between ``tool``'s height
    and the lowest tool height ``low`` the posture will be lowered to (default: ``tool``'s),
    where its range allows; the reach is shortened so that the arm stays within
    :data:`STRETCH` of its stretched length over that height range.
    """
    p = params
    low = tool[2] if low is None else low
    up, out = -p.d5 * math.sin(elevation), p.d5 * math.cos(elevation)  # tool -> wrist centre
    lift = float(np.clip(0.5 * (low + tool[2]) + up - p.d1, *p.lift_range))
    rise = max(abs(z + up - p.d1 - lift) for z in (low, tool[2]))  # wrist to shoulder height
    longest = (STRETCH * (p.a2 + p.a3)) ** 2 - rise**2
    if longest <= 0:
        return None
    rho = min(reach, math.sqrt(longest) + out)
    try:
        arm = arm_inverse_kinematics((0.0, side * rho, tool[2] - lift), p, elevation, roll)
    except ValueError:
        return None
    lo, hi = p.arm_limits
    if np.any(arm < lo) or np.any(arm > hi):
        return None
    return lift, arm


def finger_roll(beta: float, yaw: float) -> float:
    """Roll ``q5`` that closes the fingers on two faces of a cube of yaw ``yaw`` (rad), for a
    top-down tool whose arm points at world angle ``beta = theta + q1``.

    The fingers slide along the tool's x axis, at world angle ``beta - q5 + pi/2`` (spec 2.3
    with ``psi = -pi/2``); the faces' normals lie at ``yaw + k pi/2``.
    """
    quarter = math.pi / 2
    return float((beta + quarter - yaw + quarter / 2) % quarter - quarter / 2)


@dataclass(frozen=True)
class Candidate:
    """A task posture beside a table: final platform pose, lift, arm, staging pose, and the
    cost (29) of moving there from the state the move started in."""

    pose: np.ndarray
    lift: float
    arm: np.ndarray
    staging: np.ndarray
    cost: float
    rank: int
    shift: np.ndarray
    """Offset of the tool point from the move's point (the grasp shift, zero otherwise)."""
    route: list[np.ndarray]
    """Points the platform drives through in straight lines, the staging point last."""
    elevation: float
    """Approach elevation of the tool (rad)."""


class Ways:
    """Where a :class:`TableMove` may drive: the tables as zones, and corridor tests.

    The chassis sweeps a corridor of its half width (plus :data:`CLEARANCE`) along a straight
    drive and a disc of its half diagonal in a turn on the spot. The arm, reaching out
    sideways, sweeps one of the arm's reach (``sweep``), which matters only for tables whose
    top lies above the tool and the cube (``high``); the tables the arm is already above at
    the start (the pick table after the grasp, ``above``) count as low while it keeps its
    posture, until the platform is out of their reach.
    """

    def __init__(self, move: TableMove, m: Measured) -> None:
        p = move.body.params
        self.chassis = _half_width(p) + CLEARANCE
        self.diagonal = math.hypot(p.platform_size[0] / 2, _half_width(p)) + CLEARANCE
        self.sweep = max(move.reach + CUBE_SIZE, _half_width(p)) + CLEARANCE
        self.turn_width = max(self.sweep, self.diagonal)
        own, *others = move.tables
        self.zones = [own._replace(half=own.half + move.spread), *others]
        lowest = min(move.tool[2], m.ee[2]) - CUBE_SIZE / 2 - CLEARANCE
        held = m.ee[2] - CUBE_SIZE / 2 - CLEARANCE
        self.above = [t for t in others if lowest <= t.top < held
                      and not route_clear(m.pose, m.pose, [t], self.sweep)]
        self.low = [t for t in others if t.top < lowest or t in self.above] + self.zones[:1]
        self.high = [t for t in others if t not in self.low]

    def line(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Whether the straight drive ``a -> b`` is clear."""
        return (route_clear(a, b, self.low, self.chassis)
                and route_clear(a, b, self.high, self.sweep))

    def turn(self, at: np.ndarray) -> bool:
        """Whether a turn on the spot at ``at`` is clear."""
        return (route_clear(at, at, self.low, self.diagonal)
                and route_clear(at, at, self.high, self.turn_width))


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
        half width plus the table's half side plus :data:`CLEARANCE`.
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

    name = "table_move"

    def __init__(self, body: Body, tool: np.ndarray, m: Measured,
                 tables: Sequence[Table], opening: float | None,
                 cube_yaw: float | None = None, reach: float | None = None,
                 low: float | None = None, spread: float = 0.0,
                 elevations: Sequence[float] = (TOP_DOWN,), carrying: bool = False) -> None:
        self.body, self.tool, self.opening = body, np.asarray(tool, float), opening
        self.tables, self.cube_yaw, self.low = list(tables), cube_yaw, low
        self.spread, self.elevations = spread, tuple(elevations)
        p = body.params
        self.reach = reach if reach is not None else _half_width(p) + tables[0].half + CLEARANCE
        self.ways = Ways(self, m)
        self.candidate = cand = self._choose(m)
        self.legs: list[Stage] = []
        self.shift = np.zeros(3) if cand is None else cand.shift
        self.tool = self.tool + self.shift
        if cand is not None:
            # phase 1 of the scheme: for each point of the route turn towards it and drive
            # there with the heading set to its bearing (a straight line); at the staging pose
            # turn on the spot into its heading. The arm holds still during the first turn,
            # then takes the task posture.
            # (a turn's radius is twice the arrival tolerance of the drive before it, so that
            # wheel slip while turning does not hand it back to the law)
            for at, point, heading, reverse in _legs(m.pose, cand.route):
                self.legs += [Regulate((*at, heading), self.body, 2 * POINT_TOLERANCE, 0.15, opening,
                                       turn_radius=2 * POINT_TOLERANCE, carrying=carrying),
                              Regulate((*point, heading), self.body, POINT_TOLERANCE, math.pi, opening,
                                       reverse=reverse, carrying=carrying)]
            self.legs.append(Regulate(cand.staging, self.body, 2 * POINT_TOLERANCE, 0.03, opening,
                                      turn_radius=2 * POINT_TOLERANCE, carrying=carrying))
        self._hold = np.array([m.pose[2], *m.arm])
        self._first_turn = True

    @property
    def inner(self) -> Stage | None:
        """The active leg: the drive to the staging point, the turn, then the scheme."""
        return self.legs[0] if self.legs else None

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
        candidates = [self._candidate(m, problem, _nearest(k * math.pi / 2, m.pose[3]), side)
                      for k in range(4) for side in (1, -1)]
        ranked = [c for c in candidates if c is not None]
        return min(ranked, key=lambda c: (c.rank, c.cost)) if ranked else None

    def _candidate(self, m: Measured, problem: PlanProblem, theta: float, side: int
                   ) -> Candidate | None:
        """The task posture at heading ``theta`` with the tool on the left (``side = 1``) or
        right: ``None`` where the arm cannot take it or the chassis would touch a table."""
        p, ways = self.body.params, self.ways
        c, s = math.cos(theta), math.sin(theta)
        beta = theta + side * math.pi / 2  # world bearing of the arm
        shift, roll = np.zeros(3), 0.0
        if self.cube_yaw is not None:
            roll = finger_roll(beta, self.cube_yaw)
            # the pads' width direction (tool y, spec 2.3 with psi = -pi/2), inwards
            shift = -GRASP_SHIFT * np.array([math.cos(beta - roll), math.sin(beta - roll), 0.0])
        tool = self.tool + shift
        for elevation in self.elevations:  # the first that reaches far enough, else the last
            posture = side_posture(tool, side, p, self.reach, roll, self.low, elevation)
            if posture is not None and \
                    math.hypot(*arm_position(posture[1], p)[:2]) >= self.reach - 1e-6:
                break
        if posture is None:
            return None
        lift, arm = posture
        local = arm_position(arm, p)
        xy = tool[:2] - (c * local[0] - s * local[1], s * local[0] + c * local[1])  # (25)
        pose = np.array([*xy, lift, theta])
        if not footprint_clear(pose[[0, 1, 3]], p, self.tables):
            return None
        for lead in LEAD_INS:  # the shortest lead-in that leaves room to turn on the spot
            staging = np.array([xy[0] - lead * c, xy[1] - lead * s, theta])
            if footprint_clear(staging, p, ways.zones) and ways.turn(staging[:2]):
                break
        else:
            return None
        route = self._route(m.pose[:2], staging[:2])
        legs = _legs(m.pose, route or [staging[:2]])
        arrival = legs[-1][2] if legs else m.pose[3]  # heading at the staging point
        if route is None:
            rank, route = 3, [staging[:2]]
        elif len(route) > 1:
            rank = 2
        else:
            rank = 0 if abs(float(wrap_angle(theta - arrival))) <= math.pi / 2 else 1
        cost = float(problem.cost(np.array([theta, *arm])))  # (29)
        return Candidate(pose, lift, arm, staging, cost, rank, shift, route, elevation)

    def _route(self, start: np.ndarray, end: np.ndarray) -> list[np.ndarray] | None:
        """The straight line ``start -> end`` if it is clear, else the shortest clear detour
        through one waypoint around a table (eight points on a circle round each), else
        ``None``."""
        ways = self.ways
        if ways.line(start, end):
            return [end]
        best, length = None, math.inf
        for tx, ty, half, _ in self.tables:
            radius = half * math.sqrt(2) + ways.turn_width
            for k in range(8):
                w = np.array([tx + radius * math.cos(k * math.pi / 4),
                              ty + radius * math.sin(k * math.pi / 4)])
                total = float(np.linalg.norm(w - start) + np.linalg.norm(end - w))
                if total < length and ways.turn(w) and ways.line(start, w) and ways.line(w, end):
                    best, length = [w, end], total
        return best

    def _planner(self, pose: np.ndarray, arm: np.ndarray) -> PlanResult:
        """The planner at the hand-over: (29) with the weights (30) and the task posture as the
        TOMM reference, stiff on the heading and the posture so the table stays clear."""
        p, cand = self.body.params, self.candidate
        ee_height = float(pose[2] + arm_position(arm, p)[2])
        w = mobility_weights(pose, self.tool, ee_height, 0.0, p)
        problem = PlanProblem(pose, np.clip(arm, *p.arm_limits), self.tool, p,
                              weights=(*w[:3], HEADING_STIFFNESS * w[3]), reference_arm=cand.arm,
                              arm_weights=(WAIST_STIFFNESS, *[POSTURE_STIFFNESS] * 4))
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
            config = SchemeConfig(gains=GAINS, handover_distance=math.inf, handover_speed=0.05,
                                  solver="fast", position_tolerance=DRIVE_IN_TOLERANCE,
                                  heading_tolerance=0.02, turn_radius=DRIVE_IN_TOLERANCE,
                                  bidirectional=True)
            self.legs = [Scheme(self.body, self.tool, m, self.opening, config, self._planner,
                                self.candidate.elevation, self.candidate.arm[4], tolerance=0.01,
                                near=0.05, near_heading=0.1)]
        return self.legs[0].act(m)


def _legs(pose: np.ndarray, route: Sequence[np.ndarray]
          ) -> list[tuple[np.ndarray, np.ndarray, float, bool]]:
    """Straight legs through ``route`` from ``pose``: ``(from, to, heading, reverse)`` each.

    A leg whose end lies behind the heading the platform has at its start is driven backwards
    (heading opposite to its bearing), so no turn on the spot exceeds a quarter turn.
    """
    legs, at, heading = [], np.asarray(pose[:2], float), float(pose[3])
    for point in route:
        if math.dist(at, point) > 0.1:
            bearing = math.atan2(point[1] - at[1], point[0] - at[0])
            reverse = abs(float(wrap_angle(bearing - heading))) > math.pi / 2
            heading = _nearest(bearing + math.pi if reverse else bearing, heading)
            legs.append((at, np.asarray(point, float), heading, reverse))
        at = np.asarray(point, float)
    return legs


def _up(height: float) -> np.ndarray:
    """The vector ``height`` m straight up."""
    return np.array([0.0, 0.0, height])


def _nearest(theta: float, reference: float) -> float:
    """``theta`` shifted by whole turns to lie within half a turn of ``reference``."""
    return float(reference + wrap_angle(theta - reference))


# ---------------------------------------------------------------------- the policy
class PlannerPolicy:
    """The paper's planner scheme as a policy with SB3's ``predict`` convention.

    Parameters
    ----------
    env
        The unwrapped :class:`~purl_gym.envs.PurlEnv` the policy will act in. Only its static
        configuration is read (``task_name``, ``params``, ``control_type`` and
        ``action_from_command``); it may be closed afterwards.

    Raises
    ------
    ValueError
        If ``env`` is not a PURL-II task environment.
    """

    def __init__(self, env: Any) -> None:
        from purl_gym.envs import PurlEnv

        if not isinstance(env, PurlEnv):
            raise ValueError(f"the planner policy drives the PURL-II task environments "
                             f"(PurlEnv), got {type(env).__name__}")
        self.task: str = env.task_name
        self.params: RobotParameters = env.params
        self.control_type: str = env.control_type
        self._action = env.action_from_command
        self.body = Body(self.params, env.control_dt)
        self._episodes: list[Episode | None] = []

    # ------------------------------------------------------------------ SB3 interface
    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | Sequence[bool] | bool | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for one observation, or a batch of them (a leading batch axis).

        ``episode_start`` (one flag per observation) starts a new episode; without it a new
        episode is detected by a changed ``desired_goal``. ``state`` is passed through (the
        policy keeps its per-episode phase internally); ``deterministic`` has no effect.

        Raises
        ------
        ValueError
            On an observation that is not the task's dict observation.
        """
        if not isinstance(observation, Mapping):
            raise ValueError(f"observation must be the env's dict observation, got "
                             f"{type(observation).__name__}")
        obs = {k: np.asarray(v) for k, v in observation.items()}
        batched = obs["observation"].ndim == 2
        rows = obs["observation"].shape[0] if batched else 1
        starts = np.broadcast_to(np.asarray(False if episode_start is None else episode_start,
                                            dtype=bool).reshape(-1), (rows,))
        if len(self._episodes) != rows:
            self._episodes = [None] * rows
        actions = []
        for i in range(rows):
            one = {k: v[i] for k, v in obs.items()} if batched else obs
            m = measure(one, self.task)
            episode = self._episodes[i]
            if starts[i] or episode is None or not np.array_equal(episode.goal, m.goal):
                episode = self._episodes[i] = Episode(self, m)
            actions.append(self._to_action(episode.act(m)))
        return (np.stack(actions) if batched else actions[0]), state

    def reset(self) -> None:
        """Forget every episode in progress."""
        self._episodes = []

    def _to_action(self, cmd: Command) -> np.ndarray:
        return self._action(cmd.nu, cmd.omega, cmd.lift_rate, cmd.arm_rates, cmd.opening)


class Episode:
    """The phase machine of one episode: a queue of stages built as the episode goes."""

    def __init__(self, policy: PlannerPolicy, m: Measured) -> None:
        self.policy, self.goal = policy, m.goal.copy()
        self.body, self.params = policy.body, policy.params
        self.open = 2 * self.params.finger_travel
        self.stages: list[Stage] = []
        self.log: list[str] = []
        getattr(self, f"_start_{policy.task}")(m)

    @property
    def stage(self) -> str:
        """Name of the active stage."""
        return self.stages[0].name if self.stages else "idle"

    def act(self, m: Measured) -> Command:
        for _ in range(8):  # a completed stage hands the same observation to the next
            cmd, complete = self.stages[0].act(m)
            if not complete:
                return cmd
            self.log.append(self.stages.pop(0).name)
            if not self.stages:
                self._next(m)
        return cmd

    def _next(self, m: Measured) -> None:
        getattr(self, f"_next_{self.policy.task}", self._hold)(m)

    def _hold(self, m: Measured) -> None:
        self.stages.append(Hold(None if m.gripper < 0.5 * self.open else self.open))

    # ------------------------------------------------------------------ navigate
    def _start_navigate(self, m: Measured) -> None:
        g = m.goal
        self.stages.append(Regulate((g[0], g[1], math.atan2(g[3], g[2])), self.body, 0.01, 0.03,
                                    None, final=True))

    # ------------------------------------------------------------------ reach
    def _start_reach(self, m: Measured) -> None:
        config = SchemeConfig(gains=GAINS, solver="fast", handover_speed=0.05,
                              approach_deceleration=DECELERATION, turn_limit=TURN_LIMIT,
                              position_tolerance=0.05, heading_tolerance=0.08, turn_radius=0.05)
        self.stages.append(Scheme(self.body, m.goal, m, m.gripper, config,
                                  _robust_planner(m.goal, self.params), near=0.1,
                                  near_heading=0.2, final=True))

    # ------------------------------------------------------------------ carry
    def _start_carry(self, m: Measured) -> None:
        stand = Table(m.goal[0], m.goal[1], TABLE_SIZE / 2, m.goal[2] - CUBE_SIZE / 2)
        self.offset = m.cube_offset.copy()  # cube minus tool point while held
        self.stages.append(TableMove(self.body, m.goal - self.offset + _up(PRE_HEIGHT), m, [stand],
                                     None, low=m.goal[2] - self.offset[2], carrying=True))
        self._place()

    def _place(self) -> None:
        """Lower the held cube onto the target, let it go, withdraw the open gripper."""
        goal = self.goal
        self.stages += [ToolMove(self.body, goal + _up(PLACE_DROP), None, track_cube=True),
                        Gripper(self.open, 8),
                        ToolMove(self.body, goal - self.offset + _up(RETREAT), self.open,
                                 final=True)]

    # ------------------------------------------------------------------ pick and place
    def _start_pick_and_place(self, m: Measured) -> None:
        self.pick_table = Table(m.cube[0], m.cube[1], TABLE_SIZE / 2, m.cube[2] - CUBE_SIZE / 2)
        self.target_table = Table(m.goal[0], m.goal[1], TABLE_SIZE / 2, m.goal[2] - CUBE_SIZE / 2)
        self._approach_cube(m)

    def _approach_cube(self, m: Measured) -> None:
        """Move above the cube, descend with the fingers square to its faces, close."""
        grasp = m.cube - _up(CUBE_SIZE / 2 - GRASP_CLEARANCE)
        move = TableMove(self.body, grasp + _up(PRE_GRASP), m,
                         [self.pick_table, self.target_table], self.open, cube_yaw=m.cube_yaw,
                         reach=_half_width(self.params) + TABLE_SIZE / 2 + PICK_TABLE_SPREAD,
                         low=grasp[2], spread=PICK_TABLE_SPREAD, elevations=GRASP_ELEVATIONS)
        elevation = TOP_DOWN if move.candidate is None else move.candidate.elevation
        self.stages += [move, ToolMove(self.body, grasp + move.shift, self.open, elevation,
                                       align=True, tolerance=0.004),
                        Gripper(None, 6)]
        self.phase = "grasp"

    def _next_pick_and_place(self, m: Measured) -> None:
        if self.phase == "grasp" and m.gripper < 0.5 * CUBE_SIZE:  # closed on nothing
            self.stages.append(Gripper(self.open, 8))
            self.phase = "missed"
        elif self.phase == "missed":
            self._approach_cube(m)
        elif self.phase == "grasp":  # back out along the table while the lift raises the cube
            self.offset = m.cube_offset.copy()
            heading = np.array([math.cos(m.pose[3]), math.sin(m.pose[3])])
            ahead = float((m.goal[:2] - m.pose[:2]) @ heading) >= 0
            exit_pose = (*(m.pose[:2] + (1 if ahead else -1) * EXIT * heading), m.pose[3])
            lift = min(m.pose[2] + LIFT_OFF, self.params.lift_range[1])
            self.stages.append(Together(Regulate(exit_pose, self.body, 0.05, 0.1, None,
                                                 reverse=not ahead, carrying=True),
                                        Posture(self.body, lift, m.arm, None)))
            self.phase = "exit"
        elif self.phase == "exit":  # out along the pick table: carry the cube to the target
            pick_zone = self.pick_table._replace(half=TABLE_SIZE / 2 + PICK_TABLE_SPREAD)
            self.stages.append(TableMove(self.body, m.goal - self.offset + _up(PRE_HEIGHT), m,
                                         [self.target_table, pick_zone], None,
                                         low=m.goal[2] - self.offset[2], carrying=True))
            self._place()
            self.phase = "place"
        else:
            self._hold(m)


def _robust_planner(goal: np.ndarray, params: RobotParameters):
    """The scheme's planner with a fallback: the fast solver, then scipy's L-BFGS-B when the
    fast solver stops in a local minimum outside the lift range (the cost is non-convex)."""

    def planner(pose: np.ndarray, arm: np.ndarray) -> PlanResult:
        problem = PlanProblem(pose, arm, goal, params)
        result = solve(problem, "fast")
        if not result.converged:
            other = solve(problem, "scipy")
            if other.converged:
                return other
        return result

    return planner
