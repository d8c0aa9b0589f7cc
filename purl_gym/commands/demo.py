"""``purl-gym demo``: the PURL-II paper's experiment in ``PurlCarry-v0`` with the planner policy."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from purl_gym.commands.arguments import output_files, writable_directory
from purl_gym.scenarios import get_scenario
from purl_gym_agents.papers.demo import (
    SCENARIOS,
    comparison,
    image_names,
    own_files,
    record_name,
    run_demo,
    write_images,
)

DESCRIPTION = """Run the PURL-II paper's experiment 1 (or --scenario exp2) in PurlCarry-v0 with the
planner policy: the platform carries the held cube to the target stand (the two-phase scheme:
Lyapunov approach, hand-over, planner, converge), lowers it onto the stand and lets it go.
Prints the outcome beside the paper's reported numbers and writes DIR/demo_<scenario>.gif and
DIR/demo_<scenario>_strip.png (headless, TinyRenderer; the strip's frames are labelled with
their step and time); --render shows the run in PyBullet's GUI instead (needs a display) and
writes no images. Images the demo wrote itself are replaced, and the command says so (it
keeps their digests in DIR/demo_<scenario>.json), so the command can be run again; any other
file of those names in DIR is refused before the run (--overwrite replaces it too).

The printed numbers: lengths in m, angles in deg. "W_m at the hand-over" is the diagonal
(w_x, w_y, w_z) of the mobility weights of eq. (30) the planner used at the hand-over (the
cost's weights on the platform's x, y and lift moves, 1/m^2): w_x and w_y grow with the
platform's mobility along x and y, and w_z = k1 / ((z_d - z_tool)^2 + eps_z) is 1 / eps_z =
100 when the tool is already at the goal's height (the lift is then held). The paper's
column is its real robot's. "purl-gym reproduce scenarios --only exp1" runs the paper's
two-phase scheme on the ideal kinematics of the point of action; the demo runs the planner
policy in the simulated Carry task (the cube held, lowered onto the stand and released,
control steps of 0.04 s), whose hand-over state differs, so its hand-over W_m, heading and
wheel distances differ from that command's too.

Examples:
  purl-gym demo
  purl-gym demo --scenario exp2 --base-model wheels --out runs/demo --json"""

def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", choices=SCENARIOS, default="exp1",
                        help="the paper's experiment to run (default exp1)")
    parser.add_argument("--out", default="runs/demo", metavar="DIR",
                        help="directory of the GIF and the PNG strip (default runs/demo)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace files of the images' names in DIR that the demo did not "
                             "write (its own earlier images are always replaced)")
    parser.add_argument("--render", action="store_true",
                        help="show the run in PyBullet's GUI (needs a display; no images written)")
    parser.add_argument("--base-model", choices=("kinematic", "wheels"), default="kinematic",
                        help="the env's base model (default kinematic, the paper's assumption)")


def run(args: argparse.Namespace) -> dict:
    replaced: list[str] = []
    if not args.render:
        replaced = own_files(writable_directory(args.out), args.scenario)
        others = [n for n in (*image_names(args.scenario), record_name(args.scenario))
                  if n not in replaced]
        output_files(args.out, others, args.overwrite)
    result = run_demo(args.scenario, args.base_model, args.render)
    reported = get_scenario(args.scenario).reported
    rows = comparison(result, reported)
    print(f"PurlCarry-v0 {args.scenario} ({args.base_model} base), planner policy: "
          f"{'success' if result.success else 'FAILED'} after {result.steps} steps "
          f"(first success at step {result.steps_to_success}), platform path "
          f"{result.path_length:.2f} m, {result.wall_time:.1f} s")
    width = max(len(r[0]) for r in rows)
    print(f"  {'':<{width}}  {'ours':<28}paper")
    for name, ours, theirs in rows:
        print(f"  {name:<{width}}  {ours:<28}{theirs}")
    print("  (lengths m, angles deg; the paper's numbers are its real robot's, and its "
          "experiment-1 end state satisfies no cost of the form (29): see purl-gym reproduce "
          "scenarios and docs/papers/purl2.md §2.6. W_m is eq. (30)'s; its w_z is 1 / eps_z = "
          "100 when the tool starts the plan at the goal's height. purl-gym demo --help says "
          "why these differ from reproduce scenarios.)")
    images = {}
    if not args.render:
        gif, strip = write_images(result, args.out)
        images = {"gif": str(gif), "strip": str(strip)}
        print(f"  wrote {gif} ({gif.stat().st_size / 1e6:.2f} MB, {len(result.frames)} frames) "
              f"and {strip}" + (", replacing the demo's earlier images" if replaced else ""))
        images["replaced"] = [str(Path(args.out) / n) for n in replaced
                              if n in image_names(args.scenario)]
    return {"scenario": result.scenario, "base_model": result.base_model,
            "success": result.success, "steps": result.steps,
            "steps_to_success": result.steps_to_success, "target": result.target.tolist(),
            "final_point_of_action": result.cube.tolist(), "error": result.error.tolist(),
            "heading_deg": math.degrees(result.heading),
            "release_arm_deg": None if result.release_arm is None
            else np.degrees(result.release_arm).tolist(),
            "wheel_distances_m": list(result.wheel_distances),
            "path_length": result.path_length,
            "handover_weights": None if result.handover_weights is None
            else result.handover_weights.tolist(),
            "wall_time_s": result.wall_time, "paper": reported,
            "comparison": [list(r) for r in rows], **images}
