"""The PURL-II paper's figures redone with our model (provider of ``purl-gym figures``).

:func:`make_figures` writes

* ``fig10_landscape.png``: the cost (20) over the planar joints with the gradient-descent trace
  and the start and optimal configurations (the paper's Fig. 10);
* ``fig11_configurations.png``, ``fig12_configurations.png``: start and optimal configurations
  under the cost readings, top and side views, with the platform's path over the iterations;
* ``experiments.png``: the two-phase scheme on experiments 1 and 2 (paths, lift and joints);
* ``posture_convergence.png``: ``e``, ``alpha``, ``theta`` and ``V`` of the posture controller.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from purl_gym.files import atomic_path
from purl_gym.kinematics import ee_position
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.scenarios import get_scenario
from purl_gym_agents.control.plan_problem import PlanProblem
from purl_gym_agents.control.posture import FAST_GAINS, RECOMMENDED_GAINS, simulate_posture
from purl_gym_agents.papers.reproduction import experiment_runs, fig10_plan, fig11_plans, fig12_plans

__all__ = ["arm_points", "make_figures"]

_AXES = {"x": 0, "y": 1, "z": 2}


def arm_points(platform: np.ndarray, arm: np.ndarray, params: RobotParameters | str) -> np.ndarray:
    """World points of the robot's chain: floor, lift top, shoulder, elbow, wrist centre, tool.

    The links lie in the arm's vertical plane at heading ``theta + q1``: the upper arm ``a2`` at
    elevation ``q2``, the forearm ``a3`` at ``q2 - q3``, the wrist-to-tool ``d5`` at
    ``q2 - q3 - q4`` (eq. 12's terms; the tool point is :func:`~purl_gym.kinematics.ee_position`).
    """
    p = get_parameters(params)
    platform = np.asarray(platform, float)
    q1, q2, q3, q4 = np.asarray(arm, float)[:4]
    elevations = np.array([q2, q2 - q3, q2 - q3 - q4])
    lengths = np.array([p.a2, p.a3, p.d5])
    reach = np.cumsum(lengths * np.cos(elevations))
    height = platform[2] + p.d1 + np.cumsum(lengths * np.sin(elevations))
    heading = platform[3] + q1
    joints = np.column_stack([platform[0] + reach * math.cos(heading),
                              platform[1] + reach * math.sin(heading), height])
    floor = np.array([platform[0], platform[1], 0.0])
    shoulder = platform[:3] + np.array([0.0, 0.0, p.d1])
    return np.array([floor, platform[:3], shoulder, joints[0], joints[1],
                     ee_position(platform, arm, p)])


def _draw_robot(ax: object, platform: np.ndarray, arm: np.ndarray, params: RobotParameters,
                plane: str, **style: object) -> None:
    pts = arm_points(platform, arm, params)[:, [_AXES[plane[0]], _AXES[plane[1]]]]
    ax.plot(pts[:, 0], pts[:, 1], marker="o", ms=3, **style)


def _fig10(out: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    s = get_scenario("fig10")
    result = fig10_plan()
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          weights="identity", lift_limits=False)
    q1, q2 = np.meshgrid(np.radians(np.linspace(-60, 200, 261)),
                         np.radians(np.linspace(-120, 200, 321)))
    z = np.zeros((*q1.shape, 4))
    z[..., 2], z[..., 3] = q1, q2  # planar (q1, q2) = (q2, q3) of PURL-II
    cost = problem.cost(z)
    trace = np.degrees(result.trace[:, 2:4])
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.6))
    levels = np.quantile(cost, np.linspace(0, 1, 30) ** 2)
    cs = ax.contourf(np.degrees(q1), np.degrees(q2), cost, levels=levels, cmap="gray")
    fig.colorbar(cs, ax=ax, label="cost (20)")
    ax.plot(trace[:, 0], trace[:, 1], "-", color="tab:orange", lw=1.5, label="gradient method")
    ax.plot(*trace[0], "o", color="tab:blue", label="start (60, 90)")
    ax.plot(*trace[-1], "*", color="tab:red", ms=12,
            label=f"ours ({trace[-1, 0]:.2f}, {trace[-1, 1]:.2f})")
    ax.plot(*s.reported["arm_deg"], "x", color="tab:green", ms=10, mew=2,
            label="paper (36.22, 79.28)")
    ax.set(xlabel="q1 (deg)", ylabel="q2 (deg)", title="Fig. 10 (a, b): cost landscape, trace")
    ax.legend(fontsize=8, loc="upper right")
    params = get_parameters(s.geometry)
    step = max(1, len(result.trace) // 8)
    for k in range(0, len(result.trace), step):
        zk = result.trace[k]
        _draw_robot(bx, problem.platform(zk), problem.arm(zk), params, "xz", color="0.7", lw=0.8,
                    label="iterates, platform by (25)" if k == 0 else None)
    _draw_robot(bx, s.start_pose(), s.arm_start, params, "xz", color="tab:blue", label="start")
    _draw_robot(bx, result.platform, result.arm, params, "xz", color="tab:red", label="optimum")
    bx.plot(s.goal[0], s.goal[2], "k*", ms=12, label="goal")
    bx.set(xlabel="x (m)", ylabel="height (m)", title="Fig. 10 (c, d): configurations",
           aspect="equal")
    bx.legend(fontsize=8)
    return _save(fig, out / "fig10_landscape.png")


def _configurations(out: pathlib.Path, name: str, results: dict[str, object]) -> pathlib.Path:
    import matplotlib.pyplot as plt

    s = get_scenario(name)
    params = get_parameters(s.geometry)
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"][1:]
    paper = np.array(s.reported["platform"], float)
    paper_arm = np.radians([*s.reported["arm_deg"], 0.0, 0.0])
    paper[3] = math.radians(paper[3])
    problem = PlanProblem(s.start_pose(), s.arm_start, s.goal, s.geometry, planned_joints=3,
                          lift_limits=False)  # for the reconstruction (25) of the iterates
    for ax, plane in zip(axes, ("xy", "xz"), strict=True):
        _draw_robot(ax, s.start_pose(), s.arm_start, params, plane, color="k", label="start")
        _draw_robot(ax, paper, paper_arm, params, plane, color="0.6", ls="--", label="paper")
        for (label, r), color in zip(results.items(), colors, strict=False):
            path = problem.platform(r.trace)
            i, j = _AXES[plane[0]], _AXES[plane[1]]
            ax.plot(path[:, i], path[:, j], ":", color=color, lw=1)
            _draw_robot(ax, r.platform, r.arm, params, plane, color=color, label=label)
        ax.plot(s.goal[_AXES[plane[0]]], s.goal[_AXES[plane[1]]], "k*", ms=12, label="goal")
        ax.set(xlabel=f"{plane[0]} (m)", ylabel=f"{plane[1]} (m)", aspect="equal",
               title=f"{name}: {'top' if plane == 'xy' else 'side'} view")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle("optimal configurations; dotted: the platform over the iterations")
    return _save(fig, out / f"{name}_configurations.png")


def _experiments(out: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    runs = {f"{name}: {label}": run for name in ("exp1", "exp2")
            for label, run in experiment_runs(name).items()}
    fig, axes = plt.subplots(2, len(runs), figsize=(5 * len(runs), 8.5), squeeze=False)
    for col, (label, run) in enumerate(runs.items()):
        ax, bx = axes[0, col], axes[1, col]
        approach = run.phase == 0
        ax.plot(run.platform[approach, 0], run.platform[approach, 1], color="tab:blue",
                label="platform, approach")
        ax.plot(run.platform[~approach, 0], run.platform[~approach, 1], color="tab:orange",
                label="platform, converge")
        ax.plot(run.ee[:, 0], run.ee[:, 1], color="tab:green", lw=0.8, label="point of action")
        h = run.handover["platform"]
        ax.plot(h[0], h[1], "o", color="tab:red", label="hand-over")
        ax.plot(run.goal[0], run.goal[1], "k*", ms=12, label="goal")
        ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title=label)
        ax.legend(fontsize=7)
        bx.plot(run.time, run.platform[:, 2], "k", label="lift z (m)")
        for i in range(4):
            bx.plot(run.time, run.arm[:, i], label=f"q{i + 1} (rad)")
        bx.plot(run.time, run.ee[:, 2], "k--", lw=0.8, label="tool height (m)")
        bx.axvline(run.handover_time, color="tab:red", lw=0.8)
        bx.set(xlabel="time (s)", title=f"final error {run.final_error:.1e} m")
        bx.legend(fontsize=7, ncol=2)
    return _save(fig, out / "experiments.png")


def _posture(out: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    starts = {"goal behind": ((1.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
              "sideways": ((0.0, 1.0, 0.0), (0.0, 0.0, 0.0)),
              "alpha = 0": ((-1.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
              "Fig. 11 drive": ((-1.0, -1.0, math.radians(60.0)),
                                (0.055, -0.572, math.radians(45.31)))}
    fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for (label, (start, goal)), color in zip(starts.items(), colors, strict=False):
        for gains, ls in ((RECOMMENDED_GAINS, "-"), (FAST_GAINS, "--")):
            run = simulate_posture(start, goal, gains, params=None)
            name = f"{label}, (gamma, k, h) = ({gains.gamma:g}, {gains.k:g}, {gains.h:g})"
            axes[0, 0].plot(run.time, run.e, ls, color=color, label=name)
            axes[0, 1].plot(run.time, np.degrees(run.alpha), ls, color=color)
            axes[1, 0].plot(run.time, np.degrees(run.theta), ls, color=color)
            axes[1, 1].semilogy(run.time, run.V, ls, color=color)
    for ax, title in zip(axes.flat, ("e (m)", "alpha (deg)", "theta (deg)", "V (32)"),
                         strict=True):
        ax.set(title=title)
    for ax in axes[1]:
        ax.set(xlabel="time (s)")
    axes[0, 0].legend(fontsize=6)
    fig.suptitle("Lyapunov posture controller (35): V never increases")
    return _save(fig, out / "posture_convergence.png")


def _save(fig: object, path: pathlib.Path) -> pathlib.Path:
    import matplotlib.pyplot as plt

    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return path


def make_figures(out_dir: pathlib.Path) -> list[pathlib.Path]:
    """Write this module's PNGs into ``out_dir`` (created if missing); return their paths."""
    import matplotlib

    matplotlib.use("Agg")

    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig11 = fig11_plans()
    return [
        _fig10(out),
        _configurations(out, "fig11", {k: fig11[k] for k in
                                       ("(20) W = I", "(30) e = distance", "implied W_m")}),
        _configurations(out, "fig12", fig12_plans()),
        _experiments(out),
        _posture(out),
    ]
