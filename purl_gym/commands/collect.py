"""``purl-gym collect``: record a policy's rollouts as a Minari dataset."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int, purl_env_id, seed, writable_directory
from purl_gym_agents.experiments.collect import collect_dataset, dataset_id
from purl_gym_agents.loading.policies import parse_policy_spec

DESCRIPTION = """Run a policy (by default the paper's planner) for N seeded episodes and write
them as a Minari dataset (pip install 'purl-gym[offline]'), id purl_gym/<NAME>-v0, so
imitation learning and offline RL can start from the planner's demonstrations.

The dataset records the env's spec with its keyword arguments (dataset.recover_environment()
makes the env it was recorded in), its requirements (the purl-gym release) and each step's
info as Minari's DataCollector(record_infos=True) keeps it (is_success, distance, ..., the
text physics_failure_reason as bytes; entries that are None left out).
An existing dataset of the same name is refused before any episode runs (--overwrite
replaces it, once the new one is whole).

Resuming. Each episode is kept as it is recorded, in DATA_PATH/.partial/purl_gym/NAME-v0/
(with the collection's arguments), and the dataset is written only once every episode is
there: into a temporary directory beside them, then renamed into place, so a collection that
was stopped (Ctrl-C, a kill) never leaves a half dataset that Minari lists. Run the same
command with --resume to continue it: only the missing episodes run, and the dataset equals
that of a collection that was never stopped. Other --policy, --env, --episodes, --seed or
--base-model values than the stopped collection's are refused, naming them; a stopped
collection is refused without --resume (--overwrite starts it again). --resume of a complete
dataset recorded with these arguments runs nothing.

Example:
  purl-gym collect --policy planner --env PurlReach-v0 --episodes 50 --dataset reach-planner"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--policy", default="planner",
                        help="policy spec: planner, random or ALGO:PATH (default planner)")
    parser.add_argument("--env", required=True, metavar="ID",
                        help="environment id, one of the Purl* ids of purl-gym list")
    parser.add_argument("--episodes", type=bounded_int(1), default=50,
                        help="episodes to record; episode i is reset with seed S + i")
    parser.add_argument("--seed", type=seed, default=0, help="seed S of the first episode")
    parser.add_argument("--dataset", required=True, metavar="NAME",
                        help="dataset name (lower-case); the id is purl_gym/NAME-v0")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing dataset of that name (or start a stopped "
                             "collection of it again)")
    parser.add_argument("--resume", action="store_true",
                        help="continue a stopped collection of the dataset with the same "
                             "arguments, recording only the missing episodes")
    parser.add_argument("--data-path", metavar="DIR",
                        help="Minari datasets directory (default: MINARI_DATASETS_PATH or ~/.minari)")
    parser.add_argument("--base-model", choices=("wheels", "kinematic"),
                        help="the env's base model (default: the env's, kinematic)")


def run(args: argparse.Namespace) -> dict:
    env_id = purl_env_id(args.env, "collect")
    dataset_id(args.dataset)
    parse_policy_spec(args.policy)
    if args.data_path is not None:
        writable_directory(args.data_path, "--data-path")
    env_kwargs = {"base_model": args.base_model} if args.base_model else {}
    dataset = collect_dataset(args.policy, env_id, args.episodes, args.dataset, args.seed,
                              env_kwargs, args.data_path, overwrite=args.overwrite,
                              resume=args.resume)
    print(f"dataset {dataset.id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps")
    return {"dataset_id": dataset.id, "episodes": dataset.total_episodes,
            "steps": dataset.total_steps}
