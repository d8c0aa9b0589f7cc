"""``purl-gym bench planner``: planner solvers against scipy.optimize.minimize on the same cost."""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable

import gymnasium as gym

from purl_gym import ENV_IDS
from purl_gym.commands.arguments import bounded_int
from purl_gym.scenarios import get_scenario
from purl_gym_agents.common.rollout import run_episode
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.planner import solve
from purl_gym_agents.control.two_phase import SchemeConfig, run_scheme
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.feedback import LAWS

DESCRIPTION = """Time one planner solve on two problems with every solver, on the same cost (29)
and analytic gradient (23), from the same start and to the same stop rule ||grad L|| < 1e-6:

  fig11  paper-sim geometry, the paper's Fig. 11 start, W = I, q1..q3 (the paper's setting)
  exp1   purl2 geometry at the experiment-1 hand-over of the two-phase scheme, mobility
         weights (30), q1..q5, lift-range penalty active at the optimum

Solvers: the paper's gradient method (24), the fast projected Newton, our scipy solver, and
scipy.optimize.minimize called directly on PlanProblem.cost_and_gradient: L-BFGS-B with the
joint limits as bounds (gtol 1e-7, ftol 1e-16) and BFGS without bounds (gtol 1e-6; the limits
are inactive at both optima). Medians over --repeat solves after one warm-up; ratios against
the fast solver. Target: fast >= 5x faster than scipy's minimize.

Then the feedback planner's time per action (it plans from every observation): the mean
predict time over the first 100 observations of the seed-0 episode of each task it drives
(kinematic world), the median of --repeat passes. Target: at most 2 ms per action."""

TARGET = 5.0
ACTION_TARGET_MS = 2.0
"""Largest time per action of the feedback planner (ms)."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeat", type=bounded_int(1), default=15, help="solves per timing (default: 15)")


def _median_ms(fn: Callable[[], object], repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def problems() -> dict[str, object]:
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


def feedback_action_ms(repeat: int, steps: int = 100) -> dict[str, float]:
    """The feedback planner's mean time per action (ms) on each task it drives: the median
    over ``repeat`` passes over the first ``steps`` observations of the seed-0 episode."""
    class Seen:
        def __init__(self) -> None:
            self.observations: list = []

        def reset(self, obs) -> None:
            self.observations.append(obs)

        def step(self, action, obs, *rest) -> None:
            if len(self.observations) < steps:
                self.observations.append(obs)

    times = {}
    for env_id in (i for i in ENV_IDS if i.startswith("Purl") and "Dense" not in i):
        env = gym.make(env_id)
        if env.unwrapped.task_name not in LAWS:
            env.close()
            continue
        policy, seen = load_policy("feedback-planner", env), Seen()
        run_episode(policy, env, 0, recorder=seen)
        env.close()
        times[env_id] = _pass_ms(policy, seen.observations, repeat)
    return times


def _pass_ms(policy: object, observations: list, repeat: int) -> float:
    """Median over ``repeat`` passes of the mean ``predict`` time over ``observations`` (ms)."""
    passes = []
    for _ in range(repeat):
        start = time.perf_counter()
        for obs in observations:
            policy.predict(obs)
        passes.append((time.perf_counter() - start) / len(observations))
    return 1e3 * statistics.median(passes)


def run(args: argparse.Namespace) -> dict:
    import numpy as np
    from scipy.optimize import minimize

    if args.repeat < 1:
        raise ValueError(f"--repeat must be at least 1, got {args.repeat}")
    results: dict[str, dict] = {}
    for name, problem in problems().items():
        bounds = [(None if math.isinf(lo) else lo, None if math.isinf(hi) else hi)
                  for lo, hi in zip(problem.lower, problem.upper, strict=True)]
        calls = {
            "gradient": lambda p=problem: solve(p, "gradient"),
            "fast": lambda p=problem: solve(p, "fast"),
            "scipy": lambda p=problem: solve(p, "scipy"),
            "minimize L-BFGS-B": lambda p=problem, b=bounds: minimize(
                p.cost_and_gradient, p.z0, jac=True, method="L-BFGS-B", bounds=b,
                options={"gtol": 1e-7, "ftol": 1e-16, "maxiter": 5000}),
            "minimize BFGS": lambda p=problem: minimize(
                p.cost_and_gradient, p.z0, jac=True, method="BFGS", options={"gtol": 1e-6}),
        }
        reference = solve(problem, "gradient").trace[-1]
        rows = {}
        for solver, call in calls.items():
            out = call()
            z = out.trace[-1] if hasattr(out, "trace") else out.x
            cost, grad = problem.cost_and_gradient(z)
            rows[solver] = {
                "median_ms": _median_ms(call, args.repeat),
                "iterations": int(out.iterations if hasattr(out, "iterations") else out.nit),
                "evaluations": int(out.evaluations if hasattr(out, "evaluations") else out.nfev),
                "cost": cost,
                "gradient_norm": float(np.linalg.norm(problem.projected_gradient(z, grad))),
                "max_deviation_deg": float(np.degrees(np.max(np.abs(z - reference)))),
            }
        fast = rows["fast"]["median_ms"]
        for row in rows.values():
            row["time_vs_fast"] = row["median_ms"] / fast
        results[name] = rows
    print(f"{'problem':<7} {'solver':<18} {'median ms':>10} {'iter':>6} {'evals':>6} "
          f"{'cost':>12} {'|grad|':>9} {'dz deg':>9} {'x fast':>7}")
    for name, rows in results.items():
        for solver, row in rows.items():
            print(f"{name:<7} {solver:<18} {row['median_ms']:>10.3f} {row['iterations']:>6} "
                  f"{row['evaluations']:>6} {row['cost']:>12.8f} {row['gradient_norm']:>9.1e} "
                  f"{row['max_deviation_deg']:>9.1e} {row['time_vs_fast']:>7.1f}")
    verdict = {}
    for name, rows in results.items():
        for ref in ("minimize L-BFGS-B", "minimize BFGS"):
            ratio = rows[ref]["time_vs_fast"]
            verdict[f"{name}: fast vs {ref}"] = ratio
            met = "met" if ratio >= TARGET else "NOT met"
            print(f"{name}: fast is {ratio:.1f}x faster than scipy {ref} "
                  f"(target {TARGET:g}x: {met})")
    per_action = feedback_action_ms(args.repeat)
    for env_id, ms in per_action.items():
        met = "met" if ms <= ACTION_TARGET_MS else "NOT met"
        print(f"feedback-planner on {env_id}: {ms:.3f} ms per action "
              f"(target <= {ACTION_TARGET_MS:g} ms: {met})")
    return {"problems": results, "speedups": verdict, "target": TARGET,
            "target_met": {k: v >= TARGET for k, v in verdict.items()},
            "feedback_planner_ms_per_action": per_action,
            "action_target_ms": ACTION_TARGET_MS}
