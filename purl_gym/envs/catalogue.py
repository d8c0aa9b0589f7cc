"""The facts of a registered id that ``purl-gym list`` prints and the documentation's id table
shows, from one place: task, reward, episode length, space sizes and success radius."""

from __future__ import annotations

from typing import Any

import gymnasium as gym

__all__ = ["describe"]


def describe(env_id: str) -> dict[str, Any]:
    """The facts of ``env_id``, read from its registration and from ``gym.make(env_id)``.

    Returns
    -------
    dict
        ``id``, ``task``, ``reward_type``, ``max_episode_steps`` (the time limit, or the
        episode length of an env whose every episode has the same length, such as the one
        step of ``MKMotionPattern-v0``), ``observation_size``, ``goal_size`` (``None`` without
        a goal), ``action_size``, ``success_radius`` (m; ``None`` without a goal) and
        ``entry_point``.
    """
    spec = gym.spec(env_id)
    env = gym.make(env_id)
    try:
        u = env.unwrapped
        space = env.observation_space
        goal = isinstance(space, gym.spaces.Dict)
        return {
            "id": env_id,
            "task": getattr(u, "task_name", None) or env_id.split("-")[0],
            "reward_type": getattr(u, "reward_type", None) or getattr(u, "reward_kind", "-"),
            "max_episode_steps": spec.max_episode_steps or getattr(u, "episode_steps", None),
            "observation_size": int((space["observation"] if goal else space).shape[0]),
            "goal_size": int(space["desired_goal"].shape[0]) if goal else None,
            "action_size": int(env.action_space.shape[0]),
            "success_radius": float(u.task.distance_threshold) if goal else None,
            "entry_point": spec.entry_point,
        }
    finally:
        env.close()
