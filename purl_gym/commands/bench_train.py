"""``purl-gym bench train``: training steps per second, the project's pipeline against stock SB3."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import purl_env_id
from purl_gym_agents.experiments.bench_train import PARTS, bench_train
from purl_gym_agents.learning.registry import ALGORITHMS

DESCRIPTION = """\
Environment steps per second of off-policy training, the project's fast pipeline (the JAX
learner, purl_gym_agents.learning.learners; SAC only, needs purl-gym[fast]) against
stock stable-baselines3 + torch with the same hyperparameters (agents/hyperparams/<algo>.yml),
measured in one run. Both are built and warmed up first (learning_starts steps and the first
updates, so compilation is not timed); then --rounds rounds alternate between them, --steps
training steps each, so a drift of the machine's speed affects both alike. The fast pipeline's
update runs on a second core beside the environment, so rates are wall-clock rates: run it on
an otherwise idle machine with two or more cores (each pipeline's CPU-time rate, which counts
both of its threads, is in the --json output too). Each step's wall time is split into the
environment (VecEnv.step), replay sampling (replay_buffer.sample), the gradient update (train,
less its sampling: for the fast pipeline, the time collection waits for the update on the other
core) and the rest (acting, storing, callbacks). Medians over the rounds; the ratio is ours
over stock. Evaluations are not part of it.

Target: ratio >= 5 with --her on PurlReach-v0 and PurlPickAndPlace-v0.

Example:
  purl-gym bench train --env PurlReach-v0 --algo sac --her"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, metavar="ID", help="environment id")
    parser.add_argument("--algo", required=True,
                        choices=tuple(name for name, spec in ALGORITHMS.items() if spec.jax),
                        help="the algorithm (the fast pipeline implements SAC)")
    her = parser.add_mutually_exclusive_group()
    her.add_argument("--her", dest="her", action="store_true", default=None,
                     help="use hindsight experience replay (default: as the hyperparameter "
                          "file says)")
    her.add_argument("--no-her", dest="her", action="store_false",
                     help="a plain replay buffer, whatever the file says")
    parser.add_argument("--steps", type=int, default=1000,
                        help="timed training steps per pipeline and round (default 1000)")
    parser.add_argument("--rounds", type=int, default=3, help="rounds; medians reported (default 3)")
    parser.add_argument("--warmup", type=int, default=200,
                        help="untimed training steps after learning_starts (default 200)")
    parser.add_argument("--seed", type=int, default=0)


def run(args: argparse.Namespace) -> dict:
    purl_env_id(args.env, "bench train")
    for option, value, least in (("--steps", args.steps, 10), ("--rounds", args.rounds, 1),
                                 ("--warmup", args.warmup, 0)):
        if value < least:
            raise ValueError(f"{option} must be >= {least}, got {value}")
    result = bench_train(args.env, args.algo, args.her, args.steps, args.rounds, args.warmup,
                         args.seed)
    print(f"{args.env} {args.algo}{' + HER' if args.her else ''}: {args.rounds} rounds of "
          f"{args.steps} steps (wall time; ms per step: env, replay sampling, update, rest)")
    print(f"{'pipeline':<22}{'steps/s':>9}{'env':>8}{'sample':>8}{'update':>8}{'rest':>8}")
    for name in ("ours", "stock"):
        r = result[name]
        ms = r["ms_per_step"]
        print(f"{name + ' (' + r['backend'] + ')':<22}{r['steps_per_second']:>9.0f}"
              + "".join(f"{ms[p]:>8.2f}" for p in PARTS))
    print(f"ratio {result['ratio']:.2f} (target >= 5)")
    return result
