"""The experts imitation may learn from, by the ``expert`` hyperparameter of ``bc.yml``.

``planner``
    The paper's staged scheme (:class:`~purl_gym_agents.policies.planner.PlannerPolicy`): its
    choices are fixed when an episode starts, so its action is not a function of the
    observation on every task.
``feedback-planner``
    The same planner and posture law closed on the observation
    (:class:`~purl_gym_agents.policies.feedback.FeedbackPlannerPolicy`): a function of the
    observation alone, the expert DAgger's guarantee asks for (the tasks of its
    :data:`~purl_gym_agents.policies.feedback.LAWS`).
"""

from __future__ import annotations

from typing import Any

from purl_gym_agents.policies.feedback import FeedbackPlannerPolicy
from purl_gym_agents.policies.planner import PlannerPolicy

__all__ = ["EXPERTS", "make_expert"]

EXPERTS: dict[str, type] = {"planner": PlannerPolicy, "feedback-planner": FeedbackPlannerPolicy}
"""Each expert's class, by its policy spec (the names ``evaluate --policy`` takes)."""


def make_expert(name: str, env: Any) -> Any:
    """The expert ``name`` for the unwrapped env ``env``.

    Raises
    ------
    ValueError
        On an unknown name, or an expert that does not drive ``env``'s task.
    """
    if name not in EXPERTS:
        raise ValueError(f"bc hyperparameter expert must be one of {sorted(EXPERTS)}, "
                         f"got {name!r}")
    return EXPERTS[name](env)
