"""``purl-gym reproduce learners``: re-run a recorded training run from its own commands."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from purl_gym.commands.arguments import bounded_int, existing_file, run_directory
from purl_gym.commands.results_table import RESULTS_FILE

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


def cheapest_record(records: list[dict], env: str) -> dict:
    """The record of ``env`` with the shortest wall time (then the smallest budget), among the
    runs with pinned kernels if there are any: only those are expected to repeat elsewhere."""
    from purl_gym_agents.results import kernels

    mine = [r for r in records if r["env"] == env]
    if not mine:
        known = sorted({r["env"] for r in records})
        raise ValueError(f"no recorded run of {env!r}; recorded envs: {', '.join(known)}")
    pinned = [r for r in mine if kernels(r) != "unpinned"]
    return min(pinned or mine, key=lambda r: (r["wall_time_s"], r["timesteps"]))


def _with_option(tokens: list[str], name: str, value: str) -> list[str]:
    """``tokens`` with option ``name`` set to ``value`` (replaced, or appended)."""
    if name in tokens:
        i = tokens.index(name)
        return [*tokens[:i + 1], value, *tokens[i + 2:]]
    return [*tokens, name, value]


def retrain_command(record: dict, out: str, budget: int | None, overwrite: bool) -> list[str]:
    """The record's ``purl-gym train`` command as tokens, writing to ``out``, with the learner
    that trained it (``torch`` for records from before the JAX learner was the default) and,
    if given, ``budget`` steps."""
    tokens = _with_option(shlex.split(record["train_command"]), "--out", out)
    tokens = _with_option(tokens, "--learner", record.get("learner", "torch"))
    if budget is not None:
        tokens = _with_option(tokens, "--timesteps", str(budget))
    return [*tokens, "--overwrite"] if overwrite else tokens


def _run(module, tokens: list[str]) -> dict:
    parser = argparse.ArgumentParser(prog=" ".join(tokens[:2]))
    module.configure(parser)
    return module.run(parser.parse_args(tokens[2:]))


def run(args: argparse.Namespace) -> dict:
    from purl_gym.commands import evaluate, train
    from purl_gym_agents.results import kernels, load_records

    record = cheapest_record(
        load_records(existing_file(args.file, "--file", "the learner results file")), args.env)
    out = run_directory(args.out, "config.yml", overwrite=args.overwrite)
    train_tokens = retrain_command(record, str(out), args.budget, args.overwrite)
    print("training:  " + shlex.join(train_tokens))
    trained = _run(train, train_tokens)
    model = shlex.split(record["evaluate_command"])
    model = _with_option(model, "--model", str(out / "model.zip"))
    print("evaluating: " + shlex.join(model))
    ours = _run(evaluate, model)
    like_for_like = args.budget is None or args.budget == record["timesteps"]
    rows = [("", "recorded", "ours"),
            ("steps", f"{record['timesteps']}", f"{trained['timesteps']}"),
            ("success", f"{100 * record['success_rate']:.0f} % "
                        f"({100 * record['success_ci95'][0]:.0f}-{100 * record['success_ci95'][1]:.0f})",
             f"{100 * ours['success_rate']:.0f} % "
             f"({100 * ours['success_ci95'][0]:.0f}-{100 * ours['success_ci95'][1]:.0f})"),
            ("wall time", f"{record['wall_time_s']:.0f} s", f"{trained['wall_time_s']:.0f} s"),
            ("commit", record["commit"], "this checkout"),
            ("kernels", kernels(record), "pinned by the command line")]
    print(f"\n{args.env}, seed {record['seed']}" +
          ("" if like_for_like else " (another budget: not a like-for-like comparison)"))
    for name, theirs, mine in rows:
        print(f"  {name:<10} {theirs:<22} {mine}")
    return {"env": args.env, "record": record, "like_for_like": like_for_like,
            "ours": {"timesteps": trained["timesteps"], "wall_time_s": trained["wall_time_s"],
                     "success_rate": ours["success_rate"], "success_ci95": ours["success_ci95"]},
            "train_command": shlex.join(train_tokens), "evaluate_command": shlex.join(model)}
