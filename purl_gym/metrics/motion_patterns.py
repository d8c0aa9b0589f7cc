"""The MK robot's motion-pattern problem of the measures paper (section 4.1.1-4.1.2).

Maximise the compliance or admittance mobility ``m = sqrt(det D)`` of the MK robot
(:mod:`purl_gym.metrics.mk`) over the box of band-limited torques (42): the optima the paper
prints in its Tables 1-4 (:data:`PAPER_TABLES`) and the search that finds them
(:func:`maximise_mobility`).
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from purl_gym.metrics.band_limited import paper_box
from purl_gym.metrics.endogenous import EndogenousMeasures
from purl_gym.metrics.mk import MKParameters, mk_measures, mk_steps

__all__ = [
    "PAPER_TABLES",
    "TABLE_PROBLEMS",
    "MotionPattern",
    "PaperOptimum",
    "maximise_mobility",
    "symmetry_images",
]

TABLE_PROBLEMS: dict[int, tuple[str, int]] = {
    1: ("compliance", 0),
    2: ("compliance", 1),
    3: ("admittance", 0),
    4: ("admittance", 1),
}
"""Table number -> (measure, harmonics k): X = R^2 for k = 0, R^6 for k = 1."""


@dataclass(frozen=True)
class PaperOptimum:
    """One optimum printed in the paper's Tables 1-4 (one representative of its +- set)."""

    table: int
    horizon: float
    coefficients: tuple[float, ...]
    value: float

    @property
    def kind(self) -> str:
        """``"compliance"`` or ``"admittance"``."""
        return TABLE_PROBLEMS[self.table][0]

    @property
    def harmonics(self) -> int:
        """``k`` of the band-limited controls."""
        return TABLE_PROBLEMS[self.table][1]


PAPER_TABLES: tuple[PaperOptimum, ...] = (
    PaperOptimum(1, 3.0, (0.5, 0.5), 0.0112),
    PaperOptimum(1, 7.0, (0.4432, 0.5), 40.7099),
    PaperOptimum(1, 12.0, (0.4824, 0.5), 6.6540e4),
    PaperOptimum(1, 22.0, (0.4973, 0.5), 1.8854e8),
    PaperOptimum(2, 3.0, (0.5, 0.25, 0.25, 0.5, 0.25, 0.25), 0.0306),
    PaperOptimum(2, 7.0, (0.4589, 0.1802, 0.25, 0.5, 0.25, 0.25), 168.5453),
    PaperOptimum(3, 3.0, (0.5, 0.5), 0.7098),
    PaperOptimum(3, 7.0, (0.5, 0.5), 47.5042),
    PaperOptimum(3, 12.0, (0.4822, 0.5), 103.7116),
    PaperOptimum(3, 22.0, (0.4355, 0.5), 2.8158e8),
    PaperOptimum(4, 3.0, (0.5, -0.25, 0.25, 0.5, -0.25, 0.25), 1.8897),
    PaperOptimum(4, 7.0, (-0.5, 0.25, -0.25, -0.5, 0.25, -0.25), 137.3991),
    PaperOptimum(4, 12.0, (0.5, -0.25, -0.25, -0.5, 0.2496, 0.25), 2.0094e8),
)
"""The optima of the paper's Tables 1-4 as printed (mobility ``m = sqrt(det D)``)."""


RESOLVED_STEP_ERROR = 1e-4
"""Largest relative change of the optimum's mobility under a halved step accepted as resolved."""
MAX_REFINEMENT = 4
"""The optimum's step is halved at most until it is ``mk_steps`` / 4."""
MIN_IMPROVEMENT = 1e-7
"""Smallest gain of ``log det D`` the pattern search accepts as a move (a relative change of
5e-8 in the mobility, below the integration error of about 1e-6): smaller gains count as
failures, so the search ends."""


def symmetry_images(coefficients: np.ndarray, harmonics: int) -> np.ndarray:
    """``c``, ``-c`` and both with the wheels swapped: configurations of equal mobility.

    Reversing the torques mirrors the motion (``alpha -> -alpha``) and swapping the wheels
    mirrors it about the heading; both leave ``det D`` unchanged. Shape ``(4, 2 (2k + 1))``.
    """
    c = np.asarray(coefficients, dtype=float)
    width = 2 * harmonics + 1
    swapped = np.concatenate([c[width:], c[:width]])
    return np.stack([c, -c, swapped, -swapped])


