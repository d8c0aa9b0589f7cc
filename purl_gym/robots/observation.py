"""The robot's part of every PURL-II observation: its fields, their meaning and bounds.

Every task's ``observation`` vector starts with these 28 entries, in this order; tasks with
an object append theirs (:attr:`purl_gym.tasks.base.Task.object_fields`).
"""

from __future__ import annotations

import math

from purl_gym.robots.state import RobotState

__all__ = ["ROBOT_FIELD_BOUNDS", "ROBOT_FIELD_DESCRIPTIONS", "ROBOT_OBSERVATION_FIELDS",
           "robot_observation"]

ROBOT_OBSERVATION_FIELDS: dict[str, int] = {
    "platform_position": 2,
    "lift_height": 1,
    "heading_cos_sin": 2,
    "platform_velocity": 3,
    "wheel_rates": 2,
    "arm_position": 5,
    "arm_velocity": 5,
    "gripper_opening": 1,
    "gripper_velocity": 1,
    "ee_position": 3,
    "ee_velocity": 3,
}
"""The robot's observation fields, in order (name -> size); every task starts with these."""

ROBOT_FIELD_DESCRIPTIONS: dict[str, str] = {
    "platform_position": "x, y of the platform's yaw axis in the world (m)",
    "lift_height": "z, height of the platform frame {1} (top of the lift, arm base) (m)",
    "heading_cos_sin": "cos theta, sin theta of the platform heading",
    "platform_velocity": "nu forward speed (m/s), lift speed (m/s), omega yaw rate (rad/s)",
    "wheel_rates": "right, left wheel angular speed (rad/s)",
    "arm_position": "q1..q5: waist, shoulder, elbow flexion, wrist flexion, roll (rad)",
    "arm_velocity": "q1..q5 rates (rad/s)",
    "gripper_opening": "distance between the fingers (m), 0 closed .. 0.08 open",
    "gripper_velocity": "rate of the finger opening (m/s)",
    "ee_position": "tool point in the world (m)",
    "ee_velocity": "tool-point linear velocity in the world (m/s)",
}

ROBOT_FIELD_BOUNDS: dict[str, tuple[float, float]] = {
    "platform_position": (-50.0, 50.0),
    "lift_height": (-1.0, 3.0),
    "heading_cos_sin": (-1.0, 1.0),
    "platform_velocity": (-20.0, 20.0),
    "wheel_rates": (-100.0, 100.0),
    "arm_position": (-4.0, 4.0),
    "arm_velocity": (-50.0, 50.0),
    "gripper_opening": (-0.05, 0.2),
    "gripper_velocity": (-5.0, 5.0),
    "ee_position": (-50.0, 50.0),
    "ee_velocity": (-50.0, 50.0),
}
"""Observation bounds of each field (heights of position fields: see the env's spaces)."""


def robot_observation(state: RobotState) -> list:
    """The pieces of the robot's 28 observation entries, in field order (to concatenate)."""
    theta = state.platform_pose[3]
    return [state.platform_pose[:3], (math.cos(theta), math.sin(theta)),
            state.platform_velocity, state.wheel_rates, state.arm_position, state.arm_velocity,
            (state.gripper_opening, state.gripper_velocity), state.ee_position,
            state.ee_velocity]

