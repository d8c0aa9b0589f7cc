"""SAC in JAX (sbx, stable-baselines3's API) with the egocentric goal features, saved as SB3.

The learner of the fast training pipeline (:mod:`purl_gym_agents.learning.learners`). It is sbx's
``SAC`` with four changes:

* the actor and the critics see what :class:`purl_gym_agents.learning.features.EgocentricGoalExtractor`
  gives SB3's networks (observation, achieved goal, desired goal and the goal in the platform
  frame), computed by :func:`egocentric_inputs` from sbx's flattened dict observation;
* the networks start from the weights that stock stable-baselines3 gives a ``SAC`` with the
  same seed and ``policy_kwargs`` (:func:`from_sb3`), not from flax's own initialisers, so
  both pipelines begin a run from the same actor and critics;
* the update does not hold up collection: :meth:`EgocentricSAC.train` dispatches the compiled
  gradient steps and returns, XLA runs them on another thread (the second core) while the
  environment steps, and exploration acts in numpy with the actor of the update before
  (:func:`squashed_gaussian_action`); the losses of a call are logged at the next one;
* :meth:`EgocentricSAC.save` writes a stock stable-baselines3 (torch) ``SAC`` zip with the
  same weights, so a fast-path model, checkpoint or best model loads wherever any other
  does (``purl-gym evaluate --policy model:PATH``, ``stable_baselines3.SAC.load``). The
  optimiser states are not carried over; a resumable checkpoint keeps them apart
  (:meth:`EgocentricSAC.learner_state`).

Needs the optional extra ``purl-gym[fast]`` (jax, flax, optax, sbx-rl).
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Any

import flax.linen as nn
import gymnasium as gym
import jax
import jax.numpy as jnp
import numpy as np
import torch
from flax import serialization
from gymnasium import spaces
from sbx import SAC
from sbx.common.policies import BaseJaxPolicy, SquashedGaussianActor, VectorCritic
from sbx.common.type_aliases import ReplayBufferSamplesNp
from sbx.sac.policies import SACPolicy

from purl_gym_agents.learning.checkpoint import random_states, set_random_states
from purl_gym_agents.learning.features import HEADING_SLICE

__all__ = ["EgocentricSAC", "EgocentricSACPolicy", "egocentric_inputs", "from_sb3",
           "squashed_gaussian_action", "to_sb3"]

Layers = list[tuple[np.ndarray, np.ndarray]]
"""A network's dense layers as ``(kernel, bias)`` pairs, kernels shaped ``(in, out)``."""


