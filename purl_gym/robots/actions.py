"""PURL-II's action mapping: a normalised action in ``[-1, 1]^9`` to a physical command, and back.

Entry ``i`` of an action scales :attr:`ActionMapping.action_scale` ``[i]``; the first two
entries are wheel rates (``control_type="joints"``) or the platform twist ``(nu, omega)``
(``"twist"``), then lift speed, five arm joint speeds and the gripper opening target.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from purl_gym.parameters import RobotParameters
from purl_gym.validation import real_array, real_number

__all__ = ["ACTION_FIELDS", "CONTROL_TYPES", "ActionMapping", "Command"]

CONTROL_TYPES = ("joints", "twist")

ACTION_FIELDS: dict[str, tuple[str, ...]] = {
    "joints": ("wheel_right_rate", "wheel_left_rate", "lift_rate", "q1_rate", "q2_rate",
               "q3_rate", "q4_rate", "q5_rate", "gripper"),
    "twist": ("nu", "omega", "lift_rate", "q1_rate", "q2_rate", "q3_rate", "q4_rate",
              "q5_rate", "gripper"),
}
"""Meaning of each action entry per ``control_type``. Entry ``i`` in [-1, 1] scales
:attr:`ActionMapping.action_scale` ``[i]``; ``gripper`` maps -1..1 to an opening target
0..0.08 m."""


class Command(NamedTuple):
    """A physical command of PURL-II for one control step (SI units).

    ``nu`` forward speed (m/s), ``omega`` yaw rate (rad/s), ``lift_rate`` (m/s),
    ``arm_rates`` q1..q5 rates (rad/s, shape (5,)), ``gripper_opening`` target (m).
    """

    nu: float
    omega: float
    lift_rate: float
    arm_rates: np.ndarray
    gripper_opening: float


class ActionMapping:
    """The action space's meaning for one parameter set and ``control_type``.

    Parameters
    ----------
    params
        The nominal robot parameters (limits, wheel radius, half-track).
    control_type
        ``"joints"`` (wheel rates) or ``"twist"`` (platform ``(nu, omega)``).
    """

    def __init__(self, params: RobotParameters, control_type: str = "joints") -> None:
        if control_type not in CONTROL_TYPES:
            raise ValueError(f"control_type must be one of {CONTROL_TYPES}, got {control_type!r}")
        self.params, self.control_type = params, control_type
        p = params
        omega_max = p.max_speed / p.half_track
        first = [p.wheel_rate_limit] * 2 if control_type == "joints" else [p.max_speed, omega_max]
        self.action_scale = np.array([*first, p.lift_speed_limit, *p.arm_velocity_limit,
                                      2 * p.finger_travel])
        """Physical value of action +1 per entry (:data:`ACTION_FIELDS`): rad/s or m/s; the
        gripper entry is the full opening (m), reached at +1 (-1: closed)."""
        self.action_fields = ACTION_FIELDS[control_type]
        self._scale = self.action_scale.tolist()

    @staticmethod
    def validate(action: object) -> tuple[list[float], bool]:
        """The action as 9 floats clipped to [-1, 1], and whether clipping changed it.

        Raises
        ------
        InputTypeError
            For entries that are not real numbers (bools, complex numbers, text, objects).
        ValueError
            For a shape other than ``(9,)`` or a NaN or inf entry.
        """
        if isinstance(action, np.ndarray) and action.shape == (9,) and action.dtype.kind == "f":
            values = action.tolist()  # the common case: no conversion, no copy
        else:
            a = real_array(action, "action")
            if a.shape != (9,):
                raise ValueError(f"action must have shape (9,), got {a.shape}")
            values = a.tolist()
        isfinite = math.isfinite
        if not all(isfinite(v) for v in values):
            raise ValueError(f"action must be finite (no NaN or inf), got {values}")
        clipped = False
        for i, v in enumerate(values):
            if v > 1.0 or v < -1.0:
                values[i] = 1.0 if v > 1.0 else -1.0
                clipped = True
        return values, clipped

    def command_values(self, a: list[float]) -> tuple[float, float, float, list[float], float]:
        """:meth:`command_from_action` on a clipped action as plain floats (the step's path)."""
        p, s = self.params, self._scale
        if self.control_type == "joints":
            qr, ql = a[0] * s[0], a[1] * s[1]
            nu = p.wheel_radius * (qr + ql) / 2  # eq. (26a)
            omega = p.wheel_radius * (qr - ql) / (2 * p.half_track)  # eq. (26b)
        else:
            nu, omega = self.saturate(a[0] * s[0], a[1] * s[1])
        arm = [a[3] * s[3], a[4] * s[4], a[5] * s[5], a[6] * s[6], a[7] * s[7]]
        return nu, omega, a[2] * s[2], arm, (a[8] + 1.0) * p.finger_travel

    def command_from_action(self, action: np.ndarray) -> Command:
        """The physical command an action produces (after clipping to [-1, 1]).

        ``joints``: wheel rates ``a[0:2] * wheel_rate_limit`` give ``(nu, omega)`` by eq. (26).
        ``twist``: ``nu = a[0] * max_speed``, ``omega = a[1] * max_speed / half_track``; when
        that needs a wheel faster than its limit, ``(nu, omega)`` are scaled down together
        (the path curvature is kept). Lift and arm rates: ``a * limit``; gripper opening
        target ``(a[8] + 1) * finger_travel``.
        """
        a, _ = self.validate(action)
        nu, omega, lift, arm, grip = self.command_values(a)
        return Command(nu, omega, lift, np.array(arm), grip)

    def saturate(self, nu: float, omega: float) -> tuple[float, float]:
        """Scale ``(nu, omega)`` down together until no wheel exceeds its rate limit."""
        p = self.params
        fastest = max(abs(nu + omega * p.half_track), abs(nu - omega * p.half_track)) / p.wheel_radius
        if fastest > p.wheel_rate_limit:
            k = p.wheel_rate_limit / fastest
            return nu * k, omega * k
        return nu, omega

    def action_from_command(self, nu: float, omega: float, lift_rate: float = 0.0,
                            arm_rates: Sequence[float] = (0.0,) * 5,
                            gripper_opening: float | None = None) -> np.ndarray:
        """The action that commands the physical ``(nu, omega, lift_rate, arm_rates, opening)``.

        The inverse of :meth:`command_from_action` within the limits: a platform twist that
        needs a wheel beyond its rate limit is scaled down with its curvature kept, every other
        entry is clipped to [-1, 1]. ``gripper_opening=None`` keeps the gripper closed (-1).
        Returns a float32 action of shape (9,).
        """
        p, s = self.params, self.action_scale
        nu, omega = self.saturate(real_number(nu, "nu"), real_number(omega, "omega"))
        lift_rate = real_number(lift_rate, "lift_rate")
        if self.control_type == "joints":
            first = [(nu + omega * p.half_track) / p.wheel_radius / s[0],  # eq. (27c, d)
                     (nu - omega * p.half_track) / p.wheel_radius / s[1]]
        else:
            first = [nu / s[0], omega / s[1]]
        arm = real_array(arm_rates, "arm_rates")
        if arm.shape != (5,):
            raise ValueError(f"arm_rates must have 5 entries, got shape {arm.shape}")
        grip = -1.0 if gripper_opening is None else \
            real_number(gripper_opening, "gripper_opening") / p.finger_travel - 1.0
        a = np.array([*first, lift_rate / s[2], *(arm / s[3:8]), grip])
        if not np.all(np.isfinite(a)):
            raise ValueError(f"command must be finite, got {a}")
        return np.clip(a, -1.0, 1.0).astype(np.float32)
