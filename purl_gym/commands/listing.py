"""``purl-gym list``: the registered environments, one line each."""

from __future__ import annotations

import argparse

DESCRIPTION = """\
List the environments registered by purl_gym (purl_gym.ENV_IDS), one line each: id, task,
reward type, episode length, and the sizes of the observation, goal and action vectors.
With --json the same as a list of records.
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ids", nargs="+", metavar="ID", default=None,
                        help="only these ids (default: all of purl_gym.ENV_IDS)")


def _describe(env_id: str) -> dict:
    import gymnasium as gym

    spec = gym.spec(env_id)
    env = gym.make(env_id)
    try:
        u = env.unwrapped
        space = env.observation_space
        if isinstance(space, gym.spaces.Dict):
            obs_size = int(space["observation"].shape[0])
            goal_size = int(space["desired_goal"].shape[0]) if "desired_goal" in space.spaces else 0
        else:
            obs_size, goal_size = int(space.shape[0]), 0
        return {
            "id": env_id,
            "task": getattr(u, "task_name", None) or env_id.split("-")[0],
            "reward_type": getattr(u, "reward_type", spec.kwargs.get("reward_type", "-")),
            "max_episode_steps": spec.max_episode_steps,
            "observation_size": obs_size,
            "goal_size": goal_size,
            "action_size": int(env.action_space.shape[0]),
            "entry_point": spec.entry_point,
        }
    finally:
        env.close()


def run(args: argparse.Namespace) -> dict:
    import purl_gym

    ids = list(args.ids or purl_gym.ENV_IDS)
    unknown = [i for i in ids if i not in purl_gym.ENV_IDS]
    if unknown:
        raise ValueError(f"unknown ids {unknown}; registered: {list(purl_gym.ENV_IDS)}")
    rows = [_describe(i) for i in ids]
    header = ("id", "task", "reward", "steps", "obs", "goal", "act")
    widths = (max(len(r["id"]) for r in rows), 15, 7, 6, 4, 4, 4)
    print("  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)))
    for r in rows:
        steps = r["max_episode_steps"] if r["max_episode_steps"] is not None else "-"
        cells = (r["id"], r["task"], r["reward_type"], steps, r["observation_size"],
                 r["goal_size"], r["action_size"])
        print("  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=True)))
    return {"environments": rows}
