"""``purl-gym plan``: one solve of the optimal-configuration planner (eqs. 19-25, 29-30)."""

from __future__ import annotations

import argparse
import math

from purl_gym.commands.arguments import bounded_int
from purl_gym_agents.control.plan_problem import MobilityWeighting, PlanProblem
from purl_gym_agents.control.planner import solve

DESCRIPTION = """Solve the PURL-II paper's optimal-configuration problem once and print the planned
final configuration: the platform pose from the reconstruction (25) and the arm joints that put
the point of action on the goal with the least weighted motion, cost (29).

Angles are in degrees on the command line and in the output, lengths in metres. The defaults
are the paper's Fig. 11 (paper-sim geometry). Without --weights the mobility weights (30) of
the start state are used. Write negative values with '=', e.g. --platform=-1,-1,1.3,60.

examples:
  purl-gym plan
  purl-gym plan --weights=1,1,1,1 --solver fast --json
  purl-gym plan --geometry purl2 --platform=0.81,1.11,1.17,70 --arm=18,60,90,0,0 --goal=1,1.5,0.5"""


def _floats(count: str) -> object:
    """argparse type: comma-separated numbers, ``count`` like ``"4"`` or ``"3,5"`` (allowed sizes)."""
    sizes = tuple(int(c) for c in count.split(","))

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(v) for v in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated numbers, got {text!r}") from None
        if len(values) not in sizes:
            want = " or ".join(str(s) for s in sizes)
            raise argparse.ArgumentTypeError(f"expected {want} comma-separated numbers, "
                                             f"got {len(values)} in {text!r}")
        return values

    return parse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--geometry", default="paper-sim", choices=("paper-sim", "purl2"),
                        help="robot parameter set (default: paper-sim)")
    parser.add_argument("--platform", type=_floats("4"), default=(-1.0, -1.0, 1.3, 60.0),
                        metavar="X,Y,Z,THETA",
                        help="start platform pose, THETA in degrees (default: Fig. 11)")
    parser.add_argument("--arm", type=_floats("3,4,5"), default=(18.0, 60.0, 90.0),
                        metavar="Q1,Q2,Q3[,Q4,Q5]",
                        help="start arm joints in degrees; missing joints are 0 (default: Fig. 11)")
    parser.add_argument("--goal", type=_floats("3"), default=(1.0, 0.5, 0.7), metavar="X,Y,Z",
                        help="desired point of action (default: Fig. 11)")
    parser.add_argument("--planned-joints", type=int, default=None, metavar="N",
                        help="plan q1..qN (default: as many as --arm gives)")
    parser.add_argument("--weights", type=_floats("4"), default=None, metavar="WX,WY,WZ,WTHETA",
                        help="explicit W_m diagonal (default: mobility weights (30))")
    parser.add_argument("--distance", default="distance", choices=("distance", "epsilon"),
                        help="e of (30): platform-goal distance floored at 0.1, or 0.1 itself")
    parser.add_argument("--arm-weights", type=_floats("1,2,3,4,5"), default=None,
                        metavar="W1,...", help="W_t diagonal (default: 1)")
    parser.add_argument("--reference-arm", type=_floats("3,4,5"), default=None,
                        metavar="Q1,Q2,Q3[,Q4,Q5]",
                        help="desired task posture in degrees (TOMM variant; default: the start)")
    parser.add_argument("--solver", default="gradient", choices=("gradient", "fast", "scipy"),
                        help="gradient method (24), projected Newton, or scipy (default: gradient)")
    parser.add_argument("--no-lift-limits", action="store_true",
                        help="drop the lift-range penalty (the paper's simulations have none)")
    parser.add_argument("--no-joint-limits", action="store_true", help="ignore the joint limits")
    parser.add_argument("--tol", type=float, default=1e-6, help="stop when ||grad L|| < TOL")
    parser.add_argument("--max-iter", type=bounded_int(1), default=None,
                        help="iteration cap (default: the solver's own)")


def _padded(values: tuple[float, ...]) -> list[float]:
    return [math.radians(v) for v in (*values, *(0.0,) * (5 - len(values)))]


def run(args: argparse.Namespace) -> dict:
    x, y, z, theta = args.platform
    arm = _padded(args.arm)
    planned = len(args.arm) if args.planned_joints is None else args.planned_joints
    weights = MobilityWeighting(distance=args.distance) if args.weights is None else args.weights
    reference = None
    if args.reference_arm is not None:
        ref = list(args.reference_arm) + [math.degrees(q) for q in arm[len(args.reference_arm):]]
        reference = [math.radians(v) for v in ref]
    problem = PlanProblem((x, y, z, math.radians(theta)), arm, args.goal, args.geometry,
                          planned_joints=planned, weights=weights,
                          arm_weights=(None if args.arm_weights is None else
                                       list(args.arm_weights)),
                          reference_arm=reference, lift_limits=not args.no_lift_limits,
                          joint_limits=not args.no_joint_limits)
    result = solve(problem, args.solver, tol=args.tol, max_iter=args.max_iter)
    out = result.summary()
    out.update({"geometry": args.geometry, "goal": list(args.goal), "planned_joints": planned,
                "ee_error": result.ee_error})
    px, py, pz, pt = out["platform"]
    w = ", ".join(f"{v:.4g}" for v in out["weights_m"])
    print(f"geometry {args.geometry}, goal ({', '.join(f'{v:g}' for v in args.goal)}), "
          f"solver {args.solver}, W_m = diag({w})")
    print(f"platform  ({px:.4f}, {py:.4f}, {pz:.4f}, {pt:.2f} deg)")
    print(f"arm       ({', '.join(f'{v:.2f}' for v in out['arm'])}) deg")
    print(f"cost      {out['initial_cost']:.6g} -> {out['cost']:.6g} in {out['iterations']} "
          f"iterations ({out['evaluations']} evaluations)")
    print(f"converged {out['converged']}: {out['reason']}")
    print(f"point-of-action error {result.ee_error:.1e} m, lift violation "
          f"{result.lift_violation:.1e} m")
    return out
