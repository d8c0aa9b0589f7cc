"""``purl-gym train``: train a stable-baselines3 agent on a purl-gym environment."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int, purl_env_id, run_directory, seed, seed_list

DESCRIPTION = """Train an SB3 agent with the versioned hyperparameters of
agents/hyperparams/<algo>.yml (rl-baselines3-zoo format). HerReplayBuffer is used for the goal
environments where the file says so (force it with --her / --no-her); PPO is meant for the
Dense twins. --algo bc clones the paper's planner instead: behaviour cloning on --demos planner
episodes, then --dagger-rounds rounds in which the learner acts and the planner labels the
states it visits (agents/hyperparams/bc.yml; the model is an SB3 SAC actor, loaded as bc:PATH
or model:PATH). --algo residual trains SAC to set gains on the planner's motion commands,
starting from the planner itself (agents/hyperparams/residual.yml, no HER; loaded as
residual:PATH or model:PATH). Writes under --out: config.yml (the exact configuration),
model.zip, checkpoints/, eval/ (periodic success-rate evaluations, best model), tb/
(TensorBoard) and result.json.

--out holds one run: a directory that is not empty is refused (--overwrite replaces an
earlier training run there, one with a config.yml). The environment id, the hyperparameter
file and --out are checked before anything is built or trained.

--seeds 0,1,2 trains several seeds side by side (--workers processes, or Ray tasks with
--backend ray), seed S into --out/seed-S exactly as --seed S would, and prints one table.

Torch runs on one thread unless --torch-threads says otherwise.

