"""The PURL-II paper's Figs. 10-12 and experiments 1-2, rerun with our planner and scheme.

:func:`fig10_plan`, :func:`fig11_plans` and :func:`fig12_plans` solve the paper's simulations
(the paper-sim geometry, no lift range, as in the paper) under the cost readings compared;
:func:`experiment_runs` runs the two-phase scheme on the experiments in pure kinematics, and
:func:`wheel_distances` measures what the wheels rolled along a platform path.
``purl-gym reproduce scenarios`` prints these beside the paper's numbers and
:mod:`purl_gym_agents.papers.figures` draws them.
"""

from __future__ import annotations

import numpy as np

from purl_gym.scenarios import get_scenario
from purl_gym_agents.control.plan_problem import MobilityWeighting, PlanProblem, implied_weights
from purl_gym_agents.control.planner import PlanResult, plan
from purl_gym_agents.control.two_phase import SchemeConfig, SchemeRun, run_scheme

__all__ = ["experiment_runs", "fig10_plan", "fig11_plans", "fig12_plans", "wheel_distances"]


def _plan(name: str, **kwargs: object) -> PlanResult:
    """Plan scenario ``name`` from its start with its planned joints and no lift range."""
    s = get_scenario(name)
    options = {"planned_joints": s.planned_joints, "lift_limits": False, **kwargs}
    return plan(s.start_pose(), s.arm_start, s.goal, s.geometry, **options)


def fig10_plan() -> PlanResult:
    """Fig. 10: eq. (20) (W = I) from the scenario start, the paper's gradient method.

    Returns
    -------
    PlanResult
        The planar plan (the shoulder plane, ``q2``, ``q3`` planned).
    """
    return _plan("fig10", weights="identity")


def fig11_plans() -> dict[str, PlanResult]:
    """Fig. 11 under every cost reading: (20), (22), (30) twice, the implied W_m, TOMM.

    The implied ``W_m`` is solved for from (23) at the paper's printed optimum.

    Returns
    -------
    dict of str to PlanResult
        The plan of each reading, keyed by its label.
    """
    s = get_scenario("fig11")
    reported = s.reported
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          weights="identity", lift_limits=False)
    z_paper = np.radians([reported["platform"][3], *reported["arm_deg"]])
    implied, _ = implied_weights(problem, z_paper)
    return {
        "(20) W = I": _plan("fig11", weights="identity"),
        "(22) no heading row": _plan("fig11", weights="position-only"),
        "(30) e = distance": _plan("fig11", weights=MobilityWeighting(distance="distance")),
        "(30) e = 0.1": _plan("fig11", weights=MobilityWeighting(distance="epsilon")),
        "implied W_m": _plan("fig11", weights=implied),
        "implied W_m, TOMM q_ref = (0, 45, 90)": _plan(
            "fig11", weights=implied, reference_arm=np.radians((0.0, 45.0, 90.0, 0.0, 0.0))),
    }


def fig12_plans() -> dict[str, PlanResult]:
    """Fig. 12 from the implied start: (20) W = I, and (30).

    Returns
    -------
    dict of str to PlanResult
        The plan of each reading, keyed by its label.
    """
    return {"(20) W = I": _plan("fig12", weights="identity"),
            "(30) e = distance": _plan("fig12", weights="mobility")}


def experiment_runs(name: str) -> dict[str, SchemeRun]:
    """The two-phase scheme on ``exp1`` (mobility weights and the paper's W) or ``exp2``.

    Parameters
    ----------
    name
        ``"exp1"`` or ``"exp2"``.

    Returns
    -------
    dict of str to SchemeRun
        The kinematic closed-loop run of each weighting, keyed by its label.
    """
    s = get_scenario(name)
    variants = {"W from (30), e = distance": SchemeConfig(solver="gradient")}
    if name == "exp1":
        w = s.reported["W"]
        variants["paper's W = (10, 10, 2.66, 1)"] = SchemeConfig(solver="gradient",
                                                               weights=(*w, 1.0))
    return {label: run_scheme(s.start_pose(), s.arm_start, s.goal, s.geometry, cfg)
            for label, cfg in variants.items()}


def wheel_distances(platform: np.ndarray, half_track: float) -> tuple[float, float]:
    """Distances rolled by the right and left wheels along a platform path (arc odometry).

    Parameters
    ----------
    platform
        Platform poses ``(k, 4)``: ``x, y, z`` (m) and the heading (rad).
    half_track
        Half the distance between the wheels (m).

    Returns
    -------
    tuple of float
        Signed distances of the right and the left wheel (m).
    """
    step = np.diff(platform[:, :2], axis=0)
    dphi = np.diff(platform[:, 3])
    mid = platform[:-1, 3] + 0.5 * dphi
    ds = step[:, 0] * np.cos(mid) + step[:, 1] * np.sin(mid)
    return float(np.sum(ds + half_track * dphi)), float(np.sum(ds - half_track * dphi))
