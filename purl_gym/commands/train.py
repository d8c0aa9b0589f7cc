"""``purl-gym train``: train a stable-baselines3 agent on a purl-gym environment."""

from __future__ import annotations

import argparse
import statistics
from dataclasses import asdict

from purl_gym.commands.arguments import bounded_int, purl_env_id, run_directory, seed, seed_list
from purl_gym_agents.common.executors import EXECUTORS
from purl_gym_agents.learning.registry import ALGORITHMS, LEARNERS
from purl_gym_agents.learning.request import RL_ONLY, TrainRequest

DESCRIPTION = """Train an SB3 agent with the versioned hyperparameters of
agents/hyperparams/<algo>.yml (rl-baselines3-zoo format). HerReplayBuffer is used for the goal
environments where the file says so (force it with --her / --no-her); PPO is meant for the
Dense twins. --algo bc clones a planner instead: behaviour cloning on --demos expert
episodes, then --dagger-rounds rounds in which the learner acts and the expert labels the
states it visits (agents/hyperparams/bc.yml; its keys choose the expert, planner or
feedback-planner, the loss, mse, l1 or huber, a weight on the steps near the goal, the form,
a memoryless SAC actor or one with an observation history and action chunks, and
finetune_steps of SAC + HER starting from the clone; the memoryless and the fine-tuned
models are SB3 SAC models, model.zip, the history and chunk form a model.pt; all load as
bc:PATH or model:PATH; see docs/learners.md).
--algo residual trains SAC to set gains on the planner's motion commands,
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


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", required=True, metavar="ID",
                        help="environment id, one of the Purl* ids of purl-gym list")
    parser.add_argument("--algo", required=True, choices=tuple(ALGORITHMS),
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
    parser.add_argument("--backend", choices=EXECUTORS, default="process",
                        help="with --seeds: local processes, or Ray tasks (pip install "
                             "'purl-gym[ray]'), as in benchmark")
    parser.add_argument("--address",
                        help="with --seeds --backend ray: the cluster's HOST:PORT (default: "
                             "start a local Ray)")


def run(args: argparse.Namespace) -> dict:
    from purl_gym_agents.learning.launch import launch  # the train extra: imported to run
    from purl_gym_agents.learning.seeds import summary_table

    request = TrainRequest(
        purl_env_id(args.env, "train"), args.algo, args.seed, args.seeds, args.hyperparams,
        args.base_model, args.her, args.timesteps, args.n_envs, args.vec_env, args.torch_threads,
        args.eval_freq, args.eval_episodes, args.demos, args.demo_ratio, args.dagger_rounds,
        args.learner, args.workers, args.backend, args.address)
    outcome = launch(request, lambda marker: run_directory(args.out, marker, args.overwrite))
    if isinstance(outcome, list):
        print(summary_table(outcome))
        return {"env_id": request.env_id, "algo": args.algo, "seeds": args.seeds,
                "runs": [asdict(r) for r in outcome],
                "success_median": statistics.median(r.success_rate for r in outcome)}
    print(f"{outcome.env_id} {outcome.algo} seed {outcome.seed}: {outcome.timesteps} steps in "
          f"{outcome.wall_time_s:.0f} s, success rate {outcome.success_rate:.2f} over "
          f"{outcome.eval_episodes} episodes; model {outcome.model_path}")
    return asdict(outcome)
