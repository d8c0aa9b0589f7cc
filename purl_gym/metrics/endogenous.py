"""Endogenous performance measures of control-affine systems (measures paper, sections 1-4).

For ``z' = f(z) + g(z) u``, ``y = h(z)`` and a control ``u(.)`` on ``[0, T]`` (the endogenous
configuration), linearise along the trajectory (eq. 8): ``xi' = A(t) xi + B(t) du``. Then

* the mobility matrix (state Gramian, eq. 23) ``M_T = int_0^T Phi(T,t) B R^-1 B^T Phi(T,t)^T dt``,
  the solution at ``T`` of ``W' = A W + W A^T + B R^-1 B^T``, ``W(0) = 0``;
* the dexterity matrix (output Gramian, eqs. 22, 28) ``D_T = C_T M_T C_T^T`` with
  ``C_T = dh/dz(z(T))``;
* from the eigenvalues ``lambda_i`` of ``D_T`` the measures of section 3: the agility ellipsoid
  ``{eta : eta^T D^-1 eta = 1}`` (29) with half-axes ``sqrt(lambda_i)``, the agility
  ``sqrt(det D)`` (31), the mobility (33), the condition number
  ``kappa = sqrt(lambda_min / lambda_max)`` (35) and the distortion ``tr D`` (37); their global
  versions (32, 34, 36, 38) are seeded Monte Carlo averages over a box of band-limited controls.

Controls are band-limited (eq. 42), :class:`~purl_gym.metrics.band_limited.BandLimitedControl`;
the trajectory, the Gramians and the coefficient sensitivity come from
:mod:`purl_gym.metrics.variational` (a Runge-Kutta pass, or quadrature for kinematic systems).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.systems import ControlAffineSystem
from purl_gym.metrics.variational import spd_weight, variational

__all__ = [
    "Dexterity",
    "EndogenousMeasures",
    "GlobalMeasure",
    "dexterity",
    "endogenous_measures",
    "global_measures",
    "measures_from_dexterity",
]

RELIABLE_RATIO = 1e-12
"""Smallest ``lambda_min / lambda_max`` of D resolved in double precision; below it the small
half-axes are round-off, and the measures are flagged unreliable."""
RELIABLE_GRAMIAN = 1e20
"""Largest entry of ``M_T`` trusted: beyond it the transition matrix has grown so much that
the Gramian's small directions are lost (the MK robot spinning at T >= 12)."""


@dataclass(frozen=True)
class Dexterity:
    """The Gramians of one configuration (or a batch).

    Attributes
    ----------
    final_state
        ``z(T)``, shape ``(..., n)``.
    mobility_matrix
        ``M_T`` of eq. (23), shape ``(..., n, n)``.
    output_jacobian
        ``C_T`` (premultiplied by ``L^T`` when a task-space weight ``Q = L L^T`` is given),
        shape ``(..., r, n)``.
    dexterity_matrix
        ``D_T = C_T M_T C_T^T`` (eq. 22; eq. 28 with a velocity output), weighted by the
        task-space metric ``Q`` as ``L^T D_T L`` with ``Q = L L^T``; shape ``(..., r, r)``.
        Symmetric up to round-off (``eigh`` reads its lower triangle).
    platform_dexterity
        The platform's own dexterity matrix: only the platform's controls vary (the arm's are
        held) and only the outputs the platform owns are kept; shape ``(..., r_p, r_p)``.
    """

    final_state: np.ndarray
    mobility_matrix: np.ndarray
    output_jacobian: np.ndarray
    dexterity_matrix: np.ndarray
    platform_dexterity: np.ndarray


def dexterity(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    input_weight: object | None = None,
    output_weight: object | None = None,
    method: str = "auto",
    steps: int | None = None,
) -> Dexterity:
    """Mobility and dexterity matrices of ``system`` at the configuration ``control``.

    Parameters
    ----------
    system
        The control-affine system.
    control
        Band-limited controls, possibly a batch.
    z0
        Initial state; the system's :meth:`~ControlAffineSystem.initial_state` when None.
    input_weight
        ``R`` of the configuration-space metric (12), an ``(m, m)`` SPD matrix; identity when
        None.
    output_weight
        ``Q`` of the task-space metric, an ``(r, r)`` SPD matrix; identity when None.
    method
        One of :data:`METHODS`.
    steps
        Runge-Kutta steps or quadrature panels; from the default step size when None.

    Raises
    ------
    ValueError
        On mismatched shapes, non-finite values, non-SPD weights or an unknown method.
    """
    q = spd_weight(output_weight, system.output_dim, "output_weight Q")
    z_end, grams, _ = variational(system, control, z0, input_weight=input_weight,
                                   platform=True, sensitivity=False, method=method, steps=steps)
    c = system.output_jacobian(z_end)
    if q is not None:
        c = np.swapaxes(np.linalg.cholesky(q), -1, -2) @ c
    d = c @ grams[0] @ np.swapaxes(c, -1, -2)
    if len(grams) == 1 and len(system.platform_outputs) == system.output_dim:
        return Dexterity(z_end, grams[0], c, d, d)
    c_p = c[..., list(system.platform_outputs), :]
    return Dexterity(z_end, grams[0], c, d, c_p @ grams[-1] @ np.swapaxes(c_p, -1, -2))


