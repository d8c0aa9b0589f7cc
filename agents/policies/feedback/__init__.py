"""The feedback planner: the PURL-II paper's planner and posture law closed on the observation.

:class:`FeedbackPlannerPolicy` (the policy spec ``feedback-planner``) acts like the staged
:class:`~purl_gym_agents.policies.planner.PlannerPolicy` but keeps nothing between steps: the
phase of the task, the grasp point, the table face, the route and the plan are re-derived from
each observation, so its action is a function of the observation alone (a memoryless learner
can imitate it, and it recovers when the world changes under it). It drives Reach and
Navigate; Carry and PickAndPlace are not covered yet.

The modules, in reading order:

* :mod:`~.closed_scheme`: the two-phase scheme evaluated afresh from the measured state;
* :mod:`~.laws`: the law of each task;
* :mod:`~.policy`: :class:`FeedbackPlannerPolicy`.
"""

from purl_gym_agents.policies.feedback.laws import LAWS
from purl_gym_agents.policies.feedback.policy import FeedbackPlannerPolicy

__all__ = ["LAWS", "FeedbackPlannerPolicy"]
