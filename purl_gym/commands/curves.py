"""``purl-gym curves``: learning curves of training runs as PNGs, one per env."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import output_files, unit_interval
from purl_gym_agents.experiments.curves import first_reaching, load_curve, plot_learning_curves

DESCRIPTION = """\
Plot the learning curves of training runs (directories written by purl-gym train): the
success rate of the periodic evaluations (eval/evaluations.npz) against environment steps
and against wall time (eval/wall_time.csv; for older runs the TensorBoard log's times), the
runs of one env as a band from their minimum to their maximum around their median. Writes
learning_curves_<ENV>.png under --out, one per env among the runs. --compare draws a second
set of runs (another learner, say) as a second band in the same plots. For every run it
prints the first evaluation at or above --threshold: its environment steps and wall time.

Examples:
  purl-gym curves --runs runs/reach-s0 runs/reach-s1 runs/reach-s2 --out runs/curves
  purl-gym curves --runs runs/fast-s0 runs/fast-s1 --label "JAX learner" \\
      --compare runs/stock-s0 runs/stock-s1 --compare-label "stock SB3" --out runs/curves
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs", nargs="+", required=True, metavar="DIR",
                        help="training run directories (each with config.yml and eval/)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="directory for the PNGs (created; existing PNGs of the same envs "
                             "are refused unless --overwrite)")
    parser.add_argument("--label", default="seeds",
                        help="what the --runs are, in the legend (default: seeds)")
    parser.add_argument("--compare", nargs="+", default=[], metavar="DIR",
                        help="more run directories, drawn as a second band (default: none)")
    parser.add_argument("--compare-label", default="reference",
                        help="what the --compare runs are, in the legend (default: reference)")
    parser.add_argument("--threshold", type=unit_interval, default=0.9,
                        help="the success rate whose first evaluation is reported for each run "
                             "(default 0.9)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace existing learning-curve PNGs of the same envs")


def run(args: argparse.Namespace) -> dict:
    curves = [load_curve(path) for path in args.runs]
    compared = [load_curve(path) for path in args.compare]
    names = [f"learning_curves_{env}.png" for env in sorted({c.env_id for c in curves + compared})]
    out = output_files(args.out, names, overwrite=args.overwrite)
    written = plot_learning_curves(curves, out, label=args.label, reference=compared,
                                   reference_label=args.compare_label)
    for env_id, path in written.items():
        for runs, name in ((curves, args.label), (compared, args.compare_label)):
            final = [float(c.success[-1]) for c in runs if c.env_id == env_id]
            if final:
                print(f"{env_id}, {name}: {len(final)} runs, final evaluation success "
                      f"{min(final):.2f}-{max(final):.2f} -> {path}")
    print(f"first evaluation with success >= {args.threshold:g}:")
    records = []
    for group, runs in (("runs", curves), ("compare", compared)):
        for curve in runs:
            hit = first_reaching(curve, args.threshold)
            print(f"  {curve.run}: " + ("not reached" if hit is None else
                                        f"{hit[0]} steps, {hit[1] / 60:.1f} min"))
            records.append(_run_record(curve, hit, group))
    return {"written": {env: str(p) for env, p in written.items()}, "threshold": args.threshold,
            "runs": records}


def _seconds(value: float) -> float | None:
    """A wall time for strict JSON: ``None`` where it is unknown (NaN)."""
    return None if value != value else float(value)


def _run_record(curve, hit: tuple[int, float] | None, group: str) -> dict:
    return {"run": str(curve.run), "group": group, "env": curve.env_id,
            "timesteps": curve.timesteps.tolist(), "success": curve.success.tolist(),
            "wall_time_s": [_seconds(v) for v in curve.wall_time_s],
            "first_at_threshold": None if hit is None else
            {"timesteps": hit[0], "wall_time_s": _seconds(hit[1])}}
