"""``purl-gym evaluate``: success rate and episode metrics of one policy in one env."""

from __future__ import annotations

import argparse

from purl_gym.commands.arguments import bounded_int, purl_env_id, seed

DESCRIPTION = """Run a policy for N seeded episodes (episode i is reset with seed S + i, the same
starts and goals for every policy) and print its success rate with a 95 % Wilson interval
and the benchmark's episode metrics: success once / at the end, final error, steps to
success, platform path length, the paper's joint displacement cost, an energy proxy and
the compute time per action. steps_to_success is null (printed "-") when no episode
succeeded.

Examples:
  purl-gym evaluate --policy planner --env PurlReach-v0 --episodes 100 --seed 0
  purl-gym evaluate --model runs/reach/model.zip --env PurlReach-v0 --episodes 50 --json"""


def configure(parser: argparse.ArgumentParser) -> None:
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--policy", choices=("planner", "feedback-planner", "random"),
                     help="a built-in policy: the paper's planner scheme, the same closed on "
                          "the observation (memoryless), or random actions "
                          "(no default: give --policy or --model)")
    who.add_argument("--model", metavar="PATH",
                     help="a model saved by purl-gym train (its config.yml names the algorithm), "
                          "ALGO:PATH for any SB3 .zip (ALGO sac, td3, ddpg, ppo, tqc, bc "
                          "or residual), or pretrained:ID[/WORLD] for a model "
                          "shipped with purl-gym (no default: give --policy or --model)")
    parser.add_argument("--env", required=True, metavar="ID", help="environment id (purl-gym list)")
    parser.add_argument("--episodes", type=bounded_int(1), default=100,
                        help="number of episodes (default 100)")
    parser.add_argument("--seed", type=seed, default=0, help="seed of the first episode (default 0)")
    parser.add_argument("--base-model", choices=("wheels", "kinematic"),
                        help="override the world (default: a model's training base_model, "
                             "else the env's, kinematic)")
    parser.add_argument("--disturbance", type=lambda v: tuple(v.split(",")), default=(),
                        metavar="NAME[,NAME...]",
                        help="seeded disturbances of every episode (push, goal-move, "
                             "cube-shift; the env keyword disturbances); default none")
    parser.add_argument("--control-type", choices=("joints", "twist"),
                        help="override the env's control_type (default: a model's training "
                             "control_type, else the env's)")


def policy_spec(args: argparse.Namespace) -> str:
    """The :func:`purl_gym_agents.policies.load_policy` spec of the command line's policy."""
    if args.policy:
        return args.policy
    return args.model if ":" in args.model.split("/")[0] and not args.model.startswith("/") \
        else f"model:{args.model}"


def run(args: argparse.Namespace) -> dict:
    import gymnasium as gym

    from purl_gym_agents.policies import load_policy, policy_env_kwargs
    from purl_gym_agents.rollout import run_episodes, summarize

    purl_env_id(args.env, "evaluate")
    spec = policy_spec(args)
    env_kwargs = {**policy_env_kwargs(spec),
                  **{k: v for k, v in (("base_model", args.base_model),
                                       ("control_type", args.control_type),
                                       ("disturbances", args.disturbance)) if v}}
    try:
        env = gym.make(args.env, **env_kwargs)
    except ValueError as exc:
        raise SystemExit(f"purl-gym evaluate: error: {exc}") from None
    try:
        policy = load_policy(spec, env, seed=args.seed)
    finally:
        env.close()
    records = run_episodes(policy, args.env, args.episodes, args.seed, env_kwargs)
    summary = summarize(records)
    lo, hi = summary["success_ci95"]
    print(f"{args.env}  policy={spec}  episodes={args.episodes}  seed={args.seed}")
    print(f"  {'success_rate':<28}{summary['success_rate']:.3f}  (95% CI {lo:.3f}-{hi:.3f})")
    for key in ("success_once_rate", "final_distance", "steps_to_success", "path_length",
                "joint_displacement_cost", "energy", "compute_time_per_action_ms"):
        value = summary[key]
        print(f"  {key:<28}{'-' if value is None else f'{value:.4g}'}")
    return {"env": args.env, "policy": spec, "seed": args.seed, **env_kwargs,
            **summary, "per_episode": [r.as_dict() for r in records]}
