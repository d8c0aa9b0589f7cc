"""``purl-gym curves``: learning curves of training runs as PNGs, one per env."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import output_files

DESCRIPTION = """\
Plot the learning curves of training runs (directories written by purl-gym train): the
success rate of the periodic evaluations (eval/evaluations.npz) against environment steps
and against wall time (eval/wall_time.csv; for older runs the TensorBoard log's times), the
runs of one env as a band from their minimum to their maximum around their median. Writes
learning_curves_<ENV>.png under --out, one per env among the runs.

Example:
  purl-gym curves --runs runs/reach-s0 runs/reach-s1 runs/reach-s2 --out runs/curves
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--runs", nargs="+", required=True, metavar="DIR",
                        help="training run directories (each with config.yml and eval/)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="directory for the PNGs (created; existing PNGs of the same envs "
                             "are refused unless --overwrite)")
    parser.add_argument("--label", default="seeds", help="what the runs are, in the legend")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace existing learning-curve PNGs of the same envs")


def run(args: argparse.Namespace) -> dict:
    from purl_gym_agents.curves import load_curve, plot_learning_curves

    curves = [load_curve(path) for path in args.runs]
    names = [f"learning_curves_{env}.png" for env in sorted({c.env_id for c in curves})]
    out = output_files(args.out, names, overwrite=args.overwrite)
    written = plot_learning_curves(curves, out, label=args.label)
    for env_id, path in written.items():
        runs = [c for c in curves if c.env_id == env_id]
        final = [float(c.success[-1]) for c in runs]
        print(f"{env_id}: {len(runs)} runs, final evaluation success {min(final):.2f}-"
              f"{max(final):.2f} -> {path}")
    return {"written": {env: str(p) for env, p in written.items()},
            "runs": [{"run": str(c.run), "env": c.env_id, "timesteps": c.timesteps.tolist(),
                      "success": c.success.tolist(),
                      "wall_time_s": [None if v != v else float(v) for v in c.wall_time_s]}
                     for c in curves]}
