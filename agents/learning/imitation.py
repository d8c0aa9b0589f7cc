"""Imitation of the paper's planner: behaviour cloning and DAgger.

The planner policy (:mod:`purl_gym_agents.policies.planner`) is a closed-loop expert: from any
observation of its task it returns the action its scheme takes there. That makes DAgger
(Ross, Gordon and Bagnell 2011) available: round 0 clones the planner's own episodes; every
later round runs the *learner*, lets the planner label each state the learner visits, adds
those pairs to the data set and fits the learner again on all of it. Round ``i`` may act
with the paper's mixture ``beta_i pi* + (1 - beta_i) pi_i`` (:class:`ExpertMixture`,
``beta_i = p^i`` with ``p`` the ``dagger_beta`` hyperparameter): by default ``p = 0``, so
``beta_0 = 1`` and ``beta_i = 0`` afterwards, the mixing the paper reports working well; a
``p > 0`` keeps the early rounds' episodes near the expert's, so that the learner's data
reaches the later phases of a long task before it can get there alone. Plain behaviour
cloning is DAgger with no further rounds.

The learner is the actor of a stable-baselines3 SAC model (the egocentric features extractor,
a tanh-squashed Gaussian whose mean is the action), fitted by least squares on the planner's
actions. It is saved as an ordinary SAC ``model.zip``, so ``purl-gym evaluate`` and
``benchmark`` load it like any SAC agent, and reinforcement learning can start from it.

The fit's loss is a choice (:data:`LOSSES`): least squares, least absolute deviations (the
conditional median: near the goal, where most labels are zero and a few are not, it does not
average them into a small drift), or Huber's, each row weighted (:func:`goal_weights`).

A memoryless expert can label observations nobody met, which :func:`rate_twins` uses against
the "copycat" shortcut (Wen et al. 2020): where the observation holds the platform's rates,
which follow the last action from step to step, a clone learns to repeat what it observes the
platform do, and a clone that stands keeps standing. Each twin of a labelled step carries the
rates of another step and the expert's label for that, so the rates predict the label only
where the expert reads them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from purl_gym.envs import observation_slices
from purl_gym_agents.common.rollout import run_episodes

__all__ = ["HUBER_DELTA", "LOSSES", "NEAR_GOAL", "RATE_FIELDS", "Demonstrations",
           "ExpertLabeller", "ExpertMixture", "action_error", "fit", "fit_actor", "goal_weights",
           "label_episodes", "mean_action_error", "rate_twins"]

HUBER_DELTA = 0.05
"""Where Huber's loss turns from quadratic to linear (normalised action units)."""
NEAR_GOAL = 0.15
"""Distance (m) of the achieved from the desired goal within which :func:`goal_weights` weights
a step more."""
LOSSES: dict[str, Callable[[torch.Tensor, torch.Tensor], torch.Tensor]] = {
    "mse": lambda p, t: (p - t) ** 2,
    "l1": lambda p, t: (p - t).abs(),
    "huber": lambda p, t: torch.nn.functional.smooth_l1_loss(p, t, reduction="none",
                                                            beta=HUBER_DELTA),
}
"""The fit's loss per action entry, by the ``loss`` hyperparameter."""


RATE_FIELDS = tuple(observation_slices("reach")[name] for name in (
    "platform_velocity", "wheel_rates", "gripper_velocity"))
"""Where the observed rates that follow the last command sit in every task's ``observation``
(the robot's fields lead every task's): the platform's forward speed, lift speed and yaw
rate, the wheel rates and the finger opening's rate; a twin (:func:`rate_twins`) takes them
all from one other step."""


