"""``MKMotionPattern-v0``: the MK robot's motion-pattern problem of Tables 1-4 as a bandit.

One step: the action is the band-limited torque coefficients of eq. (42) within the paper's
box, the reward the chosen mobility ``m = sqrt(det D)`` (compliance or admittance) of the MK
robot (:mod:`purl_gym.metrics.mk`), by default as ``log10 m`` because the values span tens of
orders of magnitude. Learners and optimisers can then be compared on the paper's tables:
:meth:`MKMotionPatternEnv.batch_reward` evaluates many actions at once for optimisers.

* Action: ``Box(-1, 1, (2 (2k + 1),), float32)``, scaled coefficient by coefficient to the
  box ``|c_i0| <= 0.5``, ``|c_ij| <= 0.25`` (``c = action * half_widths``), ordered
  ``(c10, c11, c12, c20, c21, c22)``.
* Observation: the problem's context ``(T / 22, k, admittance)``, constant, float32.
* ``terminated`` is always True; ``info`` holds ``coefficients``, ``mobility``, ``log_det``,
  ``reliable`` and, where the paper prints the problem, ``paper_value`` and
  ``paper_coefficients``.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from purl_gym.metrics.band_limited import paper_box
from purl_gym.metrics.mk import MAX_HORIZON, MK_OUTPUTS, MKParameters, mk_measures
from purl_gym.metrics.motion_patterns import PAPER_TABLES, TABLE_PROBLEMS
from purl_gym.validation import real_array, real_number

__all__ = ["LOG10_FLOOR", "MAX_HORIZON", "REWARDS", "MKMotionPatternEnv"]

REWARDS = ("log10", "linear")
LOG10_FLOOR = -40.0
"""``log10 m`` reward of a singular configuration (m = 0) or an unreliable one."""


def _check_arguments(horizon: Any, params: Any, omega: Any) -> None:
    """Refuse a horizon outside ``(0, MAX_HORIZON]``, params that are not
    :class:`MKParameters` and an ``omega`` that is not a positive finite number."""
    real_number(horizon, "horizon", 0.0, MAX_HORIZON, "s; MAX_HORIZON", open_low=True)
    if params is not None and not isinstance(params, MKParameters):
        raise ValueError(f"params must be None or MKParameters, got {type(params).__name__}")
    if omega is not None:
        real_number(omega, "omega", 0.0, why="rad/s", open_low=True)


class MKMotionPatternEnv(gym.Env):
    """One-step environment: choose band-limited torques, receive the MK robot's mobility.

    Parameters
    ----------
    table
        1-4: the problem of that table (Tables 1, 2 compliance; 3, 4 admittance; 1, 3 with
        k = 0, 2, 4 with k = 1). Overrides ``kind`` and ``harmonics``.
    kind
        ``"compliance"`` or ``"admittance"`` (default compliance).
    harmonics
        ``k`` = 0 (X = R^2) or 1 (X = R^6) (default 0).
    horizon
        ``T`` in seconds (default 3), at most :data:`MAX_HORIZON`.
    reward
        ``"log10"`` (default; ``log10 m``, :data:`LOG10_FLOOR` when singular or unreliable) or
        ``"linear"`` (``m``).
    params
        MK robot constants (frictionless paper values by default).
    omega
        Fundamental frequency of (42); ``2 pi / T`` when None.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    episode_steps: ClassVar[int] = 1
    """Steps of every episode: the first step ends it (``terminated`` is always True)."""

    def __init__(
        self,
        table: int | None = None,
        kind: str | None = None,
        harmonics: int | None = None,
        horizon: float = 3.0,
        reward: str = "log10",
        params: MKParameters | None = None,
        omega: float | None = None,
    ) -> None:
        super().__init__()
        if table is not None:
            if table not in TABLE_PROBLEMS:
                raise ValueError(f"table must be one of {sorted(TABLE_PROBLEMS)}, got {table!r}")
            if kind is not None or harmonics is not None:
                raise ValueError("give either table or kind and harmonics, not both")
            kind, harmonics = TABLE_PROBLEMS[table]
        kind = "compliance" if kind is None else kind
        harmonics = 0 if harmonics is None else harmonics
        if kind not in MK_OUTPUTS:
            raise ValueError(f"kind must be one of {MK_OUTPUTS}, got {kind!r}")
        if harmonics not in (0, 1):
            raise ValueError(f"harmonics must be 0 or 1 (the paper's X = R^2, R^6), got {harmonics!r}")
        _check_arguments(horizon, params, omega)
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        self.kind, self.harmonics, self.horizon = kind, harmonics, float(horizon)
        self.reward_kind, self.params, self.omega = reward, params, omega
        self.half_widths = paper_box(2, harmonics)[1]
        size = self.half_widths.size
        self.action_space = spaces.Box(-1.0, 1.0, (size,), np.float32)
        self.observation_space = spaces.Box(0.0, np.float32(1e3), (3,), np.float32)
        self._observation = np.array([self.horizon / 22.0, harmonics, kind == "admittance"],
                                     dtype=np.float32)
        self.paper = next((r for r in PAPER_TABLES if r.kind == kind and r.harmonics == harmonics
                           and math.isclose(r.horizon, self.horizon)), None)

    def coefficients(self, action: np.ndarray) -> np.ndarray:
        """Coefficient vectors of (clipped) actions, shape ``(..., 2 (2k + 1))``.

        Raises
        ------
        ValueError
            If the action has the wrong trailing size or a non-finite entry.
        """
        a = real_array(action, "action", self.half_widths.size)
        return np.clip(a, -1.0, 1.0) * self.half_widths

    def _rewards(self, coefficients: np.ndarray) -> tuple[np.ndarray, Any]:
        meas = mk_measures(coefficients, self.kind, self.horizon, params=self.params,
                           omega=self.omega)
        mobility = meas.mobility
        if self.reward_kind == "linear":
            return mobility, meas
        ok = meas.reliable & (mobility > 0)
        log10 = np.log10(np.where(ok, mobility, 1.0))
        return np.where(ok, np.maximum(log10, LOG10_FLOOR), LOG10_FLOOR), meas

    def batch_reward(self, actions: np.ndarray) -> np.ndarray:
        """Rewards of a batch of actions, shape ``(n, 2 (2k + 1))`` -> ``(n,)`` (for optimisers)."""
        return self._rewards(self.coefficients(actions))[0]

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        return self._observation.copy(), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        c = self.coefficients(action)
        reward, meas = self._rewards(c)
        info: dict[str, Any] = {
            "coefficients": c.tolist(),
            "mobility": float(meas.mobility),
            "log_det": float(meas.log_det),
            "reliable": bool(meas.reliable),
        }
        if self.paper is not None:
            info["paper_value"] = self.paper.value
            info["paper_coefficients"] = list(self.paper.coefficients)
        return self._observation.copy(), float(reward), True, False, info
