"""The feedback planner: the PURL-II paper's planner and posture law closed on the observation.

:class:`FeedbackPlannerPolicy` (the policy spec ``feedback-planner``) acts like the staged
:class:`~purl_gym_agents.policies.planner.PlannerPolicy` but keeps nothing between steps: the
phase of the task, the grasp point, the table face, the route and the plan are re-derived from
each observation, so its action is a function of the observation alone (a memoryless learner
can imitate it, and it recovers when the world changes under it). It drives all four
tasks; in Carry and PickAndPlace the phase (approach, descend, close, exit, transport, lower,
release) is read off the cube's position relative to the fingers and the target, the finger
opening, the lift and the arm posture, and a cube that left the hand is picked up again
where it lies.

The modules, in reading order:

* :mod:`~.closed_scheme`: the two-phase scheme evaluated afresh from the measured state;
* :mod:`~.observed`: the phase of Carry and PickAndPlace that the observation shows;
* :mod:`~.table_move`: the staged table move built afresh at every step;
* :mod:`~.laws`: the law of each task;
* :mod:`~.policy`: :class:`FeedbackPlannerPolicy`.
"""

from purl_gym_agents.policies.feedback.laws import LAWS
from purl_gym_agents.policies.feedback.policy import FeedbackPlannerPolicy

__all__ = ["LAWS", "FeedbackPlannerPolicy"]
