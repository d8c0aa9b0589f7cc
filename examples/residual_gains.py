"""How far a residual learner's gains leave the planner's: mean and largest ``|gain - 1|`` over
its commands and the steps of seeded episodes.

    python examples/residual_gains.py runs/carry-res-s0/eval/best_model.zip [--episodes 3]

The model is one that ``purl-gym train --algo residual`` wrote (its ``config.yml`` beside it, or
one folder up, names the env and the scale). A gain ``1 + scale * r`` multiplies each of the
planner's motion commands (:mod:`purl_gym_agents.learning.residual`); 0 means the planner's own action.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym_agents.learning.registry import ALGORITHMS, training_config
from purl_gym_agents.learning.residual import ResidualPlannerEnv


def gain_deviation(path: Path, episodes: int) -> np.ndarray:
    """``|gain - 1|`` of every motion command at every step of episodes seeded 0, 1, ..."""
    config = training_config(path)
    if config is None or config.get("algo") != "residual":
        raise SystemExit(f"{path}: no config.yml of a purl-gym train --algo residual run beside it")
    scale = config["residual_scale"]
    env = ResidualPlannerEnv(gym.make(config["env_id"], **config["env_kwargs"]), scale)
    model = ALGORITHMS["residual"].model_class().load(str(path), env=env, device="cpu")
    deviation = []
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            r, _ = model.predict(obs, deterministic=True)
            deviation.append(np.abs(scale * r))
            obs, _, terminated, truncated, _ = env.step(r)
            done = terminated or truncated
    env.close()
    return np.array(deviation)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("model", type=Path, help="a residual run's model.zip or best_model.zip")
    parser.add_argument("--episodes", type=int, default=3, help="seeded episodes (default 3)")
    args = parser.parse_args()
    deviation = gain_deviation(args.model, args.episodes)
    print(f"{args.model}: mean |gain - 1| {deviation.mean():.3f}, at most {deviation.max():.2f} "
          f"over {len(deviation)} steps")


if __name__ == "__main__":
    main()
