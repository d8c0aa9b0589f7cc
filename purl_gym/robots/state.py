"""The records passed from the robot to tasks, reward terms and policies: its state after a
control step and what it touches."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from purl_gym.parameters import RobotParameters

__all__ = ["ContactSummary", "RobotState"]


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
    gripper_velocity
        Rate of change of the finger opening (m/s).
    base_height
        Height of the chassis frame above the floor (m); 0 for the kinematic base.
    base_up
        z component of the chassis's up axis (1: upright).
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
    gripper_velocity: float = 0.0
    base_height: float = 0.0
    base_up: float = 1.0


@dataclass(frozen=True)
class ContactSummary:
    """What the robot touches after a step (from one contact query).

    Attributes
    ----------
    collision
        The robot touches something it should not: any body other than the object, or the
        floor with a link other than its wheels and casters.
    object_links
        Links of the robot that touch the object.
    object_grasped
        Both fingers touch the object.
    """

    collision: bool
    object_links: frozenset[int]
    object_grasped: bool = False