Examples:
  purl-gym train --env PurlReach-v0 --algo sac --her --timesteps 30000 --seed 0 --out runs/reach-s0
  purl-gym train --env PurlCarry-v0 --algo residual --seeds 0,1,2 --workers 2 --out runs/carry-res"""


RL_ONLY = {"her": None, "timesteps": None, "n_envs": None, "vec_env": "dummy",
           "learner": "auto", "eval_freq": 5000, "seeds": None, "demo_ratio": None}
"""The options of the RL algorithms, by dest, with their defaults (``configure`` reads them
here): ``--algo bc`` refuses any of them set otherwise, its budget is its rounds."""


BACKENDS = ("process", "ray")
"""Where --seeds runs go (:data:`purl_gym_agents.executors.BACKENDS`)."""


def configure(parser: argparse.ArgumentParser) -> None:
    from purl_gym_agents.learners import BACKENDS as LEARNERS
    from purl_gym_agents.train import ALGORITHMS, IMITATION

    parser.add_argument("--env", required=True, metavar="ID",
                        help="environment id, one of the Purl* ids of purl-gym list")
    parser.add_argument("--algo", required=True, choices=(*ALGORITHMS, IMITATION),
                        help="the SB3 algorithm, tqc (sb3-contrib's TQC), bc (behaviour "
                             "cloning + DAgger from the planner) or residual (SAC learning a "
                             "correction to the planner's action, without HER); its file "
                             "agents/hyperparams/ALGO.yml is read")
    her = parser.add_mutually_exclusive_group()
    her.add_argument("--her", dest="her", action="store_true", default=None,
                     help="use HerReplayBuffer (off-policy algorithms; default: as the file says)")
    her.add_argument("--no-her", dest="her", action="store_false",
                     help="a plain replay buffer, whatever the file says")
    parser.add_argument("--timesteps", type=bounded_int(1),
                        help="training budget in env steps (default: the file's n_timesteps)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--seed", type=seed, default=0,
                       help="seed of the model and the training envs; evaluations use seed + "
                            "10000 and + 20000")
    which.add_argument("--seeds", type=seed_list, metavar="S,S",
                       help="several seeds side by side (not bc): seed S trains as --seed S "
                            "would, into --out/seed-S; --out/seeds.json and a table at the end "
                            "give every seed's result (default: one run, --seed)")
    parser.add_argument("--out", required=True, metavar="DIR",
                        help="output directory of this one run (created; must be empty)")
    parser.add_argument("--overwrite", action="store_true",
                        help="empty --out first if it holds an earlier training run")
    parser.add_argument("--n-envs", type=bounded_int(1, 256),
                        help="parallel environments (default: the file's n_envs, else 1)")
    parser.add_argument("--vec-env", choices=("dummy", "subproc"), default=RL_ONLY["vec_env"],
                        help="in-process (dummy) or one process per env (subproc)")
    parser.add_argument("--torch-threads", type=bounded_int(1, 256), default=1,
                        help="torch intra-op threads")
    parser.add_argument("--eval-freq", type=bounded_int(1), default=RL_ONLY["eval_freq"],
                        help="env steps between two success-rate evaluations (bc: one "
                             "evaluation after each round)")
    parser.add_argument("--eval-episodes", type=bounded_int(1), default=20,
                        help="episodes of each evaluation and of the final one")
    parser.add_argument("--base-model", choices=("kinematic", "wheels"),
                        help="the world to train in (default: the file's env_kwargs, "
                             "kinematic in the shipped files)")
    parser.add_argument("--hyperparams", metavar="YAML",
                        help="another zoo-format file (default: the shipped ALGO.yml)")
    parser.add_argument("--demos", type=bounded_int(0), metavar="N",
                        help="episodes of the planner policy put into the replay buffer before "
                             "learning (off-policy algorithms; default 0), or cloned in round 0 "
                             "(bc; default: the file's demonstrations)")
    parser.add_argument("--demo-ratio", type=float, metavar="R",
                        help="with --demos N and HER: keep the planner's episodes in a buffer "
                             "of their own and draw this share of every minibatch from it "
                             "(RLPD's 0.5), in (0, 1) (default: the file's demo_ratio, else the "
                             "demonstrations join the learner's own steps)")
    parser.add_argument("--dagger-rounds", type=bounded_int(0, 1000), metavar="N",
                        help="bc only: DAgger rounds after behaviour cloning, 0 for plain "
                             "behaviour cloning (default: the file's dagger_rounds)")
    parser.add_argument("--learner", choices=LEARNERS, default=RL_ONLY["learner"],
                        help="stock SB3 in torch (the reference), the JAX SAC of "
                             "purl-gym[fast] (SAC with the egocentric features: 3-4x the steps "
                             "per second of torch here, learning within torch's seed spread on "
                             "PurlReach-v0), or auto (default: JAX where it applies and is "
                             "installed, else torch)")
    parser.add_argument("--workers", type=bounded_int(1, 256),
                        help="with --seeds: runs at once (default: one per seed, at most the "
                             "CPUs here)")
    parser.add_argument("--backend", choices=BACKENDS, default="process",
                        help="with --seeds: local processes, or Ray tasks (pip install "
                             "'purl-gym[ray]'), as in benchmark")
    parser.add_argument("--address",
                        help="with --seeds --backend ray: the cluster's HOST:PORT (default: "
                             "start a local Ray)")


def run(args: argparse.Namespace) -> dict:
    from dataclasses import asdict

    from purl_gym_agents.learners import resolve_backend
    from purl_gym_agents.train import check_train_arguments, load_hyperparams, train

    env_id = purl_env_id(args.env, "train")
    params = load_hyperparams(env_id, args.algo, args.hyperparams)
    if args.base_model and isinstance(params.get("env_kwargs", {}), dict):  # else: checked below
        params["env_kwargs"] = {**params.get("env_kwargs", {}), "base_model": args.base_model}
    if (args.workers, args.backend, args.address) != (None, "process", None) and not args.seeds:
        raise ValueError("--workers, --backend and --address place the runs of --seeds")
    if args.algo == "bc":
        result = _imitate(env_id, params, args)
    else:
        if args.dagger_rounds is not None:
            raise ValueError("--dagger-rounds is an option of --algo bc")
        if args.demo_ratio is not None:
            params["demo_ratio"] = args.demo_ratio
        check_train_arguments(args.algo, params, her=args.her, demonstrations=args.demos or 0)
        resolve_backend(args.learner, args.algo, params)  # before --out is made
        arguments = {"timesteps": args.timesteps, "her": args.her, "n_envs": args.n_envs,
                     "torch_threads": args.torch_threads, "eval_freq": args.eval_freq,
                     "eval_episodes": args.eval_episodes, "hyperparams": params,
                     "vec_env": args.vec_env, "demonstrations": args.demos or 0,
                     "backend": args.learner}
        if args.seeds:
            return _train_seeds(env_id, args, arguments)
        out = run_directory(args.out, "config.yml", args.overwrite)
        result = train(env_id, args.algo, out, seed=args.seed, **arguments)
    print(f"{result.env_id} {result.algo} seed {result.seed}: {result.timesteps} steps in "
          f"{result.wall_time_s:.0f} s, success rate {result.success_rate:.2f} over "
          f"{result.eval_episodes} episodes; model {result.model_path}")
    return asdict(result)




def _train_seeds(env_id: str, args: argparse.Namespace, arguments: dict) -> dict:
    import statistics
    from dataclasses import asdict

    from purl_gym_agents.executors import check_backend
    from purl_gym_agents.seeds import SEEDS_FILE, summary_table, train_seeds

    check_backend(args.backend, args.workers or 1, args.address)
    out = run_directory(args.out, SEEDS_FILE, args.overwrite)
    results = train_seeds(env_id, args.algo, out, args.seeds, args.backend, args.workers,
                          args.address, **arguments)
    print(summary_table(results))
    return {"env_id": env_id, "algo": args.algo, "seeds": args.seeds,
            "runs": [asdict(r) for r in results],
            "success_median": statistics.median(r.success_rate for r in results)}


def _imitate(env_id: str, params: dict, args: argparse.Namespace):
    from purl_gym_agents.dagger import check_imitation_arguments, imitate

    given = [f"--{k.replace('_', '-')}" for k, default in RL_ONLY.items()
             if getattr(args, k) != default]
    if given:
        raise ValueError(f"{', '.join(given)} do not apply to --algo bc (its budget is --demos "
                         "and --dagger-rounds)")
    overrides = {"demonstrations": args.demos, "dagger_rounds": args.dagger_rounds}
    params = {**params, **{k: v for k, v in overrides.items() if v is not None}}
    check_imitation_arguments(params)
    out = run_directory(args.out, "config.yml", args.overwrite)
    return imitate(env_id, out, params, seed=args.seed, eval_episodes=args.eval_episodes,
                   torch_threads=args.torch_threads)
