"""``purl-gym bench measures``: cost of the endogenous measures against references run alongside."""

from __future__ import annotations

import argparse
from typing import Any

from purl_gym.benchmarks.measures import bench_measures
from purl_gym.commands.arguments import bounded_int, positive_number, seed

DESCRIPTION = """\
Costs of the endogenous measures, each beside a reference measured in the same run (medians
over --repeats):

1. one kinematic agility evaluation of PURL-II (purl2 set, T = 1 s, constant command, the
   closed-form quadrature) and one measure() of the five measure-based reward terms, against
   10 PyBullet sub-steps (one env step at 25 Hz) of the PURL-II URDF on a plane; target: at
   most 20 % of the env step;
2. one MK compliance-mobility evaluation at T = --mk-horizon (default 7) against scipy
   solve_ivp (DOP853, rtol 1e-9) of the same trajectory and Lyapunov equation, single and per
   configuration of a batch of --batch (default 256); relative errors against a tight
   (rtol 1e-12) solve_ivp; target: 10x faster with relative error at most 1e-5.
"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--repeats", type=bounded_int(1), default=7, help="timing repeats (default 7)")
    parser.add_argument("--batch", type=bounded_int(1), default=256,
                        help="configurations of the batched MK evaluation (default 256)")
    parser.add_argument("--mk-horizon", type=positive_number, default=7.0,
                        help="T of the MK evaluation (default 7)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the batch's configurations")


def _print_report(result: dict[str, Any]) -> None:
    env_step, mk = result["env_step_reference_s"], result["mk_compliance"]
    agility, terms_time = result["purl2_agility"]["median_s"], result["reward_terms"]["median_s"]
    print(f"reference: 10 PyBullet sub-steps (one env step) of the PURL-II URDF  "
          f"{env_step * 1e6:9.1f} us")
    print(f"PURL-II kinematic agility, T = 1 s (quadrature)               {agility * 1e6:9.1f} us"
          f"  = {agility / env_step:6.1%} of the env step (target <= 20 %)")
    print(f"measure() of the 5 measure-based reward terms                   "
          f"{terms_time * 1e6:9.1f} us  = {terms_time / env_step:6.1%} of the env step")
    print(f"\nMK compliance mobility, T = {mk['T']:g}, c = {tuple(mk['c'])}: tight solve_ivp value "
          f"{mk['value_tight']:.10g}")
    print(f"  solve_ivp DOP853 rtol 1e-9          {mk['solve_ivp_dop853_rtol1e-9_s'] * 1e3:10.2f} ms"
          f"   rel. error {mk['rel_error_solve_ivp_1e-9']:.1e}")
    print(f"  ours, one configuration             {mk['ours_single_s'] * 1e3:10.2f} ms   rel. error "
          f"{mk['rel_error_ours']:.1e}   speed-up {mk['speedup_single']:6.1f}x")
    print(f"  ours, batch of {mk['batch']}, per configuration "
          f"{mk['ours_batched_per_config_s'] * 1e3:7.3f} ms   rel. error "
          f"{mk['rel_error_batched']:.1e}   speed-up {mk['speedup_batched']:6.1f}x (target >= 10x)")


def run(args: argparse.Namespace) -> dict:
    result = bench_measures(args.repeats, args.batch, args.mk_horizon, args.seed)
    _print_report(result)
    return result