@dataclass
class Demonstrations:
    """Observations (a dict of stacked arrays, one row a step), the expert's actions, and
    ``starts``: whether a row is the first of its episode (an episode's rows are contiguous)."""

    observations: dict[str, np.ndarray] = field(default_factory=dict)
    actions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))
    starts: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    def __len__(self) -> int:
        return len(self.actions)

    def extend(self, observations: list[Mapping[str, np.ndarray]], actions: list[np.ndarray],
               starts: list[bool]) -> None:
        """Append steps: one observation dict, one expert action and one start flag each."""
        if actions:
            self.merge(Demonstrations(
                {k: np.stack([np.asarray(o[k], np.float32) for o in observations])
                 for k in observations[0]}, np.stack(actions).astype(np.float32),
                np.asarray(starts, bool)))

    def merge(self, other: Demonstrations) -> None:
        """Append ``other``'s steps."""
        if not len(self):
            self.observations, self.actions = dict(other.observations), other.actions
            self.starts = other.starts
        elif len(other):
            self.observations = {k: np.concatenate([v, other.observations[k]])
                                 for k, v in self.observations.items()}
            self.actions = np.concatenate([self.actions, other.actions])
            self.starts = np.concatenate([self.starts, other.starts])

    def tensors(self, index: np.ndarray | None = None) -> dict[str, Any]:
        """The observations (at ``index``, else all) as torch tensors, keyed as the space."""
        return {k: torch.as_tensor(v if index is None else v[index])
                for k, v in self.observations.items()}

    def subset(self, index: np.ndarray) -> Demonstrations:
        """The steps at ``index`` (each a start of its own episode only where it was one)."""
        return Demonstrations({k: v[index] for k, v in self.observations.items()},
                              self.actions[index], self.starts[index])


class ExpertLabeller:
    """A rollout recorder (:func:`purl_gym_agents.common.rollout.run_episode`) that asks the expert
    for its action at every observation the acting policy meets, and keeps the pairs.

    The last observation of an episode is not labelled: no action follows it.
    """

    def __init__(self, expert: Any) -> None:
        self.expert = expert
        self.observations: list[Mapping[str, np.ndarray]] = []
        self.actions: list[np.ndarray] = []
        self.starts: list[bool] = []

    def _label(self, obs: Mapping[str, np.ndarray], start: bool) -> None:
        action, _ = self.expert.predict(obs, episode_start=np.array([start]), deterministic=True)
        self.observations.append({k: np.array(v, copy=True) for k, v in obs.items()})
        self.actions.append(np.asarray(action, np.float32))
        self.starts.append(start)

    def reset(self, obs: Mapping[str, np.ndarray]) -> None:
        self._label(obs, start=True)

    def step(self, action: np.ndarray, obs: Mapping[str, np.ndarray], reward: float,
             terminated: bool, truncated: bool, info: dict[str, Any]) -> None:
        if not (terminated or truncated):
            self._label(obs, start=False)


class ExpertMixture:
    """DAgger's mixture policy: at each step the expert's action with probability ``beta``,
    else ``actor``'s.

    The expert's action is the one ``labeller`` (an :class:`ExpertLabeller`) has just given
    the same observation, so the expert is asked once a step; ``actor`` is asked at every
    step, so a policy with a memory of its own (temporal ensembling) sees every observation.
    One draw of ``rng`` a step, whoever acts.
    """

    def __init__(self, actor: Any, labeller: ExpertLabeller, beta: float,
                 rng: np.random.Generator) -> None:
        self.actor, self.labeller, self.beta, self.rng = actor, labeller, float(beta), rng

    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: Any = None, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The mixture's action for ``observation``."""
        action, state = self.actor.predict(observation, state=state, episode_start=episode_start,
                                           deterministic=deterministic)
        if self.rng.random() < self.beta:
            action = self.labeller.actions[-1]
        return action, state


def label_episodes(actor: Any, expert: Any, make_env: Callable[[], gym.Env], episodes: int,
                   seed: int, beta: float = 0.0) -> tuple[Demonstrations, list[Any]]:
    """Run ``episodes`` episodes of ``actor`` (reset with ``seed, seed + 1, ...``) and label
    every visited state with ``expert``'s action; with ``beta > 0`` the episodes are the
    :class:`ExpertMixture`'s (its generator seeded with ``seed``).

    Returns the labelled steps and the episodes' records
    (:class:`~purl_gym_agents.common.rollout.EpisodeRecord`). With ``actor`` the expert itself this is
    behaviour cloning's data set.
    """
    labeller = ExpertLabeller(expert)
    if beta > 0:
        actor = ExpertMixture(actor, labeller, beta, np.random.default_rng(seed))
    records = run_episodes(actor, make_env, episodes, seed, progress=False, recorder=labeller)
    data = Demonstrations()
    data.extend(labeller.observations, labeller.actions, labeller.starts)
    return data, records


