"""The named reward terms and the resolution of an environment's ``reward_terms`` argument.

:data:`REWARD_TERMS` lists every term this package defines under its
:attr:`~purl_gym.rewards.RewardTerm.name`; :func:`register_reward_term` adds a user-defined one.
"""

from __future__ import annotations

from collections.abc import Sequence

from purl_gym.rewards.measure_terms import (
    AgilityTerm,
    ConditionNumberTerm,
    DistortionTerm,
    ManipulabilityTerm,
    MobilityTerm,
)
from purl_gym.rewards.task_terms import HeadingError, ObjectReach
from purl_gym.rewards.terms import ActionCost, Collision, GoalDistance, RewardTerm, Success

__all__ = ["REWARD_TERMS", "make_reward_terms", "register_reward_term"]

REWARD_TERMS: dict[str, type[RewardTerm]] = {
    cls.name: cls
    for cls in (
        GoalDistance,
        Success,
        ActionCost,
        Collision,
        HeadingError,
        ObjectReach,
        MobilityTerm,
        ManipulabilityTerm,
        AgilityTerm,
        ConditionNumberTerm,
        DistortionTerm,
    )
}
"""Term name -> term class, for the ``(name, weight)`` entries of ``reward_terms``."""


def register_reward_term(cls: type[RewardTerm]) -> type[RewardTerm]:
    """Make a term class available by its :attr:`~RewardTerm.name` (usable as a decorator)."""
    REWARD_TERMS[cls.name] = cls
    return cls


def make_reward_terms(spec: Sequence[RewardTerm | tuple[str, float]]) -> list[RewardTerm]:
    """Resolve a ``reward_terms`` argument into term objects.

    Raises
    ------
    ValueError
        On an unknown term name or a malformed entry.
    """
    if not isinstance(spec, list | tuple):
        raise ValueError(f"reward_terms must be a list of RewardTerm objects or (name, weight) "
                         f"pairs, got {spec!r}")
    terms: list[RewardTerm] = []
    for entry in spec:
        if isinstance(entry, RewardTerm):
            terms.append(entry)
            continue
        if not (isinstance(entry, tuple | list) and len(entry) == 2 and isinstance(entry[0], str)):
            raise ValueError(f"reward_terms entry must be a RewardTerm or a (name, weight) pair, "
                             f"got {entry!r}")
        name, weight = entry
        if name not in REWARD_TERMS:
            known = ", ".join(sorted(REWARD_TERMS))
            raise ValueError(f"unknown reward term {name!r} in reward_terms; expected one of {known}")
        terms.append(REWARD_TERMS[name](weight))
    if not terms:
        raise ValueError("reward_terms must name at least one term")
    return terms
