"""Where an imitation learner stalls on Carry or PickAndPlace, and what its expert would do there.

    python examples/clone_stalls.py runs/bc-carry-s0/model.zip [--episodes 20] [--seed 0]

The model is one that ``purl-gym train --algo bc`` wrote (its ``config.yml`` beside it names
the env and its arguments). A stall is :data:`STILL_STEPS` steps in a row with the platform
standing (speed below :data:`STILL_SPEED`, yaw rate below :data:`STILL_YAW_RATE`). At the step
that makes one, the script prints the phase the feedback planner reads off the observation,
the learner's action beside the planner's label, and the label's platform twist with the
target moved 1 cm along each world axis: a label that keeps its sign there is no tie between
two ways round a table, so the learner stands where its expert has one clear command. Last,
the learner's twist with the observed yaw rate set to each of :data:`YAW_RATE_PROBES`: a
learner whose yaw command follows the observed yaw rate repeats what the platform did (the
"copycat" shortcut), and one that stands keeps standing (``rate_twins`` in ``bc.yml``).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.envs import observation_slices
from purl_gym_agents.learning.registry import training_config
from purl_gym_agents.loading.policies import load_policy
from purl_gym_agents.policies.feedback.observed import object_phase
from purl_gym_agents.policies.feedback.policy import FeedbackPlannerPolicy, finger_rate
from purl_gym_agents.policies.planner import measure

STILL_STEPS = 25
"""Steps in a row with the platform standing that make a stall."""
STILL_SPEED = 0.02
"""Largest platform speed (m/s) of a standing platform."""
STILL_YAW_RATE = 0.05
"""Largest yaw rate (rad/s) of a standing platform."""
TARGET_MOVES = ((0.01, 0.0), (-0.01, 0.0), (0.0, 0.01), (0.0, -0.01))
"""The target moves (m, world x and y) at which the label is asked again."""
YAW_RATE_PROBES = (-1.0, 1.0)
"""The observed yaw rates (rad/s) at which the learner is asked again."""
_YAW_RATE = observation_slices("carry")["platform_velocity"].start + 2


@dataclass
class Stall:
    """One stall: its episode seed and step, the observed phase, the learner's action, the
    expert's label, the label's platform twist at each of :data:`TARGET_MOVES`, and the
    learner's at each of :data:`YAW_RATE_PROBES`."""

    seed: int
    step: int
    phase: str
    action: np.ndarray
    label: np.ndarray
    moved_twists: np.ndarray
    probed_twists: np.ndarray


def _moved(obs: dict[str, np.ndarray], dx: float, dy: float) -> dict[str, np.ndarray]:
    """``obs`` with its target moved by ``(dx, dy)``."""
    moved = {key: value.copy() for key, value in obs.items()}
    moved["desired_goal"][:2] += (dx, dy)
    return moved


def _turning(obs: dict[str, np.ndarray], yaw_rate: float) -> dict[str, np.ndarray]:
    """``obs`` with its observed yaw rate set to ``yaw_rate``."""
    turning = {key: value.copy() for key, value in obs.items()}
    turning["observation"][_YAW_RATE] = yaw_rate
    return turning


def episode_stalls(policy: Any, env: gym.Env, seed: int) -> tuple[list[Stall], bool]:
    """Run ``policy`` for the episode seeded ``seed``; its stalls and its success at the end."""
    expert = FeedbackPlannerPolicy(env.unwrapped)
    obs, info = env.reset(seed=seed)
    stalls, still, step, done = [], 0, 0, False
    while not done:
        action, _ = policy.predict(obs, deterministic=True)
        m = measure(obs, expert.task)
        standing = abs(m.speed) < STILL_SPEED and abs(m.yaw_rate) < STILL_YAW_RATE
        still = still + 1 if standing else 0
        if still == STILL_STEPS:
            twists = [expert.predict(_moved(obs, dx, dy))[0][:2] for dx, dy in TARGET_MOVES]
            probed = [policy.predict(_turning(obs, rate), deterministic=True)[0][:2]
                      for rate in YAW_RATE_PROBES]
            phase = object_phase(m, expert.params, finger_rate(obs, expert.task))
            stalls.append(Stall(seed, step, phase.value, np.asarray(action),
                                expert.predict(obs)[0], np.array(twists), np.array(probed)))
        obs, _, terminated, truncated, info = env.step(action)
        step, done = step + 1, terminated or truncated
    return stalls, bool(info["is_success"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path, help="a model.zip written by purl-gym train --algo bc")
    parser.add_argument("--episodes", type=int, default=20, help="episodes (default 20)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first (default 0)")
    args = parser.parse_args()
    config = training_config(args.model)
    if config is None or config.get("env_id") not in ("PurlCarry-v0", "PurlPickAndPlace-v0"):
        raise SystemExit(f"{args.model}: no config.yml of a Carry or PickAndPlace run beside it")
    env = gym.make(config["env_id"], **config["env_kwargs"])
    policy = load_policy(f"model:{args.model}", env)
    np.set_printoptions(precision=3, suppress=True)
    for seed in range(args.seed, args.seed + args.episodes):
        stalls, success = episode_stalls(policy, env, seed)
        first = stalls[0] if stalls else None
        print(f"seed {seed}: {'success' if success else 'failure'}; "
              + ("no stall" if first is None else
                 f"first stall at step {first.step} in phase {first.phase}: learner "
                 f"{first.action}, expert {first.label}, expert twist with the target moved "
                 f"1 cm {first.moved_twists.tolist()}, learner twist at an observed yaw "
                 f"rate of {YAW_RATE_PROBES} rad/s {first.probed_twists.tolist()}"))
    env.close()


if __name__ == "__main__":
    main()
