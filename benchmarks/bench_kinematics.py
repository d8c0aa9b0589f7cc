"""Analytic FK + Jacobian against PyBullet; same as ``purl-gym bench kinematics``."""

import sys

from purl_gym.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", "kinematics", *sys.argv[1:]]))