def egocentric_inputs(flat: Any, goal_dim: int, xp: ModuleType = jnp) -> Any:
    """:class:`~purl_gym_agents.learning.features.EgocentricGoalExtractor`'s features from a flattened
    dict observation ``(achieved_goal, desired_goal, observation)`` (sbx's key order).

    Returns ``(observation, achieved_goal, desired_goal, egocentric goal)``, batched over the
    first axis, in the order and with the values of the torch extractor; ``xp`` is the array
    module (``jax.numpy`` inside the compiled update, ``numpy`` for acting).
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
        rest = xp.concatenate([cg * ca + sg * sa, sg * ca - cg * sa], axis=1)
    else:
        rest = d[:, 2:]
    return xp.concatenate([observation, achieved, desired, forward, left, rest], axis=1)


def squashed_gaussian_action(layers: Layers, features: np.ndarray, noise: np.ndarray,
                             log_std_range: tuple[float, float] = (-20.0, 2.0)) -> np.ndarray:
    """``tanh(mean + std * noise)``: a sample of sbx's ``SquashedGaussianActor`` (ReLU hidden
    layers, then a mean and a log-std layer, the log-std clipped to ``log_std_range``) for
    standard-normal ``noise``, in numpy. ``noise = 0`` gives the deterministic action."""
    hidden = features
    for kernel, bias in layers[:-2]:
        hidden = np.maximum(hidden @ kernel + bias, 0.0)
    mean = hidden @ layers[-2][0] + layers[-2][1]
    log_std = np.clip(hidden @ layers[-1][0] + layers[-1][1], *log_std_range)
    return np.tanh(mean + np.exp(log_std) * noise)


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


class EgocentricSACPolicy(SACPolicy):
    """sbx's ``SACPolicy`` with :class:`EgocentricActor` and :class:`EgocentricCritic`.

    Exploration samples in numpy (:func:`squashed_gaussian_action`) from ``acting_layers``,
    the actor that :meth:`act_with` was last given, with noise from ``noise``; deterministic
    actions come from the current actor, in JAX.
    """

    def __init__(self, observation_space: spaces.Dict, action_space: spaces.Box, lr_schedule: Any,
                 **kwargs: Any) -> None:
        self.goal_dim = observation_space["desired_goal"].shape[0]
        super().__init__(observation_space, action_space, lr_schedule,
                         actor_class=functools.partial(EgocentricActor, goal_dim=self.goal_dim),
                         vector_critic_class=functools.partial(EgocentricCritic,
                                                               goal_dim=self.goal_dim),
                         **kwargs)
        self.acting_layers: Layers | None = None
        self.noise = np.random.default_rng()

    def act_with(self, actor_params: Any) -> None:
        """Explore with these actor parameters from now on (waits for them to be computed)."""
        self.acting_layers = _dense_pairs(actor_params["params"]["SquashedGaussianActor_0"])

    def _predict(self, observation: np.ndarray, deterministic: bool = False) -> Any:  # type: ignore[override]
        if deterministic:
            return BaseJaxPolicy.select_action(self.actor_state, observation)
        if self.acting_layers is None:
            self.act_with(self.actor_state.params)
        features = egocentric_inputs(observation, self.goal_dim, np)
        noise = self.noise.standard_normal((len(observation), self.action_space.shape[0]))
        return squashed_gaussian_action(self.acting_layers, features, noise).astype(np.float32)


class EgocentricSAC(SAC):
    """sbx's ``SAC`` with :class:`EgocentricSACPolicy`, started from stock SB3's weights,
    updating beside collection, and saved as a stock SB3 ``SAC``.

    Parameters
    ----------
    torch_policy_kwargs
        The ``policy_kwargs`` of the SB3 model it starts from and is saved as (with
        ``features_extractor_class=EgocentricGoalExtractor``); ``net_arch`` must match.
    **kwargs
        sbx ``SAC``'s arguments; ``policy`` is ``"MultiInputPolicy"``.
    """

    policy_aliases = {"MultiInputPolicy": EgocentricSACPolicy}  # noqa: RUF012 (sbx's class attribute)

    def __init__(self, *args: Any, torch_policy_kwargs: dict[str, Any], **kwargs: Any) -> None:
        self.torch_policy_kwargs = torch_policy_kwargs
        self._pending_losses: tuple[jax.Array, ...] | None = None
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        # the same torch draws as stock SB3's own setup, so its weights are stock's for this seed
        from_sb3(self, _torch_twin(self))
        self.policy.noise = np.random.default_rng(self.seed)

    def train(self, gradient_steps: int, batch_size: int) -> None:
        """Dispatch ``gradient_steps`` updates on a fresh sample and return without waiting.

        As sbx's ``SAC.train``, except that exploration switches to the actor of the previous
        call (finished by now, or waited for) before this call's updates start, and that the
        previous call's losses are logged, so that nothing here waits for this call's.
        """
        data = self._sampled_batches(gradient_steps, batch_size)
        learning_rate = self.lr_schedule(self._current_progress_remaining)
        self._update_learning_rate(self.policy.actor_state.opt_state, learning_rate=learning_rate,
                                   name="learning_rate_actor")
        self._update_learning_rate(self.policy.qf_state.opt_state,
                                   learning_rate=self.initial_qf_learning_rate or learning_rate,
                                   name="learning_rate_critic")
        self._maybe_reset_params()
        self.policy.act_with(self.policy.actor_state.params)
        self._record_losses()
        (self.policy.qf_state, self.policy.actor_state, self.ent_coef_state, self.key,
         self._pending_losses) = self._train(
            self.tau, self.target_entropy, gradient_steps, data, self.policy_delay,
            (self._n_updates + 1) % self.policy_delay, self.policy.qf_state,
            self.policy.actor_state, self.ent_coef_state, self.key)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")

    def _sampled_batches(self, gradient_steps: int, batch_size: int) -> ReplayBufferSamplesNp:
        """``gradient_steps`` minibatches in one replay sample, flattened as sbx's."""
        data = self.replay_buffer.sample(batch_size * gradient_steps, env=self._vec_normalize_env)
        keys = list(self.observation_space.keys())
        return ReplayBufferSamplesNp(
            np.concatenate([data.observations[key].numpy() for key in keys], axis=1),
            data.actions.numpy(),
            np.concatenate([data.next_observations[key].numpy() for key in keys], axis=1),
            data.dones.numpy().flatten(), data.rewards.numpy().flatten(),
            np.full((batch_size * gradient_steps,), self.gamma, dtype=np.float32))

    def _record_losses(self) -> None:
        if self._pending_losses is not None:
            for name, value in zip(("actor_loss", "critic_loss", "ent_coef_loss", "ent_coef"),
                                   self._pending_losses, strict=True):
                self.logger.record(f"train/{name}", float(value))

    def learner_state(self) -> dict[str, Any]:
        """Everything the updates and the exploration continue from, as numpy values: the
        actor, critic and entropy-coefficient train states (parameters, target parameters,
        optimiser states), the JAX keys, the exploration noise generator and the actor it
        acts with, and the losses not yet logged (waits for a call in flight)."""
        policy = self.policy
        return jax.device_get({
            "actor": serialization.to_state_dict(policy.actor_state),
            "qf": serialization.to_state_dict(policy.qf_state),
            "ent_coef": serialization.to_state_dict(self.ent_coef_state),
            "keys": (self.key, policy.key, policy.noise_key),
            "noise": policy.noise.bit_generator.state, "acting_layers": policy.acting_layers,
            "pending_losses": self._pending_losses})

    def restore_learner_state(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`learner_state` (a model built with the same arguments)."""
        policy = self.policy

        def restored(target: Any, saved: Any) -> Any:
            return jax.tree.map(jnp.asarray, serialization.from_state_dict(target, saved))

        policy.actor_state = restored(policy.actor_state, state["actor"])
        policy.qf_state = restored(policy.qf_state, state["qf"])
        self.ent_coef_state = restored(self.ent_coef_state, state["ent_coef"])
        self.key, policy.key, policy.noise_key = (jnp.asarray(k) for k in state["keys"])
        policy.noise.bit_generator.state = state["noise"]
        policy.acting_layers = state["acting_layers"]
        losses = state["pending_losses"]
        self._pending_losses = None if losses is None else tuple(map(jnp.asarray, losses))

    def save(self, path: str | Path, exclude: Any = None, include: Any = None) -> None:  # type: ignore[override]
        """Write the model as a stock stable-baselines3 ``SAC`` zip (:func:`to_sb3`)."""
        to_sb3(self).save(path)


class _Spaces(gym.Env):
    """An env that is only its spaces: what a torch twin is built on, so that building it
    leaves the training env and its seeds alone."""

    def __init__(self, observation_space: spaces.Space, action_space: spaces.Space) -> None:
        self.observation_space = copy.deepcopy(observation_space)
        self.action_space = copy.deepcopy(action_space)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        return self.observation_space.sample(), 0.0, False, False, {}


def _torch_twin(model: EgocentricSAC) -> Any:
    """A stock stable-baselines3 ``SAC`` with ``model``'s seed, spaces and hyperparameters."""
    import stable_baselines3 as sb3

    return sb3.SAC("MultiInputPolicy", _Spaces(model.observation_space, model.action_space),
                   buffer_size=1, seed=model.seed, device="cpu",
                   learning_rate=model.learning_rate, batch_size=model.batch_size, tau=model.tau,
                   gamma=model.gamma, learning_starts=model.learning_starts,
                   policy_kwargs=model.torch_policy_kwargs)


@contextmanager
def _global_generators_kept() -> Iterator[None]:
    """Restore Python's, numpy's and torch's global generators on leaving (SB3 reseeds them)."""
    states = random_states()
    try:
        yield
    finally:
        set_random_states(states)


def _dense_names(params: dict[str, Any]) -> list[str]:
    """A flax module's ``Dense_i`` layer names, in layer order."""
    return sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k[6:]))


