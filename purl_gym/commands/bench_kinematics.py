"""``purl-gym bench kinematics``: analytic FK + Jacobian against PyBullet's own calls."""

from __future__ import annotations

import argparse

from purl_gym.benchmarks.kinematics import bench_kinematics
from purl_gym.commands.arguments import bounded_int

DESCRIPTION = """Time the analytic forward kinematics + whole-body Jacobian of PURL-II
(purl_gym.kinematics) for one configuration and for a batch of 1024, against PyBullet on the
same configurations in the same run: resetJointState of the 9 configuration joints, then
getLinkState(computeForwardKinematics) + calculateJacobian on the planar-base URDF.

Reports medians over repeats (microseconds per configuration) and the speed-up ratio."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=bounded_int(1), default=7, help="timing repeats (median taken)")
    parser.add_argument("--batch", type=bounded_int(1), default=1024, help="batch size (default 1024)")


def run(args: argparse.Namespace) -> dict:
    result = bench_kinematics(args.repeats, args.batch)
    print(f"{'case':<12}{'analytic us':>14}{'pybullet us':>14}{'speed-up':>10}")
    for case, row in result.items():
        print(f"{case:<12}{row['analytic_us']:>14.2f}{row['pybullet_us']:>14.2f}"
              f"{row['speedup']:>9.1f}x")
    print("(per configuration: FK pose + 6x9 Jacobian; PyBullet: reset joints, "
          "getLinkState, calculateJacobian)")
    return result
