"""Analytic forward kinematics + whole-body Jacobian of PURL-II against PyBullet's own calls.

PyBullet, on the same configurations in the same run: ``resetJointState`` of the 9
configuration joints, then ``getLinkState(computeForwardKinematics)`` + ``calculateJacobian``
on the planar-base URDF.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pybullet as pb

from purl_gym import kinematics as kin
from purl_gym.robots.urdf import urdf_path

CONFIGURATION_JOINTS = ("base_x", "base_y", "lift", "base_yaw", "joint1", "joint2", "joint3",
                        "joint4", "joint5")
"""The URDF joints of the configuration (q_m, q_t), in order."""


def _median_time(fn: Callable[[], object], repeats: int, number: int) -> float:
    """Median over ``repeats`` of the mean time of ``number`` calls (seconds)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - start) / number)
    times.sort()
    return times[len(times) // 2]


def _configurations(n: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` seeded platform configurations q_m (x, y, lift, yaw) and arm configurations q_t."""
    rng = np.random.default_rng(0)
    q_m = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(0.6, 1.3, n),
                           rng.uniform(-3, 3, n)])
    return q_m, rng.uniform(-1.5, 1.5, (n, 5))


def _pybullet_call(cid: int, q_all: np.ndarray) -> Callable[[int], None]:
    """PyBullet's FK pose + Jacobian of configuration ``k`` of ``q_all``, on client ``cid``."""
    body = pb.loadURDF(str(urdf_path("purl2", "planar")), useFixedBase=True, physicsClientId=cid)
    infos = [pb.getJointInfo(body, j, physicsClientId=cid)
             for j in range(pb.getNumJoints(body, physicsClientId=cid))]
    index = {i[1].decode(): i[0] for i in infos}
    tool = next(i[0] for i in infos if i[12].decode() == "tool")
    movable = [i[0] for i in infos if i[2] != pb.JOINT_FIXED]
    config = [index[k] for k in CONFIGURATION_JOINTS]
    slots = [movable.index(j) for j in config]
    zeros = [0.0] * len(movable)

    def pybullet_one(k: int = 0) -> None:
        positions = list(zeros)
        for j, slot, value in zip(config, slots, q_all[k], strict=True):
            pb.resetJointState(body, j, value, physicsClientId=cid)
            positions[slot] = value
        pb.getLinkState(body, tool, computeForwardKinematics=1, physicsClientId=cid)
        pb.calculateJacobian(body, tool, [0, 0, 0], positions, zeros, zeros, physicsClientId=cid)

    return pybullet_one


def bench_kinematics(repeats: int, batch: int) -> dict[str, dict[str, float]]:
    """Microseconds per configuration of the analytic FK + Jacobian and of PyBullet's.

    Parameters
    ----------
    repeats : int
        Timing repeats; the median is taken.
    batch : int
        Configurations of the batched case.

    Returns
    -------
    dict
        ``{"single": row, "batch<batch>": row}``, each row ``analytic_us``, ``pybullet_us``
        and ``speedup`` (PyBullet's time over the analytic one).
    """
    q_m, q_t = _configurations(batch)

    def analytic_one() -> None:
        kin.ee_pose(q_m[0], q_t[0])
        kin.whole_body_jacobian(q_m[0], q_t[0])

    def analytic_batch() -> None:
        kin.ee_pose(q_m, q_t)
        kin.whole_body_jacobian(q_m, q_t)

    cid = pb.connect(pb.DIRECT)
    try:
        pybullet_one = _pybullet_call(cid, np.concatenate([q_m, q_t], axis=1))

        def pybullet_batch() -> None:
            for k in range(batch):
                pybullet_one(k)

        one = {"analytic": _median_time(analytic_one, repeats, 2000),
               "pybullet": _median_time(pybullet_one, repeats, 2000)}
        many = {"analytic": _median_time(analytic_batch, repeats, 20) / batch,
                "pybullet": _median_time(pybullet_batch, repeats, 1) / batch}
    finally:
        pb.disconnect(cid)
    return {case: {"analytic_us": t["analytic"] * 1e6, "pybullet_us": t["pybullet"] * 1e6,
                   "speedup": t["pybullet"] / t["analytic"]}
            for case, t in {"single": one, f"batch{batch}": many}.items()}
