"""Reinforcement learning from the clone: an off-policy learner whose actor starts as the
DAgger learner (``finetune_steps`` of ``bc.yml``).

The learner is built from the algorithm's own hyperparameter file (``finetune_algo``'s section
for the env: HER, discount, buffer; ``learning_starts`` 0, since the buffer starts full) with
the clone's ``policy_kwargs``, so its actor has the clone's shape and takes the clone's
weights; the critics' features extractors take the clone's standardisation. Then:

1. ``finetune_demos`` episodes of the expert go into the replay buffer;
2. the actor's spread starts at ``finetune_std`` (its log-std layer was never fitted: a clone
   is fitted on the mean alone) and the entropy coefficient at :data:`INITIAL_ENT_COEF`;
3. for ``finetune_warmup`` environment steps the actor is frozen (no gradient reaches it)
   while the critics learn from the expert's and the clone's own steps;
4. then actor and critics learn together for the rest of ``finetune_steps``.

The warm-up and each block of the rest end with an evaluation and a checkpoint of the
fine-tuning model (:func:`~purl_gym_agents.learning.checkpoint.capture`: networks, optimisers,
replay buffer, env, generators), from which a killed run redoes the stage it was killed in.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from purl_gym_agents.learning.checkpoint import capture, restore
from purl_gym_agents.learning.demonstrations import add_demonstrations
from purl_gym_agents.learning.hyperparams import load_hyperparams
from purl_gym_agents.learning.learners import make_learner
from purl_gym_agents.learning.registry import ALGORITHMS, IMITATION, algorithm
from purl_gym_agents.learning.resumable_env import resumable_vec_env
from purl_gym_agents.learning.train import plan_training

__all__ = ["FINETUNE_DEFAULTS", "INITIAL_ENT_COEF", "check_finetune", "fine_tune"]

FINETUNE_DEFAULTS: dict[str, Any] = {"finetune_steps": 0, "finetune_algo": None,
                                     "finetune_warmup": 5_000, "finetune_std": 0.1,
                                     "finetune_demos": 50}
"""The fine-tuning keys of a ``bc.yml`` section and their defaults (0 steps: none)."""
INITIAL_ENT_COEF = "auto_0.01"
"""SAC's entropy coefficient, learned from 0.01 (from 1, the default, the entropy bonus
would outweigh the sparse reward of -1 per step and undo the clone)."""


def _same_model(name: str) -> bool:
    """Whether ``name`` is an off-policy algorithm saved as the clone's model class."""
    spec = algorithm(name)
    return (spec.off_policy and not spec.residual and not spec.imitation
            and spec.model_class() is algorithm(IMITATION).model_class())


def check_finetune(params: dict[str, Any]) -> None:
    """Check the fine-tuning keys (``ValueError`` naming the key)."""
    recipe = {**FINETUNE_DEFAULTS, **params}
    for key in ("finetune_steps", "finetune_warmup", "finetune_demos"):
        value = recipe[key]
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f"bc hyperparameter {key} must be an integer >= 0, got {value!r}")
    std = recipe["finetune_std"]
    if isinstance(std, bool) or not isinstance(std, int | float) or not 0 < std <= 1:
        raise ValueError(f"bc hyperparameter finetune_std must be in (0, 1], got {std!r}")
    if not recipe["finetune_steps"]:
        return
    name = recipe["finetune_algo"]
    if not isinstance(name, str) or name not in _candidates() or not _same_model(name):
        raise ValueError(f"bc hyperparameter finetune_algo must be one of {_candidates()}, "
                         f"got {name!r}")
    if recipe.get("history", 1) != 1 or recipe.get("chunk", 1) != 1:
        raise ValueError("fine-tuning starts from the memoryless clone (history 1, chunk 1)")


def _candidates() -> list[str]:
    return [name for name in ALGORITHMS if _same_model(name)]


def _start_from(model: Any, clone: Any, std: float) -> None:
    """Give ``model`` the clone's actor, its standardisation to the critics, and a spread of
    ``std`` on every action entry."""
    model.policy.actor.load_state_dict(clone.policy.actor.state_dict())
    features = clone.policy.actor.features_extractor.state_dict()
    for critic in (model.policy.critic, model.policy.critic_target):
        critic.features_extractor.load_state_dict(features)
    log_std = model.policy.actor.log_std
    log_std.weight.data.zero_()
    log_std.bias.data.fill_(math.log(std))


def _stages(warmup: int, rest: int, blocks: int) -> list[int]:
    """The env steps of each stage: the warm-up, then ``blocks`` near-equal blocks of the rest;
    an empty stage is skipped (no learning, no evaluation)."""
    return [warmup] + [rest * (b + 1) // blocks - rest * b // blocks for b in range(blocks)]


def fine_tune(clone: Any, env_id: str, params: dict[str, Any], seed: int,
              evaluate: Callable[[Any, int], None], blocks: int,
              checkpoint: Callable[[dict[str, Any]], None] | None = None,
              resumed: dict[str, Any] | None = None) -> tuple[Any, int]:
    """Fine-tune ``clone`` (the SAC model of the memoryless form) as the module docstring
    says; ``evaluate(model, steps)`` is called after the warm-up and after each of ``blocks``
    equal blocks of the rest, and ``checkpoint(state)`` after each evaluation with the state
    to continue from. ``resumed``, such a state, continues after its stage. Returns the
    trained model and the expert's steps put into its buffer."""
    section = load_hyperparams(env_id, params["finetune_algo"])
    section.update(policy_kwargs=params.get("policy_kwargs"), learning_starts=0,
                   ent_coef=INITIAL_ENT_COEF)
    plan = plan_training(env_id, params["finetune_algo"], params["finetune_steps"], seed,
                         hyperparams=section, env_kwargs=params.get("env_kwargs", {}),
                         learner="torch", progress=False)
    env = resumable_vec_env(env_id, 1, seed, plan.env_kwargs)
    try:
        model = make_learner(plan.algo, plan.learner, env, seed, plan.params)
        warmup = min(params["finetune_warmup"], plan.timesteps)
        stages = _stages(warmup, plan.timesteps - warmup, blocks)
        if resumed is None:
            _start_from(model, clone, params["finetune_std"])
            if params["finetune_demos"]:
                add_demonstrations(model, env_id, params["finetune_demos"], seed,
                                   plan.env_kwargs, params["expert"])
            first, expert_steps = 0, model.replay_buffer.size()
        else:
            restore(model, None, resumed["model"])
            first, expert_steps = resumed["stage"] + 1, resumed["expert_steps"]
        for stage in range(first, len(stages)):
            model.policy.actor.requires_grad_(stage > 0)  # frozen in the warm-up
            if not stages[stage]:
                continue
            model.learn(stages[stage], reset_num_timesteps=stage == 0)
            evaluate(model, sum(stages[:stage + 1]))
            if checkpoint is not None:
                checkpoint({"stage": stage, "expert_steps": expert_steps,
                            "model": capture(model, None, {}, {})})
    finally:
        env.close()
    return model, expert_steps
