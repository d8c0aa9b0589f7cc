"""``purl-gym reproduce mk-tables``: the MK robot's Tables 1-4, ours beside the paper's."""

from __future__ import annotations

import argparse
import math

from purl_gym.commands.arguments import bounded_int, seed
from purl_gym.metrics.mk import MKParameters, mk_measures
from purl_gym.metrics.motion_patterns import PAPER_TABLES, maximise_mobility, symmetry_images

DESCRIPTION = """\
Maximise the MK robot's compliance (Tables 1-2) and admittance (Tables 3-4) mobility
m = sqrt(det D) over the paper's box of band-limited wheel torques (|c_i0| <= 0.5,
|c_ij| <= 0.25; X = R^2 for k = 0, R^6 for k = 1) and print our optimum beside the paper's.

The model is the reading of docs/papers/measures.md §6 (friction k1 = k2 = 0, omega = 2 pi / T); the
options below evaluate other readings. Mobility is invariant under c -> -c and under swapping
the wheels, so our optimum is shown as the image closest to the paper's printed one. For
T >= 12 the frictionless model's global optimum spins the robot; the forward-driving branch
(c10, c20 >= 0) is reported beside it. "ours @ paper c" is our model evaluated at the paper's
optimal coefficients; --evaluate-only computes only that (seconds). The full run takes about
half an hour (a progress bar on stderr).
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--tables", default="1,2,3,4",
                        help="comma-separated table numbers (default: 1,2,3,4)")
    parser.add_argument("--horizons", default=None,
                        help="comma-separated horizons T to keep (default: the paper's)")
    parser.add_argument("--grid", type=bounded_int(1), default=21,
                        help="lattice points per axis of the global stage for k = 0 (default 21)")
    parser.add_argument("--samples", type=bounded_int(1), default=256,
                        help="random draws besides the 64 corners for k = 1 (default 256)")
    parser.add_argument("--starts", type=bounded_int(1), default=3,
                        help="local searches from the best distinct candidates (default 3)")
    parser.add_argument("--tolerance", type=float, default=5e-5,
                        help="final pattern-search step (default 5e-5)")
    parser.add_argument("--max-iterations", type=bounded_int(1), default=60,
                        help="pattern-search iterations at most (default 60)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the random draws")
    parser.add_argument("--no-forward", action="store_true",
                        help="skip the forward-branch optimum for T >= 12")
    parser.add_argument("--evaluate-only", action="store_true",
                        help="no optimisation: evaluate our model at the paper's coefficients "
                             "(fast; for comparing readings)")
    parser.add_argument("--omega", type=float, default=None,
                        help="fundamental frequency of (42) in rad/s (default 2 pi / T)")
    parser.add_argument("--friction", type=float, default=0.0,
                        help="wheel friction k1 = k2 of (41), N m s (default 0: not printed)")
    parser.add_argument("--pitch-inertia-factor", type=float, default=0.5,
                        help="beta of the body's pitch inertia beta m_c r_c^2 (printed 1/2)")


def _numbers(text: str, kind: type, name: str) -> list:
    try:
        return [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--{name} must be a comma-separated list of numbers, got {text!r}") \
            from None


def closest_image(c: list[float], reference: tuple[float, ...], harmonics: int) -> list[float]:
    """Among the images of ``c`` under the symmetries (all of equal mobility), the one closest
    to ``reference``."""
    import numpy as np

    images = symmetry_images(np.asarray(c), harmonics)
    best = np.argmin(np.sum((images - np.asarray(reference)) ** 2, axis=1))
    return images[best].tolist()


def _flags(result: dict) -> str:
    flags = [] if result.get("reliable", True) else ["unreliable"]
    flags += [] if result.get("converged", True) else ["search not converged"]
    flags += [] if result.get("resolved", True) else [
        f"unresolved: halving h = {result['step']:g} s changes m by {result['step_error']:.1e}"]
    return "".join(f"  {f}" for f in flags)


def _fmt_c(c: list[float] | tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{v:+.4f}" for v in c) + ")"


def run(args: argparse.Namespace) -> dict:
    from tqdm import tqdm

    tables = _numbers(args.tables, int, "tables")
    if not tables or any(t not in (1, 2, 3, 4) for t in tables):
        raise ValueError(f"--tables must list numbers among 1, 2, 3, 4, got {args.tables!r}")
    horizons = None if args.horizons is None else _numbers(args.horizons, float, "horizons")
    rows = [r for r in PAPER_TABLES if r.table in tables
            and (horizons is None or any(math.isclose(r.horizon, h) for h in horizons))]
    if not rows:
        raise ValueError("no table row matches --tables and --horizons")
    params = MKParameters(k1=args.friction, k2=args.friction,
                          pitch_inertia_factor=args.pitch_inertia_factor)
    settings = dict(grid=args.grid, samples=args.samples, starts=args.starts,
                    tolerance=args.tolerance, max_iterations=args.max_iterations,
                    seed=args.seed, params=params, omega=args.omega)
    out = []
    with tqdm(desc="mk-tables", unit="config") as bar:
        for row in rows:
            bar.set_postfix_str(f"table {row.table}, T = {row.horizon:g}")
            at_paper = mk_measures(row.coefficients, row.kind, row.horizon, params=params,
                                   omega=args.omega)
            bar.update()
            if args.evaluate_only:
                ours = {"c": list(row.coefficients), "value": float(at_paper.mobility),
                        "reliable": bool(at_paper.reliable)}
            else:
                best = maximise_mobility(row.kind, row.harmonics, row.horizon,
                                         progress=bar.update, **settings)
                ours = {"c": closest_image(best.coefficients.tolist(), row.coefficients,
                                           row.harmonics),
                        "value": best.value, "reliable": best.reliable,
                        "step_error": best.step_error, "converged": best.converged,
                        "resolved": best.resolved, "step": best.step}
            entry = {
                "table": row.table,
                "T": row.horizon,
                "kind": row.kind,
                "harmonics": row.harmonics,
                "ours": ours,
                "paper": {"c": list(row.coefficients), "value": row.value},
                "ours_at_paper_c": float(at_paper.mobility),
            }
            if row.horizon >= 12 and not (args.no_forward or args.evaluate_only):
                fwd = maximise_mobility(row.kind, row.harmonics, row.horizon, forward=True,
                                        progress=bar.update, **settings)
                entry["forward"] = {"c": fwd.coefficients.tolist(), "value": fwd.value,
                                    "reliable": fwd.reliable, "step_error": fwd.step_error,
                                    "converged": fwd.converged, "resolved": fwd.resolved,
                                    "step": fwd.step}
            out.append(entry)
    header = (f"{'table':>5} {'T':>4}  {'paper c':<52} {'paper m':>10}  {'our c':<52} "
              f"{'our m':>10} {'ours/paper':>10} {'ours @ paper c':>14}")
    print(f"MK robot, k1 = k2 = {args.friction:g}, beta = {args.pitch_inertia_factor:g}, "
          f"omega = {'2 pi / T' if args.omega is None else args.omega}")
    print(header)
    for e in out:
        print(f"{e['table']:>5} {e['T']:>4g}  {_fmt_c(e['paper']['c']):<52} "
              f"{e['paper']['value']:>10.4g}  {_fmt_c(e['ours']['c']):<52} "
              f"{e['ours']['value']:>10.4g} {e['ours']['value'] / e['paper']['value']:>10.3g} "
              f"{e['ours_at_paper_c']:>14.4g}" + _flags(e["ours"]))
        if "forward" in e:
            f = e["forward"]
            print(f"{'':>5} {'':>4}  {'forward branch (c10, c20 >= 0):':<52} {'':>10}  "
                  f"{_fmt_c(f['c']):<52} {f['value']:>10.4g} "
                  f"{f['value'] / e['paper']['value']:>10.3g}" + _flags(f))
    return {"rows": out, "mode": "evaluate" if args.evaluate_only else "optimise",
            "reading": {"friction": args.friction, "pitch_inertia_factor": args.pitch_inertia_factor,
                        "omega": args.omega}}
