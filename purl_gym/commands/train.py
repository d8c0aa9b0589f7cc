"""``purl-gym train``: train a stable-baselines3 agent on a purl-gym environment."""

from __future__ import annotations

import argparse
import statistics
from dataclasses import asdict
from pathlib import Path
from typing import Any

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

--resume DIR continues a run that stopped (killed, the machine down) from its last checkpoint,
written every --checkpoint-freq env steps (bc: after every round) to DIR/checkpoints/: the
model, optimiser states, replay buffers, every random generator, the envs' episodes and the
counters. It ends with the weights, evaluations and wall-time rows of the uninterrupted run,
bit for bit, on the same machine and library versions. Options given with --resume must
agree with DIR/config.yml.

--seeds 0,1,2 trains several seeds side by side (--workers processes, or Ray tasks with
--backend ray), seed S into --out/seed-S exactly as --seed S would, and prints one table.

Torch runs on one thread unless --torch-threads says otherwise.

Examples:
  purl-gym train --env PurlReach-v0 --algo sac --her --timesteps 30000 --seed 0 --out runs/reach-s0
  purl-gym train --env PurlCarry-v0 --algo residual --seeds 0,1,2 --workers 2 --out runs/carry-res
  purl-gym train --resume runs/reach-s0"""


class _Given(argparse.Action):
    """Stores an option's value and notes that it was given (``--resume`` checks those)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace,
                 values: Any, option_string: str | None = None) -> None:
        setattr(namespace, self.dest, values)
        namespace.given = [*getattr(namespace, "given", []), self.dest]


def _checkpoint_options(parser: argparse.ArgumentParser) -> None:
    """``--resume`` and ``--checkpoint-freq``."""
    parser.add_argument("--resume", metavar="DIR",
                        help="continue the run in DIR from its last checkpoint (the run's "
                             "options are read from DIR/config.yml; any given here must agree "
                             "with it; default: a new run in --out)")
    parser.add_argument("--checkpoint-freq", type=bounded_int(1), metavar="N", action=_Given,
                        default=RL_ONLY["checkpoint_freq"],
                        help="env steps between two checkpoints, the last one kept "
                             "(DIR/checkpoints/; not bc, which checkpoints after every round)")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--env", metavar="ID", action=_Given,
                        help="environment id, one of the Purl* ids of purl-gym list (no default: "
                             "required unless --resume)")
    parser.add_argument("--algo", choices=tuple(ALGORITHMS), action=_Given,
                        help="the SB3 algorithm, tqc (sb3-contrib's TQC), bc (behaviour "
                             "cloning + DAgger from the planner) or residual (SAC learning a "
                             "correction to the planner's action, without HER); its file "
                             "agents/hyperparams/ALGO.yml is read (no default: required "
                             "unless --resume)")
    her = parser.add_mutually_exclusive_group()
    her.add_argument("--her", dest="her", action="store_true", default=None,
                     help="use HerReplayBuffer (off-policy algorithms; default: as the file says)")
    her.add_argument("--no-her", dest="her", action="store_false",
                     help="a plain replay buffer, whatever the file says")
    parser.add_argument("--timesteps", type=bounded_int(1), action=_Given,
                        help="training budget in env steps (default: the file's n_timesteps)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--seed", type=seed, default=0, action=_Given,
                       help="seed of the model and the training envs; evaluations use seed + "
                            "10000 and + 20000")
    which.add_argument("--seeds", type=seed_list, metavar="S,S", action=_Given,
                       help="several seeds side by side (not bc): seed S trains as --seed S "
                            "would, into --out/seed-S; --out/seeds.json and a table at the end "
                            "give every seed's result (default: one run, --seed)")
    parser.add_argument("--out", metavar="DIR", action=_Given,
                        help="output directory of this one run (created; must be empty; no "
                             "default: required unless --resume)")
    parser.add_argument("--overwrite", action="store_true",
                        help="empty --out first if it holds an earlier training run")
    _checkpoint_options(parser)
    parser.add_argument("--n-envs", type=bounded_int(1, 256), action=_Given,
                        help="parallel environments (default: the file's n_envs, else 1)")
    parser.add_argument("--vec-env", choices=("dummy", "subproc"), default=RL_ONLY["vec_env"],
                        action=_Given,
                        help="in-process (dummy) or one process per env (subproc; its "
                             "checkpoints read the envs from their processes)")
    parser.add_argument("--torch-threads", type=bounded_int(1, 256), default=1, action=_Given,
                        help="torch intra-op threads")
    parser.add_argument("--eval-freq", type=bounded_int(1), default=RL_ONLY["eval_freq"],
                        action=_Given,
                        help="env steps between two success-rate evaluations (bc: one "
                             "evaluation after each round)")
    parser.add_argument("--eval-episodes", type=bounded_int(1), default=20, action=_Given,
                        help="episodes of each evaluation and of the final one")
    parser.add_argument("--base-model", choices=("kinematic", "wheels"), action=_Given,
                        help="the world to train in (default: the file's env_kwargs, "
                             "kinematic in the shipped files)")
    parser.add_argument("--hyperparams", metavar="YAML", action=_Given,
                        help="another zoo-format file (default: the shipped ALGO.yml)")
    parser.add_argument("--demos", type=bounded_int(0), metavar="N", action=_Given,
                        help="episodes of the planner policy put into the replay buffer before "
                             "learning (off-policy algorithms; default 0), or cloned in round 0 "
                             "(bc; default: the file's demonstrations)")
    parser.add_argument("--demo-ratio", type=float, metavar="R", action=_Given,
                        help="with --demos N and HER: keep the planner's episodes in a buffer "
                             "of their own and draw this share of every minibatch from it "
                             "(RLPD's 0.5), in (0, 1) (default: the file's demo_ratio, else the "
                             "demonstrations join the learner's own steps)")
    parser.add_argument("--dagger-rounds", type=bounded_int(0, 1000), metavar="N", action=_Given,
                        help="bc only: DAgger rounds after behaviour cloning, 0 for plain "
                             "behaviour cloning (default: the file's dagger_rounds)")
    parser.add_argument("--learner", choices=LEARNERS, default=RL_ONLY["learner"], action=_Given,
                        help="stock SB3 in torch (the reference), the JAX SAC of "
                             "purl-gym[fast] (SAC with the egocentric features: 3-4x the steps "
                             "per second of torch here, learning within torch's seed spread on "
                             "PurlReach-v0), or auto (default: JAX where it applies and is "
                             "installed, else torch)")
    parser.add_argument("--workers", type=bounded_int(1, 256), action=_Given,
                        help="with --seeds: runs at once (default: one per seed, at most the "
                             "CPUs here)")
    parser.add_argument("--backend", choices=EXECUTORS, default="process", action=_Given,
                        help="with --seeds: local processes, or Ray tasks (pip install "
                             "'purl-gym[ray]'), as in benchmark")
    parser.add_argument("--address", action=_Given,
                        help="with --seeds --backend ray: the cluster's HOST:PORT (default: "
                             "start a local Ray)")


