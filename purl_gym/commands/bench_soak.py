"""``purl-gym bench soak``: resident memory and PyBullet clients over a long run with resets."""

from __future__ import annotations

import argparse

from purl_gym.benchmarks.soak import CYCLE_STEPS, GROWTH_MAX, bench_soak
from purl_gym.commands.arguments import bounded_int, name_list, seed

DESCRIPTION = f"""\
Soak: each id (and base model, for the ids that take one) is stepped --steps times with
actions its seeded action space draws, reset whenever an episode ends, and every
--sample-every steps the process's resident memory (VmRSS) and the number of connected
PyBullet clients are read. Then the env is made, reset, stepped {CYCLE_STEPS} times and closed
--cycles times, the clients and memory read after each close.

Targets: no sample after the warm-up (--warm-up steps, default a tenth of --steps)
exceeds the RSS at the end of the warm-up by more than {100 * GROWTH_MAX:g} %;
the client count is the same at every sample, and every close gives back every client the
env connected. Rates are CPU time of this thread, resets and sampling included (wall-clock
rates in the --json output). Subjects of one call share the process: for figures free of
each other's memory, soak one subject per call. A Purl id steps at about 700-1800 steps/s
of CPU time, so the default million steps costs 10-25 CPU minutes per subject;
MKMotionPattern-v0 solves an ODE per step (tens of steps/s).
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=bounded_int(10), default=1_000_000,
                        help="env steps per subject, resets not counted (default 1000000)")
    parser.add_argument("--envs", type=name_list, default=None, metavar="ID,ID",
                        help="env ids, comma-separated (default: every registered id)")
    parser.add_argument("--base-models", type=name_list, default=["kinematic", "wheels"],
                        metavar="B,B", help="kinematic and/or wheels (default both)")
    parser.add_argument("--sample-every", type=bounded_int(1), default=None, metavar="K",
                        help="steps between samples (default: a hundredth of --steps)")
    parser.add_argument("--warm-up", type=bounded_int(0), default=None, metavar="W",
                        help="steps before the reference RSS, below --steps (default: a "
                             "tenth of --steps)")
    parser.add_argument("--cycles", type=bounded_int(2, 10_000), default=20,
                        help="make / reset / close cycles per subject (default 20)")
    parser.add_argument("--seed", type=seed, default=0,
                        help="seed of the action space and of the first reset")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f}"


def run(args: argparse.Namespace) -> dict:
    sample_every = args.sample_every or max(1, args.steps // 100)
    warm_up = args.steps // 10 if args.warm_up is None else args.warm_up
    if warm_up >= args.steps:
        raise ValueError(f"--warm-up must be below --steps ({args.steps}), got {warm_up}")
    if sample_every > args.steps:
        raise ValueError(f"--sample-every must be at most --steps ({args.steps}), got "
                         f"{sample_every}")
    result = bench_soak(args.envs, args.base_models, args.steps, sample_every, warm_up,
                        args.cycles, args.seed, progress=not args.no_progress)
    print(f"{'id':<26}{'base model':<12}{'steps':>9}{'steps/s':>9}{'RSS MiB warm-up':>17}"
          f"{'final':>8}{'growth':>9}{'peak':>8}{'clients':>9}{'cycles':>8}")
    for r in result["results"]:
        cycles = r["make_close"]
        print(f"{r['id']:<26}{r['base_model'] or '-':<12}{r['steps']:>9}"
              f"{r['steps_per_second']:>9.0f}{_mib(r['rss_warm_up_bytes']):>17}"
              f"{_mib(r['rss_final_bytes']):>8}{r['rss_growth_percent']:>8.2f}%"
              f"{r['rss_peak_growth_percent']:>7.2f}%"
              f"{r['connections_min']:>5}-{r['connections_max']:<3}"
              f"{'flat' if cycles['connections_flat'] else 'LEAK':>8}")
    targets = result["targets"]
    print(f"memory {'flat' if targets['memory_flat'] else 'NOT flat'} (peak growth after "
          f"warm-up <= {targets['growth_max_percent']:g} %); PyBullet clients "
          f"{'flat' if targets['connections_flat'] else 'NOT flat'}")
    return result
