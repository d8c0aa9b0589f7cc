"""Training steps per second, the fast pipeline against stock SB3: the same benchmark as
``purl-gym bench train``.

Usage: ``python benchmarks/bench_train.py --env PurlReach-v0 --algo sac --her [--json]``.
"""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "train", *sys.argv[1:]]))
