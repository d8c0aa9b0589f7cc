"""``purl-gym train``: train a stable-baselines3 agent on a purl-gym environment."""

from __future__ import annotations

import argparse

DESCRIPTION = """Train an SB3 agent with the versioned hyperparameters of
agents/hyperparams/<algo>.yml (rl-baselines3-zoo format). HerReplayBuffer is used for the goal
environments where the file says so (force it with --her / --no-her); PPO is meant for the
Dense twins. Writes under --out: config.yml (the exact configuration), model.zip, checkpoints/,
eval/ (periodic success-rate evaluations, best model), tb/ (TensorBoard) and result.json.

Torch runs on one thread unless --torch-threads says otherwise.

Example:
  purl-gym train --env PurlReach-v0 --algo sac --her --timesteps 30000 --seed 0 --out runs/reach-s0"""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, metavar="ID", help="environment id")
    parser.add_argument("--algo", required=True, choices=("sac", "td3", "ddpg", "ppo"))
    her = parser.add_mutually_exclusive_group()
    her.add_argument("--her", dest="her", action="store_true", default=None,
                     help="use HerReplayBuffer (off-policy algorithms)")
    her.add_argument("--no-her", dest="her", action="store_false")
    parser.add_argument("--timesteps", type=int, help="training budget (default: the file's)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--n-envs", type=int, help="parallel environments (default: the file's)")
    parser.add_argument("--vec-env", choices=("dummy", "subproc"), default="dummy",
                        help="in-process (dummy) or one process per env (subproc)")
    parser.add_argument("--torch-threads", type=int, default=1)
    parser.add_argument("--eval-freq", type=int, default=5000, help="steps between evaluations")
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--hyperparams", metavar="YAML", help="another zoo-format file")
    parser.add_argument("--demos", type=int, default=0, metavar="N",
                        help="episodes of the planner policy put into the replay buffer before "
                             "learning (off-policy algorithms; default 0)")


def run(args: argparse.Namespace) -> dict:
    from dataclasses import asdict

    from purl_gym_agents.train import load_hyperparams, train

    params = load_hyperparams(args.env, args.algo, args.hyperparams)
    result = train(args.env, args.algo, args.out, timesteps=args.timesteps, seed=args.seed,
                   her=args.her, n_envs=args.n_envs, torch_threads=args.torch_threads,
                   eval_freq=args.eval_freq, eval_episodes=args.eval_episodes,
                   hyperparams=params, vec_env=args.vec_env, demonstrations=args.demos)
    print(f"{result.env_id} {result.algo} seed {result.seed}: {result.timesteps} steps in "
          f"{result.wall_time_s:.0f} s, success rate {result.success_rate:.2f} over "
          f"{result.eval_episodes} episodes; model {result.model_path}")
    return asdict(result)