def _dense_pairs(params: dict[str, Any]) -> Layers:
    """``(kernel, bias)`` of a flax module's ``Dense_i`` layers, in layer order."""
    return [(np.asarray(params[k]["kernel"]), np.asarray(params[k]["bias"]))
            for k in _dense_names(params)]


def _with_dense(params: dict[str, Any], pairs: Layers) -> dict[str, Any]:
    """A copy of a flax module's parameters with its ``Dense_i`` layers set to ``pairs``."""
    out = dict(params)
    names = _dense_names(params)
    if len(names) != len(pairs):
        raise ValueError(f"{len(pairs)} torch layers for {len(names)} dense layers: net_arch differs")
    for name, (kernel, bias) in zip(names, pairs, strict=True):
        out[name] = {"kernel": jnp.asarray(kernel, jnp.float32), "bias": jnp.asarray(bias, jnp.float32)}
    return out


def _torch_pairs(linears: list[torch.nn.Linear]) -> Layers:
    return [(lin.weight.detach().numpy().T.copy(), lin.bias.detach().numpy().copy()) for lin in linears]


def _copy_linears(linears: list[torch.nn.Linear], pairs: Layers) -> None:
    if len(linears) != len(pairs):
        raise ValueError(f"{len(pairs)} dense layers for {len(linears)} torch layers: net_arch differs")
    for linear, (kernel, bias) in zip(linears, pairs, strict=True):
        linear.weight.data.copy_(torch.as_tensor(kernel.T.copy()))
        linear.bias.data.copy_(torch.as_tensor(bias.copy()))


