"""``purl-gym results robustness``: the disturbance table of docs/robustness.md and the README,
generated from benchmark runs."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from purl_gym.commands.arguments import existing_file
from purl_gym.files import write_text
from purl_gym_agents.experiments.robustness import (
    PAGES,
    ROBUSTNESS_FILE,
    load_report,
    render_robustness,
    robustness_table,
    summary_of,
)

DESCRIPTION = """\
The benchmark's disturbance axis as one table: success at the end of the episode without and
with each disturbance, a row per env, world and disturbance, a column per policy (planner,
feedback-planner, the shipped learner of that world, random), with the commands that made it.

--from DIR [DIR ...] reads the benchmark runs (each DIR/benchmark.json of purl-gym benchmark
--disturbance ...); without --from the summary file (--file) is read. Print the table, or
check that every page's generated block matches it (--check: exit 2 if not), or rewrite the
summary file from --from (if given) and every page's block from the summary (--write).
Run from the repository root.

Example (after the benchmarks of docs/robustness.md):
  purl-gym results robustness --from runs/robust/reach runs/robust/navigate \\
      runs/robust/carry runs/robust/pick-and-place --write"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--from", dest="runs", nargs="+", type=Path, metavar="DIR",
                        help="benchmark output directories (or their benchmark.json) whose "
                             "cells make the table (default: read --file)")
    parser.add_argument("--file", type=Path, default=ROBUSTNESS_FILE,
                        help=f"the summary file (default {ROBUSTNESS_FILE})")
    parser.add_argument("--page", type=Path, action="append",
                        help="a page whose generated block holds the table; repeat for more "
                             f"(default {', '.join(map(str, PAGES))})")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true",
                      help="exit with status 2 if a page's table differs from the summary")
    mode.add_argument("--write", action="store_true",
                      help="rewrite the summary file from --from (if given) and every page's "
                           "block from the summary file")


def run(args: argparse.Namespace) -> dict:
    if args.runs:
        summary = summary_of([load_report(path) for path in args.runs])
    else:
        summary = json.loads(existing_file(args.file, "--file", "the robustness summary").read_text())
    if not (args.check or args.write):
        print(robustness_table(summary))
        return {"cells": len(summary["cells"])}
    if args.write and args.runs:
        args.file.parent.mkdir(parents=True, exist_ok=True)
        write_text(args.file, json.dumps(summary, indent=1) + "\n")
        print(f"{args.file}: {len(summary['cells'])} cells from {len(args.runs)} benchmark runs")
    changed = []
    for page in args.page or PAGES:
        text = existing_file(page, "--page", "a page with the robustness block").read_text()
        wanted = render_robustness(text, summary)
        if wanted != text:
            changed.append(str(page))
            if args.write:
                write_text(page, wanted)
    if args.check and changed:
        raise ValueError(f"{', '.join(changed)}: the robustness table differs from "
                         f"{'--from' if args.runs else args.file}: run purl-gym results "
                         f"robustness --write")
    verb = "rewritten" if args.write else "matches"
    print(f"{', '.join(map(str, args.page or PAGES))}: robustness table {verb} "
          f"({len(summary['cells'])} cells)")
    return {"cells": len(summary["cells"]), "changed": changed}
