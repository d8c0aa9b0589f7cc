"""The ``purl-gym`` command line.

Each subcommand lives in its own module, imported only when it runs (so ``purl-gym list``
never imports torch). A command module provides::

    DESCRIPTION: str                            # the text of ``purl-gym CMD --help``
    def configure(parser: argparse.ArgumentParser) -> None
    def run(args: argparse.Namespace) -> dict | None

``run`` prints its human-readable report and returns the results. Every subcommand accepts
``--json``; with it, the returned dict is printed as one JSON object on the last line.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from collections.abc import Sequence

import numpy as np

__all__ = ["COMMANDS", "main"]

# words -> (module, one-line help). A command is one word ("plan") or a group and a word
# ("bench env"). Only the module of the command being run is imported.
COMMANDS: dict[tuple[str, ...], tuple[str, str]] = {
    ("list",): ("purl_gym.commands.listing", "list the registered environments, one per line"),
    ("info",): ("purl_gym.commands.info", "versions of the stack and the robot parameters in use"),
    ("measures",): ("purl_gym.commands.measures",
                    "endogenous performance measures of one configuration of a system"),
    ("figures",): ("purl_gym.commands.figures", "write the papers' figures, redone, as PNGs"),
    ("bench", "env"): ("purl_gym.commands.bench_env",
                       "env steps per second against raw PyBullet stepping"),
    ("bench", "kinematics"): ("purl_gym.commands.bench_kinematics",
                              "FK + Jacobian against PyBullet's calculateJacobian"),
    ("bench", "measures"): ("purl_gym.commands.bench_measures",
                            "agility / mobility evaluation cost against solve_ivp and env steps"),
    ("bench", "planner"): ("purl_gym.commands.bench_planner",
                           "planner solvers against scipy.optimize.minimize"),
    ("bench", "train"): ("purl_gym.commands.bench_train",
                         "training steps per second, ours against stock stable-baselines3"),
    ("reproduce", "scenarios"): ("purl_gym.commands.reproduce_scenarios",
                                 "the PURL-II paper's Figs. 10-12 and experiments, ours beside theirs"),
    ("reproduce", "wheeled-jack"): ("purl_gym.commands.reproduce_wheeled_jack",
                                    "J J^T singular, dexterity matrix regular: the wheeled jack"),
    ("reproduce", "mk-tables"): ("purl_gym.commands.reproduce_mk_tables",
                                 "the MK robot's Tables 1-4, ours beside the paper's"),
    ("demo",): ("purl_gym.commands.demo",
                "the paper's experiment 1 (or 2) in PurlCarry-v0 with the planner policy"),
    ("plan",): ("purl_gym.commands.plan", "one optimal-configuration planner solve"),
    ("evaluate",): ("purl_gym.commands.evaluate", "success rate and episode metrics of a policy"),
    ("train",): ("purl_gym.commands.train", "train a stable-baselines3 agent"),
    ("benchmark",): ("purl_gym.commands.benchmark",
                     "planners against learners on identical seeded episodes"),
    ("collect",): ("purl_gym.commands.collect", "record policy rollouts as a Minari dataset"),
}

GROUP_HELP = {
    "bench": "performance benchmarks, each reported against a reference measured in the same run",
    "reproduce": "re-run the papers' numerical results and print ours beside theirs",
}


def _json_default(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def build_parser(argv: Sequence[str]) -> argparse.ArgumentParser:
    """Build the parser, importing only the module of the command named in ``argv``."""
    from purl_gym import __version__

    parser = argparse.ArgumentParser(
        prog="purl-gym",
        description="Gymnasium environments, the paper's planners and performance measures "
                    "for the PURL-II mobile manipulator.",
        epilog="Run 'purl-gym COMMAND --help' for the options of one command.",
    )
    parser.add_argument("--version", action="version", version=f"purl-gym {__version__}")
    top = parser.add_subparsers(dest="command", metavar="COMMAND")
    wanted = tuple(a for a in argv if not a.startswith("-"))[:2]
    groups: dict[str, argparse._SubParsersAction] = {}
    for words, (module_name, help_line) in COMMANDS.items():
        if len(words) == 2 and words[0] not in groups:
            group = top.add_parser(words[0], help=GROUP_HELP[words[0]],
                                   description=GROUP_HELP[words[0]])
            group.set_defaults(_group=group)
            groups[words[0]] = group.add_subparsers(dest="subcommand", metavar="SUBCOMMAND")
        sub = groups[words[0]] if len(words) == 2 else top
        selected = wanted[: len(words)] == words
        parser_kw = {"help": help_line, "description": help_line,
                     "formatter_class": argparse.RawDescriptionHelpFormatter}
        if not selected:
            sub.add_parser(words[-1], **parser_kw)
            continue
        module = importlib.import_module(module_name)
        parser_kw["description"] = getattr(module, "DESCRIPTION", help_line)
        cmd = sub.add_parser(words[-1], **parser_kw)
        module.configure(cmd)
        cmd.add_argument("--json", action="store_true",
                         help="print the results as one JSON object on the last line")
        cmd.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``purl-gym`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    module = getattr(args, "_module", None)
    if module is None:
        (getattr(args, "_group", None) or parser).print_help()
        return 2
    try:
        result = module.run(args)
    except (ValueError, FileNotFoundError, RuntimeError) as exc:
        print(f"purl-gym: error: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result if result is not None else {}, default=_json_default))
    return 0


if __name__ == "__main__":
    sys.exit(main())