@dataclass(frozen=True)
class EndogenousMeasures:
    """Local endogenous measures of section 3 (arrays carry the batch shape).

    The eigen-decomposition is done once; every measure is derived from it on access.

    Attributes
    ----------
    dexterity_matrix
        ``D_T``, shape ``(..., r, r)``.
    eigenvalues
        Eigenvalues of ``D_T`` in ascending order, as computed (a tiny negative one is
        round-off; the measures use them clipped at 0).
    directions
        Unit eigenvectors, the directions of the ellipsoid's half-axes, as columns.
    platform_dexterity
        The platform's own dexterity matrix (``D_T`` itself for a platform with no arm).
    mobility_matrix
        ``M_T``, or None when only ``D_T`` is known.
    """

    dexterity_matrix: np.ndarray
    eigenvalues: np.ndarray
    directions: np.ndarray
    platform_dexterity: np.ndarray
    mobility_matrix: np.ndarray | None = None

    @property
    def _lam(self) -> np.ndarray:
        return np.maximum(self.eigenvalues, 0.0)

    @property
    def axes(self) -> np.ndarray:
        """Half-axes ``sqrt(lambda_i)`` of the agility ellipsoid (29), ascending."""
        return np.sqrt(self._lam)

    @property
    def agility(self) -> np.ndarray:
        """``sqrt(det D_T)`` (31)."""
        return np.sqrt(np.prod(self._lam, axis=-1))

    @property
    def log_det(self) -> np.ndarray:
        """``log det D_T`` (``-inf`` when singular), the objective for optimisation: the values
        span tens of orders of magnitude."""
        lam = self._lam
        return np.sum(np.log(lam, out=np.full_like(lam, -np.inf), where=lam > 0), axis=-1)

    @property
    def kappa(self) -> np.ndarray:
        """Condition number ``sqrt(lambda_min / lambda_max)`` in [0, 1] (35): 1 isotropic,
        0 singular."""
        lam = self._lam
        return np.sqrt(lam[..., 0] / np.maximum(lam[..., -1], np.finfo(float).tiny))

    @property
    def condition_number(self) -> np.ndarray:
        """The paper's condition number (35), :attr:`kappa`."""
        return self.kappa

    @property
    def cond2(self) -> np.ndarray:
        """The classical 2-norm condition number ``sqrt(lambda_max / lambda_min)`` of the
        endogenous Jacobian, ``1 / kappa`` (inf when singular)."""
        kappa = self.kappa
        return np.where(kappa > 0, 1 / np.maximum(kappa, np.finfo(float).tiny), np.inf)

    @property
    def distortion(self) -> np.ndarray:
        """``tr D_T`` (37)."""
        return np.trace(self.dexterity_matrix, axis1=-2, axis2=-1)

    @property
    def mobility(self) -> np.ndarray:
        """``sqrt(det)`` of the platform's own dexterity matrix (33); the agility for a
        platform with no arm (the MK robot)."""
        if self.platform_dexterity is self.dexterity_matrix:
            return self.agility
        return np.sqrt(np.maximum(np.linalg.det(self.platform_dexterity), 0.0))

    @property
    def reliable(self) -> np.ndarray:
        """False where double precision cannot resolve ``D_T``: ``lambda_min / lambda_max``
        below :data:`RELIABLE_RATIO` (a negative eigenvalue, the mark of an integration error,
        included) or an entry of ``M_T`` above :data:`RELIABLE_GRAMIAN`."""
        lam = self.eigenvalues
        ok = lam[..., 0] >= RELIABLE_RATIO * np.maximum(lam[..., -1], np.finfo(float).tiny)
        if self.mobility_matrix is not None:
            ok &= np.max(np.abs(self.mobility_matrix), axis=(-1, -2)) <= RELIABLE_GRAMIAN
        return ok

    def as_dict(self) -> dict[str, object]:
        """Plain values (lists and floats) for JSON output."""
        out: dict[str, object] = {}
        for key in ("agility", "mobility", "condition_number", "kappa", "cond2", "distortion",
                    "log_det", "reliable", "dexterity_matrix", "eigenvalues", "axes",
                    "directions"):
            value = np.asarray(getattr(self, key))
            out[key] = value.tolist() if value.ndim else value.item()
        return out


