"""Imitation of the paper's planner: behaviour cloning and DAgger.

The planner policy (:mod:`purl_gym_agents.policies.planner`) is a closed-loop expert: from any
observation of its task it returns the action its scheme takes there. That makes DAgger
(Ross, Gordon and Bagnell 2011) available: round 0 clones the planner's own episodes; every
later round runs the *learner*, lets the planner label each state the learner visits, adds
those pairs to the data set and fits the learner again on all of it (``beta_0 = 1``,
``beta_i = 0`` afterwards, the mixing the paper reports working well). Plain behaviour cloning
is DAgger with no further rounds.

The learner is the actor of a stable-baselines3 SAC model (the egocentric features extractor,
a tanh-squashed Gaussian whose mean is the action), fitted by least squares on the planner's
actions. It is saved as an ordinary SAC ``model.zip``, so ``purl-gym evaluate`` and
``benchmark`` load it like any SAC agent, and reinforcement learning can start from it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch

from purl_gym_agents.common.rollout import run_episodes

__all__ = ["Demonstrations", "ExpertLabeller", "action_error", "fit_actor", "label_episodes",
           "mean_action_error"]


@dataclass
class Demonstrations:
    """Observations (a dict of stacked arrays, one row a step) and the expert's actions."""

    observations: dict[str, np.ndarray] = field(default_factory=dict)
    actions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))

    def __len__(self) -> int:
        return len(self.actions)

    def extend(self, observations: list[Mapping[str, np.ndarray]],
               actions: list[np.ndarray]) -> None:
        """Append steps: one observation dict and one expert action each."""
        if actions:
            self.merge(Demonstrations(
                {k: np.stack([np.asarray(o[k], np.float32) for o in observations])
                 for k in observations[0]}, np.stack(actions).astype(np.float32)))

    def merge(self, other: Demonstrations) -> None:
        """Append ``other``'s steps."""
        if not len(self):
            self.observations, self.actions = dict(other.observations), other.actions
        elif len(other):
            self.observations = {k: np.concatenate([v, other.observations[k]])
                                 for k, v in self.observations.items()}
            self.actions = np.concatenate([self.actions, other.actions])

    def tensors(self, index: np.ndarray | None = None) -> dict[str, Any]:
        """The observations (at ``index``, else all) as torch tensors, keyed as the space."""
        return {k: torch.as_tensor(v if index is None else v[index])
                for k, v in self.observations.items()}

    def subset(self, index: np.ndarray) -> Demonstrations:
        """The steps at ``index``."""
        return Demonstrations({k: v[index] for k, v in self.observations.items()},
                              self.actions[index])


class ExpertLabeller:
    """A rollout recorder (:func:`purl_gym_agents.common.rollout.run_episode`) that asks the expert
    for its action at every observation the acting policy meets, and keeps the pairs.

    The last observation of an episode is not labelled: no action follows it.
    """

    def __init__(self, expert: Any) -> None:
        self.expert = expert
        self.observations: list[Mapping[str, np.ndarray]] = []
        self.actions: list[np.ndarray] = []

    def _label(self, obs: Mapping[str, np.ndarray], start: bool) -> None:
        action, _ = self.expert.predict(obs, episode_start=np.array([start]), deterministic=True)
        self.observations.append({k: np.array(v, copy=True) for k, v in obs.items()})
        self.actions.append(np.asarray(action, np.float32))

    def reset(self, obs: Mapping[str, np.ndarray]) -> None:
        self._label(obs, start=True)

    def step(self, action: np.ndarray, obs: Mapping[str, np.ndarray], reward: float,
             terminated: bool, truncated: bool, info: dict[str, Any]) -> None:
        if not (terminated or truncated):
            self._label(obs, start=False)


def label_episodes(actor: Any, expert: Any, make_env: Callable[[], gym.Env], episodes: int,
                   seed: int) -> tuple[Demonstrations, list[Any]]:
    """Run ``episodes`` episodes of ``actor`` (reset with ``seed, seed + 1, ...``) and label
    every visited state with ``expert``'s action.

    Returns the labelled steps and the episodes' records
    (:class:`~purl_gym_agents.common.rollout.EpisodeRecord`). With ``actor`` the expert itself this is
    behaviour cloning's data set.
    """
    labeller = ExpertLabeller(expert)
    records = run_episodes(actor, make_env, episodes, seed, progress=False, recorder=labeller)
    data = Demonstrations()
    data.extend(labeller.observations, labeller.actions)
    return data, records


def fit_actor(actor: Any, optimizer: Any, data: Demonstrations, epochs: int, batch_size: int,
              rng: np.random.Generator) -> float:
    """Fit ``actor``'s deterministic action to ``data``'s actions by least squares.

    ``epochs`` passes over the data in shuffled minibatches; returns the last epoch's mean
    squared error (per action entry).
    """
    targets = torch.as_tensor(data.actions)
    loss_sum = 0.0
    for _ in range(epochs):
        order = rng.permutation(len(data))
        loss_sum = 0.0
        for start in range(0, len(order), batch_size):
            index = order[start:start + batch_size]
            predicted = actor(data.tensors(index), deterministic=True)
            loss = torch.nn.functional.mse_loss(predicted, targets[index])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            loss_sum += float(loss.detach()) * len(index)
    return loss_sum / max(len(data), 1)


def action_error(actor: Any, data: Demonstrations) -> float:
    """Mean squared error (per action entry) of ``actor``'s deterministic actions on ``data``."""
    with torch.no_grad():
        predicted = actor(data.tensors(), deterministic=True)
    return float(torch.mean((predicted - torch.as_tensor(data.actions)) ** 2))


def mean_action_error(train: Demonstrations, held_out: Demonstrations) -> float:
    """The baseline :func:`action_error` is judged against: predicting ``train``'s mean action
    everywhere, scored on ``held_out``."""
    return float(np.mean((held_out.actions - train.actions.mean(axis=0)) ** 2))
