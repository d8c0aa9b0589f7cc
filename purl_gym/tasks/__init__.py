"""Tasks: goals, success evaluation, episode starts and the task-specific objects.

* :mod:`purl_gym.tasks.base`: the :class:`~purl_gym.tasks.base.Task` interface, the cube tasks'
  base class and the IK-based reachability check;
* :mod:`purl_gym.tasks.reach`, :mod:`purl_gym.tasks.carry`,
  :mod:`purl_gym.tasks.pick_and_place`, :mod:`purl_gym.tasks.navigate`: the four tasks.

:mod:`purl_gym.envs` composes one of them with the simulation and the robot.
"""