def _actor_linears(twin: Any) -> list[torch.nn.Linear]:
    actor = twin.policy.actor
    return [m for m in actor.latent_pi if isinstance(m, torch.nn.Linear)] + [actor.mu, actor.log_std]


def _q_linears(critic: Any) -> list[list[torch.nn.Linear]]:
    return [[m for m in q_net if isinstance(m, torch.nn.Linear)] for q_net in critic.q_networks]


def _critic_layers(params: dict[str, Any]) -> list[Layers]:
    """Each critic's dense layers from the vmapped critic parameters (leading axis: critic)."""
    (vmapped,) = params["params"]["VectorCritic_0"].values()
    pairs = _dense_pairs(vmapped)
    n = pairs[0][0].shape[0]
    return [[(kernel[i], bias[i]) for kernel, bias in pairs] for i in range(n)]


def _with_critic_layers(params: dict[str, Any], critics: list[Layers]) -> dict[str, Any]:
    """The vmapped critic parameters with each critic's dense layers set from ``critics``."""
    (name, vmapped), = params["params"]["VectorCritic_0"].items()
    stacked = [(np.stack([c[i][0] for c in critics]), np.stack([c[i][1] for c in critics]))
               for i in range(len(critics[0]))]
    return {**params, "params": {**params["params"],
                                 "VectorCritic_0": {name: _with_dense(vmapped, stacked)}}}


def from_sb3(model: EgocentricSAC, twin: Any) -> None:
    """Set ``model``'s actor, critics and target critics to the weights of the stock SB3
    ``SAC`` ``twin`` (same ``net_arch``); optimiser states are left as they are."""
    policy = model.policy
    actor = policy.actor_state.params
    actor = {**actor, "params": {**actor["params"], "SquashedGaussianActor_0": _with_dense(
        actor["params"]["SquashedGaussianActor_0"], _torch_pairs(_actor_linears(twin)))}}
    policy.actor_state = policy.actor_state.replace(params=actor)
    critics = [_torch_pairs(q) for q in _q_linears(twin.policy.critic)]
    targets = [_torch_pairs(q) for q in _q_linears(twin.policy.critic_target)]
    policy.qf_state = policy.qf_state.replace(
        params=_with_critic_layers(policy.qf_state.params, critics),
        target_params=_with_critic_layers(policy.qf_state.target_params, targets))


def to_sb3(model: EgocentricSAC) -> Any:
    """A stock stable-baselines3 ``SAC`` with ``model``'s actor, critics, targets and entropy
    coefficient (optimiser states not included); the global random generators are left as
    they were, so saving a checkpoint does not change the rest of a run."""
    with _global_generators_kept():
        twin = _torch_twin(model)
    twin.num_timesteps = model.num_timesteps
    policy = model.policy
    _copy_linears(_actor_linears(twin), _dense_pairs(
        policy.actor_state.params["params"]["SquashedGaussianActor_0"]))
    for torch_critic, params in ((twin.policy.critic, policy.qf_state.params),
                                 (twin.policy.critic_target, policy.qf_state.target_params)):
        for linears, layers in zip(_q_linears(torch_critic), _critic_layers(params), strict=True):
            _copy_linears(linears, layers)
    log_ent_coef = model.ent_coef_state.params.get("log_ent_coef")
    if log_ent_coef is not None and twin.log_ent_coef is not None:
        twin.log_ent_coef.data.fill_(float(log_ent_coef))
    return twin
