"""What an environment asks of a robot: the :class:`Robot` protocol.

A robot is made once, without a simulation: its nominal parameters, its action space and the
fields it adds to the observation are known then. The environment builds it into every world
it creates (:meth:`Robot.build`), as it builds the task (:meth:`purl_gym.tasks.base.Task.build`),
and drives one control step as ``set_action``, ``step``; it then reads the robot's ``state``,
``observe``, ``failure`` and ``contacts``. :class:`~purl_gym.robots.purl2.Purl2Robot` is
PURL-II's implementation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Protocol, runtime_checkable

import numpy as np
from gymnasium import spaces

from purl_gym.parameters import RobotParameters
from purl_gym.robots.state import ContactSummary, RobotState
from purl_gym.sim import Simulation

__all__ = ["Robot"]


@runtime_checkable
class Robot(Protocol):
    """A robot of the environments (:class:`purl_gym.envs.PurlEnv` receives one).

    Attributes
    ----------
    params
        The nominal parameters: tasks sample their episodes and policies plan with them.
    action_space
        The normalised actions the robot takes.
    action_fields
        The meaning of each action entry.
    action_scale
        The physical value of action +1 per entry.
    observation_fields
        The robot's part of ``observation``, in order (name -> number of entries); every
        observation starts with it, the task's fields follow.
    field_descriptions, field_bounds
        The meaning and unit, and the bounds, of each of :attr:`observation_fields`.
    body
        The robot's body in the simulation it was last built into (None before
        :meth:`build`).
    """

    params: RobotParameters
    action_space: spaces.Box
    action_fields: tuple[str, ...]
    action_scale: np.ndarray
    observation_fields: Mapping[str, int]
    field_descriptions: Mapping[str, str]
    field_bounds: Mapping[str, tuple[float, float]]
    body: int | None

    def build(self, sim: Simulation, wheel_radius_factor: float = 1.0) -> None:
        """Load the robot into a fresh simulation (once per world the environment builds),
        its simulated wheels ``wheel_radius_factor`` times the nominal radius."""

    def set_wheel_radius_factor(self, factor: float) -> bool:
        """Simulate wheels ``factor`` times the nominal radius from the next episode on, or
        return False when that needs a new body (the environment then builds a new world)."""

    def rest(self) -> None:
        """Stand still at the origin, clear of the floor: the start state a world is saved in."""

    def reset(self, platform_pose: np.ndarray, arm_position: np.ndarray,
              gripper_opening: float) -> None:
        """Place the robot at rest in an episode's start configuration."""

    def validate_action(self, action: object) -> tuple[list[float], bool]:
        """The action clipped to the action space as floats, and whether clipping changed it.
        ``ValueError`` for a wrong shape or a NaN or inf entry."""

    def set_action(self, action: Sequence[float]) -> None:
        """Set the motors for the next control step from a validated action."""

    def hold(self) -> None:
        """Set the motors to hold the robot still (the gripper closing) for the next step."""

    def step(self) -> None:
        """Run one control step of physics."""

    def state(self) -> RobotState:
        """Read the robot's state now."""

    def observe(self, state: RobotState) -> list:
        """The pieces of the robot's observation entries, in :attr:`observation_fields`
        order (to concatenate)."""

    def failure(self, state: RobotState) -> str | None:
        """Why the robot's state is no longer valid (it tipped over, left the floor), or None."""

    def contacts(self, obj: int | None = None) -> ContactSummary:
        """What the robot touches now: a collision, its links on the body ``obj``, a grasp."""

    def tool_pose(self) -> tuple[np.ndarray, tuple[float, ...]]:
        """World position and quaternion ``(x, y, z, w)`` of the tool frame now."""
