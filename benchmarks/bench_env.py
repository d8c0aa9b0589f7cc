"""Environment steps per second against the physics floor: ``purl-gym bench env``.

Usage: ``python benchmarks/bench_env.py [--steps N] [--ids ID ...] [--base-model M] [--json]``
"""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "env", *sys.argv[1:]]))
