"""One policy's success rate and episode metrics in one env, over seeded episodes
(``purl-gym evaluate``, and ``results record``'s evaluation of a run)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym

from purl_gym_agents.common.rollout import METRICS, format_metric, run_episodes, summarize
from purl_gym_agents.loading.policies import BUILT_IN, load_policy, policy_env_kwargs

__all__ = ["evaluate_policy", "evaluation_lines", "model_spec"]


def model_spec(model: str) -> str:
    """The policy spec of a model named as ``ALGO:PATH``, ``pretrained:ID``,
    ``planner-residual:ID`` or a bare path (a model of a training run, ``model:PATH``).

    Raises
    ------
    ValueError
        On ``--model planner`` or ``--model random`` where no such file exists: the built-in
        policies are ``--policy``'s.
    """
    if model in BUILT_IN and not Path(model).exists():
        raise ValueError(f"--model {model}: no saved model of that name; for the built-in "
                         f"{model} policy use --policy {model}")
    return model if ":" in model.split("/")[0] and not model.startswith("/") \
        else f"model:{model}"


def evaluate_policy(spec: str, env_id: str, episodes: int, seed: int,
                    base_model: str | None = None,
                    control_type: str | None = None,
                    disturbances: Sequence[str] = (),
                    max_episode_steps: int | None = None) -> dict[str, Any]:
    """Run the policy of ``spec`` for ``episodes`` episodes (episode ``i`` reset with
    ``seed + i``) in the env a trained model was trained in, or the given world and control
    type, with the seeded ``disturbances`` (the env keyword) and, where given, a time limit
    of ``max_episode_steps`` instead of the id's; the summary of
    :func:`~purl_gym_agents.common.rollout.summarize` with the episodes and the time limit
    they ran under (``max_episode_steps``)."""
    env_kwargs = {**policy_env_kwargs(spec),
                  **{k: v for k, v in (("base_model", base_model),
                                       ("control_type", control_type),
                                       ("disturbances", tuple(disturbances))) if v}}
    make_kwargs = env_kwargs if max_episode_steps is None \
        else {**env_kwargs, "max_episode_steps": max_episode_steps}
    env = gym.make(env_id, **make_kwargs)
    try:
        policy = load_policy(spec, env, seed=seed)
        limit = env.spec.max_episode_steps
    finally:
        env.close()
    records = run_episodes(policy, env_id, episodes, seed, make_kwargs)
    return {"env": env_id, "policy": spec, "seed": seed, **env_kwargs,
            "max_episode_steps": limit, **summarize(records),
            "per_episode": [r.as_dict() for r in records]}


def evaluation_lines(report: dict[str, Any], episodes: int) -> list[str]:
    """The printed report of :func:`evaluate_policy`'s ``report``."""
    lo, hi = report["success_ci95"]
    ci = "-".join(format_metric("success_ci95", bound) for bound in (lo, hi))
    lines = [f"{report['env']}  policy={report['policy']}  episodes={episodes}  "
             f"seed={report['seed']}",
             f"  {'success_rate':<28}{format_metric('success_rate', report['success_rate'])}"
             f"  (95% CI {ci})"]
    lines += [f"  {key:<28}{format_metric(key, report[key])}" for key in METRICS]
    return lines
