"""The robot as the stages command it: a physical :class:`Command` and the lift and arm
feedback of :class:`Body`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from purl_gym.kinematics import whole_body_jacobian, wrap_angle
from purl_gym.parameters import RobotParameters
from purl_gym_agents.policies.planner.measured import Measured
from purl_gym_agents.policies.planner.tuning import TUNING

__all__ = ["Body", "Command"]


@dataclass
class Command:
    """A physical command (SI units): platform twist, lift and arm rates, finger opening."""

    nu: float = 0.0
    omega: float = 0.0
    lift_rate: float = 0.0
    arm_rates: np.ndarray = field(default_factory=lambda: np.zeros(5))
    opening: float | None = None


class Body:
    """Joint-space and tool-space feedback of the lift and the arm.

    Parameters
    ----------
    params
        The robot parameters (geometry and limits).
    dt
        Control period (s).
    """

    def __init__(self, params: RobotParameters, dt: float) -> None:
        self.params, self.dt = params, float(dt)
        self.limits = np.array([params.lift_speed_limit, *params.arm_velocity_limit])
        self.lower = np.array([params.lift_range[0], *params.arm_lower])
        self.upper = np.array([params.lift_range[1], *params.arm_upper])

    def _scaled(self, rates: np.ndarray) -> tuple[float, np.ndarray]:
        worst = float(np.max(np.abs(rates) / self.limits))
        if worst > 1.0:  # keep the direction of the joint motion
            rates = rates / worst
        return float(rates[0]), rates[1:]

    def track(self, m: Measured, lift: float, arm: np.ndarray) -> tuple[float, np.ndarray]:
        """Rates that move the lift and the arm to their references (P feedback, rate-limited).

        Returns
        -------
        tuple
            The lift rate (m/s) and the arm rates (rad/s).
        """
        ref = np.clip(np.array([lift, *arm]), self.lower, self.upper)
        return self._scaled(TUNING.joint_gain * (ref - np.array([m.pose[2], *m.arm])))

    def reach(self, m: Measured, error: np.ndarray, elevation: float | None = None,
              roll: float | None = None, posture: np.ndarray | None = None
              ) -> tuple[float, np.ndarray]:
        """Lift and arm rates that move the observed tool point by ``error`` (m).

        Damped least squares on the whole-body Jacobian (16)-(18) restricted to the lift and the
        arm (the platform stands), with optional rows that hold the approach elevation
        ``q2 - q3 - q4`` and the roll ``q5``; ``posture`` (lift, q1..q5) pulls the remaining
        freedom towards a reference.

        Returns
        -------
        tuple
            The lift rate (m/s) and the arm rates (rad/s), rate-limited.
        """
        gain = TUNING.tool_gain
        jac = whole_body_jacobian(m.pose, m.arm, self.params)[:3][:, [2, 4, 5, 6, 7, 8]]
        rows, target = [jac], [gain * np.asarray(error, float)]
        if elevation is not None:
            rows.append(np.array([[0.0, 0.0, 1.0, -1.0, -1.0, 0.0]]))
            target.append([gain * float(wrap_angle(elevation - m.elevation))])
        if roll is not None:
            rows.append(np.array([[0.0, 0.0, 0.0, 0.0, 0.0, 1.0]]))
            target.append([gain * float(wrap_angle(roll - m.arm[4]))])
        a, b = np.vstack(rows), np.concatenate(target)
        q = np.array([m.pose[2], *m.arm])
        pull = (np.zeros(6) if posture is None
                else TUNING.joint_gain * (np.asarray(posture, float) - q))
        free = np.ones(6, dtype=bool)
        for _ in range(6):  # drop the joints a limit blocks, and solve again
            af = a[:, free]
            pinv = af.T @ np.linalg.inv(af @ af.T + TUNING.damping**2 * np.eye(len(b)))
            rates = np.zeros(6)
            rates[free] = pinv @ b + (np.eye(int(free.sum())) - pinv @ af) @ pull[free]
            blocked = free & (((q <= self.lower + 1e-3) & (rates < 0))
                              | ((q >= self.upper - 1e-3) & (rates > 0)))
            if not blocked.any():
                break
            free &= ~blocked
        return self._scaled(rates)
