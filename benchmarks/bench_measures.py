"""Benchmark of the endogenous measures: the same run as ``purl-gym bench measures``.

Usage: ``python benchmarks/bench_measures.py [--json] [--repeats N] [--batch N]``.
"""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "measures", *sys.argv[1:]]))
