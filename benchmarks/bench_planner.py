"""Planner solvers against scipy.optimize.minimize: the same benchmark as ``purl-gym bench planner``.

Usage: ``python benchmarks/bench_planner.py [--repeat N] [--json]``.
"""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "planner", *sys.argv[1:]]))
