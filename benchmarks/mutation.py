"""Mutation testing of the code users read their results from, with mutmut 3.

Each group names the functions it mutates and the test files that exercise them; mutmut runs
the selected tests once to learn which test reaches which function, then each mutant only
against the tests that reach its function. The run takes place in a staged copy under
``build/mutation/<group>`` where ``agents/`` is copied as ``purl_gym_agents`` (its import
name; mutmut names mutants by file path, and the trampolines must match the imported module).

Groups marked with a sample size run a seeded random sample of their mutants (the whole
kinematics and solver modules hold about 2500; the others run in full). Mutants listed in
``EQUIVALENT`` survive by construction (the reason is given beside each) and are excluded from
the score. The results go to ``results/mutation.json``; a group not run keeps its earlier
entry.

Usage (not part of the default ``pytest`` run; one worker, about half an hour for every group)::

    OMP_NUM_THREADS=1 nice -n 10 python benchmarks/mutation.py [--group NAME ...]
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import random
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from fnmatch import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGE = ROOT / "build" / "mutation"
RESULTS = ROOT / "results" / "mutation.json"
SEED = 0
DETECTED = ("killed", "timeout")
"""The statuses that count as killed: a failing test, or a test run past its time limit."""


@dataclass(frozen=True)
class Group:
    """Functions of one or more modules, the tests that exercise them, and an optional sample."""

    functions: dict[str, tuple[str, ...]]
    """Module (import name) -> function names (``Class.method`` for methods; ``*`` for all)."""
    tests: tuple[str, ...]
    sample: int | None = None
    data: tuple[str, ...] = ()
    """Repository files the tests read (copied beside the staged tests)."""


GROUPS: dict[str, Group] = {
    "task success": Group(
        {"purl_gym.tasks.base": ("is_single_pair", "goal_distance", "ObjectTask.measure",
                                 "ObjectTask.evaluate"),
         "purl_gym.tasks.navigate": ("heading_error", "NavigateTask.evaluate"),
         "purl_gym.tasks.reach": ("ReachTask.evaluate",),
         "purl_gym.tasks.pick_and_place": ("PickAndPlaceTask.measure",)},
        ("tests/test_task_success.py",)),
    "reward": Group(
        {"purl_gym.envs.reward": ("*",),
         "purl_gym.rewards.terms": ("*",),
         "purl_gym.rewards.task_terms": ("*",)},
        ("tests/test_task_success.py", "tests/test_goal_reward.py")),
    "rollout summaries": Group(
        {"purl_gym_agents.common.rollout": ("EpisodeRecord.as_dict", "summarize", "format_metric")},
        ("tests/test_aggregates.py", "tests/test_learner_tools.py::test_wilson_interval_and_means",
         "tests/test_learner_tools.py::test_one_rounding_rule_for_the_tables")),
    "strict json": Group(
        {"purl_gym_agents.common.rollout": ("_finite", "strict_json")},
        ("tests/test_strict_json.py",)),
    "benchmark aggregation": Group(
        {"purl_gym_agents.experiments.benchmark": ("_chunks", "_run_chunk", "_run_cells",
                                                   "_markdown", "write_outputs"),
         "purl_gym_agents.experiments.evaluation": ("evaluate_policy", "evaluation_lines")},
        ("tests/test_aggregates.py",
         "tests/test_learner_tools.py::test_episode_chunks_cover_every_seed_once")),
    "results summaries": Group(
        {"purl_gym_agents.experiments.results": ("enough_seeds", "_percent", "_span", "_rows",
                                                 "_comparisons", "success_difference",
                                                 "learner_table")},
        ("tests/test_results.py",), data=("results/learners.json", "docs/learners.md")),
    "metering": Group(
        {"purl_gym.envs.meter": ("*",)},
        ("tests/test_meter.py",)),
    "kinematics": Group(
        {"purl_gym.kinematics": ("*",)},
        ("tests/test_kinematics.py",), sample=120),
    "planner solver": Group(
        {"purl_gym_agents.control.planner": ("*",),
         "purl_gym_agents.control.plan_problem": ("*",)},
        # The optimality-identity test (14 s alone) is left out: per mutant it would cost
        # more than the rest of the file together.
        ("tests/test_planner.py", "--deselect",
         "tests/test_planner.py::test_optimality_identity_holds_at_every_stationary_point"),
        sample=100),
}

_INF_SIGN = ("the branch sees only +inf or -inf (NaN and finite values are decided before it), "
             "which every threshold between them sorts alike")
_ALLOW_NAN = ("_finite has replaced every non-finite float value by None before json.dumps, so "
              "allow_nan never sees one; it differs only on a non-finite float dict key, which "
              "the original refuses and the mutant writes as the string key \"NaN\" (strict JSON either way)")
_FLAG = ("the flag is 0.0 or 1.0 (measure writes float(bool)), which 0.5 splits alike under "
         "> and >=")
_PAIR_AS_BATCH = ("a single pair then takes the batch branch: the same IEEE operations in the same "
                  "order on numpy scalars, returning numpy.float64, itself a float")
_TOTAL = ("every term value is a float or a float array already (as_values), so the sum is one "
          "too; an empty sum is the int 0, which float() turns into 0.0 either way")
_TRIM = "trim='k' is numpy's default for format_float_positional"
_WILSON_TOP = ("for k < n the Wilson upper bound is below 1 (by 8.8e-5 or more for every n up to "
               "2000), so a clamp at 1 or at 2 never acts")
_NEWLINE = ("on POSIX the text layer translates no line end, so newline=None writes the csv "
            "module's \\r\\n as newline='' does (the two differ on Windows only)")
_MEAN = ("success rates are floats; an integer or boolean array would give numpy the same float64 "
         "means and resamples")
_ONE_SIDE = ("the other goal is still made float64, and numpy promotes the float32 side exactly "
             "before any arithmetic on the two: the same numbers")
_POLICY_SEED = ("run_episode reseeds the random baseline from each episode's seed before its first "
                "action, and no other built-in policy draws from the load-time seed")
_NONEMPTY = "_chunks never makes a chunk without seeds, so the else branch is never taken"
_THREADS = ("a worker's thread settings: the runs here export OMP_NUM_THREADS already (setdefault "
            "writes nothing), and thread counts change the speed of the workers, not the records "
            "of the built-in policies")
_WRAP_SHIFT = ("(a - pi) and (a + pi) differ by 2 pi, which the modulo removes: the two agree up "
               "to the rounding of one addition")
_FALSY = "_model tests its flag for truth only: None asks for what False asks for"
_ZIP = "names is built from terms one to one: the two never differ in length"
_OBJECT = "numpy makes a list of dicts an object array without being told, and keeps one"
EQUIVALENT: dict[str, str] = {
    "purl_gym.tasks.base.x_goal_distance__mutmut_1": _PAIR_AS_BATCH,
    "purl_gym.tasks.base.x_goal_distance__mutmut_2": _PAIR_AS_BATCH,
    "purl_gym.tasks.navigate.xǁNavigateTaskǁevaluate__mutmut_1": _PAIR_AS_BATCH,
    "purl_gym.tasks.navigate.xǁNavigateTaskǁevaluate__mutmut_2": _PAIR_AS_BATCH,
    "purl_gym.tasks.base.xǁObjectTaskǁevaluate__mutmut_13": _FLAG,
    **{f"purl_gym.tasks.base.x_goal_distance__mutmut_{k}": _ONE_SIDE for k in (21, 23, 26, 28)},
    **{f"purl_gym.tasks.navigate.x_heading_error__mutmut_{k}": _ONE_SIDE for k in (3, 5, 8, 10)},
    **{f"purl_gym.tasks.navigate.xǁNavigateTaskǁevaluate__mutmut_{k}": _ONE_SIDE
       for k in (30, 32, 35, 37)},
    "purl_gym.tasks.pick_and_place.xǁPickAndPlaceTaskǁmeasure__mutmut_2": (
        "ObjectTask.measure reads only the cube state and the contacts, never the robot state"),
    "purl_gym.rewards.task_terms.xǁObjectReachǁreward__mutmut_8": _FLAG,
    "purl_gym.envs.reward.xǁGoalRewardǁ__call____mutmut_41": _TOTAL,
    "purl_gym.envs.reward.xǁGoalRewardǁ__call____mutmut_43": _TOTAL,
    "purl_gym.envs.reward.xǁGoalRewardǁterms_and_evaluation__mutmut_21": _ZIP,
    "purl_gym.envs.reward.xǁGoalRewardǁterms_and_evaluation__mutmut_24": _ZIP,
    "purl_gym.envs.reward.xǁGoalRewardǁterms_and_evaluation__mutmut_25": _ZIP,
    "purl_gym.rewards.terms.x_info_values__mutmut_8": _OBJECT,
    "purl_gym.rewards.terms.x_info_values__mutmut_10": _OBJECT,
    "purl_gym.envs.meter.xǁEpisodeMeterǁadvance__mutmut_16": (
        "the unwrapped heading is read only as (theta - theta_0)^2, which turning every "
        "increment's sign leaves as it is"),
    "purl_gym_agents.common.rollout.x_format_metric__mutmut_20": _TRIM,
    **{f"purl_gym_agents.experiments.results.x_success_difference__mutmut_{k}": _MEAN
       for k in (5, 7, 9, 11)},
    "purl_gym_agents.experiments.evaluation.x_evaluate_policy__mutmut_17": _POLICY_SEED,
    "purl_gym_agents.experiments.evaluation.x_evaluate_policy__mutmut_20": _POLICY_SEED,
    **{f"purl_gym_agents.experiments.benchmark.x__run_chunk__mutmut_{k}": _THREADS
       for k in (2, 5, 6, 7, 9)},
    **{f"purl_gym_agents.experiments.benchmark.x__run_chunk__mutmut_{k}": _POLICY_SEED
       for k in (25, 28, 29)},
    "purl_gym_agents.experiments.benchmark.x__run_chunk__mutmut_30": _NONEMPTY,
    "purl_gym_agents.experiments.benchmark.x__run_chunk__mutmut_32": _NONEMPTY,
    "purl_gym_agents.experiments.benchmark.x_write_outputs__mutmut_23": _NEWLINE,
    "purl_gym.kinematics.x_wrap_angle__mutmut_8": _WRAP_SHIFT,
    "purl_gym_agents.control.planner.x__solve_scipy__mutmut_14": (
        "lower and upper are built together, one entry per variable: the two never differ in length"),
    "purl_gym_agents.control.planner.x__solve_fast__mutmut_46": _FALSY,
    "purl_gym_agents.control.planner.x__solve_fast__mutmut_37": (
        "every way out of the loop sets the reason (_stops, or the failed line search), so the "
        "initial one is never read"),
    "purl_gym_agents.control.plan_problem.xǁPlanProblemǁcost_and_gradient__mutmut_3": _FALSY,
    "purl_gym.kinematics.x_arm_inverse_kinematics__mutmut_58": (
        "differs only where the computed |cos q3| is 1 + 1e-12 to the last bit: the edge of a "
        "rounding tolerance, not a threshold any input is meant to sit on"),
    "purl_gym_agents.experiments.benchmark.x_write_outputs__mutmut_26": _NEWLINE,
    "purl_gym_agents.common.rollout.x_summarize__mutmut_69": _WILSON_TOP,
    "purl_gym_agents.common.rollout.x__finite__mutmut_18": _INF_SIGN,
    "purl_gym_agents.common.rollout.x__finite__mutmut_19": _INF_SIGN,
    "purl_gym_agents.common.rollout.x_strict_json__mutmut_16": _ALLOW_NAN,
    "purl_gym_agents.common.rollout.x_strict_json__mutmut_19": _ALLOW_NAN,
    "purl_gym_agents.common.rollout.x_strict_json__mutmut_20": _ALLOW_NAN,
}
"""Mutant name -> why no test can tell it from the original."""


def _file_of(module: str) -> str:
    parts = module.split(".")
    return "/".join(parts) + ".py"


def _pattern(module: str, function: str) -> str:
    """The mutmut name pattern of ``function``'s mutants (``x_f`` or ``xǁClassǁmethod``)."""
    if function == "*":
        return f"{module}.*"
    if "." in function:
        cls, method = function.split(".")
        return f"{module}.xǁ{cls}ǁ{method}__mutmut_*"
    return f"{module}.x_{function}__mutmut_*"


