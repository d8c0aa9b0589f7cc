"""The stages of a task's phase machine: each acts on the measured state until it is complete.

:class:`Stage` is the interface; the platform stages drive (:class:`Regulate`), the body stages
move the lift, the arm and the fingers with the platform standing (:class:`ToolMove`,
:class:`Posture`, :class:`Gripper`, :class:`Hold`), and :class:`Together` runs one of each at
once. The scheme and the table move are stages too
(:mod:`~purl_gym_agents.policies.planner.scheme`, :mod:`~purl_gym_agents.policies.planner.table_move`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym_agents.control.planner import PlanResult
from purl_gym_agents.control.posture import PostureRegulator
from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.postures import finger_roll
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["STAGED_CAPS", "CarryCaps", "Gripper", "Hold", "Posture", "Regulate", "Stage", "Stand",
           "Together", "ToolMove"]


class Stage(ABC):
    """One step of a task's phase machine: :meth:`act` gives the command and whether the stage
    is complete (then the next stage acts on the same observation)."""


    @abstractmethod
    def act(self, m: Measured) -> tuple[Command, bool]:
        """The command for the measured state, and whether the stage is complete."""

    @property
    def plan(self) -> PlanResult | None:
        """The planner's latest result for this stage; ``None`` for stages that do not plan."""
        return None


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
        return TUNING.gains.k * float(wrap_angle(self.heading - m.pose[3]))


@dataclass(frozen=True)
class CarryCaps:
    """How a carrying leg (:class:`Regulate` with ``carrying``) caps its twist: at the
    measured speeds plus one step of the carrying accelerations.

    Attributes
    ----------
    compound
        Where the speed cap and the yaw-rate cap both bind, their scales multiply (the staged
        planner's, kept so that its pinned actions and published results stand); ``False``:
        the twist is scaled once, by the tighter cap
        (:class:`~purl_gym_agents.control.posture.PostureRegulator`'s ``compound_limits``).
    turn_floor
        Yaw rate (rad/s) the yaw-rate cap grows from where the measured one is lower: a cap
        that grows from the measured rate alone stalls where the wheels' friction holds a
        slowly commanded turn on the spot.
    """

    compound: bool = True
    turn_floor: float = 0.0


STAGED_CAPS = CarryCaps()
"""The staged planner's carrying caps."""


class Regulate(Stage):
    """Drive the platform to a posture with the posture law; lift and arm hold still.

    ``carrying``: the gripper holds the cube, swung round at the arm's reach, so the twist is
    capped at the measured speeds plus one step of :attr:`PlannerTuning.carry_acceleration`
    (the yaw rate at the same tangential acceleration at the arm's reach) and the yaw rate at
    :attr:`PlannerTuning.carry_turn_rate`, as ``caps`` says (:class:`CarryCaps`).
    """


    def __init__(self, goal: Sequence[float], body: Body, position_tolerance: float,
                 heading_tolerance: float, opening: float | None, final: bool = False,
                 reverse: bool = False, turn_radius: float | None = None,
                 carrying: bool = False, caps: CarryCaps = STAGED_CAPS) -> None:
        self.goal, self.body = np.asarray(goal, dtype=float), body
        turn = position_tolerance / 2 if turn_radius is None else turn_radius
        self.regulator = PostureRegulator(TUNING.gains, body.params, position_tolerance,
                                          heading_tolerance, turn, compound_limits=caps.compound)
        self.opening, self.final, self.reverse = opening, final, reverse
        self.carrying, self.caps = carrying, caps

    def act(self, m: Measured) -> tuple[Command, bool]:
        speed_limit = turn_limit = None
        if self.carrying:
            step = TUNING.carry_acceleration * self.body.dt
            speed_limit = abs(m.speed) + step
            turn_limit = min(TUNING.carry_turn_rate, max(abs(m.yaw_rate), self.caps.turn_floor)
                             + step / self.body.params.arm_reach)
        cmd = self.regulator(m.pose, self.goal, speed_limit, self.reverse, turn_limit)
        return Command(cmd.nu, cmd.omega, opening=self.opening), cmd.arrived and not self.final


class ToolMove(Stage):
    """Move the tool point (or the held cube) to a point with the platform standing still."""


    def __init__(self, body: Body, target: np.ndarray, opening: float | None,
                 elevation: float | None = TUNING.top_down, align: bool = False,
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
        self.done = [False, False]

    def act(self, m: Measured) -> tuple[Command, bool]:
        drive, self.done[0] = self.platform.act(m)
        cmd, self.done[1] = self.body.act(m)
        cmd.nu, cmd.omega = drive.nu, drive.omega
        return cmd, all(self.done)


class Hold(Stage):
    """Everything holds still (the heading too) with a given finger opening; never completes."""


    def __init__(self, opening: float | None) -> None:
        self.opening, self.stand = opening, Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        return Command(omega=self.stand.omega(m), opening=self.opening), False


class Gripper(Stage):
    """Set the finger opening and wait while everything else holds still."""


    def __init__(self, opening: float | None, steps: int) -> None:
        self.opening, self.steps, self.count = opening, steps, 0
        self.stand = Stand()

    def act(self, m: Measured) -> tuple[Command, bool]:
        self.count += 1
        return Command(omega=self.stand.omega(m), opening=self.opening), self.count >= self.steps
