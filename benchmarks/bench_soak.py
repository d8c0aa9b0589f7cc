"""Resident memory and PyBullet clients over a long run with resets: ``purl-gym bench soak``.

Usage: ``python benchmarks/bench_soak.py [--steps N] [--envs ID,ID] [--base-models B,B] [--json]``
"""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "soak", *sys.argv[1:]]))
