"""The robot-state record passed from the simulation to tasks, reward terms and policies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from purl_gym.parameters import RobotParameters

__all__ = ["RobotState"]


@dataclass(frozen=True)
class RobotState:
    """Snapshot of PURL-II after a control step. SI units, angles in radians.

    Attributes
    ----------
    platform_pose
        ``(x, y, z, theta)``: yaw-axis position, lift height, heading.
    platform_velocity
        ``(nu, nu_z, omega)``: forward speed, lift speed, yaw rate (eq. 2's inputs).
    wheel_rates
        ``(qdot_r, qdot_l)`` (rad/s).
    arm_position, arm_velocity
        ``q1..q5`` and their rates.
    gripper_opening
        Distance between the fingers (m).
    ee_position, ee_velocity
        World position and linear velocity of the tool point.
    command
        The nominal control of the kinematic PURL-II system commanded this step,
        ``u = (nu, omega, nu_z, qdot_1..qdot_5)``: platform twist, lift speed, arm joint speeds.
    params
        The parameter set of the robot.
    """

    platform_pose: np.ndarray
    platform_velocity: np.ndarray
    wheel_rates: np.ndarray
    arm_position: np.ndarray
    arm_velocity: np.ndarray
    gripper_opening: float
    ee_position: np.ndarray
    ee_velocity: np.ndarray
    command: np.ndarray
    params: RobotParameters
