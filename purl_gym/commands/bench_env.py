"""``purl-gym bench env``: environment steps per second against the physics floor."""

from __future__ import annotations

import argparse

from purl_gym.benchmarks.env import PANDA_ID, SEED_STRIDE, bench_env
from purl_gym.commands.arguments import bounded_int, seed

DESCRIPTION = """\
Environment steps per second with seeded random actions, for each id and base model, and
the ratio of the env's time per step to the time PyBullet's stepSimulation takes for the
same sub-steps of the same rollout (the physics floor): inside every env step the calls to
stepSimulation are timed, so env and physics are measured on the same states in the same
run. Times are CPU times of this thread (time.thread_time), so other load on a shared
machine does not count; wall-clock rates are in the --json output too. A ratio of 1.15 means
the env adds 15 % on top of the physics. Resets happen outside the timed region. Medians over
--repeats, which go round-robin over all ids (and panda-gym), so a shared machine's drift
during the run affects them alike. Repeat r draws its own actions and starts its episodes at
seed S + 1000 r, so the figures cover several episodes of each id rather than one: where
random actions leave an object decides the physics cost of a whole episode.

When panda-gym is installed, PandaPickAndPlace-v3 is measured the same way in the same run.
Targets: ratio <= 1.2; steps per second >= panda-gym's on the same machine.
"""

def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=bounded_int(10), default=500,
                        help="env steps per repeat (default 500)")
    parser.add_argument("--repeats", type=bounded_int(1), default=3,
                        help="repeats; medians reported (default 3)")
    parser.add_argument("--ids", nargs="+", metavar="ID", default=None,
                        help="ids to measure (default: the four sparse Purl tasks)")
    parser.add_argument("--base-model", choices=("kinematic", "wheels", "both"), default="both",
                        help="base model(s) of the Purl envs (default both)")
    parser.add_argument("--seed", type=seed, default=0,
                        help="seed of the first repeat's episodes; later repeats add "
                             f"{SEED_STRIDE}")
    parser.add_argument("--no-panda", action="store_true", help="skip the panda-gym reference")


def run(args: argparse.Namespace) -> dict:
    result = bench_env(args.ids, args.base_model, args.steps, args.repeats, args.seed,
                       panda=not args.no_panda)
    results, panda = result["results"], result["panda_gym"]
    if panda is None and not args.no_panda:
        print(f"{PANDA_ID}: panda-gym is not installed (pip install panda-gym); skipped")
    print(f"{'id':<26}{'base model':<12}{'steps/s':>9}{'floor/s':>9}{'ratio':>8}   (CPU time)")
    for r in [*results, *([panda] if panda else [])]:
        print(f"{r['id']:<26}{r.get('base_model', '-'):<12}{r['steps_per_second']:>9.0f}"
              f"{r['floor_steps_per_second']:>9.0f}{r['ratio']:>8.3f}")
    worst = max(r["ratio"] for r in results)
    slowest = min(r["steps_per_second"] for r in results)
    print(f"largest ratio {worst:.3f} (target <= {result['targets']['ratio_max']:g})"
          + (f"; slowest {slowest:.0f} steps/s against panda-gym's {panda['steps_per_second']:.0f}"
             if panda else ""))
    return result
