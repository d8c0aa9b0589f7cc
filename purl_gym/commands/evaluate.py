"""``purl-gym evaluate``: success rate and episode metrics of one policy in one env."""

from __future__ import annotations

import argparse

from purl_gym import MAX_EPISODE_STEPS
from purl_gym.commands.arguments import bounded_int, name_list, purl_env_id, seed
from purl_gym_agents.experiments.evaluation import evaluate_policy, evaluation_lines, model_spec
from purl_gym_agents.loading.policies import BUILT_IN

DESCRIPTION = """Run a policy for N seeded episodes (episode i is reset with seed S + i, the same
starts and goals for every policy) and print its success rate with a 95 % Wilson interval
and the benchmark's episode metrics: success once / at the end, final error, steps to
success, platform path length, the paper's joint displacement cost, an energy proxy and
the compute time per action. steps_to_success is null (printed "-") when no episode
succeeded.

Examples:
  purl-gym evaluate --policy planner --env PurlReach-v0 --episodes 100 --seed 0
  purl-gym evaluate --model runs/reach/model.zip --env PurlReach-v0 --episodes 50 --json"""

_LIMITS = ", ".join(f"{task} {steps}" for task, steps in MAX_EPISODE_STEPS.items())


def configure(parser: argparse.ArgumentParser) -> None:
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", choices=BUILT_IN,
                     help="a built-in policy: the paper's planner scheme, the same closed on "
                          "the observation (memoryless), or random actions "
                          "(no default: give --policy or --model)")
    who.add_argument("--model", metavar="PATH",
                     help="a model saved by purl-gym train (its config.yml names the algorithm), "
                          "ALGO:PATH for any SB3 .zip (ALGO sac, td3, ddpg, ppo, tqc, bc "
                          "or residual), pretrained:ID[/WORLD] for the planner-free model "
                          "shipped with purl-gym or planner-residual:ID[/WORLD] for a shipped "
                          "residual one, which runs the planner (no default: give --policy "
                          "or --model)")
    parser.add_argument("--env", required=True, metavar="ID", help="environment id (purl-gym list)")
    parser.add_argument("--episodes", type=bounded_int(1), default=100,
                        help="number of episodes (default 100)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the first episode (default 0)")
    parser.add_argument("--base-model", choices=("wheels", "kinematic"),
                        help="override the world (default: a model's training base_model, "
                             "else the env's, kinematic)")
    parser.add_argument("--disturbance", type=name_list, default=(),
                        metavar="NAME[,NAME...]",
                        help="seeded disturbances of every episode (push, goal-move, "
                             "cube-shift, cube-drop; the env keyword disturbances); default none")
    parser.add_argument("--control-type", choices=("joints", "twist"),
                        help="override the env's control_type (default: a model's training "
                             "control_type, else the env's)")
    parser.add_argument("--max-episode-steps", type=bounded_int(1), metavar="N",
                        help="time limit of every episode in control steps of 0.04 s "
                             f"(default: the id's, by task {_LIMITS}); a longer one measures "
                             "what the policy finishes given the time, e.g. how many disturbed "
                             "episodes it recovers")


def run(args: argparse.Namespace) -> dict:
    purl_env_id(args.env, "evaluate")
    spec = args.policy or model_spec(args.model)
    report = evaluate_policy(spec, args.env, args.episodes, args.seed, args.base_model,
                             args.control_type, args.disturbance, args.max_episode_steps)
    print("\n".join(evaluation_lines(report, args.episodes)))
    return report
