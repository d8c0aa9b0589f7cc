"""``purl-gym info``: versions of the stack and the robot parameters in use."""

from __future__ import annotations

import argparse
from importlib import metadata

from purl_gym.parameters import get_parameters

DESCRIPTION = """Print the versions of purl-gym and the packages it runs on, and the robot
parameters of one parameter set (all of them: geometry, limits, masses, gripper).

Versions are read from the installed distributions, so nothing heavy (torch) is imported."""

PACKAGES = ("purl-gym", "gymnasium", "pybullet", "numpy", "scipy", "torch", "stable-baselines3")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--geometry", default="purl2", choices=("purl2", "paper-sim"),
                        help="robot parameter set to print (default: purl2)")


def run(args: argparse.Namespace) -> dict:
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    params = get_parameters(args.geometry).as_dict()
    width = max(map(len, PACKAGES))
    for name, version in versions.items():
        print(f"{name:<{width}}  {version or 'not installed'}")
    print(f"\nrobot parameters ({args.geometry}; lengths m, angles rad, masses kg):")
    width = max(map(len, params))
    for key, value in params.items():
        shown = ", ".join(f"{v:g}" for v in value) if isinstance(value, tuple) else value
        print(f"  {key:<{width}}  {shown}")
    return {"versions": versions, "parameters": params}
