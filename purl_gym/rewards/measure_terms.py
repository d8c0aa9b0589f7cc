"""Reward terms built on the performance measures.

Each term's :meth:`~purl_gym.rewards.RewardTerm.measure` computes its quantity from the current
:class:`~purl_gym.robots.state.RobotState` inside ``env.step`` and returns it under the term's
``info`` key; :meth:`~purl_gym.rewards.RewardTerm.reward` reads it back with
:func:`~purl_gym.rewards.info_values`, so ``compute_reward`` reproduces the reward when HER
relabels goals (the measures do not depend on the goal). Every reward is dimensionless and O(1).

Terms (``info`` key = term name; the reward is unweighted):

``mobility``
    info: ``nu(omega_hat) / nu_max`` of PURL-II eq. (28), with ``omega_hat = omega / ||qdot||``
    the yaw rate per unit wheel-rate input of the measured motion (eq. 28 is stated for inputs
    of unit 2-norm, ``qdot = (qdot_r, qdot_l)`` from eq. 27). 1 at rest or driving straight,
    0 turning in place. Reward: the value, in [0, 1].
``manipulability``
    info: the arm's Yoshikawa ``sqrt(det J_v J_v^T)`` (tool-point position rows) divided by its
    maximum within the joint limits. Reward: the value, in [0, 1].
``agility``
    info: ``a = sqrt(det D_T)`` (eq. 31, m^3 per unit-L2 control). Reward: ``a^(1/3) / sqrt(T)``,
    the agility ellipsoid's geometric-mean half-axis per sqrt(second), O(0.1-1) m.
``condition_number``
    info: ``kappa = sqrt(lambda_min / lambda_max)`` of the same ``D_T`` (eq. 35). Reward: the
    value, in [0, 1].
``distortion``
    info: ``tr D_T`` (eq. 37, m^2). Reward: ``tr D_T / (3 T)``, the mean squared half-axis per
    second, O(0.1-1).

The endogenous terms share one evaluation per step: the kinematic PURL-II of
:class:`~purl_gym.metrics.systems.KinematicPurl2` (tool-point position output) from the state
``(platform_pose, arm_position)`` under the constant nominal control ``state.command`` over the
horizon ``T`` (default 1 s, the ``horizon`` argument), with ``R = Q = I``. At rest the platform
cannot move the tool sideways in the linearisation, so the arm carries the agility there.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from typing import Any

import numpy as np

from purl_gym.kinematics import twist_to_wheel_rates
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import EndogenousMeasures, endogenous_measures
from purl_gym.metrics.manipulability import arm_manipulability, max_arm_manipulability
from purl_gym.metrics.mobility import normalized_mobility
from purl_gym.metrics.systems import KinematicPurl2
from purl_gym.parameters import RobotParameters
from purl_gym.rewards.terms import RewardTerm, info_values
from purl_gym.robots.state import RobotState

__all__ = [
    "AgilityTerm",
    "ConditionNumberTerm",
    "DistortionTerm",
    "ManipulabilityTerm",
    "MobilityTerm",
    "kinematic_measures",
]

DEFAULT_HORIZON = 1.0
"""Horizon ``T`` (s) over which the current command is held for the endogenous terms."""


@functools.cache
def _system(params: RobotParameters) -> KinematicPurl2:
    return KinematicPurl2(params)


class _LastEvaluation:
    """The endogenous measures of the last state asked for (one evaluation per step)."""

    state: RobotState | None = None
    horizon: float = 0.0
    measures: EndogenousMeasures | None = None


_LAST = _LastEvaluation()


def kinematic_measures(state: RobotState, horizon: float = DEFAULT_HORIZON) -> EndogenousMeasures:
    """Endogenous measures of the kinematic PURL-II at ``state`` under its current command.

    The control ``state.command = (nu, omega, nu_z, qdot_1..qdot_5)`` is held constant over
    ``[0, horizon]`` from ``z0 = (platform_pose, arm_position)``; the output is the tool-point
    position. Repeated calls with the same state object reuse the last result.
    """
    if _LAST.state is state and _LAST.horizon == horizon and _LAST.measures is not None:
        return _LAST.measures
    z0 = np.concatenate([state.platform_pose, state.arm_position])
    control = BandLimitedControl.constant(state.command, horizon)
    measures = endogenous_measures(_system(state.params), control, z0)
    _LAST.state, _LAST.horizon, _LAST.measures = state, horizon, measures
    return measures


class _EndogenousTerm(RewardTerm):
    """A term computed from :func:`kinematic_measures` over ``horizon`` seconds."""

    def __init__(self, weight: float = 1.0, horizon: float = DEFAULT_HORIZON) -> None:
        super().__init__(weight)
        if not (np.isfinite(horizon) and horizon > 0):
            raise ValueError(f"{self.name} horizon must be positive and finite, got {horizon}")
        self.horizon = float(horizon)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(weight={self.weight}, horizon={self.horizon})"


class MobilityTerm(RewardTerm):
    """PURL-II platform mobility, eq. (28), of the current motion direction, in [0, 1].

    ``nu(omega_hat) / nu_max`` with ``omega_hat`` the yaw rate of the measured twist scaled to a
    wheel-rate input of unit 2-norm; 1 at rest.
    """

    name = "mobility"
    keys = ("mobility",)

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        nu, omega = state.platform_velocity[0], state.platform_velocity[2]
        rates = np.hypot(*twist_to_wheel_rates(nu, omega, state.params))
        omega_hat = omega / rates if rates > 1e-12 else 0.0
        return {"mobility": float(normalized_mobility(omega_hat, state.params))}

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return info_values(info, "mobility")


class ManipulabilityTerm(RewardTerm):
    """Arm manipulability ``sqrt(det J_v J_v^T)`` over its maximum in the joint limits, [0, 1]."""

    name = "manipulability"
    keys = ("manipulability",)

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        w = float(arm_manipulability(state.arm_position, state.params))
        return {"manipulability": w / max_arm_manipulability(state.params)}

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return info_values(info, "manipulability")


class AgilityTerm(_EndogenousTerm):
    """Endogenous agility ``a = sqrt(det D_T)``; reward ``a^(1/3) / sqrt(T)``."""

    name = "agility"
    keys = ("agility",)

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        return {"agility": float(kinematic_measures(state, self.horizon).agility)}

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return np.cbrt(info_values(info, "agility")) / np.sqrt(self.horizon)


class ConditionNumberTerm(_EndogenousTerm):
    """Endogenous condition number ``kappa = sqrt(lambda_min / lambda_max)`` in [0, 1]."""

    name = "condition_number"
    keys = ("condition_number",)

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        return {"condition_number": float(kinematic_measures(state, self.horizon).kappa)}

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return info_values(info, "condition_number")


class DistortionTerm(_EndogenousTerm):
    """Endogenous distortion ``tr D_T``; reward ``tr D_T / (3 T)``."""

    name = "distortion"
    keys = ("distortion",)

    def measure(self, state: RobotState, info: Mapping[str, Any]) -> dict[str, float]:
        return {"distortion": float(kinematic_measures(state, self.horizon).distortion)}

    def reward(self, achieved_goal, desired_goal, info, evaluation):
        return info_values(info, "distortion") / (3 * self.horizon)
