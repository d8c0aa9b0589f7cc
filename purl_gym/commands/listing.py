"""``purl-gym list``: the registered environments, one line each."""

from __future__ import annotations

import argparse

import purl_gym
from purl_gym.envs.catalogue import describe

DESCRIPTION = """\
List the environments registered by purl_gym (purl_gym.ENV_IDS), one line each: id, task,
reward type, episode length, and the sizes of the observation, goal and action vectors (the
facts of the documentation's id table, from purl_gym.envs.catalogue.describe).
With --json the same as a list of records.
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ids", nargs="+", metavar="ID", default=None,
                        help="only these ids (default: all of purl_gym.ENV_IDS)")


def run(args: argparse.Namespace) -> dict:
    ids = list(args.ids or purl_gym.ENV_IDS)
    unknown = [i for i in ids if i not in purl_gym.ENV_IDS]
    if unknown:
        raise ValueError(f"unknown ids {unknown}; registered: {list(purl_gym.ENV_IDS)}")
    rows = [describe(i) for i in ids]
    header = ("id", "task", "reward", "steps", "obs", "goal", "act")
    widths = (max(len(r["id"]) for r in rows), 15, 7, 6, 4, 4, 4)
    print("  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True)))
    for r in rows:
        cells = (r["id"], r["task"], r["reward_type"], r["max_episode_steps"], r["observation_size"],
                 r["goal_size"], r["action_size"])
        print("  ".join(("-" if c is None else str(c)).ljust(w) for c, w in zip(cells, widths, strict=True)))
    return {"environments": rows}
