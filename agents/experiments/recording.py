"""A training run's record in the results file (``purl-gym results record``): its model
evaluated on the recorded episodes, its commands, its commit and its numerics."""

from __future__ import annotations

import json
import shlex
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from purl_gym.files import write_text
from purl_gym_agents.common.run_directory import (
    BEST_MODEL_FILE,
    CONFIG_FILE,
    MODEL_FILE,
    RESULT_FILE,
    read_config,
)
from purl_gym_agents.experiments.evaluation import evaluate_policy, model_spec
from purl_gym_agents.experiments.results import check_record

__all__ = ["MODELS", "Recorded", "head_commit", "method_name", "record_run"]

MODELS = {"final": MODEL_FILE, "best": BEST_MODEL_FILE}
"""The model of a run that ``--model`` names, by its path in the run directory."""


def head_commit() -> str:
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
    that share of every minibatch), or the ``method`` it names itself (``bc+dagger``, with
    its :func:`~purl_gym_agents.learning.imitation_forms.recipe_name`); a run
    of the JAX learner says so (``sac+her, jax``)."""
    if "method" in config:  # an imitation run: its recipe too
        from purl_gym_agents.learning.imitation_forms import recipe_name  # torch: train extra

        return config["method"] + recipe_name(config.get("hyperparams") or {})
    method = config["algo"] + ("+her" if config.get("her") else "")
    if config.get("demonstrations"):
        method += f"+{config['demonstrations']} demos"
        if config.get("demo_ratio") is not None:
            method += f" at {config['demo_ratio']:g}"
    if config.get("backend") == "jax":
        method += ", jax"
    return method


@dataclass(frozen=True)
class Recorded:
    """The record appended, the evaluation it was made from, and the records the file holds."""

    record: dict[str, Any]
    evaluation: dict[str, Any]
    total: int


def record_run(run: Path, train_command: str, file: Path, episodes: int = 100, seed: int = 0,
               commit: str | None = None, model: str = "final") -> Recorded:
    """Evaluate the ``model`` (``final`` or ``best``) of the run directory ``run`` and append
    its record to the results ``file``.

    Raises
    ------
    ValueError
        If ``train_command`` is not a ``purl-gym train`` command line, the run has no such
        model, or the commit cannot be found.
    """
    config = read_config(run / CONFIG_FILE)
    trained = json.loads((run / RESULT_FILE).read_text())
    if not shlex.split(train_command)[:2] == ["purl-gym", "train"]:
        raise ValueError("--train-command must be the purl-gym train command line of the run")
    commit = commit or head_commit()
    path = run / (Path(trained["model_path"]).name if model == "final" else MODELS[model])
    if not path.is_file():
        raise ValueError(f"{path} does not exist: the run has no {model} model")
    evaluate_command = (f"purl-gym evaluate --model {path} --env {config['env_id']} "
                        f"--episodes {episodes} --seed {seed}")
    summary = evaluate_policy(model_spec(str(path)), config["env_id"], episodes, seed)
    record = check_record({
        "env": config["env_id"], "base_model": config["env_kwargs"].get("base_model", "kinematic"),
        "algo": config["algo"],
        "method": method_name(config) + (", best evaluation" if model == "best" else ""),
        "seed": config["seed"], "timesteps": config["timesteps"], "commit": commit,
        "train_command": train_command, "evaluate_command": evaluate_command,
        "success_rate": summary["success_rate"], "success_ci95": summary["success_ci95"],
        "wall_time_s": trained["wall_time_s"], "success_once": summary["success_once_rate"],
        "steps_to_success": summary["steps_to_success"],
        "final_distance_m": summary["final_distance"], "numerics": config.get("numerics"),
        "learner": config.get("backend", "torch")})
    data = json.loads(file.read_text()) if file.exists() else {"records": []}
    data["records"].append(record)
    file.parent.mkdir(parents=True, exist_ok=True)
    write_text(file, json.dumps(data, indent=1) + "\n")
    return Recorded(record, summary, len(data["records"]))
