"""``purl-gym reproduce scenarios``: the PURL-II paper's Figs. 10-12 and experiments, ours beside theirs.

The reruns are :mod:`purl_gym_agents.papers.reproduction`'s; this command prints them beside the paper's
numbers, with the reason wherever they differ.
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from purl_gym.parameters import get_parameters
from purl_gym.scenarios import get_scenario
from purl_gym_agents.papers.reproduction import (
    experiment_runs,
    fig10_plan,
    fig11_plans,
    fig12_plans,
    wheel_distances,
)

DESCRIPTION = """Re-run the PURL-II paper's simulations (Figs. 10, 11, 12: the planner on the
paper-sim geometry, no lift range, as in the paper) and experiments (exp1, exp2: the full
two-phase scheme on the purl2 geometry in pure kinematics: Lyapunov approach, mobility weights
(30) at the hand-over, planner, converge while the lift and arm follow the plan), and print our
numbers beside the paper's, with the reason wherever they differ. Angles in degrees."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--only", nargs="+", choices=("fig10", "fig11", "fig12", "exp1", "exp2"),
                        help="run only these scenarios (default: all five)")


def _fmt(values: object, digits: int = 3) -> str:
    arr = np.atleast_1d(np.asarray(values, float))
    return "(" + ", ".join(f"{v:.{digits}f}" for v in arr) + ")"


def _pose(result: object) -> str:
    p = result.platform
    return f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}, {math.degrees(p[3]):.2f})"


def _plan_row(label: str, result: object) -> dict:
    return {"variant": label, "platform": [*result.platform[:3], math.degrees(result.platform[3])],
            "arm_deg": np.degrees(result.arm).tolist(), "weights_m": result.weights_m.tolist(),
            "iterations": result.iterations, "initial_cost": float(result.cost_history[0]),
            "cost": result.cost, "converged": result.converged, "monotone": result.monotone}


def _print_plans(results: dict[str, object], joints: int) -> None:
    for label, r in results.items():
        w = "/".join(f"{v:.3g}" for v in r.weights_m)
        print(f"  {label:<38} W {w:<22} platform {_pose(r)}  arm "
              f"{_fmt(np.degrees(r.arm[:joints]), 2)}  {r.iterations} it, "
              f"L {r.cost_history[0]:.4g} -> {r.cost:.5g}")


def _fig10() -> dict:
    s = get_scenario("fig10")
    r = fig10_plan()
    ours_xy = (r.platform[0], r.platform[2] - s.goal[2])
    print("fig10  planar case in the shoulder plane, (20) W = I, gradient method")
    print(f"  platform (x, y)   ours {_fmt(ours_xy)}   paper {_fmt(s.reported['platform_xy'], 2)}")
    print(f"  arm (q1, q2) deg  ours {_fmt(np.degrees(r.arm[1:3]), 2)}   paper "
          f"{_fmt(s.reported['arm_deg'], 2)}")
    print(f"  {r.iterations} iterations, L {r.cost_history[0]:.4f} -> {r.cost:.4f}")
    why = ("not reproduced: from the start that gives the printed start point (0.866, 1.666), "
           "the printed optimum is not stationary for any positive weights (its elbow row has "
           "the wrong sign); the start implied by W = I stationarity at it makes it a saddle.")
    print(f"  {why}")
    return {"ours": {"platform_xy": list(ours_xy), "arm_deg": np.degrees(r.arm[1:3]).tolist(),
                     "iterations": r.iterations, "cost": r.cost},
            "paper": {"platform_xy": list(s.reported["platform_xy"]),
                      "arm_deg": list(s.reported["arm_deg"])}, "explanation": why}


def _figure(name: str, plans: dict[str, object], header: str, why: str) -> dict:
    """Print the plan variants of Fig. 11 or 12 below the paper's optimum; their JSON rows."""
    reported = get_scenario(name).reported
    p, a = reported["platform"], reported["arm_deg"]
    print(f"{name}  {header}")
    print(f"  {'paper':<38} {'':<24} platform ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}, {p[3]:.2f})"
          f"  arm {_fmt(a, 2)}")
    _print_plans(plans, 3)
    print(f"  {why}")
    return {"variants": [_plan_row(k, v) for k, v in plans.items()],
            "paper": {"platform": list(p), "arm_deg": list(a)}, "explanation": why}