def _stage(name: str, group: Group) -> Path:
    """A fresh copy of the sources and tests with the group's mutmut configuration."""
    stage = STAGE / name.replace(" ", "_")
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    shutil.copytree(ROOT / "purl_gym", stage / "purl_gym", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "agents", stage / "purl_gym_agents",
                    ignore=shutil.ignore_patterns("__pycache__", "pretrained"))
    files = sorted({_file_of(m) for m in group.functions})
    config = (ROOT / "pyproject.toml").read_text()
    config += "\n[tool.mutmut]\n" + "\n".join([
        'source_paths = ["purl_gym", "purl_gym_agents"]',
        f"only_mutate = {json.dumps(files)}",
        f"pytest_add_cli_args_test_selection = {json.dumps(list(group.tests))}",
        # Folders: mutmut copies a single file only into a folder that exists already.
        f"also_copy = {json.dumps(sorted({p.split('/')[0] for p in group.data}))}",
    ]) + "\n"
    for path in group.data:
        (stage / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / path, stage / path)
    (stage / "pyproject.toml").write_text(config)
    shutil.copytree(ROOT / "tests", stage / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    return stage


def _mutant_names(stage: Path, group: Group) -> list[str]:
    """Every mutant of the group's functions (mutmut's own names), sampled where asked."""
    from mutmut.mutation.file_mutation import mutate_file_contents

    names = []
    cwd = os.getcwd()
    os.chdir(stage)  # mutmut reads its configuration from the working directory
    try:
        for module, functions in group.functions.items():
            path = _file_of(module)
            made = mutate_file_contents(path, Path(path).read_text()).mutant_names
            patterns = [_pattern(module, f) for f in functions]
            names += [f"{module}.{n}" for n in made
                      if any(fnmatch(f"{module}.{n}", p) for p in patterns)]
    finally:
        os.chdir(cwd)
    if group.sample is not None and group.sample < len(names):
        names = sorted(random.Random(SEED).sample(sorted(names), group.sample))
    return names


def _statuses(stage: Path, names: list[str]) -> dict[str, str]:
    from mutmut.stats import status_by_exit_code

    found: dict[str, str] = {}
    for meta in (stage / "mutants").rglob("*.py.meta"):
        codes = json.loads(meta.read_text())["exit_code_by_key"]
        found.update({k: status_by_exit_code[v] for k, v in codes.items()})
    return {n: found.get(n, "not checked") for n in names}


def _diffs(stage: Path, names: list[str]) -> dict[str, str]:
    """The changed lines of each mutant (mutmut's ``show`` without its header)."""
    from mutmut.mutation.diff_apply import get_diff_for_mutant

    cwd = os.getcwd()
    os.chdir(stage)
    try:
        shown = {n: get_diff_for_mutant(n, path=_file_of(n.rsplit(".", 1)[0])) for n in names}
    finally:
        os.chdir(cwd)
    return {n: "\n".join(line for line in text.splitlines()
                         if line[:1] in "+-" and line[:3] not in ("+++", "---"))
            for n, text in shown.items()}


def run_group(name: str, group: Group) -> dict:
    """Stage, run and tally one group."""
    stage = _stage(name, group)
    names = _mutant_names(stage, group)
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children", "1", *names],
                   cwd=stage, check=False, env={**os.environ, "OMP_NUM_THREADS": "1"})
    return recount(name, group, time.monotonic() - start)


