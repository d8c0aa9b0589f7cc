"""Costs of the endogenous measures, each beside a reference measured in the same run.

The kinematic agility of PURL-II and the measure-based reward terms against one env step of
PyBullet physics; the MK compliance mobility against scipy's ``solve_ivp`` of the same
trajectory and Lyapunov equation.
"""

from __future__ import annotations

import dataclasses
import statistics
import timeit
from collections.abc import Callable
from typing import Any

import numpy as np
import pybullet as pb
import pybullet_data
from scipy.integrate import solve_ivp
from tqdm import tqdm

from purl_gym.metrics.band_limited import BandLimitedControl, paper_box
from purl_gym.metrics.endogenous import endogenous_measures
from purl_gym.metrics.mk import MKRobot, mk_measures
from purl_gym.metrics.systems import KinematicPurl2
from purl_gym.parameters import get_parameters
from purl_gym.rewards import make_reward_terms
from purl_gym.robots.state import RobotState
from purl_gym.robots.urdf import urdf_path

AGILITY_TARGET_FRACTION = 0.2
"""Largest share of one env step that the kinematic agility evaluation may take."""


def _median_time(fn: Callable[[], object], repeats: int, number: int = 1) -> float:
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeats)) / number


def _pybullet_reference(repeats: int) -> float:
    """Seconds of 10 ``stepSimulation`` calls with the PURL-II URDF on a plane."""
    client = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
        pb.loadURDF("plane.urdf", physicsClientId=client)
        pb.loadURDF(str(urdf_path("purl2")), [0, 0, 0.1], physicsClientId=client)
        pb.setGravity(0, 0, -9.81, physicsClientId=client)
        pb.setTimeStep(0.004, physicsClientId=client)

        def ten_steps() -> None:
            for _ in range(10):
                pb.stepSimulation(physicsClientId=client)

        ten_steps()
        return _median_time(ten_steps, repeats, number=20)
    finally:
        pb.disconnect(client)


def _solve_ivp_mobility(robot: MKRobot, control: BandLimitedControl, rtol: float) -> float:
    n = robot.state_dim

    def rhs(t, y):
        f, a, b = robot.linearize(y[:n], control(t))
        w = y[n:].reshape(n, n)
        aw = a @ w
        return np.concatenate([f, (aw + aw.T + b @ b.T).ravel()])

    sol = solve_ivp(rhs, (0.0, control.horizon), np.zeros(n + n * n), method="DOP853",
                    rtol=rtol, atol=1e-12)
    z, w = sol.y[:n, -1], sol.y[n:, -1].reshape(n, n)
    c = robot.output_jacobian(z)
    return float(np.sqrt(np.linalg.det(c @ w @ c.T)))


def _purl2_times(repeats: int) -> tuple[float, list[str], float]:
    """Median seconds of the PURL-II kinematic agility (T = 1 s) and of ``measure()`` of the five
    measure-based reward terms, with the terms' names."""
    params = get_parameters("purl2")
    system = KinematicPurl2(params)
    command = np.array([0.3, 0.2, 0.05, 0.1, -0.1, 0.2, 0.0, 0.0])
    z0 = np.r_[0.5, 0.2, 0.8, 0.3, np.radians([10, 60, 90, 20, 0])]
    control = BandLimitedControl.constant(command, 1.0)
    agility = _median_time(lambda: endogenous_measures(system, control, z0).agility,
                           repeats, number=200)
    state = RobotState(platform_pose=z0[:4], platform_velocity=command[[0, 2, 1]],
                       wheel_rates=np.zeros(2), arm_position=z0[4:], arm_velocity=command[3:],
                       gripper_opening=0.0, ee_position=np.zeros(3), ee_velocity=np.zeros(3),
                       command=command, params=params)
    terms = make_reward_terms([(name, 1.0) for name in ("mobility", "manipulability", "agility",
                                                        "condition_number", "distortion")])

    def measure_terms() -> None:
        step_state = dataclasses.replace(state)  # a new state object, as every env step makes
        info: dict = {}
        for term in terms:
            info.update(term.measure(step_state, info))

    measure_terms()
    return agility, [t.name for t in terms], _median_time(measure_terms, repeats, number=200)