def _fig11() -> dict:
    return _figure(
        "fig11", fig11_plans(), "paper-sim, start (-1, -1, 1.3, 60) / (18, 60, 90), goal (1, 0.5, 0.7)",
        "the paper's weights are not printed and no reading of (30) gives them; the implied "
        "W_m (solved from (23) at the printed optimum, w_theta ~ 1) reproduces it.")


def _fig12() -> dict:
    return _figure(
        "fig12", fig12_plans(), "paper-sim, goal (-1, -1, 1.3), start implied by optimality (see scenarios)",
        "the start is not printed; the one used makes the printed optimum stationary for "
        "W = I, so W = I returns to it (within the rounding of the printed values).")


def _experiment(name: str) -> dict:
    s = get_scenario(name)
    params = get_parameters(s.geometry)
    runs = experiment_runs(name)
    print(f"{name}  purl2, start {_fmt(s.start_pose()[:3])}, heading 0, arm (18, 60, 90, 0, 0), "
          f"goal {_fmt(s.goal, 2)}")
    rows = []
    for label, run in runs.items():
        h = run.handover["platform"]
        plan = run.plan
        k = int(np.flatnonzero(run.phase != 0)[0])  # the hand-over sample
        s1 = wheel_distances(run.platform[: k + 1], params.half_track)
        s2 = wheel_distances(run.platform[k:], params.half_track)
        heading = np.degrees(run.platform[:, 3])
        row = {"variant": label, "handover": [*h[:3], math.degrees(h[3])],
               "handover_time": run.handover_time, "plan": _plan_row(label, plan),
               "wheels_phase1": s1, "wheels_phase2": s2,
               "heading_after_phase1": float(heading[k]),
               "heading_change_phase2": float(heading[-1] - heading[k]),
               "final_error": run.final_error, "duration": run.duration, "success": run.success}
        rows.append(row)
        print(f"  {label}")
        print(f"    hand-over at {run.handover_time:.3f} s: platform ({h[0]:.3f}, {h[1]:.3f}, "
              f"{math.degrees(h[3]):.2f}), W = {'/'.join(f'{v:.3g}' for v in plan.weights_m)}")
        print(f"    plan: platform {_pose(plan)}, arm {_fmt(np.degrees(plan.arm), 2)}, "
              f"{plan.iterations} iterations")
        print(f"    wheels (right, left): phase 1 {_fmt(s1, 2)} m, phase 2 {_fmt(s2, 2)} m; heading "
              f"after phase 1 {row['heading_after_phase1']:.2f}, phase-2 change "
              f"{row['heading_change_phase2']:.2f}")
        print(f"    final point-of-action error {run.final_error:.1e} m after {run.duration:.2f} s")
    if name == "exp1":
        r = s.reported
        print(f"  paper: W = {r['W']}; stage 1 wheels (right, left, our labels) (1.4, 0.8) m, "
              f"heading 76.52; stage 2 (0.5, 0.4) m, +11.64; total heading {r['heading_deg']}, "
              f"arm {r['arm_final_deg']}, measured end point {r['final_point_of_action']}")
        why = ("the paper prints the wheels with left and right swapped; its end state breaks "
               "the optimality identity w_theta dtheta = W_t11 dq1 (dtheta = +11.64 against "
               "dq1 = -24.45), so no cost of the form (29) gives it, and its start point "
               "(0.02, 0.04, 1.30) is inconsistent with the joints (only its height is used). "
               "Its 0.2-0.3 m end error is the real robot's; ours is the ideal kinematics'.")
    else:
        r = s.reported
        print(f"  paper: reached {r['reached']} (error {r['error_m']} m) on the real robot")
        why = ("the paper reports only the real robot's end point; the kinematic scheme ends on "
               "the goal. The printed start (0, 0, 0.5) does not say what is at 0.5 m; the "
               "experiment-1 start is used.")
    print(f"  {why}")
    return {"variants": rows, "paper": dict(s.reported), "explanation": why}


def run(args: argparse.Namespace) -> dict:
    jobs = {"fig10": _fig10, "fig11": _fig11, "fig12": _fig12,
            "exp1": lambda: _experiment("exp1"), "exp2": lambda: _experiment("exp2")}
    out = {}
    for name in args.only or jobs:
        out[name] = jobs[name]()
        print()
    return out
