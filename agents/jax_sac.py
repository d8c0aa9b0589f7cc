"""SAC in JAX (sbx, stable-baselines3's API) with the egocentric goal features, saved as SB3.

The learner of the fast training pipeline (:mod:`purl_gym_agents.learners`). It is sbx's
``SAC`` with three changes:

* the actor and the critics see what :class:`purl_gym_agents.features.EgocentricGoalExtractor`
  gives SB3's networks (observation, achieved goal, desired goal and the goal in the platform
  frame), computed by :func:`egocentric_inputs` from sbx's flattened dict observation;
* an exploration action costs one compiled call (sbx splits its key in a separate one);
* :meth:`EgocentricSAC.save` writes a stock stable-baselines3 (torch) ``SAC`` zip with the
  same weights, so a fast-path model, checkpoint or best model loads wherever any other
  does (``purl-gym evaluate --policy model:PATH``, ``stable_baselines3.SAC.load``). The
  optimiser states are not carried over.

Needs the optional extra ``purl-gym[fast]`` (jax, flax, optax, sbx-rl).
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import torch
from gymnasium import spaces
from sbx import SAC
from sbx.common.policies import BaseJaxPolicy, SquashedGaussianActor, VectorCritic
from sbx.sac.policies import SACPolicy

from purl_gym_agents.features import HEADING_SLICE

__all__ = ["EgocentricSAC", "EgocentricSACPolicy", "egocentric_inputs", "to_sb3"]


def egocentric_inputs(flat: jax.Array, goal_dim: int) -> jax.Array:
    """:class:`~purl_gym_agents.features.EgocentricGoalExtractor`'s features from a flattened
    dict observation ``(achieved_goal, desired_goal, observation)`` (sbx's key order).

    Returns ``(observation, achieved_goal, desired_goal, egocentric goal)``, batched over the
    first axis, in the order and with the values of the torch extractor.
    """
    achieved, desired = flat[:, :goal_dim], flat[:, goal_dim:2 * goal_dim]
    observation = flat[:, 2 * goal_dim:]
    heading = observation[:, HEADING_SLICE]
    c, s = heading[:, :1], heading[:, 1:]
    d = desired - achieved
    forward = c * d[:, :1] + s * d[:, 1:2]
    left = -s * d[:, :1] + c * d[:, 1:2]
    if goal_dim == 4:  # platform pose: the remaining turn as cos, sin of the angle difference
        ca, sa = achieved[:, 2:3], achieved[:, 3:4]
        cg, sg = desired[:, 2:3], desired[:, 3:4]
        rest = jnp.concatenate([cg * ca + sg * sa, sg * ca - cg * sa], axis=1)
    else:
        rest = d[:, 2:]
    return jnp.concatenate([observation, achieved, desired, forward, left, rest], axis=1)


class EgocentricActor(nn.Module):
    """sbx's squashed Gaussian actor on :func:`egocentric_inputs`."""

    net_arch: tuple[int, ...]
    action_dim: int
    goal_dim: int = 3
    activation_fn: Any = nn.relu

    @nn.compact
    def __call__(self, flat: jax.Array) -> Any:
        return SquashedGaussianActor(net_arch=self.net_arch, action_dim=self.action_dim,
                                     activation_fn=self.activation_fn)(
            egocentric_inputs(flat, self.goal_dim))


class EgocentricCritic(nn.Module):
    """sbx's vectorised twin critics on :func:`egocentric_inputs` and the action."""

    net_arch: tuple[int, ...]
    goal_dim: int = 3
    use_layer_norm: bool = False
    dropout_rate: float | None = None
    n_critics: int = 2
    activation_fn: Any = nn.relu

    @nn.compact
    def __call__(self, flat: jax.Array, action: jax.Array) -> jax.Array:
        return VectorCritic(net_arch=self.net_arch, use_layer_norm=self.use_layer_norm,
                            dropout_rate=self.dropout_rate, n_critics=self.n_critics,
                            activation_fn=self.activation_fn)(
            egocentric_inputs(flat, self.goal_dim), action)


@functools.partial(jax.jit, static_argnums=0)
def _explore(apply_fn: Any, params: Any, observations: jax.Array,
             key: jax.Array) -> tuple[jax.Array, jax.Array]:
    """A sampled action and the next key, in one compiled call that takes only the actor's
    parameters (not its optimiser state)."""
    key, noise_key = jax.random.split(key)
    return apply_fn(params, observations).sample(seed=noise_key), key


class EgocentricSACPolicy(SACPolicy):
    """sbx's ``SACPolicy`` with :class:`EgocentricActor` and :class:`EgocentricCritic`."""

    def __init__(self, observation_space: spaces.Dict, action_space: spaces.Box, lr_schedule: Any,
                 **kwargs: Any) -> None:
        goal_dim = observation_space["desired_goal"].shape[0]
        super().__init__(observation_space, action_space, lr_schedule,
                         actor_class=functools.partial(EgocentricActor, goal_dim=goal_dim),
                         vector_critic_class=functools.partial(EgocentricCritic, goal_dim=goal_dim),
                         **kwargs)

    def _predict(self, observation: np.ndarray, deterministic: bool = False) -> jax.Array:  # type: ignore[override]
        if deterministic:
            return BaseJaxPolicy.select_action(self.actor_state, observation)
        action, self.key = _explore(self.actor_state.apply_fn, self.actor_state.params, observation,
                                    self.key)
        return action


class EgocentricSAC(SAC):
    """sbx's ``SAC`` with :class:`EgocentricSACPolicy`, saved as a stock SB3 ``SAC``.

    Parameters
    ----------
    torch_policy_kwargs
        The ``policy_kwargs`` of the SB3 model it is saved as (with
        ``features_extractor_class=EgocentricGoalExtractor``); ``net_arch`` must match.
    **kwargs
        sbx ``SAC``'s arguments; ``policy`` is ``"MultiInputPolicy"``.
    """

    policy_aliases = {"MultiInputPolicy": EgocentricSACPolicy}  # noqa: RUF012 (sbx's class attribute)

    def __init__(self, *args: Any, torch_policy_kwargs: dict[str, Any], **kwargs: Any) -> None:
        self.torch_policy_kwargs = torch_policy_kwargs
        super().__init__(*args, **kwargs)

    def save(self, path: str | Path, exclude: Any = None, include: Any = None) -> None:  # type: ignore[override]
        """Write the model as a stock stable-baselines3 ``SAC`` zip (:func:`to_sb3`)."""
        to_sb3(self).save(path)


def _dense_pairs(params: dict[str, Any]) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(kernel, bias)`` of a flax module's ``Dense_i`` layers, in layer order."""
    names = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k[6:]))
    return [(np.asarray(params[k]["kernel"]), np.asarray(params[k]["bias"])) for k in names]


