"""The PURL-II paper's two-phase scheme as a controller (:class:`TwoPhaseScheme`), closed on the
kinematic model by :func:`run_scheme`.

``docs/papers/purl2.md`` §6, "Use in the scheme":

1. **Approach.** The Lyapunov posture controller drives the platform toward the goal point
   ``(x_d, y_d)`` with the goal heading set to the bearing of the goal from the start. The lift
   and the arm hold their start values. The phase ends when the distance ``e`` falls below
   ``handover_fraction`` times the arm's reach.
2. **Plan.** At the hand-over state the mobility weights (30) are evaluated and the planner
   (:mod:`purl_gym_agents.control.planner`) computes the optimal final configuration.
3. **Converge.** The posture controller drives the platform to the planned pose
   ``(x_m,f, y_m,f, theta_m,f)``; meanwhile the lift and the arm are interpolated from their
   hand-over values to the plan by the progress ``s = 1 - sqrt(V / V_0)`` of the controller's
   Lyapunov function (monotone, since ``V`` never increases).

On a measured robot (a policy in the environments) phase 2 ends on arrival within a position
and heading tolerance instead (:class:`~purl_gym_agents.control.posture.PostureRegulator`), and a
task may plan its own way at the hand-over (the ``planner`` argument), e.g. with a reference
posture that keeps the platform clear of a table.

:class:`TwoPhaseScheme` is the controller (one :meth:`~TwoPhaseScheme.step` per control
period, from the measured state to commands); :func:`run_scheme` closes the loop on the
kinematic model (exact unicycle integration, rate-limited lift and arm).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from purl_gym.kinematics import as_array, ee_position
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym_agents.control.plan_problem import PlanProblem, WeightsLike
from purl_gym_agents.control.planner import PlanResult, solve
from purl_gym_agents.control.posture import (
    RECOMMENDED_GAINS,
    PostureCommand,
    PostureGains,
    PostureRegulator,
    closed_loop_step,
    posture_errors,
)

__all__ = ["PHASES", "Planner", "SchemeCommand", "SchemeConfig", "SchemeRun", "TwoPhaseScheme",
           "run_scheme"]

PHASES = ("approach", "converge", "done", "failed")

Planner = Callable[[np.ndarray, np.ndarray], PlanResult]
"""A hand-over planner: ``(platform_pose, arm) -> PlanResult``."""


@dataclass(frozen=True)
class SchemeConfig:
    """Settings of the two-phase scheme.

    Attributes
    ----------
    gains
        Posture-controller gains (35), both phases.
    handover_fraction
        Phase 1 ends when ``e < handover_fraction * arm_reach`` (docs/papers/purl2.md §6: 0.8).
    handover_distance
        Phase 1 ends when ``e`` falls below this distance (m) instead; ``inf`` plans at once.
    handover_speed
        With a value (m/s), the plan waits inside the hand-over distance, with a zero twist,
        until the measured forward speed passed to :meth:`TwoPhaseScheme.step` falls below it:
        a real platform coasts, and a plan from a moving state starts from the wrong place.
    approach_deceleration
        With a value (m/s^2), phase 1 caps the forward speed at
        ``sqrt(2 a (e - handover distance)) + handover_speed / 2`` (scaling ``(nu, omega)``
        together), so the platform arrives at the hand-over nearly at rest.
    approach_range
        With a value (m), phase 1 steers to the point of the segment from the platform to the
        goal this far from the platform, while the goal lies farther: the law (35) with the
        distance ``e`` held at this value, so that far from the goal the platform turns
        towards it on a path whose curvature does not shrink as ``1 / e`` (the forward speed
        is saturated there anyway). ``None``: the goal itself, as the paper's phase 1.
    weights, reference_arm, arm_weights, planned_joints, lift_limits, solver
        Passed to the planner (:class:`~purl_gym_agents.control.plan_problem.PlanProblem`,
        :func:`~purl_gym_agents.control.planner.solve`).
    saturate
        Scale the twist to the wheel-rate limit
        (:func:`~purl_gym_agents.control.posture.saturate_twist`).
    v_tol
        Phase 2 ends when the controller's ``V`` falls below ``v_tol``.
    position_tolerance, heading_tolerance, turn_radius
        The terminal region of phase 2 (:class:`~purl_gym_agents.control.posture.PostureRegulator`):
        with a positive ``position_tolerance`` phase 2 also ends on arrival, and phase ``done``
        returns to ``converge`` when the platform drifts out of twice the tolerances.
    bidirectional
        Phase 2 backs up to a goal that lies behind (``PostureRegulator(bidirectional=True)``).
    turn_limit
        Largest yaw rate of both phases (rad/s), applied by scaling ``(nu, omega)`` together
        (the path and the sign of ``Vdot`` are kept); ``None``: the wheel-rate limit only.
    """

    gains: PostureGains = RECOMMENDED_GAINS
    handover_fraction: float = 0.8
    handover_distance: float | None = None
    handover_speed: float | None = None
    approach_deceleration: float | None = None
    approach_range: float | None = None
    weights: WeightsLike = "mobility"
    reference_arm: tuple[float, ...] | None = None
    arm_weights: float | tuple[float, ...] | None = None
    planned_joints: int = 5
    lift_limits: bool = True
    solver: str = "fast"
    saturate: bool = True
    v_tol: float = 1e-12
    position_tolerance: float = 0.0
    heading_tolerance: float = 0.0
    turn_radius: float = 0.0
    bidirectional: bool = False
    turn_limit: float | None = None

    def __post_init__(self) -> None:
        if not 0 < self.handover_fraction:
            raise ValueError(f"handover_fraction must be positive, got {self.handover_fraction}")
        if self.handover_distance is not None and not self.handover_distance > 0:
            raise ValueError(f"handover_distance must be positive, got {self.handover_distance}")
        for name in ("handover_speed", "approach_deceleration", "approach_range", "turn_limit"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise ValueError(f"{name} must be positive, got {value}")
        if not self.v_tol > 0:
            raise ValueError(f"v_tol must be positive, got {self.v_tol}")


@dataclass(frozen=True)
class SchemeCommand:
    """Commands of one control period.

    Attributes
    ----------
    phase
        One of :data:`PHASES` after this step.
    nu, omega
        Platform twist (m/s, rad/s), wheel-limited when the config says so.
    lift
        Lift-height reference (m).
    arm
        Arm joint references ``q1..q5`` (rad).
    e, alpha, theta, V
        Errors and Lyapunov function of the active posture goal.
    """

    phase: str
    nu: float
    omega: float
    lift: float
    arm: np.ndarray
    e: float
    alpha: float
    theta: float
    V: float


class TwoPhaseScheme:
    """The approach / plan / converge scheme as a state machine.

    Parameters
    ----------
    goal
        Desired point of action ``(x, y, z)`` (m).
    params
        Robot parameter set.
    config
        Settings; see :class:`SchemeConfig`.
    planner
        Plans the final configuration from the hand-over state, ``(platform_pose, arm) ->
        PlanResult``; default: :class:`~purl_gym_agents.control.plan_problem.PlanProblem` with the
        config's options, solved by :func:`~purl_gym_agents.control.planner.solve`.

    Examples
    --------
    ::

        scheme = TwoPhaseScheme(goal, "purl2")
        scheme.reset(platform_pose, arm)
        while scheme.phase not in ("done", "failed"):
            cmd = scheme.step(platform_pose, arm)   # measured state in, commands out
            ...apply cmd.nu, cmd.omega, cmd.lift, cmd.arm...
    """

    def __init__(self, goal: Sequence[float] | np.ndarray, params: RobotParameters | str = "purl2",
                 config: SchemeConfig | None = None, planner: Planner | None = None) -> None:
        self.goal = as_array(goal, 3, "goal").copy()
        if self.goal.shape != (3,):
            raise ValueError(f"goal must have shape (3,), got {self.goal.shape}")
        self.params = get_parameters(params)
        self.config = cfg = config or SchemeConfig()
        self.handover_distance = (cfg.handover_fraction * self.params.arm_reach
                                  if cfg.handover_distance is None else cfg.handover_distance)
        self._planner = planner or self._default_planner
        limits = self.params if cfg.saturate else None
        self._approach = PostureRegulator(cfg.gains, limits)
        self._regulator = PostureRegulator(cfg.gains, limits, cfg.position_tolerance,
                                           cfg.heading_tolerance, cfg.turn_radius,
                                           cfg.bidirectional)
        self.phase = "approach"
        self.plan_result: PlanResult | None = None
        self.failure = ""
        self.approach_goal: np.ndarray | None = None

    def reset(self, platform_pose: Sequence[float] | np.ndarray,
              arm: Sequence[float] | np.ndarray, backwards: bool = False) -> None:
        """Start a new run from the measured platform pose ``(x, y, z, theta)`` and arm
        ``q1..q5``; ``backwards``: phase 2 starts backing up (``PostureRegulator.reset``)."""
        pose = _state(platform_pose, arm)[0]
        self.phase = "approach"
        self.plan_result = None
        self.failure = ""
        self._start_arm = as_array(arm, 5, "arm").copy()
        self._start_lift = float(pose[2])
        bearing = math.atan2(self.goal[1] - pose[1], self.goal[0] - pose[0])
        self.approach_goal = np.array([self.goal[0], self.goal[1], bearing])
        self.handover: dict[str, np.ndarray] | None = None
        self._regulator.reset(backwards)

    def _default_planner(self, pose: np.ndarray, arm: np.ndarray) -> PlanResult:
        cfg = self.config
        problem = PlanProblem(pose, arm, self.goal, self.params, planned_joints=cfg.planned_joints,
                              weights=cfg.weights, reference_arm=cfg.reference_arm,
                              arm_weights=cfg.arm_weights, lift_limits=cfg.lift_limits)
        return solve(problem, cfg.solver)

    def _plan(self, pose: np.ndarray, arm: np.ndarray) -> None:
        self.plan_result = result = self._planner(pose, arm)
        self.handover = {"platform": pose.copy(), "arm": arm.copy()}
        if not result.converged:
            self.phase, self.failure = "failed", f"planner did not converge: {result.reason}"
            return
        self.phase = "converge"
        self.final_goal = result.platform[[0, 1, 3]]
        self._v0 = None

    @property
    def posture_goal(self) -> np.ndarray:
        """Goal pose ``(x, y, theta)`` of the posture controller in the current phase."""
        return self.approach_goal if self.phase == "approach" else self.final_goal

    def step(self, platform_pose: Sequence[float] | np.ndarray,
             arm: Sequence[float] | np.ndarray,
             platform_speed: float | None = None) -> SchemeCommand:
        """Commands for the measured state; advances the phase when its end condition holds.

        ``platform_speed`` is the measured forward speed (m/s), needed when the config sets a
        ``handover_speed``.
        """
        if self.approach_goal is None:
            raise RuntimeError("call reset() with the start state before step()")
        pose, arm = _state(platform_pose, arm)
        cfg = self.config
        if self.phase == "approach":
            limit = None
            if cfg.approach_deceleration is not None:
                e = float(posture_errors(pose, self.approach_goal)[0])
                limit = (math.sqrt(2 * cfg.approach_deceleration
                                   * max(e - self.handover_distance, 0.0))
                         + 0.5 * (cfg.handover_speed or 0.0))
            cmd = self._approach(pose, self._steering_goal(pose), limit,
                                 turn_limit=cfg.turn_limit)
            if cfg.approach_range is not None:  # the distance of the goal itself
                cmd = replace(cmd, e=float(posture_errors(pose, self.approach_goal)[0]))
            if cmd.e >= self.handover_distance:
                return self._command(cmd, self._start_lift, self._start_arm)
            if cfg.handover_speed is not None:
                if platform_speed is None:
                    raise ValueError("this scheme's config sets handover_speed: pass the measured "
                                     "platform_speed to step()")
                if abs(platform_speed) >= cfg.handover_speed:  # brake before planning
                    stop = PostureCommand(0.0, 0.0, cmd.e, cmd.alpha, cmd.theta, cmd.V,
                                          cmd.heading_error, "arrived")
                    return self._command(stop, self._start_lift, self._start_arm)
            self._plan(pose, arm)
        tolerant = cfg.position_tolerance > 0
        if self.phase == "failed" or (self.phase == "done" and not tolerant):
            lift, ref_arm = ((self.plan_result.platform[2], self.plan_result.arm)
                             if self.phase == "done" else (pose[2], arm))
            return SchemeCommand(self.phase, 0.0, 0.0, float(lift), np.array(ref_arm),
                                 math.nan, math.nan, math.nan, math.nan)
        cmd = self._regulator(pose, self.final_goal, turn_limit=cfg.turn_limit)
        if self._v0 is None:
            self._v0 = max(cmd.V, cfg.v_tol)
        plan = self.plan_result
        if cmd.V < cfg.v_tol or cmd.arrived:
            self.phase = "done"
            return SchemeCommand("done", 0.0, 0.0, float(plan.platform[2]), plan.arm.copy(),
                                 cmd.e, cmd.alpha, cmd.theta, cmd.V)
        self.phase = "converge"
        s = min(max(1.0 - math.sqrt(cmd.V / self._v0), 0.0), 1.0)  # progress of phase 2
        lift = (1 - s) * self.handover["platform"][2] + s * plan.platform[2]
        ref_arm = (1 - s) * self.handover["arm"] + s * plan.arm
        return self._command(cmd, lift, ref_arm)

    def _steering_goal(self, pose: np.ndarray) -> np.ndarray:
        """The goal pose phase 1 steers to: the approach goal or, while it lies farther than
        :attr:`SchemeConfig.approach_range`, the point that far on the way to it."""
        goal, reach = self.approach_goal, self.config.approach_range
        offset = goal[:2] - pose[:2]
        e = math.hypot(offset[0], offset[1])
        if reach is None or e <= reach:
            return goal
        return np.array([*(pose[:2] + reach / e * offset), goal[2]])

    def _command(self, cmd: PostureCommand, lift: float, arm: np.ndarray) -> SchemeCommand:
        return SchemeCommand(self.phase, cmd.nu, cmd.omega, float(lift), np.array(arm),
                             cmd.e, cmd.alpha, cmd.theta, cmd.V)


def _state(platform_pose: object, arm: object) -> tuple[np.ndarray, np.ndarray]:
    pose = as_array(platform_pose, 4, "platform_pose")
    q = as_array(arm, 5, "arm")
    if pose.shape != (4,) or q.shape != (5,):
        raise ValueError("platform_pose must have shape (4,) and arm shape (5,)")
    return pose, q


@dataclass(frozen=True)
class SchemeRun:
    """Closed-loop trajectory of :func:`run_scheme` in pure kinematics.

    Attributes
    ----------
    time
        Sample times (s), shape ``(k,)``.
    platform, arm, ee
        Platform pose ``(x, y, z, theta)``, arm ``q1..q5`` and tool-point position per sample.
    phase
        Index into :data:`PHASES` of the phase active at each sample.
    e, alpha, theta, V
        Errors and Lyapunov function of the active posture goal (``nan`` once done).
    handover_time
        End of phase 1 (s).
    handover
        ``{"platform": ..., "arm": ...}`` at the hand-over.
    plan
        The planner's result at the hand-over.
    success
        Whether the run ended in phase ``done`` with the lift and the arm on their plan.
    reason
        Why the run ended.
    """

    time: np.ndarray
    platform: np.ndarray
    arm: np.ndarray
    ee: np.ndarray
    phase: np.ndarray
    e: np.ndarray
    alpha: np.ndarray
    theta: np.ndarray
    V: np.ndarray
    handover_time: float
    handover: dict[str, np.ndarray]
    plan: PlanResult
    success: bool
    reason: str
    goal: np.ndarray

    @property
    def final_error(self) -> float:
        """Distance of the final point of action from the goal (m)."""
        return float(np.linalg.norm(self.ee[-1] - self.goal))

    @property
    def duration(self) -> float:
        """Time of the last sample (s)."""
        return float(self.time[-1])


def run_scheme(
    platform_start: Sequence[float] | np.ndarray,
    arm_start: Sequence[float] | np.ndarray,
    goal: Sequence[float] | np.ndarray,
    params: RobotParameters | str = "purl2",
    config: SchemeConfig | None = None,
    dt: float = 0.01,
    duration: float = 60.0,
    handover_resolution: float = 1e-3,
) -> SchemeRun:
    """Run :class:`TwoPhaseScheme` on the kinematic PURL-II model.

    Every period ``dt`` the scheme is stepped (phase changes, lift and arm references); over the
    period the platform follows the continuous closed loop of the posture law toward the current
    posture goal (:func:`~purl_gym_agents.control.posture.closed_loop_step`), and the lift and the arm
    move toward their references at most at ``lift_speed_limit`` and ``arm_velocity_limit``. The
    step that crosses the hand-over distance is shortened to the first sample of a grid of
    ``handover_resolution`` (default 1 ms, PURL-II's control period) past the crossing, so the
    hand-over state does not depend on ``dt``. The run ends when the scheme is done and the lift
    and arm have reached the plan, when it fails, or after ``duration``.

    Raises
    ------
    ValueError
        On malformed input or non-positive ``dt``, ``duration``, ``handover_resolution``.
    RuntimeError
        If the approach does not reach the hand-over distance within ``duration``.
    """
    if not (dt > 0 and duration > 0 and handover_resolution > 0):
        raise ValueError(f"dt, duration and handover_resolution must be positive, got {dt}, "
                         f"{duration}, {handover_resolution}")
    p = get_parameters(params)
    scheme = TwoPhaseScheme(goal, p, config)
    pose, arm = (v.copy() for v in _state(platform_start, arm_start))
    scheme.reset(pose, arm)
    rows: list[tuple] = []
    handover_time, t = math.nan, 0.0
    reason, success = f"time limit {duration:g} s reached", False
    while True:
        phase_before = scheme.phase
        cmd = scheme.step(pose, arm)
        if phase_before == "approach" and scheme.phase != "approach":
            handover_time = t
        rows.append((t, *pose, *arm, PHASES.index(cmd.phase), cmd.e, cmd.alpha, cmd.theta,
                     cmd.V))
        if cmd.phase == "failed":
            reason = scheme.failure
            break
        if (cmd.phase == "done" and abs(pose[2] - cmd.lift) < 1e-12
                and np.all(np.abs(arm - cmd.arm) < 1e-12)):
            success, reason = True, "posture converged and the lift and arm reached the plan"
            break
        if t >= duration:
            break
        t += _advance(scheme, cmd, pose, arm, p, dt, handover_resolution)
    if scheme.plan_result is None:
        raise RuntimeError(f"the approach did not reach the hand-over distance "
                           f"{scheme.handover_distance:.3f} m within {duration:g} s")
    data = np.array(rows)
    platform, joints = data[:, 1:5], data[:, 5:10]
    return SchemeRun(
        time=data[:, 0], platform=platform, arm=joints, ee=ee_position(platform, joints, p),
        phase=data[:, 10].astype(int), e=data[:, 11], alpha=data[:, 12], theta=data[:, 13],
        V=data[:, 14], handover_time=handover_time, handover=scheme.handover,
        plan=scheme.plan_result, success=success, reason=reason, goal=scheme.goal,
    )


def _advance(scheme: TwoPhaseScheme, cmd: SchemeCommand, pose: np.ndarray, arm: np.ndarray,
             p: RobotParameters, dt: float, handover_resolution: float) -> float:
    """Move ``pose`` and ``arm`` (in place) over one period under the scheme's command ``cmd``;
    returns the period, ``dt`` or shorter where it crosses the hand-over (see :func:`run_scheme`)."""
    cfg = scheme.config
    limits = p if cfg.saturate else None
    step = dt
    if cmd.phase != "done":
        planar = pose[[0, 1, 3]]
        goal_pose = scheme.posture_goal
        new = closed_loop_step(planar, goal_pose, step, cfg.gains, limits)
        if scheme.phase == "approach" and _distance(new, goal_pose) < scheme.handover_distance:
            # shorten the step to the first sample of the finer grid past the hand-over
            for j in range(1, math.ceil(dt / handover_resolution)):
                trial = closed_loop_step(planar, goal_pose, j * handover_resolution,
                                         cfg.gains, limits)
                if _distance(trial, goal_pose) < scheme.handover_distance:
                    step, new = j * handover_resolution, trial
                    break
        pose[[0, 1, 3]] = new
    lift_step = p.lift_speed_limit * step
    arm_step = np.asarray(p.arm_velocity_limit) * step
    pose[2] += float(np.clip(cmd.lift - pose[2], -lift_step, lift_step))
    arm += np.clip(cmd.arm - arm, -arm_step, arm_step)
    return step


def _distance(pose: np.ndarray, goal_pose: np.ndarray) -> float:
    return math.hypot(pose[0] - goal_pose[0], pose[1] - goal_pose[1])
