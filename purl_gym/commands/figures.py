"""``purl-gym figures``: write the papers' figures, redone with our model, as PNGs."""

from __future__ import annotations

import argparse
import importlib
import pathlib
import sys
from collections.abc import Callable
from types import ModuleType

from purl_gym.commands.arguments import writable_directory

DESCRIPTION = """Write PNGs that redo the papers' figures with purl-gym's model, from every figure
provider: purl_gym_agents.papers.figures (the PURL-II paper: Fig. 10 cost landscape and
gradient-descent trace, Figs. 11-12 optimal configurations, the experiments' two-phase runs, the
posture controller's convergence) and purl_gym_agents.papers.measures_figures (the
performance-measure figures). A provider that cannot be imported or fails is reported and the
others still run. Prints each written path."""


def _purl2_paper_figures() -> ModuleType:
    from purl_gym_agents.papers import figures

    return figures


def _measures_paper_figures() -> ModuleType:
    from purl_gym_agents.papers import measures_figures

    return measures_figures


_BUILT_IN: dict[str, Callable[[], ModuleType]] = {
    "purl_gym_agents.papers.figures": _purl2_paper_figures,
    "purl_gym_agents.papers.measures_figures": _measures_paper_figures,
}

PROVIDERS = tuple(_BUILT_IN)
"""Import names of the modules whose ``make_figures(out_dir)`` runs, in this order."""


def _provider(name: str) -> ModuleType:
    """The figure provider ``name``: a built-in one by its own import, any other by its name.

    Raises
    ------
    ImportError
        If the provider, or what it needs, cannot be imported.
    """
    load = _BUILT_IN.get(name)
    return importlib.import_module(name) if load is None else load()


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=pathlib.Path, required=True, metavar="DIR",
                        help="output directory (created if missing; the figures' PNGs there "
                             "are rewritten)")


def run(args: argparse.Namespace) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    writable_directory(args.out)
    written: dict[str, list[str]] = {}
    errors: dict[str, str] = {}
    for name in PROVIDERS:
        try:
            paths = _provider(name).make_figures(args.out)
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
