"""The ``purl-gym`` command line.

Each subcommand lives in its own module, imported only when it runs (so ``purl-gym list``
never imports torch). A command module provides::

    DESCRIPTION: str                            # the text of ``purl-gym CMD --help``
    def configure(parser: argparse.ArgumentParser) -> None
    def run(args: argparse.Namespace) -> dict | None

``run`` prints its human-readable report and returns the results. Every subcommand accepts
``--json``; with it, the returned dict is printed as one JSON object on the last line.

Errors. A user mistake (a bad option value, an id a command cannot run, an output
directory that is a file, read-only or holds an earlier run, a file that is not what it
should be, a missing optional package) ends as one line on stderr, ``purl-gym: error:
...``, and exit status 2, before the command's expensive part where it can be known then.
Any other failure is one line ``purl-gym: internal error: ...`` and status 1 (set
``PURL_GYM_TRACEBACK=1`` for the traceback); Ctrl-C is status 130.

Strict JSON. The ``--json`` object parses with a strict parser (RFC 8259): no ``NaN`` or
``Infinity``. A value that is undefined is written as ``null``: a non-finite number (an
infinite condition number, a mean over nothing) also gets its reason, under the object's
``"undefined"`` member, keyed by its JSON pointer, e.g. ``{"kappa": null, "undefined":
{"/kappa": "Infinity"}}``; a quantity that does not exist for the run (the step of a
success that never came) is ``null`` alone, as each command's help says.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from collections.abc import Sequence

from purl_gym_agents.common.numerics import pin_numerics

__all__ = ["COMMANDS", "JSON_HELP", "main"]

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
    ("results", "table"): ("purl_gym.commands.results_table",
                           "the learner table, generated from results/learners.json"),
    ("results", "robustness"): ("purl_gym.commands.results_robustness",
                                "the disturbance table, generated from benchmark runs"),
    ("results", "record"): ("purl_gym.commands.results_record",
                            "evaluate a training run and append its record to the results file"),
    ("reproduce", "learners"): ("purl_gym.commands.reproduce_learners",
                                "re-run the cheapest recorded training run of an env, ours beside it"),
    ("curves",): ("purl_gym.commands.curves",
                  "learning curves of training runs (success against steps and wall time)"),
    ("collect",): ("purl_gym.commands.collect", "record policy rollouts as a Minari dataset"),
}

GROUP_HELP = {
    "bench": "performance benchmarks, each reported against a reference measured in the same run",
    "reproduce": "re-run the papers' numerical results and the recorded learner runs, and print "
                 "ours beside theirs",
    "results": "the results files (learners, disturbances) and the tables generated from them",
}


JSON_HELP = ("print the results as one strict JSON object on the last line (no NaN or "
             "Infinity: an undefined number is null and its reason is listed under "
             "\"undefined\"; a quantity the run did not have is null)")
EXTRAS = {"stable_baselines3": "train", "torch": "train", "yaml": "train", "tensorboard": "train",
          "ray": "ray", "minari": "offline", "h5py": "offline", "panda_gym": "bench"}
"""Optional packages -> the extra of purl-gym that installs them."""
USER_ERRORS = (ValueError, OSError, RuntimeError, argparse.ArgumentTypeError)
"""What a user's input can raise: reported in one line, exit status 2."""


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the descriptions' layout and ends every option's help with its default, unless
    the help says it or the option is required or a flag."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if "default" in text.lower() or action.required or action.default is None \
                or action.nargs == 0 or action.default is argparse.SUPPRESS \
                or not action.option_strings:  # a flag (nargs 0) has no default to show
            return text
        default = ",".join(map(str, action.default)) if isinstance(action.default, list | tuple) \
            else str(action.default)
        return f"{text} (default: {default.replace('%', '%%')})".lstrip()


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


def _missing_package(exc: ModuleNotFoundError) -> str:
    root = (exc.name or "").split(".")[0]
    extra = EXTRAS.get(root)
    hint = f" (pip install 'purl-gym[{extra}]')" if extra else ""
    return f"this command needs the package {root!r}{hint}"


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
                     "formatter_class": HelpFormatter}
        if not selected:
            sub.add_parser(words[-1], **parser_kw)
            continue
        module = importlib.import_module(module_name)
        parser_kw["description"] = getattr(module, "DESCRIPTION", help_line)
        cmd = sub.add_parser(words[-1], **parser_kw)
        module.configure(cmd)
        cmd.add_argument("--json", action="store_true", help=JSON_HELP)
        cmd.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``purl-gym`` console script; returns the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    pin_numerics()  # before any command computes with torch: runs reproduce across CPUs
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    module = getattr(args, "_module", None)
    if module is None:
        (getattr(args, "_group", None) or parser).print_help()
        return 2
    try:
        result = module.run(args)
        if args.json:
            from purl_gym_agents.common.rollout import strict_json

            print(strict_json(result if result is not None else {}))
    except KeyboardInterrupt:
        print("purl-gym: interrupted", file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:
        print(f"purl-gym: error: {_missing_package(exc)}", file=sys.stderr)
        return 2
    except USER_ERRORS as exc:
        print(f"purl-gym: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:
        if os.environ.get("PURL_GYM_TRACEBACK"):
            raise
        print(f"purl-gym: internal error: {type(exc).__name__}: {_one_line(exc)} (set "
              "PURL_GYM_TRACEBACK=1 for the traceback)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
