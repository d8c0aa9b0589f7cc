"""Band-limited controls, eq. (42) of the measures paper: the endogenous configurations.

A configuration is the coefficient vector of a truncated Fourier series per input on
``[0, T]`` (:class:`BandLimitedControl`); the paper's Tables 1-4 search the box
:func:`paper_box`. :mod:`purl_gym.metrics.variational` integrates a system under them and
:mod:`purl_gym.metrics.endogenous` measures it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from purl_gym.validation import real_array, real_number, whole_number

__all__ = ["BandLimitedControl", "paper_box"]


@dataclass(frozen=True)
class BandLimitedControl:
    """Band-limited controls, eq. (42): truncated Fourier series on ``[0, T]``.

    ``u_i(t) = c_i0 + sum_{j=1..k} (c_{i,2j-1} sin(j w t) + c_{i,2j} cos(j w t))``,
    ``w = 2 pi / T`` by default.

    Attributes
    ----------
    coefficients
        Shape ``(..., m, 2k + 1)``: a batch of configurations, ``m`` inputs, ``k`` harmonics.
    horizon
        ``T`` (s).
    omega
        Fundamental frequency ``w`` (rad/s).
    """

    coefficients: np.ndarray
    horizon: float
    omega: float

    def __post_init__(self) -> None:
        c = real_array(self.coefficients, "coefficients")
        if c.ndim < 2 or c.shape[-1] % 2 != 1:
            raise ValueError("coefficients must have shape (..., m, 2k+1), got shape "
                             f"{c.shape}")
        object.__setattr__(self, "horizon", real_number(self.horizon, "horizon T", 0.0,
                                                        why="s", open_low=True))
        object.__setattr__(self, "omega", real_number(self.omega, "omega", why="rad/s"))
        object.__setattr__(self, "coefficients", c)

    @classmethod
    def from_vector(
        cls,
        vector: object,
        n_inputs: int,
        horizon: float,
        omega: float | None = None,
    ) -> BandLimitedControl:
        """Controls from coefficient vectors ``(c10, c11, c12, ..., c20, c21, ...)``.

        Parameters
        ----------
        vector
            Shape ``(..., m (2k + 1))``; ``k`` follows from the length.
        n_inputs
            ``m``.
        horizon
            ``T`` (s).
        omega
            Fundamental frequency; ``2 pi / T`` when ``None``.

        Raises
        ------
        ValueError
            If the length is not a multiple ``m (2k + 1)`` or an entry is not finite.
        """
        c = real_array(vector, "coefficient vector")
        n_inputs = whole_number(n_inputs, "n_inputs", 1)
        if c.ndim == 0 or c.shape[-1] % n_inputs or (c.shape[-1] // n_inputs) % 2 != 1:
            raise ValueError(f"coefficient vector of {n_inputs} inputs must have length "
                             f"{n_inputs} (2k+1), got shape {c.shape}")
        width = c.shape[-1] // n_inputs
        horizon = real_number(horizon, "horizon T", 0.0, why="s", open_low=True)
        return cls(c.reshape(*c.shape[:-1], n_inputs, width), horizon,
                   2 * math.pi / horizon if omega is None else omega)

    @classmethod
    def constant(cls, u: object, horizon: float) -> BandLimitedControl:
        """Constant controls ``u`` (k = 0), shape ``(..., m)``."""
        u = real_array(u, "constant control")
        if u.ndim == 0:
            raise ValueError("constant control must have shape (..., m)")
        return cls.from_vector(u, u.shape[-1], horizon)

    @property
    def n_inputs(self) -> int:
        """Number of inputs ``m``."""
        return self.coefficients.shape[-2]

    @property
    def harmonics(self) -> int:
        """Number of harmonics ``k``."""
        return self.coefficients.shape[-1] // 2

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading batch shape of the coefficients."""
        return self.coefficients.shape[:-2]

    @property
    def vector(self) -> np.ndarray:
        """Coefficient vectors ``(c10, c11, ..., c20, ...)``, shape ``(..., m (2k + 1))``."""
        return self.coefficients.reshape(*self.batch_shape, -1)

    def basis(self, t: np.ndarray | float) -> np.ndarray:
        """``(1, sin wt, cos wt, sin 2wt, cos 2wt, ...)`` at times ``t``, shape ``(*t.shape, 2k+1)``."""
        t = np.asarray(t, dtype=float)
        j = np.arange(1, self.harmonics + 1)
        phase = self.omega * t[..., None] * j
        out = np.empty((*t.shape, 2 * self.harmonics + 1))
        out[..., 0] = 1.0
        out[..., 1::2] = np.sin(phase)
        out[..., 2::2] = np.cos(phase)
        return out

    def __call__(self, t: np.ndarray | float) -> np.ndarray:
        """Control values, shape ``(..., *t.shape, m)``."""
        basis = self.basis(t)
        values = basis.reshape(-1, basis.shape[-1]) @ np.swapaxes(self.coefficients, -1, -2)
        return values.reshape(*self.batch_shape, *basis.shape[:-1], self.n_inputs)


def paper_box(n_inputs: int = 2, harmonics: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The paper's box of band-limited coefficients: ``|c_i0| <= 0.5``, ``|c_ij| <= 0.25``.

    Returns the lower and upper bounds as coefficient vectors of length ``m (2k + 1)``.
    """
    if n_inputs < 1 or harmonics < 0:
        raise ValueError(f"need n_inputs >= 1 and harmonics >= 0, got {n_inputs}, {harmonics}")
    high = np.tile(np.r_[0.5, np.full(2 * harmonics, 0.25)], n_inputs)
    return -high, high