def rate_twins(data: Demonstrations, expert: Any, count: int,
               rng: np.random.Generator) -> Demonstrations:
    """``count`` twins of every step of ``data``, labelled by ``expert``.

    Twin ``j`` of step ``i`` is step ``i``'s observation with the fields of
    :data:`RATE_FIELDS` taken from step ``pi_j(i)``, for a permutation ``pi_j`` of the steps
    drawn from ``rng``; its label is ``expert``'s action at that observation. Every twin
    starts an episode of its own (it follows no step). ``expert`` must be memoryless (its
    action a function of the observation) and answer a batch: the feedback planner.

    Returns
    -------
    Demonstrations
        ``count * len(data)`` steps, twin ``j`` of every step before twin ``j + 1``.
    """
    twins = Demonstrations()
    size = len(data)
    for _ in range(count):
        source = rng.permutation(size)
        observations = {k: v.copy() for k, v in data.observations.items()}
        for part in RATE_FIELDS:
            observations["observation"][:, part] = data.observations["observation"][source, part]
        actions, _ = expert.predict(observations, deterministic=True)  # the batch at once
        twins.merge(Demonstrations(observations, np.asarray(actions, np.float32),
                                   np.ones(size, bool)))
    return twins


def goal_weights(data: Demonstrations, near_goal_weight: float) -> np.ndarray:
    """One weight per step: ``1 + near_goal_weight`` where the achieved goal lies within
    :data:`NEAR_GOAL` of the desired one (the planar distance of a pose goal), else 1."""
    achieved, desired = data.observations["achieved_goal"], data.observations["desired_goal"]
    planar = 2 if desired.shape[1] == 4 else desired.shape[1]
    distance = np.linalg.norm(desired[:, :planar] - achieved[:, :planar], axis=1)
    return (1.0 + near_goal_weight * (distance < NEAR_GOAL)).astype(np.float32)


def fit(forward: Callable[[np.ndarray], torch.Tensor], targets: torch.Tensor,
        weights: torch.Tensor, optimizer: Any, epochs: int, batch_size: int,
        rng: np.random.Generator, loss: str = "mse") -> float:
    """Fit ``forward(index)`` (the predictions for the rows at ``index``) to ``targets``.

    ``weights`` has ``targets``' shape less its last axis (the action entries); a row's loss is
    the mean of :data:`LOSSES` ``[loss]`` over its entries, and a minibatch's the weighted
    mean of its rows'. ``epochs`` passes in shuffled minibatches; returns the last epoch's
    weighted mean loss.
    """
    per_entry = LOSSES[loss]
    loss_sum = weight_sum = 0.0
    for _ in range(epochs):
        order = rng.permutation(len(targets))
        loss_sum = weight_sum = 0.0
        for start in range(0, len(order), batch_size):
            index = order[start:start + batch_size]
            w = weights[index]
            rows = per_entry(forward(index), targets[index]).mean(dim=-1)
            value = (w * rows).sum() / w.sum().clamp(min=1e-8)
            optimizer.zero_grad()
            value.backward()
            optimizer.step()
            loss_sum += float(value.detach()) * float(w.sum())
            weight_sum += float(w.sum())
    return loss_sum / max(weight_sum, 1e-8)


def fit_actor(actor: Any, optimizer: Any, data: Demonstrations, epochs: int, batch_size: int,
              rng: np.random.Generator, loss: str = "mse",
              weights: np.ndarray | None = None) -> float:
    """Fit ``actor``'s deterministic action to ``data``'s actions (:func:`fit`; every row of
    weight 1 unless ``weights`` are given); returns the last epoch's mean loss."""
    w = np.ones(len(data), np.float32) if weights is None else weights
    return fit(lambda index: actor(data.tensors(index), deterministic=True),
               torch.as_tensor(data.actions), torch.as_tensor(w), optimizer, epochs,
               batch_size, rng, loss)


def action_error(actor: Any, data: Demonstrations) -> float:
    """Mean squared error (per action entry) of ``actor``'s deterministic actions on ``data``."""
    with torch.no_grad():
        predicted = actor(data.tensors(), deterministic=True)
    return float(torch.mean((predicted - torch.as_tensor(data.actions)) ** 2))


def mean_action_error(train: Demonstrations, held_out: Demonstrations) -> float:
    """The baseline :func:`action_error` is judged against: predicting ``train``'s mean action
    everywhere, scored on ``held_out``."""
    return float(np.mean((held_out.actions - train.actions.mean(axis=0)) ** 2))
