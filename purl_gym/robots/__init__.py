"""Robots: the interface an environment drives (:mod:`purl_gym.robots.protocol`), PURL-II in
PyBullet (:mod:`purl_gym.robots.purl2` with its action mapping and observation) and the state
record every robot reports."""

from purl_gym.robots.state import RobotState

__all__ = ["RobotState"]