def recount(name: str, group: Group, wall: float) -> dict:
    """Tally the group's staged run as it stands (after :data:`EQUIVALENT` changed, say)."""
    stage = STAGE / name.replace(" ", "_")
    statuses = _statuses(stage, _mutant_names(stage, group))
    return tally(name, group, statuses, wall,
                 _diffs(stage, [n for n, s in statuses.items() if s not in DETECTED]))


def tally(name: str, group: Group, statuses: dict[str, str], wall: float, diffs: dict[str, str]) -> dict:
    """Per-module counts and the score ``killed / (mutants - equivalent)``."""
    modules = {}
    for module in group.functions:
        mine = {n: s for n, s in statuses.items() if n.startswith(module + ".")}
        killed = sum(s in DETECTED for s in mine.values())
        equivalent = sorted(n for n, s in mine.items() if n in EQUIVALENT and s not in DETECTED)
        survived = sorted(n for n, s in mine.items() if s not in DETECTED and n not in EQUIVALENT)
        scored = len(mine) - len(equivalent)
        modules[module] = {
            "functions": list(group.functions[module]),
            "mutants": len(mine), "killed": killed, "survived": len(survived),
            "of_which_timeout": sum(s == "timeout" for s in mine.values()),
            "equivalent": len(equivalent),
            "score": round(killed / scored, 4) if scored else None,
            "survivors": [{"mutant": n, "status": mine[n], "diff": diffs.get(n, "")}
                          for n in survived],
            "equivalents": [{"mutant": n, "why": EQUIVALENT[n], "diff": diffs.get(n, "")}
                            for n in equivalent],
        }
    return {"tests": list(group.tests), "sample": group.sample, "seed": SEED if group.sample else None,
            "wall_s": round(wall, 1), "modules": modules}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", action="append", choices=sorted(GROUPS),
                        help="run only this group (repeatable; default: every group)")
    parser.add_argument("--recount", action="store_true",
                        help="count the last run of each group again without running it")
    args = parser.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True, check=False).stdout.strip()
    for name in args.group or list(GROUPS):
        results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {"groups": {}}
        if args.recount:
            last = results["groups"][name]
            entry = {**recount(name, GROUPS[name], last["wall_s"]),
                     "commit": last["commit"], "tool": last.get("tool")}
        else:
            entry = {**run_group(name, GROUPS[name]), "commit": commit,
                     "tool": f"mutmut {importlib.metadata.version('mutmut')}"}
        results["groups"][name] = entry
        results["command"] = "OMP_NUM_THREADS=1 nice -n 10 python benchmarks/mutation.py"
        results["score"] = ("killed / (mutants - equivalent); killed includes the mutants whose "
                            "tests ran past mutmut's time limit (of_which_timeout)")
        RESULTS.write_text(json.dumps(results, indent=1, ensure_ascii=False) + "\n")
        for module, counts in entry["modules"].items():
            print(f"{name:22s} {module:42s} {counts['mutants']:4d} mutants {counts['killed']:4d} killed "
                  f"{counts['survived']:4d} survived {counts['equivalent']:3d} equivalent  "
                  f"score {counts['score']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