def measures_from_dexterity(
    dexterity_matrix: np.ndarray,
    platform_dexterity: np.ndarray | None = None,
    mobility_matrix: np.ndarray | None = None,
) -> EndogenousMeasures:
    """Measures (29)-(37) from a dexterity matrix ``D`` of shape ``(..., r, r)``.

    ``platform_dexterity`` gives the mobility (``D`` itself when None); ``mobility_matrix``
    (``M_T``) only enters the reliability flag.
    """
    d = np.asarray(dexterity_matrix, dtype=float)
    if d.ndim < 2 or d.shape[-1] != d.shape[-2] or not np.all(np.isfinite(d)):
        raise ValueError(f"dexterity matrix must be finite with shape (..., r, r), got {d.shape}")
    lam, vec = np.linalg.eigh(d)
    platform = d if platform_dexterity is None else np.asarray(platform_dexterity, dtype=float)
    return EndogenousMeasures(d, lam, vec, platform, mobility_matrix)


def endogenous_measures(
    system: ControlAffineSystem,
    control: BandLimitedControl,
    z0: object | None = None,
    *,
    input_weight: object | None = None,
    output_weight: object | None = None,
    method: str = "auto",
    steps: int | None = None,
) -> EndogenousMeasures:
    """Local endogenous measures of ``system`` at ``control``; see :func:`dexterity`."""
    dex = dexterity(system, control, z0, input_weight=input_weight, output_weight=output_weight,
                    method=method, steps=steps)
    return measures_from_dexterity(dex.dexterity_matrix, dex.platform_dexterity,
                                   dex.mobility_matrix)


@dataclass(frozen=True)
class GlobalMeasure:
    """A global measure (32, 34, 36, 38): the mean of a local one over a region.

    Attributes
    ----------
    mean
        Monte Carlo estimate of ``(1 / vol X) int_X mu(c) dc``.
    standard_error
        Its standard error, ``std / sqrt(samples)``.
    samples
        Number of configurations drawn.
    """

    mean: float
    standard_error: float
    samples: int


GLOBAL_MEASURES = ("agility", "mobility", "kappa", "distortion")


def global_measures(
    system: ControlAffineSystem,
    horizon: float,
    low: object,
    high: object,
    *,
    samples: int = 256,
    seed: int = 0,
    z0: object | None = None,
    omega: float | None = None,
    batch: int = 256,
    method: str = "auto",
    steps: int | None = None,
    progress: bool = False,
) -> dict[str, GlobalMeasure]:
    """Global agility, mobility, condition number and distortion over a box of coefficients.

    Configurations are drawn uniformly from ``[low, high]`` (coefficient vectors of length
    ``m (2k + 1)``, e.g. :func:`paper_box`) with ``numpy.random.default_rng(seed)`` and
    evaluated in batches of ``batch``.

    Returns
    -------
    dict
        ``{"agility", "mobility", "kappa", "distortion"}`` -> :class:`GlobalMeasure`.
    """
    low, high = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    if low.ndim != 1 or low.shape != high.shape or not np.all(np.isfinite(low + high)) \
            or np.any(low > high):
        raise ValueError("low and high must be finite vectors of equal length with low <= high")
    if samples < 2 or batch < 1:
        raise ValueError(f"need samples >= 2 and batch >= 1, got {samples}, {batch}")
    draws = np.random.default_rng(seed).uniform(low, high, size=(samples, low.size))
    values: dict[str, list[np.ndarray]] = {k: [] for k in GLOBAL_MEASURES}
    starts = range(0, samples, batch)
    if progress:
        from tqdm import tqdm

        starts = tqdm(starts, desc="global measures", unit="batch")
    for start in starts:
        control = BandLimitedControl.from_vector(draws[start:start + batch], system.input_dim,
                                                 horizon, omega)
        local = endogenous_measures(system, control, z0, method=method, steps=steps)
        for key in GLOBAL_MEASURES:
            values[key].append(getattr(local, key))
    out = {}
    for key, chunks in values.items():
        v = np.concatenate(chunks)
        out[key] = GlobalMeasure(float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)),
                                 int(v.size))
    return out
