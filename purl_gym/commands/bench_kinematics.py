"""``purl-gym bench kinematics``: analytic FK + Jacobian against PyBullet's own calls."""

from __future__ import annotations

import argparse
import time

from purl_gym import kinematics as kin
from purl_gym.commands.arguments import bounded_int
from purl_gym.robots.urdf import urdf_path

DESCRIPTION = """Time the analytic forward kinematics + whole-body Jacobian of PURL-II
(purl_gym.kinematics) for one configuration and for a batch of 1024, against PyBullet on the
same configurations in the same run: resetJointState of the 9 configuration joints, then
getLinkState(computeForwardKinematics) + calculateJacobian on the planar-base URDF.

Reports medians over repeats (microseconds per configuration) and the speed-up ratio."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=bounded_int(1), default=7, help="timing repeats (median taken)")
    parser.add_argument("--batch", type=bounded_int(1), default=1024, help="batch size (default 1024)")


def _median_time(fn, repeats: int, number: int) -> float:
    """Median over ``repeats`` of the mean time of ``number`` calls (seconds)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - start) / number)
    times.sort()
    return times[len(times) // 2]


def run(args: argparse.Namespace) -> dict:
    import numpy as np
    import pybullet as pb

    if args.repeats < 1 or args.batch < 1:
        raise ValueError("--repeats and --batch must be positive")
    rng = np.random.default_rng(0)
    n = args.batch
    q_m = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(0.6, 1.3, n),
                           rng.uniform(-3, 3, n)])
    q_t = rng.uniform(-1.5, 1.5, (n, 5))

    def analytic_one() -> None:
        kin.ee_pose(q_m[0], q_t[0])
        kin.whole_body_jacobian(q_m[0], q_t[0])

    def analytic_batch() -> None:
        kin.ee_pose(q_m, q_t)
        kin.whole_body_jacobian(q_m, q_t)

    cid = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(str(urdf_path("purl2", "planar")), useFixedBase=True,
                           physicsClientId=cid)
        infos = [pb.getJointInfo(body, j, physicsClientId=cid)
                 for j in range(pb.getNumJoints(body, physicsClientId=cid))]
        index = {i[1].decode(): i[0] for i in infos}
        tool = next(i[0] for i in infos if i[12].decode() == "tool")
        movable = [i[0] for i in infos if i[2] != pb.JOINT_FIXED]
        config = [index[k] for k in ("base_x", "base_y", "lift", "base_yaw", "joint1", "joint2",
                                     "joint3", "joint4", "joint5")]
        slots = [movable.index(j) for j in config]
        zeros = [0.0] * len(movable)
        q_all = np.concatenate([q_m, q_t], axis=1)

        def pybullet_one(k: int = 0) -> None:
            positions = list(zeros)
            for j, slot, value in zip(config, slots, q_all[k], strict=True):
                pb.resetJointState(body, j, value, physicsClientId=cid)
                positions[slot] = value
            pb.getLinkState(body, tool, computeForwardKinematics=1, physicsClientId=cid)
            pb.calculateJacobian(body, tool, [0, 0, 0], positions, zeros, zeros,
                                 physicsClientId=cid)

        def pybullet_batch() -> None:
            for k in range(n):
                pybullet_one(k)

        one = {"analytic": _median_time(analytic_one, args.repeats, 2000),
               "pybullet": _median_time(pybullet_one, args.repeats, 2000)}
        batch = {"analytic": _median_time(analytic_batch, args.repeats, 20) / n,
                 "pybullet": _median_time(pybullet_batch, args.repeats, 1) / n}
    finally:
        pb.disconnect(cid)
    rows = {"single": one, f"batch{n}": batch}
    print(f"{'case':<12}{'analytic us':>14}{'pybullet us':>14}{'speed-up':>10}")
    result = {}
    for case, t in rows.items():
        ratio = t["pybullet"] / t["analytic"]
        print(f"{case:<12}{t['analytic'] * 1e6:>14.2f}{t['pybullet'] * 1e6:>14.2f}{ratio:>9.1f}x")
        result[case] = {"analytic_us": t["analytic"] * 1e6, "pybullet_us": t["pybullet"] * 1e6,
                        "speedup": ratio}
    print("(per configuration: FK pose + 6x9 Jacobian; PyBullet: reset joints, "
          "getLinkState, calculateJacobian)")
    return result
