"""Planner solvers against ``scipy.optimize.minimize`` on the same cost, and the feedback
planner's time per action.

Every solver runs on the same cost (29) and analytic gradient (23), from the same start and
to the same stop rule ||grad L|| < 1e-6, on two problems: ``fig11`` (paper-sim geometry, the
paper's Fig. 11 start, W = I, q1..q3) and ``exp1`` (purl2 geometry at the experiment-1
hand-over of the two-phase scheme, mobility weights (30), q1..q5).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from scipy.optimize import minimize

from purl_gym import ENV_IDS
from purl_gym.scenarios import get_scenario
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve
from purl_gym_agents.control.two_phase import SchemeConfig, run_scheme
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.planner import postures as planner_postures
from purl_gym_agents.policies.planner import tables as planner_tables

TARGET = 5.0
"""Least speed-up of the fast solver over scipy's minimize."""
ACTION_TARGET_MS = 2.0
"""Largest time per action of the feedback planner (ms)."""

SCIPY_REFERENCES = ("minimize L-BFGS-B", "minimize BFGS")
"""The rows of scipy.optimize.minimize called directly."""


def _median_ms(fn: Callable[[], object], repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def problems() -> dict[str, PlanProblem]:
    """The two benchmark problems, as :class:`~purl_gym_agents.control.plan_problem.PlanProblem` instances."""
    fig11 = get_scenario("fig11")
    exp1 = get_scenario("exp1")
    handover = run_scheme(exp1.start_pose(), exp1.arm_start, exp1.goal, exp1.geometry,
                          SchemeConfig(solver="fast")).handover
    return {
        "fig11": PlanProblem(fig11.start_pose(), fig11.arm_start, fig11.goal, fig11.geometry,
                             planned_joints=3, weights="identity", lift_limits=False),
        "exp1": PlanProblem(handover["platform"], handover["arm"], exp1.goal, exp1.geometry,
                            planned_joints=5),
    }


def _forget() -> None:
    """Empty the planner's memos (task postures, corridor tests), so that a pass over an
    episode's observations meets them as the episode's own steps did, not filled by an
    earlier pass over the same observations."""
    planner_postures._task_posture.cache_clear()
    planner_tables._route_clear.cache_clear()


def _first_observations(env_id: str, steps: int) -> tuple[Any, list, float]:
    """The feedback planner on ``env_id`` (kinematic world), the first ``steps``
    observations of its seed-0 episode, and its mean time per action over the whole
    episode (ms; the memos emptied before it)."""
    class Seen:
        def __init__(self) -> None:
            self.observations: list = []

        def reset(self, obs) -> None:
            self.observations.append(obs)

        def step(self, action, obs, *rest) -> None:
            if len(self.observations) < steps:
                self.observations.append(obs)

    env = gym.make(env_id)
    policy, seen = load_policy("feedback-planner", env), Seen()
    _forget()
    record = run_episode(policy, env, 0, recorder=seen)
    env.close()
    return policy, seen.observations, 1e3 * record.compute_time_per_action


def feedback_action_ms(repeat: int, steps: int = 100
                       ) -> tuple[dict[str, float], dict[str, float]]:
    """The feedback planner's mean time per action (ms) on each task: the median over
    ``repeat`` passes over the first ``steps`` observations of the seed-0 episode (the
    memos emptied before each), and over the whole episode (one run)."""
    first, episode = {}, {}
    for env_id in (i for i in ENV_IDS if i.startswith("Purl") and "Dense" not in i):
        policy, observations, episode[env_id] = _first_observations(env_id, steps)
        first[env_id] = _pass_ms(policy, observations, repeat)
    return first, episode


def corridor_tests(repeat: int, env_id: str = "PurlPickAndPlace-v0", steps: int = 100
                   ) -> dict[str, float]:
    """:func:`~purl_gym_agents.policies.planner.tables.route_clear` (its memo and the exact
    segment distance) against its definition,
    :func:`~purl_gym_agents.policies.planner.tables.sampled_route_clear`, on the corridor
    tests that the feedback planner's first ``steps`` actions on ``env_id`` ask, in their
    order, the memo emptied before each pass: ``calls``, ``fast_ms`` and ``sampled_ms`` (the
    median pass), ``speedup`` and ``agree`` (both give every answer alike)."""
    policy, observations, _ = _first_observations(env_id, steps)
    asked, fast = [], planner_tables._route_clear

    def record(*args: Any) -> bool:
        asked.append(args)
        return fast(*args)

    planner_tables._route_clear = record
    try:
        for obs in observations:
            policy.predict(obs)
    finally:
        planner_tables._route_clear = fast

    def fast_pass() -> list[bool]:
        fast.cache_clear()
        return [fast(*args) for args in asked]

    def sampled_pass() -> list[bool]:
        return [planner_tables.sampled_route_clear(*args) for args in asked]

    fast_ms, sampled_ms = _median_ms(fast_pass, repeat), _median_ms(sampled_pass, repeat)
    return {"calls": len(asked), "fast_ms": fast_ms, "sampled_ms": sampled_ms,
            "speedup": sampled_ms / fast_ms, "agree": fast_pass() == sampled_pass()}


def _pass_ms(policy: object, observations: list, repeat: int) -> float:
    """Median over ``repeat`` passes of the mean ``predict`` time over ``observations`` (ms)."""
    passes = []
    for _ in range(repeat):
        _forget()
        start = time.perf_counter()
        for obs in observations:
            policy.predict(obs)
        passes.append((time.perf_counter() - start) / len(observations))
    return 1e3 * statistics.median(passes)


def _solver_calls(problem: PlanProblem) -> dict[str, Callable[[], Any]]:
    """One solve of ``problem`` by each solver, by row name."""
    bounds = [(None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
              for lo, hi in zip(problem.lower, problem.upper, strict=True)]
    return {
        "gradient": lambda: solve(problem, "gradient"),
        "fast": lambda: solve(problem, "fast"),
        "scipy": lambda: solve(problem, "scipy"),
        "minimize L-BFGS-B": lambda: minimize(
            problem.cost_and_gradient, problem.z0, jac=True, method="L-BFGS-B", bounds=bounds,
            options={"gtol": 1e-7, "ftol": 1e-16, "maxiter": 5000}),
        "minimize BFGS": lambda: minimize(
            problem.cost_and_gradient, problem.z0, jac=True, method="BFGS",
            options={"gtol": 1e-6}),
    }


def _solver_rows(problem: PlanProblem, repeat: int) -> dict[str, dict[str, float]]:
    """Median time, iterations, evaluations, cost, projected gradient norm and deviation from
    the gradient method's optimum of each solver on ``problem``, with its time over fast's."""
    reference = solve(problem, "gradient").trace[-1]
    rows = {}
    for solver, call in _solver_calls(problem).items():
        out = call()
        z = out.trace[-1] if hasattr(out, "trace") else out.x
        cost, grad = problem.cost_and_gradient(z)
        rows[solver] = {
            "median_ms": _median_ms(call, repeat),
            "iterations": int(out.iterations if hasattr(out, "iterations") else out.nit),
            "evaluations": int(out.evaluations if hasattr(out, "evaluations") else out.nfev),
            "cost": cost,
            "gradient_norm": float(np.linalg.norm(problem.projected_gradient(z, grad))),
            "max_deviation_deg": float(np.degrees(np.max(np.abs(z - reference)))),
        }
    fast = rows["fast"]["median_ms"]
    for row in rows.values():
        row["time_vs_fast"] = row["median_ms"] / fast
    return rows


def bench_planner(repeat: int) -> dict[str, Any]:
    """Every solver on both :func:`problems`, then the feedback planner's time per action.

    Parameters
    ----------
    repeat : int
        Solves per timing after one warm-up (medians reported), and passes over the
        observations of the feedback planner's timing.

    Returns
    -------
    dict
        ``problems`` (problem -> solver -> row of :func:`_solver_rows`), ``speedups``
        (``"<problem>: fast vs <reference>"`` -> the reference's time over fast's), ``target``,
        ``target_met``, ``feedback_planner_ms_per_action`` (env id -> ms, the first
        observations), ``feedback_planner_episode_ms_per_action`` (env id -> ms, the whole
        episode), ``action_target_ms`` and ``corridor_tests`` (:func:`corridor_tests`).
    """
    results = {name: _solver_rows(problem, repeat) for name, problem in problems().items()}
    verdict = {f"{name}: fast vs {ref}": rows[ref]["time_vs_fast"]
               for name, rows in results.items() for ref in SCIPY_REFERENCES}
    first, episode = feedback_action_ms(repeat)
    return {"problems": results, "speedups": verdict, "target": TARGET,
            "target_met": {k: v >= TARGET for k, v in verdict.items()},
            "feedback_planner_ms_per_action": first,
            "feedback_planner_episode_ms_per_action": episode,
            "action_target_ms": ACTION_TARGET_MS, "corridor_tests": corridor_tests(repeat)}