def _given(args: argparse.Namespace) -> dict[str, Any]:
    """The options given on the command line, by name (``--n-envs``: ``n_envs``)."""
    given = {name: getattr(args, name) for name in getattr(args, "given", [])}
    if args.her is not None:
        given["her"] = args.her
    if args.overwrite:
        given["overwrite"] = True
    return given


def _resume(args: argparse.Namespace) -> Any:
    from purl_gym_agents.learning.launch import resume

    given = _given(args)
    if "env" in given:
        given["env"] = purl_env_id(given["env"], "train")
    return resume(Path(args.resume), given)


def _train(args: argparse.Namespace) -> Any:
    from purl_gym_agents.learning.launch import launch  # the train extra: imported to run

    missing = [f"--{name}" for name in ("env", "algo", "out") if getattr(args, name) is None]
    if missing:
        raise ValueError(f"missing {', '.join(missing)} (required unless --resume DIR)")
    request = TrainRequest(
        purl_env_id(args.env, "train"), args.algo, seed=args.seed, seeds=args.seeds,
        hyperparams=args.hyperparams, base_model=args.base_model, her=args.her,
        timesteps=args.timesteps, n_envs=args.n_envs, vec_env=args.vec_env,
        torch_threads=args.torch_threads, eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq, demos=args.demos,
        demo_ratio=args.demo_ratio, dagger_rounds=args.dagger_rounds, learner=args.learner,
        workers=args.workers, executor=args.backend, address=args.address)
    return launch(request, lambda marker: run_directory(args.out, marker, args.overwrite))


def run(args: argparse.Namespace) -> dict:
    from purl_gym_agents.learning.seeds import summary_table

    outcome = _resume(args) if args.resume else _train(args)
    if isinstance(outcome, list):
        print(summary_table(outcome))
        return {"env_id": outcome[0].env_id, "algo": outcome[0].algo,
                "seeds": [r.seed for r in outcome], "runs": [asdict(r) for r in outcome],
                "success_median": statistics.median(r.success_rate for r in outcome)}
    print(f"{outcome.env_id} {outcome.algo} seed {outcome.seed}: {outcome.timesteps} steps in "
          f"{outcome.wall_time_s:.0f} s, success rate {outcome.success_rate:.2f} over "
          f"{outcome.eval_episodes} episodes; model {outcome.model_path}")
    return asdict(outcome)
