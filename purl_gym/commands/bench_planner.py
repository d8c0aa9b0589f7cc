"""``purl-gym bench planner``: planner solvers against scipy.optimize.minimize on the same cost."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int
from purl_gym_agents.experiments.bench_planner import SCIPY_REFERENCES, bench_planner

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
(kinematic world; on Carry and PickAndPlace the drive past the tables, its dearest part), the
median of --repeat passes, its memos emptied before each; and the mean over that whole
episode (one run). Target: at most 2 ms per action.

Last, the corridor tests those actions ask on PickAndPlace (route_clear: a memo and the
segment's exact distance to each table) against their definition, sampled_route_clear (the
points 2 cm apart), in the order asked, the memo emptied before each pass."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeat", type=bounded_int(1), default=15, help="solves per timing (default: 15)")


def run(args: argparse.Namespace) -> dict:
    result = bench_planner(args.repeat)
    print(f"{'problem':<7} {'solver':<18} {'median ms':>10} {'iter':>6} {'evals':>6} "
          f"{'cost':>12} {'|grad|':>9} {'dz deg':>9} {'x fast':>7}")
    for name, rows in result["problems"].items():
        for solver, row in rows.items():
            print(f"{name:<7} {solver:<18} {row['median_ms']:>10.3f} {row['iterations']:>6} "
                  f"{row['evaluations']:>6} {row['cost']:>12.8f} {row['gradient_norm']:>9.1e} "
                  f"{row['max_deviation_deg']:>9.1e} {row['time_vs_fast']:>7.1f}")
    target, action_target = result["target"], result["action_target_ms"]
    for name in result["problems"]:
        for ref in SCIPY_REFERENCES:
            ratio = result["speedups"][f"{name}: fast vs {ref}"]
            met = "met" if ratio >= target else "NOT met"
            print(f"{name}: fast is {ratio:.1f}x faster than scipy {ref} "
                  f"(target {target:g}x: {met})")
    episode = result["feedback_planner_episode_ms_per_action"]
    for env_id, ms in result["feedback_planner_ms_per_action"].items():
        for window, value in (("first 100 actions", ms), ("whole episode", episode[env_id])):
            met = "met" if value <= action_target else "NOT met"
            print(f"feedback-planner on {env_id}, {window}: {value:.3f} ms per action "
                  f"(target <= {action_target:g} ms: {met})")
    corridor = result["corridor_tests"]
    print(f"corridor tests of those actions on PurlPickAndPlace-v0: {corridor['calls']} calls, "
          f"route_clear {corridor['fast_ms']:.2f} ms, sampled_route_clear "
          f"{corridor['sampled_ms']:.2f} ms: {corridor['speedup']:.1f}x, answers "
          f"{'alike' if corridor['agree'] else 'DIFFERENT'}")
    return result
