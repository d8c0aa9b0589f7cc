"""``purl-gym benchmark``: planners against learners on identical seeded episodes."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int, name_list, purl_env_id, run_directory, seed
from purl_gym_agents.experiments.benchmark import EXECUTORS, RAY_CONNECT_TIMEOUT_S, benchmark

DESCRIPTION = """Run each policy on the same seeded episodes (episode i is reset with seed S + i:
the same starts and goals for every policy), for every environment and base model, and
report per cell: success rate with a 95 % Wilson interval, success once and at the end,
final error, steps to success, platform path length, the paper's joint displacement cost,
an energy proxy and the compute time per action.

With --disturbance NAME[,NAME...] every cell also runs with each named disturbance that
applies to its env (the same events for every policy on a seed); each episode's events (step
and size) are in episodes.csv (a JSON list) and benchmark.json (disturbance_events).

Writes under --out: benchmark.json, episodes.csv (one row per episode), benchmark.md (the
table) and PNG plots (success rates; distributions of path length and joint displacement).
--out holds one run: a directory that is not empty is refused (--overwrite replaces an
earlier benchmark there, one with a benchmark.json). Ids, policy specs and --out are checked
before any episode runs. In benchmark.json and --json, steps_to_success is null for a cell
with no success.

Policies: planner, feedback-planner (the planner closed on the observation, Reach and
Navigate), random, and trained models as sac:PATH, td3:PATH, ddpg:PATH, ppo:PATH,
tqc:PATH (sb3-contrib's TQC), bc:PATH (a planner clone of train --algo bc), residual:PATH (a
correction learned on the planner, train --algo residual), model:PATH (a model written by
purl-gym train), or pretrained:ID[/WORLD] (a model shipped with purl-gym, trained in WORLD,
default kinematic).

Example:
  purl-gym benchmark --envs PurlReach-v0,PurlNavigate-v0 --policies planner,random \\
      --episodes 20 --seed 0 --out runs/bench --workers 2"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--envs", type=name_list, required=True, metavar="ID,ID",
                        help="environment ids, comma-separated")
    parser.add_argument("--policies", type=name_list, required=True, metavar="SPEC,SPEC",
                        help="policy specs, comma-separated (see above)")
    parser.add_argument("--episodes", type=bounded_int(1), default=20, help="episodes per cell (default 20)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the first episode")
    parser.add_argument("--disturbance", type=name_list, default=[], metavar="NAME[,NAME...]",
                        help="a disturbance axis: every cell also runs with each named "
                             "disturbance that applies to its env (push, goal-move, "
                             "cube-shift, cube-drop); default none")
    parser.add_argument("--base-models", type=name_list, default=["kinematic", "wheels"],
                        metavar="B,B", help="kinematic and/or wheels (default both)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory of this one run (created; must be empty)")
    parser.add_argument("--overwrite", action="store_true",
                        help="empty --out first if it holds an earlier benchmark")
    parser.add_argument("--workers", type=bounded_int(1, 256), default=1,
                        help="parallel worker processes (or Ray tasks in flight)")
    parser.add_argument("--backend", choices=EXECUTORS, default="process",
                        help="local processes, or Ray tasks (pip install 'purl-gym[ray]')")
    parser.add_argument("--address",
                        help="Ray cluster address HOST:PORT (or ray://HOST:PORT); one that does "
                             f"not answer within {RAY_CONNECT_TIMEOUT_S:g} s fails (default: "
                             "start a local Ray)")


def run(args: argparse.Namespace) -> dict:
    for env_id in args.envs:
        purl_env_id(env_id, "benchmark")
    report = benchmark(args.envs, args.policies, args.episodes,
                       lambda marker: run_directory(args.out, marker, args.overwrite), args.seed,
                       args.base_models, args.workers, args.backend, args.address,
                       args.disturbance)
    print(open(report["files"][2]).read(), end="")
    print("wrote " + ", ".join(report["files"]))
    return report
