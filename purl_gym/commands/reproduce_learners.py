"""``purl-gym reproduce learners``: re-run a recorded training run from its own commands."""

from __future__ import annotations

import argparse
from pathlib import Path

from purl_gym.commands.arguments import bounded_int, existing_file, run_directory
from purl_gym_agents.common.run_directory import CONFIG_FILE
from purl_gym_agents.experiments.rerun import cheapest_record, comparison_rows, rerun
from purl_gym_agents.experiments.results import RESULTS_FILE, load_records

DESCRIPTION = """\
Re-run the cheapest recorded training run of an env (the record of results/learners.json with
the shortest wall time among those trained with pinned CPU kernels, which reproduce on another
x86-64 machine with AVX2; among all where none is) from its own training and evaluation
commands, into --out, and print our success and wall time beside the recorded ones.
--budget N trains for N steps instead of the record's budget (then the comparison is not like
for like, and the output says so).

Example:
  purl-gym reproduce learners --env PurlReach-v0 --out runs/reproduce-reach
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, metavar="ID", help="an env with recorded runs")
    parser.add_argument("--budget", type=bounded_int(1), default=None,
                        help="training steps (default: the record's)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="the new run's directory (empty or new; --overwrite replaces an "
                             "earlier training run there)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an earlier training run in --out")
    parser.add_argument("--file", type=Path, default=RESULTS_FILE,
                        help=f"the results file (default {RESULTS_FILE})")


def run(args: argparse.Namespace) -> dict:
    records = load_records(existing_file(args.file, "--file", "the learner results file"))
    record = cheapest_record(records, args.env)
    out = run_directory(args.out, CONFIG_FILE, overwrite=args.overwrite)
    report = rerun(record, out, args.budget, args.overwrite)
    print(f"\n{args.env}, seed {record['seed']}" + ("" if report["like_for_like"] else
          " (another budget: not a like-for-like comparison)"))
    for name, theirs, mine in comparison_rows(record, report["ours"]):
        print(f"  {name:<10} {theirs:<22} {mine}")
    return report
