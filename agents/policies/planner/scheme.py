"""The stage of the planner policy that runs :class:`~purl_gym_agents.control.two_phase.TwoPhaseScheme`
on the measured state, with re-planning."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from purl_gym.kinematics import wrap_angle
from purl_gym_agents.control.planner import PlanResult
from purl_gym_agents.control.two_phase import SchemeConfig, TwoPhaseScheme
from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.stages import Stage
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Planner", "Scheme", "settled"]

Planner = Callable[[np.ndarray, np.ndarray], PlanResult]
"""A planner for :class:`~purl_gym_agents.control.two_phase.TwoPhaseScheme`: the final configuration
from the platform pose and the arm at the hand-over."""


class Scheme(Stage):
    """The paper's two-phase scheme to a tool goal, closed on the measured state.

    Every step the scheme gets the observed platform pose and arm: the posture law drives the
    platform, the lift and the arm track the scheme's references by feedback on their observed
    values. When the platform is within ``near`` (m) and ``near_heading`` (rad) of its plan,
    or has arrived, the arm instead closes the loop on the observed tool point (the platform never
    ends exactly on its plan when the wheels slip). If the tracking error grows (the distance
    ``e`` to the planned pose rises :attr:`PlannerTuning.replan_distance` above its lowest
    value; under the law ``edot = -gamma e cos(alpha)^2 <= 0``, eq. 31a with 35, so only slip
    or coasting make it grow), the final configuration is planned again from the measured
    state, at most :attr:`PlannerTuning.replans` times.
    """


    def __init__(self, body: Body, goal: np.ndarray, m: Measured, opening: float | None,
                 config: SchemeConfig, planner: Planner | None = None,
                 elevation: float | None = None, roll: float | None = None,
                 tolerance: float = 0.01, near: float = 0.0, near_heading: float = 0.0,
                 final: bool = False) -> None:
        self.body, self.goal, self.opening = body, np.asarray(goal, float), opening
        self.config, self.planner = config, planner
        self.near, self.near_heading = near, near_heading
        self.elevation, self.roll, self.tolerance, self.final = elevation, roll, tolerance, final
        self.scheme = TwoPhaseScheme(self.goal, body.params, config, planner)
        self.scheme.reset(m.pose, self._arm(m))
        self.e_min, self.replans = math.inf, 0

    @property
    def plan(self) -> PlanResult | None:
        """The scheme's latest plan (``None`` before the hand-over)."""
        return self.scheme.plan_result

    def _arm(self, m: Measured) -> np.ndarray:
        return np.clip(m.arm, self.body.lower[1:], self.body.upper[1:])

    def act(self, m: Measured) -> tuple[Command, bool]:
        cmd = self.scheme.step(m.pose, self._arm(m), m.speed)
        if cmd.phase == "converge":
            if cmd.e > self.e_min + TUNING.replan_distance and self.replans < TUNING.replans:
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
            done = (float(np.linalg.norm(error)) < self.tolerance and settled(m)
                    and not self.final)
            return Command(cmd.nu, cmd.omega, lift, rates, self.opening), done
        lift, rates = self.body.track(m, cmd.lift, cmd.arm)
        return Command(cmd.nu, cmd.omega, lift, rates, self.opening), False


def settled(m: Measured) -> bool:
    """Whether the platform has (nearly) stopped: forward speed and yaw rate both small."""
    return abs(m.speed) < TUNING.settled and abs(m.yaw_rate) < TUNING.settled_yaw
