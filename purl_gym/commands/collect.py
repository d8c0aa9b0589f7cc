"""``purl-gym collect``: record a policy's rollouts as a Minari dataset."""

from __future__ import annotations

import argparse

DESCRIPTION = """Run a policy (by default the paper's planner) for N seeded episodes and write
them as a Minari dataset (pip install 'purl-gym[offline]'), id purl_gym/<NAME>-v0, so
imitation learning and offline RL can start from the planner's demonstrations.

Example:
  purl-gym collect --policy planner --env PurlReach-v0 --episodes 50 --dataset reach-planner"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", default="planner",
                        help="policy spec: planner, random or ALGO:PATH (default planner)")
    parser.add_argument("--env", required=True, metavar="ID")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--dataset", required=True, metavar="NAME",
                        help="dataset name (lower-case); the id is purl_gym/NAME-v0")
    parser.add_argument("--data-path", metavar="DIR",
                        help="Minari datasets directory (default: MINARI_DATASETS_PATH or ~/.minari)")
    parser.add_argument("--base-model", choices=("wheels", "kinematic"))


def run(args: argparse.Namespace) -> dict:
    from purl_gym_agents.collect import collect_dataset

    env_kwargs = {"base_model": args.base_model} if args.base_model else {}
    dataset = collect_dataset(args.policy, args.env, args.episodes, args.dataset, args.seed,
                              env_kwargs, args.data_path)
    print(f"dataset {dataset.id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps")
    return {"dataset_id": dataset.id, "episodes": dataset.total_episodes,
            "steps": dataset.total_steps}
