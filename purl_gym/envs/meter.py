"""Episode metering: the platform's path and the paper's joint displacement cost.

The configuration is the paper's ``q = (x, y, z, theta, q1..q5)`` (eq. 19); each step adds
its displacement ``dq`` (heading change wrapped) to the running sums.
"""

from __future__ import annotations

import math
from operator import mul, sub

from purl_gym.kinematics import wrap_angle
from purl_gym.robots.state import RobotState

__all__ = ["EpisodeMeter", "configuration"]


def configuration(state: RobotState) -> list[float]:
    """The paper's configuration ``q = (x, y, z, theta, q1..q5)`` (eq. 19)."""
    return state.platform_pose.tolist() + state.arm_position.tolist()


class EpisodeMeter:
    """Running sums of one episode, started at its reset state.

    ``platform_path_length`` (m, the (x, y) displacement per step summed),
    ``joint_displacement_cost`` (sum over steps of ``dq^T dq``) and
    ``configuration_displacement`` (``(q - q_0)^T (q - q_0)``, the paper's cost (20) with unit
    weights, heading unwrapped).
    """

    def start(self, state: RobotState) -> None:
        """Begin an episode at ``state``."""
        q = configuration(state)
        self._q_prev, self._q0, self._heading = q, list(q), q[3]
        self.path_length = 0.0
        self.joint_cost = 0.0

    def advance(self, state: RobotState) -> None:
        """Add one step ending in ``state``."""
        # map() over the lists: the same float operations in the same order as a comprehension,
        # at a third of its cost (this runs every step).
        q = configuration(state)
        dq = list(map(sub, q, self._q_prev))
        dq[3] = wrap_angle(dq[3])  # heading increment
        self._heading += dq[3]
        self.path_length += math.hypot(dq[0], dq[1])
        self.joint_cost += sum(map(mul, dq, dq))
        self._q_prev = q

    def info(self) -> dict[str, float]:
        """The three sums by their ``info`` keys."""
        q, q0 = self._q_prev, self._q0
        dq0 = list(map(sub, q, q0))
        dq0[3] = self._heading - q0[3]
        return {"platform_path_length": self.path_length,
                "joint_displacement_cost": self.joint_cost,
                "configuration_displacement": sum(map(mul, dq0, dq0))}
