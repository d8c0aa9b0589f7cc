"""``purl-gym benchmark``: planners against learners on identical seeded episodes."""

from __future__ import annotations

import argparse
from pathlib import Path

from purl_gym.commands.arguments import bounded_int, name_list, purl_env_id, run_directory, seed
from purl_gym_agents.common.executors import WORKER_RETRIES
from purl_gym_agents.experiments.benchmark import (
    EXECUTORS,
    RAY_CONNECT_TIMEOUT_S,
    REPORT_FILE,
    benchmark,
)
from purl_gym_agents.experiments.journal import stored_arguments

DESCRIPTION = f"""Run each policy on the same seeded episodes (episode i is reset with seed S + i:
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
earlier benchmark there, one with a benchmark.json or a journal). Ids, policy specs and --out are checked
before any episode runs. In benchmark.json and --json, steps_to_success is null for a cell
with no success.

Resuming. --out DIR also holds journal/: the run's arguments (arguments.json) and one entry
per finished chunk of episodes (a cell's episodes on one worker), each written whole as the
chunk finishes. --resume DIR continues a run that was stopped (Ctrl-C, a kill, a machine that
went down) in place of --out DIR: only the episodes no entry holds run, and the outputs equal
those of a run that was never stopped, apart from the measured compute times
(compute_time_per_action in episodes.csv, compute_time_per_action_ms in benchmark.json, the
ms/action column of benchmark.md). --envs, --policies, --episodes, --seed, --base-models and
--disturbance may be left out (the run's own are used); one given with another value is
refused, naming it. --workers, --backend and --address may differ from the first part's.
--resume of a finished run (its benchmark.json written) runs nothing and changes nothing.
A worker that dies (killed, out of memory, a lost Ray node) does not fail the run: its chunks
run again, up to {WORKER_RETRIES} times.

Policies: planner, feedback-planner (the planner closed on the observation, Reach and
Navigate), random, and trained models as sac:PATH, td3:PATH, ddpg:PATH, ppo:PATH,
tqc:PATH (sb3-contrib's TQC), bc:PATH (a planner clone of train --algo bc), residual:PATH (a
correction learned on the planner, train --algo residual), model:PATH (a model written by
purl-gym train), pretrained:ID[/WORLD] (the planner-free model shipped with purl-gym for
the task, trained in WORLD, default kinematic) or planner-residual:ID[/WORLD] (a shipped
residual model, which runs the planner).

Example:
  purl-gym benchmark --envs PurlReach-v0,PurlNavigate-v0 --policies planner,random \\
      --episodes 20 --seed 0 --out runs/bench --workers 2"""


DEFAULTS = {"episodes": 20, "seed": 0, "base_models": ["kinematic", "wheels"], "disturbance": []}
"""The defaults of the arguments that decide the results; ``--resume`` takes the run's own
in place of them."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--envs", type=name_list, metavar="ID,ID",
                        help="environment ids, comma-separated (no default: required, except "
                             "with --resume)")
    parser.add_argument("--policies", type=name_list, metavar="SPEC,SPEC",
                        help="policy specs, comma-separated, see above (no default: required, "
                             "except with --resume)")
    parser.add_argument("--episodes", type=bounded_int(1),
                        help=f"episodes per cell (default {DEFAULTS['episodes']})")
    parser.add_argument("--seed", type=seed,
                        help=f"seed of the first episode (default {DEFAULTS['seed']})")
    parser.add_argument("--disturbance", type=name_list, metavar="NAME[,NAME...]",
                        help="a disturbance axis: every cell also runs with each named "
                             "disturbance that applies to its env (push, goal-move, "
                             "cube-shift, cube-drop); default none")
    parser.add_argument("--base-models", type=name_list, metavar="B,B",
                        help="kinematic and/or wheels (default both)")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--out", metavar="DIR",
                       help="output directory of this one run (created; must be empty; no "
                            "default: give --out or --resume)")
    where.add_argument("--resume", metavar="DIR",
                       help="continue the stopped run in DIR (its --out), running only the "
                            "episodes its journal lacks (a finished run: nothing); see "
                            "Resuming above (no default: give --out or --resume)")
    parser.add_argument("--overwrite", action="store_true",
                        help="empty --out first if it holds an earlier benchmark (refused "
                             "with --resume)")
    parser.add_argument("--workers", type=bounded_int(1, 256), default=1,
                        help="parallel worker processes (or Ray tasks in flight)")
    parser.add_argument("--backend", choices=EXECUTORS, default="process",
                        help="local processes, or Ray tasks (pip install 'purl-gym[ray]')")
    parser.add_argument("--address",
                        help="Ray cluster address HOST:PORT (or ray://HOST:PORT); one that does "
                             f"not answer within {RAY_CONNECT_TIMEOUT_S:g} s fails (default: "
                             "start a local Ray)")


def _run_arguments(args: argparse.Namespace) -> None:
    """Fill the arguments that decide the results and were left out: from the run to resume,
    else the defaults (--envs and --policies have none)."""
    if args.resume and args.overwrite:
        raise ValueError(f"--resume {args.resume} continues the run there and --overwrite "
                         "would empty it: give one of them")
    stored = stored_arguments(args.resume) if args.resume else {}
    for dest in ("envs", "policies", *DEFAULTS):
        option = "--" + dest.replace("_", "-")
        if getattr(args, dest) is None:
            if option not in stored and dest not in DEFAULTS:
                raise ValueError(f"{option} is required to start a benchmark (only --resume "
                                 "takes it from the run it continues)")
            setattr(args, dest, stored.get(option, DEFAULTS.get(dest)))


def run(args: argparse.Namespace) -> dict:
    _run_arguments(args)
    for env_id in args.envs:
        purl_env_id(env_id, "benchmark")
    finished = args.resume is not None and (Path(args.resume) / REPORT_FILE).is_file()
    claim = (lambda _: Path(args.resume)) if args.resume else \
        (lambda markers: run_directory(args.out, markers, args.overwrite))
    report = benchmark(args.envs, args.policies, args.episodes, claim, args.seed,
                       args.base_models, args.workers, args.backend, args.address,
                       args.disturbance, resume=args.resume is not None)
    print(open(report["files"][2]).read(), end="")
    print(f"nothing to run: the benchmark in {args.resume} is complete; its files: "
          if finished else "wrote ", end="")
    print(", ".join(report["files"]))
    return report
