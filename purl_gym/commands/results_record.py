"""``purl-gym results record``: evaluate a training run and append its record to the results file."""

from __future__ import annotations

import argparse
from pathlib import Path

from purl_gym.commands.arguments import bounded_int, existing_file, seed
from purl_gym_agents.common.run_directory import CONFIG_FILE, RESULT_FILE
from purl_gym_agents.experiments.evaluation import evaluation_lines
from purl_gym_agents.experiments.recording import MODELS, record_run
from purl_gym_agents.experiments.results import RESULTS_FILE

DESCRIPTION = """\
Evaluate the model of a training run (its 100 seeded episodes by default, exactly as the
recorded evaluate command says) and append one record to the results file: env, world,
algorithm, seed, budget, commit, the training and evaluation commands, success with its 95 %
Wilson interval, the run's wall time, and the numerics settings it was trained with.

--model best records the run's best evaluated model instead of its final one
(eval/best_model.zip: the highest mean return of the periodic evaluations, whose episodes,
seeded from seed + 10000, are not the recorded ones); its method is marked "best evaluation".

Example:
  purl-gym results record --run runs/reach-s0 \\
      --train-command "purl-gym train --env PurlReach-v0 --algo sac --her --seed 0 --out runs/reach-s0"
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--run", type=Path, required=True, metavar="DIR",
                        help="a directory written by purl-gym train")
    parser.add_argument("--train-command", required=True,
                        help="the exact purl-gym train command that made the run (quoted)")
    parser.add_argument("--episodes", type=bounded_int(1), default=100,
                        help="evaluation episodes (default 100)")
    parser.add_argument("--seed", type=seed, default=0,
                        help="seed of the first evaluation episode (default 0)")
    parser.add_argument("--commit", default=None,
                        help="commit the run was trained at (default: git rev-parse HEAD here)")
    parser.add_argument("--model", choices=tuple(MODELS), default="final",
                        help="the run's final model.zip, or the best of its periodic "
                             "evaluations, eval/best_model.zip")
    parser.add_argument("--file", type=Path, default=RESULTS_FILE,
                        help=f"the results file to append to (default {RESULTS_FILE})")


def run(args: argparse.Namespace) -> dict:
    for name in (CONFIG_FILE, RESULT_FILE):
        existing_file(args.run / name, "--run", "a purl-gym train run writes it")
    done = record_run(args.run, args.train_command, args.file, args.episodes, args.seed,
                      args.commit, args.model)
    print("\n".join(evaluation_lines(done.evaluation, args.episodes)))
    record = done.record
    print(f"{args.file}: recorded {record['env']} seed {record['seed']}: "
          f"{100 * record['success_rate']:.0f} % ({done.total} records)")
    return record
