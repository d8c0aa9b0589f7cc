"""``purl-gym figures``: write the papers' figures, redone with our model, as PNGs."""

from __future__ import annotations

import argparse
import importlib
import pathlib
import sys

DESCRIPTION = """Write PNGs that redo the papers' figures with purl-gym's model, from every figure
provider: purl_gym_agents.figures (the PURL-II paper: Fig. 10 cost landscape and gradient-descent trace,
Figs. 11-12 optimal configurations, the experiments' two-phase runs, the posture controller's
convergence) and purl_gym.metrics.figures (the performance-measure figures). A provider that
cannot be imported or fails is reported and the others still run. Prints each written path."""

PROVIDERS = ("purl_gym_agents.figures", "purl_gym.metrics.figures")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=pathlib.Path, required=True, metavar="DIR",
                        help="output directory (created if missing)")


def run(args: argparse.Namespace) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    args.out.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[str]] = {}
    errors: dict[str, str] = {}
    for name in PROVIDERS:
        try:
            provider = importlib.import_module(name)
            paths = provider.make_figures(args.out)
        except Exception as exc:  # one provider failing must not stop the others
            errors[name] = f"{type(exc).__name__}: {exc}"
            print(f"purl-gym figures: {name} failed: {errors[name]}", file=sys.stderr)
            continue
        written[name] = [str(p) for p in paths]
        for path in paths:
            print(path)
    if not written:
        raise RuntimeError("no figure provider succeeded: " + "; ".join(errors.values()))
    return {"written": written, "errors": errors}