@dataclass(frozen=True)
class MotionPattern:
    """A mobility-optimal configuration found by :func:`maximise_mobility`.

    Attributes
    ----------
    coefficients
        The optimal coefficient vector.
    value
        Its mobility ``sqrt(det D)``.
    log_det
        ``log det D``, the objective.
    reliable
        The measures' reliability flag at the optimum.
    step_error
        Relative change of ``value`` when the integration step is halved.
    evaluations
        Number of configurations evaluated.
    converged
        Whether the last pattern search reached ``tolerance`` within ``max_iterations``.
    step
        The integration step of the reported value (s); ``step_error`` above
        :data:`RESOLVED_STEP_ERROR` means it is unresolved even at the finest step tried.
    """

    coefficients: np.ndarray
    value: float
    log_det: float
    reliable: bool
    step_error: float
    evaluations: int
    converged: bool
    step: float

    @property
    def resolved(self) -> bool:
        """Whether halving the step changes the value by at most :data:`RESOLVED_STEP_ERROR`."""
        return self.step_error <= RESOLVED_STEP_ERROR


def _pattern_search(
    objective: Callable[[np.ndarray], np.ndarray],
    x: np.ndarray,
    fx: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    initial: np.ndarray,
    directions: np.ndarray,
    tolerance: float,
    max_iterations: int,
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Batched pattern search of ``objective`` from the starts ``x`` (values ``fx``) in a box.

    Every start tries every direction at its step and at half of it in one batch (small batches
    cost little more than one configuration) and moves to the best gain of at least
    :data:`MIN_IMPROVEMENT`, doubling the step if the full step found it and halving it if the
    half step did; on failure the step is quartered. Returns the points, their values and
    whether every step fell below ``tolerance`` within ``max_iterations``.
    """
    x, fx = x.copy(), fx.copy()
    step = np.tile(initial, (len(x), 1))
    scales = np.array([1.0, 0.5])
    for _ in range(max_iterations):
        if np.max(step) <= tolerance:
            break
        trial = x[:, None, None, :] + scales[:, None, None] * step[:, None, None, :] * directions
        trial = np.clip(trial, low, high).reshape(len(x), -1, low.size)
        ft = objective(trial.reshape(-1, low.size)).reshape(len(x), -1)
        best = np.argmax(ft, axis=1)
        improved = ft[np.arange(len(x)), best] > fx + MIN_IMPROVEMENT
        x[improved] = trial[improved, best[improved]]
        fx[improved] = ft[improved, best[improved]]
        at_half = best >= len(directions)
        step[improved & ~at_half] = np.minimum(2 * step[improved & ~at_half], (high - low) / 2)
        step[improved & at_half] /= 2
        step[~improved] /= 4
    return x, fx, bool(np.max(step) <= tolerance)


def maximise_mobility(
    kind: str,
    harmonics: int,
    horizon: float,
    *,
    forward: bool = False,
    grid: int = 21,
    samples: int = 256,
    starts: int = 3,
    tolerance: float = 5e-5,
    max_iterations: int = 60,
    seed: int = 0,
    params: MKParameters | None = None,
    omega: float | None = None,
    batch: int = 512,
    progress: Callable[[int], object] | None = None,
) -> MotionPattern:
    """Maximise the MK robot's compliance or admittance mobility over the paper's box.

    ``log det D`` is maximised over ``|c_i0| <= 0.5``, ``|c_ij| <= 0.25`` (``c10, c20 >= 0``
    with ``forward=True``, the paper's forward-driving branch): a global stage (a
    ``grid x grid`` lattice for k = 0; the 64 corners and ``samples`` seeded uniform draws for
    k = 1), then a batched pattern search (:func:`_pattern_search`; the 3x3 stencil for k = 0,
    the coordinate directions for k = 1) from the ``starts`` best distinct candidates down to
    ``tolerance``. Where halving the integration step changes the optimum's value by more than
    :data:`RESOLVED_STEP_ERROR`, the starts are re-ranked and searched again at the halved step
    (at most down to a quarter of :func:`mk_steps`'s step), so that the search does not climb
    integration error.

    Parameters
    ----------
    kind, harmonics, horizon
        The problem: measure, ``k`` and ``T``.
    forward
        Restrict to the forward branch.
    grid, samples, starts, tolerance, max_iterations, seed
        Global stage and local search settings; the starts are distinct modulo the symmetries
        of :func:`symmetry_images`.
    params, omega
        Model constants and fundamental frequency, as in :func:`mk_measures`.
    batch
        Configurations integrated together.
    progress
        Called with the number of configurations after each batch (a progress bar's update).
    """
    if harmonics not in (0, 1):
        raise ValueError(f"the paper's tables use k = 0 or 1 harmonics, got {harmonics}")
    if grid < 2 or starts < 1 or samples < 0 or not tolerance > 0 or max_iterations < 1:
        raise ValueError("need grid >= 2, starts >= 1, samples >= 0, tolerance > 0 and "
                         "max_iterations >= 1")
    low, high = paper_box(2, harmonics)
    width = 2 * harmonics + 1
    if forward:
        low[[0, width]] = 0.0
    objective = _LogDetObjective(kind, horizon, params, omega, batch, progress)
    steps = mk_steps(horizon)
    candidates = _global_candidates(low, high, harmonics, grid, samples, seed)
    scores = objective(candidates, steps)
    chosen = _distinct_starts(candidates, scores, harmonics, low, high, starts)
    if harmonics == 0:  # the 3x3 stencil
        directions = np.array([d for d in itertools.product((-1, 0, 1), repeat=2) if any(d)])
    else:
        directions = np.concatenate([np.eye(low.size), -np.eye(low.size)])
    initial = (high - low) / (grid - 1 if harmonics == 0 else 4)
    search = functools.partial(_pattern_search, low=low, high=high, directions=directions,
                               tolerance=tolerance, max_iterations=max_iterations)
    x, fx, converged = search(functools.partial(objective, steps=steps), candidates[chosen],
                              scores[chosen], initial=initial)
    while True:
        # Resolve the optimum: where halving the step changes the value by more than
        # RESOLVED_STEP_ERROR, re-rank the starts and search again at the halved step.
        c = x[int(np.argmax(fx))]
        coarse, step_error = objective.step_error(c, steps)
        if step_error <= RESOLVED_STEP_ERROR or steps >= MAX_REFINEMENT * mk_steps(horizon):
            break
        steps *= 2
        x, fx, converged = search(functools.partial(objective, steps=steps), x,
                                  objective(x, steps), initial=initial / 8)
    return MotionPattern(c, float(coarse.mobility), float(coarse.log_det), bool(coarse.reliable),
                         step_error, objective.count, converged, horizon / steps)


class _LogDetObjective:
    """``log det D`` of the MK robot's configurations in batches, ``-inf`` where unreliable;
    counts the configurations it integrates (:attr:`count`)."""

    def __init__(self, kind: str, horizon: float, params: MKParameters | None,
                 omega: float | None, batch: int, progress: Callable[[int], object] | None
                 ) -> None:
        self.kind, self.horizon, self.params, self.omega = kind, horizon, params, omega
        self.batch, self.progress, self.count = batch, progress, 0

    def measures(self, c: np.ndarray, steps: int) -> EndogenousMeasures:
        """The measures of the configurations ``c`` with ``steps`` integration steps."""
        return mk_measures(c, self.kind, self.horizon, params=self.params, omega=self.omega,
                           steps=steps)

    def __call__(self, c: np.ndarray, steps: int) -> np.ndarray:
        out = []
        for start in range(0, len(c), self.batch):
            meas = self.measures(c[start:start + self.batch], steps)
            out.append(np.where(meas.reliable, meas.log_det, -np.inf))
            self.count += len(c[start:start + self.batch])
            if self.progress is not None:
                self.progress(len(c[start:start + self.batch]))
        return np.concatenate(out)

    def step_error(self, c: np.ndarray, steps: int) -> tuple[EndogenousMeasures, float]:
        """The measures of ``c`` at ``steps`` and the relative change of the mobility when the
        step is halved."""
        coarse, fine = (self.measures(c, n) for n in (steps, 2 * steps))
        self.count += 2
        error = abs(float(fine.mobility) - float(coarse.mobility)) / max(
            float(fine.mobility), np.finfo(float).tiny)
        return coarse, error


def _global_candidates(low: np.ndarray, high: np.ndarray, harmonics: int, grid: int,
                       samples: int, seed: int) -> np.ndarray:
    """The global stage: a ``grid x grid`` lattice for k = 0; the box's corners and
    ``samples`` seeded uniform draws for k = 1."""
    if harmonics == 0:
        axes = [np.linspace(lo, hi, grid) for lo, hi in zip(low, high, strict=True)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, low.size)
    corners = np.array(list(itertools.product(*zip(low, high, strict=True))))
    draws = np.random.default_rng(seed).uniform(low, high, size=(samples, low.size))
    return np.concatenate([corners, draws])


def _distinct_starts(candidates: np.ndarray, scores: np.ndarray, harmonics: int,
                     low: np.ndarray, high: np.ndarray, starts: int) -> list[int]:
    """Indices of the ``starts`` best candidates that are neither neighbours (within a tenth
    of the box per coordinate) nor images under :func:`symmetry_images` of a better one."""
    chosen: list[int] = []
    for i in np.argsort(-scores):
        images = symmetry_images(candidates[i], harmonics)
        if all(np.min(np.max(np.abs(images - candidates[j]) / (high - low), axis=1)) > 0.1
               for j in chosen):
            chosen.append(int(i))
        if len(chosen) == starts:
            break
    return chosen
