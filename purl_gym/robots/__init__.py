"""Robot models: the PURL-II mobile manipulator in PyBullet and its state record."""

from purl_gym.robots.state import RobotState

__all__ = ["RobotState"]