def _copy_linears(linears: list[torch.nn.Linear], pairs: list[tuple[np.ndarray, np.ndarray]]) -> None:
    if len(linears) != len(pairs):
        raise ValueError(f"{len(pairs)} dense layers for {len(linears)} torch layers: net_arch differs")
    for linear, (kernel, bias) in zip(linears, pairs, strict=True):
        linear.weight.data.copy_(torch.as_tensor(kernel.T.copy()))
        linear.bias.data.copy_(torch.as_tensor(bias.copy()))


def _critic_layers(params: dict[str, Any]) -> list[list[tuple[np.ndarray, np.ndarray]]]:
    """Each critic's dense layers from the vmapped critic parameters (leading axis: critic)."""
    (vmapped,) = params["params"]["VectorCritic_0"].values()
    pairs = _dense_pairs(vmapped)
    n = pairs[0][0].shape[0]
    return [[(kernel[i], bias[i]) for kernel, bias in pairs] for i in range(n)]


def to_sb3(model: EgocentricSAC) -> Any:
    """A stock stable-baselines3 ``SAC`` with ``model``'s actor, critics, targets and entropy
    coefficient (optimiser states not included)."""
    import stable_baselines3 as sb3

    twin = sb3.SAC("MultiInputPolicy", model.env, buffer_size=1, seed=model.seed, device="cpu",
                   learning_rate=model.learning_rate, batch_size=model.batch_size, tau=model.tau,
                   gamma=model.gamma, learning_starts=model.learning_starts,
                   policy_kwargs=model.torch_policy_kwargs)
    twin.num_timesteps = model.num_timesteps
    policy = model.policy
    actor = policy.actor_state.params["params"]["SquashedGaussianActor_0"]
    torch_actor = twin.policy.actor
    _copy_linears([m for m in torch_actor.latent_pi if isinstance(m, torch.nn.Linear)]
                  + [torch_actor.mu, torch_actor.log_std], _dense_pairs(actor))
    for torch_critic, params in ((twin.policy.critic, policy.qf_state.params),
                                 (twin.policy.critic_target, policy.qf_state.target_params)):
        for q_net, layers in zip(torch_critic.q_networks, _critic_layers(params), strict=True):
            _copy_linears([m for m in q_net if isinstance(m, torch.nn.Linear)], layers)
    log_ent_coef = model.ent_coef_state.params.get("log_ent_coef")
    if log_ent_coef is not None and twin.log_ent_coef is not None:
        twin.log_ent_coef.data.fill_(float(log_ent_coef))
    return twin
