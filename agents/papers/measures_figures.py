"""Figures of the measures paper, redone: MK motion patterns (Figs. 2-5) and PURL-II landscapes.

:func:`make_figures` writes PNGs (matplotlib, Agg backend):

* ``mk_fig2_compliance_R2.png`` ... ``mk_fig5_admittance_R6.png``: the MK robot's motion
  pattern on the x-y plane (axle midpoint and task point) under the paper's optimal
  configurations of Tables 1-4, each beside its mobility ellipsoid
  ``{eta : eta^T D^-1 eta = 1}`` (half-axes ``sqrt(lambda_i)`` along the eigenvectors of D);
* ``purl2_agility_landscape.png``: the kinematic PURL-II's agility ``sqrt(det D)`` over the
  arm's ``(q2, q3)`` at rest (where it equals the classical ``T^(3/2) sqrt(det J J^T)``) and
  while driving, and over constant platform controls ``(nu, omega)`` with the arm fixed, with
  the condition number ``kappa``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from purl_gym.files import atomic_path
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import endogenous_measures
from purl_gym.metrics.mk import MKRobot, mk_measures, mk_steps
from purl_gym.metrics.motion_patterns import PAPER_TABLES
from purl_gym.metrics.systems import KinematicPurl2
from purl_gym.metrics.variational import simulate

__all__ = ["FIGURES", "make_figures"]

FIGURES = {
    2: ("compliance", 0, (3.0, 7.0)),
    3: ("compliance", 1, (3.0, 7.0)),
    4: ("admittance", 0, (3.0, 12.0)),
    5: ("admittance", 1, (3.0, 12.0)),
}
"""Paper figure -> (measure, harmonics, horizons of panels a and b)."""


def _ellipsoid(ax, matrix: np.ndarray, color: str) -> None:
    """Draw ``{eta : eta^T D^-1 eta = 1}`` as a wireframe."""
    lam, vec = np.linalg.eigh(matrix)
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 40), np.linspace(0, math.pi, 20))
    sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)], axis=-1)
    points = sphere @ (vec * np.sqrt(np.maximum(lam, 0.0))).T
    ax.plot_wireframe(points[..., 0], points[..., 1], points[..., 2], color=color, linewidth=0.4)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


def _motion_pattern_figure(number: int, out_dir: Path) -> Path:
    import matplotlib.pyplot as plt

    kind, harmonics, horizons = FIGURES[number]
    fig = plt.figure(figsize=(11, 9))
    for row, horizon in enumerate(horizons):
        optimum = next(r for r in PAPER_TABLES if r.kind == kind and r.harmonics == harmonics
                       and math.isclose(r.horizon, horizon))
        robot = MKRobot(kind)
        control = BandLimitedControl.from_vector(optimum.coefficients, 2, horizon)
        _, states = simulate(robot, control, steps=mk_steps(horizon))
        task_point = MKRobot("compliance").output(states)
        meas = mk_measures(optimum.coefficients, kind, horizon)
        path = fig.add_subplot(2, 2, 2 * row + 1)
        path.plot(states[:, 0], states[:, 1], color="tab:blue", label="axle midpoint")
        path.plot(task_point[:, 0], task_point[:, 1], color="tab:orange", linewidth=0.8,
                  label="task point")
        path.plot(*states[-1, :2], "o", color="tab:blue")
        path.set_aspect("equal", adjustable="datalim")
        path.set_xlabel("x [m]")
        path.set_ylabel("y [m]")
        path.grid(alpha=0.3)
        path.legend(loc="best", fontsize=8)
        path.set_title(f"{'ab'[row]}) T = {horizon:g} s, c = "
                       + "(" + ", ".join(f"{v:g}" for v in optimum.coefficients) + ")",
                       fontsize=9)
        ell = fig.add_subplot(2, 2, 2 * row + 2, projection="3d")
        _ellipsoid(ell, meas.dexterity_matrix, "tab:green")
        ell.set_title(f"{kind} mobility ellipsoid: m = {float(meas.mobility):.4g} "
                      f"(paper {optimum.value:.4g})\nhalf-axes "
                      + ", ".join(f"{a:.3g}" for a in meas.axes), fontsize=9)
    space = "R^2" if harmonics == 0 else "R^6"
    fig.suptitle(f"MK robot, {kind} mobile configurations of the paper (X = {space}), "
                 f"our model: cf. Fig. {number}")
    fig.tight_layout()
    out = out_dir / f"mk_fig{number}_{kind}_{space.replace('^', '')}.png"
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out


def _landscape_figure(out_dir: Path, params: str = "paper-sim") -> Path:
    import matplotlib.pyplot as plt

    system = KinematicPurl2(params)
    horizon = 1.0
    base = system.initial_state()
    q2, q3 = np.meshgrid(np.linspace(-0.5, 2.5, 61), np.linspace(0.05, 3.0, 61), indexing="ij")
    states = np.broadcast_to(base, (*q2.shape, 9)).copy()
    states[..., 5], states[..., 6] = q2, q3
    rest = endogenous_measures(system, BandLimitedControl.constant(np.zeros(8), horizon), states)
    driving = np.zeros(8)
    driving[:2] = (0.5, 0.5)
    drive = endogenous_measures(system, BandLimitedControl.constant(driving, horizon), states)
    nu, omega = np.meshgrid(np.linspace(-1, 1, 61), np.linspace(-1.5, 1.5, 61), indexing="ij")
    controls = np.zeros((*nu.shape, 8))
    controls[..., 0], controls[..., 1] = nu, omega
    moving = endogenous_measures(system, BandLimitedControl.constant(controls, horizon), base)

    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    panels = [
        (axes[0, 0], q2, q3, np.log10(np.maximum(rest.agility, 1e-12)), "q2 [rad]", "q3 [rad]",
         "log10 agility at rest (u = 0) = log10 T^1.5 sqrt(det J J^T)"),
        (axes[0, 1], q2, q3, np.log10(np.maximum(drive.agility, 1e-12)), "q2 [rad]", "q3 [rad]",
         "log10 agility driving (nu, omega) = (0.5, 0.5): the singular lines close"),
        (axes[1, 0], nu, omega, np.log10(np.maximum(moving.agility, 1e-12)), "nu [m/s]",
         "omega [rad/s]", "log10 agility over constant (nu, omega)"),
        (axes[1, 1], nu, omega, moving.kappa, "nu [m/s]", "omega [rad/s]",
         "condition number kappa = sqrt(lmin / lmax)"),
    ]
    for ax, x, y, value, xlabel, ylabel, title in panels:
        mesh = ax.pcolormesh(x, y, value, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"Kinematic PURL-II ({params}), tool-point position, T = {horizon:g} s, "
                 f"start {np.round(base, 2).tolist()}", fontsize=10)
    fig.tight_layout()
    out = out_dir / "purl2_agility_landscape.png"
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out


def make_figures(out_dir: Path) -> list[Path]:
    """Write the MK motion-pattern figures (cf. the paper's Figs. 2-5) and the PURL-II
    agility landscape into ``out_dir`` (created if missing); return the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [_motion_pattern_figure(number, out_dir) for number in FIGURES]
    paths.append(_landscape_figure(out_dir))
    return paths
