"""The planner policy: a task script per purl-gym task, built on the paper's scheme
(:mod:`purl_gym_agents.control.two_phase`), behind stable-baselines3's ``predict``.

:class:`PlannerPolicy` has stable-baselines3's calling convention,
``predict(observation, state=None, episode_start=None, deterministic=True) -> (action, state)``,
so benchmarks run it through the same loop as the learners; a batch of observations (a
leading axis, as from a VecEnv) gives a batch of actions. It acts from the public observation
(:func:`purl_gym.envs.split_observation`) and reads, beyond it, only the environment's static
configuration at construction: the robot parameters (geometry and limits), the task name,
``control_dt`` and the action conversion of its ``control_type``; and the task geometry the
task docstrings state: the cube's size, the tables and stands as axis-aligned squares of
:data:`~purl_gym.tasks.base.TABLE_SIZE` whose top carries the cube, the target's stand centred
under the target, the pick table's centre within 0.07 m of the cube. It never touches the
simulation.

Each episode runs a task script (:class:`~.script.TaskScript`, one per task in
:data:`~.policy.SCRIPTS`): a small phase machine of *stages* (:class:`Stage`), closed on the
observation at every step:

``navigate``
    The Lyapunov posture law (31)-(36) with wheel-limit scaling to the goal posture
    (:class:`~purl_gym_agents.control.posture.PostureRegulator`).
``reach``
    The paper's scheme (:class:`~purl_gym_agents.control.two_phase.TwoPhaseScheme`): the posture law
    drives to the goal point with the heading set to its bearing, slowing down so the platform
    stands at the hand-over (``e < 0.8 x reach``); the planner fixes the final configuration
    with the mobility weights (30); the platform drives there while the lift and the arm follow
    the plan. Near the end the arm closes the loop on the observed tool point.
``carry``
    A table move (below) to 4 cm above the target with the cube held, then the cube is
    lowered onto the stand by feedback on its observed position, released, and the open
    gripper withdraws upwards.
``pick_and_place``
    A table move to above the cube, a descent with the fingers square to the cube's faces,
    closing (again from the start when the fingers closed on nothing), backing out along the
    table while the lift raises the cube, a table move to above the target, and the Carry's
    placing (the phases: :class:`~.pick_and_place.Phase`).

A table move (:class:`TableMove`) is the scheme with the tables taken into account
(:mod:`~.table_move`).

The modules, in reading order:

* :mod:`~.tuning`: every gain, tolerance and margin (:class:`PlannerTuning`, :data:`TUNING`);
* :mod:`~.measured`: the state a step works from (:class:`Measured`, :func:`measure`);
* :mod:`~.body`: the physical :class:`Command` and the lift and arm feedback (:class:`Body`);
* :mod:`~.stages`: the :class:`Stage` interface and the simple stages;
* :mod:`~.scheme`: the paper's scheme as a stage, with re-planning (:class:`Scheme`);
* :mod:`~.tables`, :mod:`~.postures`, :mod:`~.routing`: table geometry, task postures beside
  a table, and the ways between the tables;
* :mod:`~.table_move`: the table move;
* :mod:`~.script`, :mod:`~.navigate`, :mod:`~.reach`, :mod:`~.carry`,
  :mod:`~.pick_and_place`: the phase machine of an episode and the script of each task;
* :mod:`~.policy`: :class:`PlannerPolicy`.
"""

from purl_gym_agents.policies.planner.body import Body, Command
from purl_gym_agents.policies.planner.measured import Measured, measure
from purl_gym_agents.policies.planner.policy import SCRIPTS, PlannerPolicy
from purl_gym_agents.policies.planner.postures import finger_roll, side_posture
from purl_gym_agents.policies.planner.scheme import Scheme
from purl_gym_agents.policies.planner.script import TaskScript
from purl_gym_agents.policies.planner.stages import Stage
from purl_gym_agents.policies.planner.table_move import TableMove
from purl_gym_agents.policies.planner.tables import Table, footprint_clear, route_clear
from purl_gym_agents.policies.planner.tuning import GAINS, TUNING, PlannerTuning

__all__ = [
    "GAINS",
    "SCRIPTS",
    "TUNING",
    "Body",
    "Command",
    "Measured",
    "PlannerPolicy",
    "PlannerTuning",
    "Scheme",
    "Stage",
    "Table",
    "TableMove",
    "TaskScript",
    "finger_roll",
    "footprint_clear",
    "measure",
    "route_clear",
    "side_posture",
]
