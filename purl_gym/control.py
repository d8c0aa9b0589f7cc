"""Low-level controllers shared by the simulation and the baseline policies.

:class:`IncrementalPID` is the paper's wheel-velocity loop, eqs. (37)-(39) with the
corrected coefficients (``docs/papers/purl2.md`` §7).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from purl_gym.validation import real_array, real_number, whole_number

__all__ = ["MAX_SAMPLE_TIME", "IncrementalPID"]


MAX_SAMPLE_TIME = 1.0
"""Longest sample period ``Ts`` (s): a loop slower than once a second controls no motor of the
robot (PURL-II's runs every 4 ms)."""


class IncrementalPID:
    """Incremental (velocity-form) PID, eqs. (38)-(39), for one or many channels at once.

    ``m(k) = m(k-1) + nu0 e(k) + nu1 e(k-1) + nu2 e(k-2)`` with
    ``nu0 = Kp + KI + KD``, ``nu1 = -Kp - 2 KD``, ``nu2 = KD`` (eq. 39, the paper's printed
    ``2 KD`` corrected), where ``KI = Ki Ts`` and ``KD = Kd / Ts`` are the discrete gains of the
    continuous ``Kp, Ki, Kd`` of eq. (37). The output is clamped to ``[-limit, limit]``; the
    incremental form then needs no separate anti-windup.

    Parameters
    ----------
    kp, ki, kd
        Continuous-time gains of eq. (37) (``Kp = K``, ``Ki = K / Ti``, ``Kd = K Td``).
    sample_time
        Sample period ``Ts`` (s).
    limit
        Output clamp (scalar or one value per channel); ``inf`` for none.
    channels
        Number of independent loops evaluated together.
    """

    def __init__(
        self,
        kp: float,
        ki: float,
        kd: float,
        sample_time: float,
        limit: float | np.ndarray = np.inf,
        channels: int = 1,
    ) -> None:
        kp, ki, kd = (real_number(v, name) for v, name in ((kp, "kp"), (ki, "ki"), (kd, "kd")))
        sample_time = real_number(sample_time, "sample_time", 0.0, MAX_SAMPLE_TIME,
                                  "s, a control period", open_low=True)
        channels = whole_number(channels, "channels", 1)
        if np.any(real_array(limit, "limit", finite=False) < 0):
            raise ValueError(f"limit must be >= 0 (inf: no clamp), got {limit!r}")
        k_i, k_d = ki * sample_time, kd / sample_time
        self.nu = np.array([kp + k_i + k_d, -kp - 2 * k_d, k_d])  # eq. (39)
        self.limit = np.broadcast_to(np.asarray(limit, float), (channels,)).copy()
        self.channels = channels
        self.reset()

    def reset(self) -> None:
        """Zero the output and the error history."""
        self.output = np.zeros(self.channels)
        self._e1 = np.zeros(self.channels)
        self._e2 = np.zeros(self.channels)

    def __call__(self, error: np.ndarray | float) -> np.ndarray:
        """Advance one sample with the current error ``e(k)``; return the clamped output ``m(k)``."""
        e = np.broadcast_to(np.asarray(error, float), (self.channels,))
        delta = self.nu[0] * e + self.nu[1] * self._e1 + self.nu[2] * self._e2  # eq. (39)
        self.output = np.clip(self.output + delta, -self.limit, self.limit)
        self._e2, self._e1 = self._e1, e.copy()
        return self.output.copy()

    def run(self, targets: Sequence[float], measure: Callable[[], Sequence[float]],
            actuate: Callable[[list[float]], None], samples: int) -> None:
        """Close the loop for ``samples`` periods around a plant driven by callables.

        Each period reads the plant with ``measure()``, forms ``e(k) = targets - measure()``,
        advances the controller exactly as :meth:`__call__` does (the same floating-point
        operations in the same order, in Python floats: the wheel loop runs this at every
        physics sub-step) and hands the clamped output ``m(k)`` to ``actuate``, which applies
        it and advances the plant by one period.
        """
        n0, n1, n2 = self.nu.tolist()
        limits = self.limit.tolist()
        m, e1, e2 = self.output.tolist(), self._e1.tolist(), self._e2.tolist()
        channels = range(self.channels)
        for _ in range(samples):
            e = [t - y for t, y in zip(targets, measure(), strict=True)]
            for i in channels:
                v, lim = m[i] + (n0 * e[i] + n1 * e1[i] + n2 * e2[i]), limits[i]  # eq. (39)
                m[i] = -lim if v < -lim else lim if v > lim else v
            e2, e1 = e1, e
            actuate(m)
        self.output, self._e1, self._e2 = np.array(m), np.array(e1), np.array(e2)
