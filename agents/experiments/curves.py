"""Learning curves: success rate against environment steps and against wall time, from runs.

A run directory of :func:`purl_gym_agents.learning.train.train` holds its periodic evaluations
(``eval/evaluations.npz``, stable-baselines3's ``EvalCallback``) and the wall time of each
(``eval/wall_time.csv``, written by :class:`~purl_gym_agents.learning.callbacks.RunEvaluation`; for
runs without it, the wall times of the ``eval/success_rate`` TensorBoard scalars). Seeds of one
env are drawn as a band (their minimum to maximum) around the median.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from purl_gym.files import atomic_path
from purl_gym_agents.common.run_directory import (
    CONFIG_FILE,
    EVALUATIONS_FILE,
    TENSORBOARD_DIR,
    WALL_TIME_FILE,
    read_config,
)

__all__ = ["LearningCurve", "first_reaching", "load_curve", "plot_learning_curves"]


@dataclass(frozen=True)
class LearningCurve:
    """One run's evaluations: steps, success rate, wall time (s; NaN where unknown)."""

    run: Path
    env_id: str
    timesteps: np.ndarray
    success: np.ndarray
    wall_time_s: np.ndarray


def _wall_times(run: Path, timesteps: np.ndarray) -> np.ndarray:
    table = run / WALL_TIME_FILE
    if table.is_file():
        with table.open() as f:
            rows = {int(r["timesteps"]): float(r["wall_time_s"]) for r in csv.DictReader(f)}
    else:
        rows = _tensorboard_wall_times(run)
    return np.array([rows.get(int(t), np.nan) for t in timesteps])


def _tensorboard_wall_times(run: Path) -> dict[int, float]:
    files = sorted((run / TENSORBOARD_DIR).glob("*/events.out.tfevents.*"))
    if not files:
        return {}
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(files[0]))
    events.Reload()
    if "eval/success_rate" not in events.Tags()["scalars"]:
        return {}
    start = events.FirstEventTimestamp()
    return {e.step: e.wall_time - start for e in events.Scalars("eval/success_rate")}


def load_curve(run: str | Path) -> LearningCurve:
    """The learning curve of one run directory.

    Raises
    ------
    FileNotFoundError
        If the directory has no ``config.yml`` or no ``eval/evaluations.npz``.
    """
    run = Path(run)
    config, evaluations = run / CONFIG_FILE, run / EVALUATIONS_FILE
    for path in (config, evaluations):
        if not path.is_file():
            raise FileNotFoundError(f"{run} is not a training run with evaluations: no {path.name}")
    data = np.load(evaluations)
    if "successes" not in data:
        raise ValueError(f"{evaluations} holds no success flags (an env without is_success?)")
    timesteps = data["timesteps"]
    env_id = read_config(config)["env_id"]
    return LearningCurve(run, env_id, timesteps, data["successes"].mean(axis=1),
                         _wall_times(run, timesteps))


def first_reaching(curve: LearningCurve, threshold: float) -> tuple[int, float] | None:
    """Environment steps and wall time (s; NaN where unknown) of the run's first evaluation
    with a success rate of at least ``threshold``; ``None`` if none reached it."""
    hits = np.flatnonzero(curve.success >= threshold)
    if not len(hits):
        return None
    return int(curve.timesteps[hits[0]]), float(curve.wall_time_s[hits[0]])


def _band(ax, curves: Sequence[LearningCurve], x_of, label: str) -> None:
    """Median and min-max band of the seeds' success on a common grid of ``x``."""
    xs = [x_of(c) for c in curves]
    ok = [np.isfinite(x) for x in xs]
    if not all(m.any() for m in ok):
        ax.text(0.5, 0.5, "no wall times recorded", ha="center", transform=ax.transAxes)
        return
    grid = np.unique(np.concatenate([x[m] for x, m in zip(xs, ok, strict=True)]))
    grid = grid[grid <= min(x[m].max() for x, m in zip(xs, ok, strict=True))]
    ys = np.array([np.interp(grid, x[m], c.success[m]) for c, x, m in zip(curves, xs, ok, strict=True)])
    ax.fill_between(grid, ys.min(0), ys.max(0), alpha=0.25, label=f"{label}, min-max")
    ax.plot(grid, np.median(ys, axis=0), lw=2, label=f"{label}, median")
    ax.legend(loc="lower right", fontsize=8)


def plot_learning_curves(curves: Sequence[LearningCurve], out_dir: str | Path,
                         label: str = "seeds", reference: Sequence[LearningCurve] = (),
                         reference_label: str = "reference") -> dict[str, Path]:
    """One PNG per env: success against env steps (left) and wall time (right); the
    ``reference`` runs of the same env, if any, as a second band beside them.

    Returns ``{env_id: path}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = {}
    for env_id in sorted({c.env_id for c in [*curves, *reference]}):
        fig, (steps_ax, wall_ax) = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
        for runs, name in ((curves, label), (reference, reference_label)):
            group = [c for c in runs if c.env_id == env_id]
            if group:
                _band(steps_ax, group, lambda c: c.timesteps.astype(float), f"{len(group)} {name}")
                _band(wall_ax, group, lambda c: c.wall_time_s / 60.0, f"{len(group)} {name}")
        steps_ax.set(xlabel="environment steps", ylabel="success rate (evaluations)",
                     ylim=(-0.02, 1.02), title=env_id)
        wall_ax.set(xlabel="wall time (min)", title=f"{env_id}, against wall time")
        for ax in (steps_ax, wall_ax):
            ax.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"learning_curves_{env_id}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100)
        plt.close(fig)
        written[env_id] = path
    return written