def _mk_compliance(horizon: float, repeats: int, batch_size: int, seed: int,
                   progress: Any) -> dict[str, Any]:
    """The MK compliance mobility: solve_ivp against ours, one configuration and a batch."""
    c = np.array([0.4432, 0.5])
    robot = MKRobot("compliance")
    mk_control = BandLimitedControl.from_vector(c, 2, horizon)
    tight = _solve_ivp_mobility(robot, mk_control, 1e-12)
    reference_value = _solve_ivp_mobility(robot, mk_control, 1e-9)
    reference = _median_time(lambda: _solve_ivp_mobility(robot, mk_control, 1e-9),
                             max(1, min(repeats, 3)))
    progress.update()
    ours_value = float(mk_measures(c, "compliance", horizon).mobility)
    ours = _median_time(lambda: mk_measures(c, "compliance", horizon).mobility,
                        max(1, min(repeats, 5)))
    progress.update()
    low, high = paper_box(2, 0)
    batch = np.random.default_rng(seed).uniform(low, high, size=(batch_size, 2))
    batch[0] = c
    batch_values = mk_measures(batch, "compliance", horizon).mobility
    batched = _median_time(lambda: mk_measures(batch, "compliance", horizon).mobility,
                           max(1, min(repeats, 3))) / batch_size
    progress.update()
    return {
        "T": horizon, "c": c.tolist(),
        "solve_ivp_dop853_rtol1e-9_s": reference,
        "ours_single_s": ours,
        "ours_batched_per_config_s": batched,
        "batch": batch_size,
        "speedup_single": reference / ours,
        "speedup_batched": reference / batched,
        "value_tight": tight,
        "rel_error_ours": abs(ours_value - tight) / tight,
        "rel_error_batched": abs(float(batch_values[0]) - tight) / tight,
        "rel_error_solve_ivp_1e-9": abs(reference_value - tight) / tight,
        "ok_single": reference / ours >= 10 and abs(ours_value - tight) / tight <= 1e-5,
        "ok_batched": reference / batched >= 10
        and abs(float(batch_values[0]) - tight) / tight <= 1e-5,
    }


def bench_measures(repeats: int, batch: int, mk_horizon: float, seed: int) -> dict[str, Any]:
    """Median costs of the endogenous measures and of their references, with a progress bar.

    Parameters
    ----------
    repeats : int
        Timing repeats (medians reported).
    batch : int
        Configurations of the batched MK evaluation.
    mk_horizon : float
        T of the MK evaluation (s).
    seed : int
        Seed of the batch's configurations.

    Returns
    -------
    dict
        ``env_step_reference_s`` (10 PyBullet sub-steps), ``purl2_agility``,
        ``reward_terms`` and ``mk_compliance`` (times, speed-ups, relative errors, verdicts).
    """
    progress = tqdm(total=5, desc="bench measures", unit="stage")
    env_step = _pybullet_reference(repeats)
    progress.update()
    agility, terms, terms_time = _purl2_times(repeats)
    progress.update()
    mk = _mk_compliance(mk_horizon, repeats, batch, seed, progress)
    progress.close()
    return {
        "env_step_reference_s": env_step,
        "purl2_agility": {"median_s": agility, "fraction_of_env_step": agility / env_step,
                          "target_fraction": AGILITY_TARGET_FRACTION,
                          "ok": agility / env_step <= AGILITY_TARGET_FRACTION},
        "reward_terms": {"terms": terms, "median_s": terms_time,
                         "fraction_of_env_step": terms_time / env_step},
        "mk_compliance": mk,
    }
