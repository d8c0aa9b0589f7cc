"""``purl-gym results record``: evaluate a training run and append its record to the results file."""

from __future__ import annotations

import argparse
import json
import shlex
import subprocess
from pathlib import Path

from purl_gym.commands.arguments import bounded_int, existing_file, seed
from purl_gym.commands.results_table import RESULTS_FILE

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


MODELS = {"final": "model.zip", "best": "eval/best_model.zip"}
"""The model of a run that ``--model`` names, by its path in the run directory."""


def _head_commit() -> str:
    """``git rev-parse HEAD`` of the working directory.

    Raises
    ------
    ValueError
        Outside a git repository (or without git), asking for ``--commit``.
    """
    try:
        done = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True)
    except FileNotFoundError:
        done = None
    if done is None or done.returncode != 0:
        raise ValueError("the working directory is not a git checkout: give the commit the run "
                         "was trained at with --commit")
    return done.stdout.strip()


def method_name(config: dict) -> str:
    """The method a run's ``config.yml`` describes: ``sac+her``, ``sac+her+50 demos`` (planner
    episodes in the replay buffer), ``sac+her+50 demos at 0.5`` (in a buffer of their own at
    that share of every minibatch), or the ``method`` it names itself (``bc+dagger``); a run
    of the JAX learner says so (``sac+her, jax``)."""
    if "method" in config:
        return config["method"]
    method = config["algo"] + ("+her" if config.get("her") else "")
    if config.get("demonstrations"):
        method += f"+{config['demonstrations']} demos"
        if config.get("demo_ratio") is not None:
            method += f" at {config['demo_ratio']:g}"
    if config.get("backend") == "jax":
        method += ", jax"
    return method


def run(args: argparse.Namespace) -> dict:
    import yaml

    from purl_gym.commands import evaluate
    from purl_gym_agents.results import check_record

    run_files = [existing_file(args.run / name, "--run", "a purl-gym train run writes it")
                 for name in ("config.yml", "result.json")]
    config = yaml.safe_load(run_files[0].read_text())
    trained = json.loads(run_files[1].read_text())
    if not shlex.split(args.train_command)[:2] == ["purl-gym", "train"]:
        raise ValueError("--train-command must be the purl-gym train command line of the run")
    commit = args.commit or _head_commit()
    model = args.run / MODELS[args.model]
    if not model.is_file():
        raise ValueError(f"{model} does not exist: the run has no {args.model} model")
    evaluate_command = (f"purl-gym evaluate --model {model} --env {config['env_id']} "
                        f"--episodes {args.episodes} --seed {args.seed}")
    parser = argparse.ArgumentParser()
    evaluate.configure(parser)
    summary = evaluate.run(parser.parse_args(shlex.split(evaluate_command)[2:]))
    method = method_name(config)
    record = check_record({
        "env": config["env_id"], "base_model": config["env_kwargs"].get("base_model", "kinematic"),
        "algo": config["algo"],
        "method": method + (", best evaluation" if args.model == "best" else ""),
        "seed": config["seed"], "timesteps": config["timesteps"], "commit": commit,
        "train_command": args.train_command, "evaluate_command": evaluate_command,
        "success_rate": summary["success_rate"], "success_ci95": summary["success_ci95"],
        "wall_time_s": trained["wall_time_s"], "success_once": summary["success_once_rate"],
        "steps_to_success": summary["steps_to_success"],
        "final_distance_m": summary["final_distance"], "numerics": config.get("numerics"),
        "learner": config.get("backend", "torch")})
    data = json.loads(args.file.read_text()) if args.file.exists() else {"records": []}
    data["records"].append(record)
    args.file.parent.mkdir(parents=True, exist_ok=True)
    args.file.write_text(json.dumps(data, indent=1) + "\n")
    print(f"{args.file}: recorded {record['env']} seed {record['seed']}: "
          f"{100 * record['success_rate']:.0f} % ({len(data['records'])} records)")
    return record
