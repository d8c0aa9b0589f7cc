"""The Reach task's script: the paper's scheme to the goal point."""

from __future__ import annotations

import numpy as np

from purl_gym.parameters import RobotParameters
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import PlanResult, solve
from purl_gym_agents.control.two_phase import SchemeConfig
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.scheme import Scheme
from purl_gym_agents.policies.planner.script import TaskScript
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["ReachScript", "RobustPlanner"]


class ReachScript(TaskScript):
    """The paper's scheme (:class:`~purl_gym_agents.control.two_phase.TwoPhaseScheme`): the posture law
    drives to the goal point with the heading set to its bearing, slowing down so the platform
    stands at the hand-over (``e < 0.8 x reach``); the planner fixes the final configuration
    with the mobility weights (30); the platform drives there while the lift and the arm follow
    the plan. Near the end the arm closes the loop on the observed tool point."""

    def start(self, m: Measured) -> None:
        config = SchemeConfig(gains=TUNING.gains, solver="fast", handover_speed=0.05,
                              approach_deceleration=TUNING.deceleration,
                              turn_limit=TUNING.turn_limit, position_tolerance=0.05,
                              heading_tolerance=0.08, turn_radius=0.05)
        self.stages.append(Scheme(self.body, m.goal, m, m.gripper, config,
                                  RobustPlanner(m.goal, self.params), near=0.1,
                                  near_heading=0.2, final=True))


class RobustPlanner:
    """The scheme's planner with a fallback: the fast solver, then scipy's L-BFGS-B when the
    fast solver stops in a local minimum outside the lift range (the cost is non-convex).

    A plain object (not a closure) so that a policy holding one pickles, as a checkpoint of
    the residual learner's envs needs."""

    def __init__(self, goal: np.ndarray, params: RobotParameters) -> None:
        self.goal, self.params = goal, params

    def __call__(self, pose: np.ndarray, arm: np.ndarray) -> PlanResult:
        problem = PlanProblem(pose, arm, self.goal, self.params)
        result = solve(problem, "fast")
        if not result.converged:
            other = solve(problem, "scipy")
            if other.converged:
                return other
        return result

