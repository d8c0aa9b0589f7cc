"""``purl-gym results table``: the learner table of docs/learners.md, generated from the results file."""

from __future__ import annotations

import argparse
from pathlib import Path

from purl_gym.commands.arguments import existing_file
from purl_gym.files import write_text
from purl_gym_agents.experiments.results import RESULTS_FILE, learner_table, load_records, render_tables

PAGE = Path("docs/learners.md")

DESCRIPTION = """\
Print the learner table made from the results file (one record per training run; one row per
env, world, method and budget with its seeds, the median and range of their success and each
seed's success with its 95 % interval), or check that the page's generated block matches it
(--check: exit 2 if not), or rewrite that block (--write). Run from the repository root.
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--file", type=Path, default=RESULTS_FILE,
                        help=f"the results file (default {RESULTS_FILE})")
    parser.add_argument("--page", type=Path, default=PAGE,
                        help=f"the page whose generated block holds the table (default {PAGE})")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true",
                      help="exit with status 2 if the page's table differs from the file's "
                           "(default: print the table)")
    mode.add_argument("--write", action="store_true",
                      help="rewrite the page's generated block from the file (default: print)")


def run(args: argparse.Namespace) -> dict:
    records = load_records(existing_file(args.file, "--file", "the learner results file"))
    if not (args.check or args.write):
        print(learner_table(records))
        return {"records": len(records)}
    page = args.page.read_text()
    wanted = render_tables(page, records)
    if args.check and wanted != page:
        raise ValueError(f"{args.page}'s learner table differs from {args.file}: run purl-gym "
                         f"results table --write")
    if args.write and wanted != page:
        write_text(args.page, wanted)
        print(f"{args.page}: learner table rewritten from {len(records)} records")
    else:
        print(f"{args.page}: learner table matches {args.file} ({len(records)} records)")
    return {"records": len(records), "page": str(args.page), "changed": wanted != page}
