"""Tasks: goals, success evaluation, episode starts and the task-specific objects.

* :mod:`purl_gym.tasks.base`: the :class:`~purl_gym.tasks.base.Task` interface, the cube tasks'
  base class and the IK-based reachability check;
* :mod:`purl_gym.tasks.reach`, :mod:`purl_gym.tasks.carry`,
  :mod:`purl_gym.tasks.pick_and_place`, :mod:`purl_gym.tasks.navigate`: the four tasks.

:mod:`purl_gym.envs` composes one of them with the simulation and the robot.
"""

from purl_gym.tasks.base import Task
from purl_gym.tasks.carry import CarryTask
from purl_gym.tasks.navigate import NavigateTask
from purl_gym.tasks.pick_and_place import PickAndPlaceTask
from purl_gym.tasks.reach import ReachTask

TASKS: dict[str, type[Task]] = {
    t.name: t for t in (ReachTask, CarryTask, PickAndPlaceTask, NavigateTask)
}
"""Every task class by its name (the ``task`` argument of :class:`purl_gym.envs.PurlEnv`)."""

__all__ = ["TASKS", "CarryTask", "NavigateTask", "PickAndPlaceTask", "ReachTask", "Task"]
