"""A learner that sees a short history of observations and predicts a chunk of future actions.

:class:`ChunkedActor` maps the last ``history`` observations (each through the same
:class:`~purl_gym_agents.learning.features.StandardisedEgocentricExtractor`, oldest first) to
the next ``chunk`` actions at once (Zhao et al. 2023, ACT). :class:`ChunkedPolicy` acts with it
through stable-baselines3's ``predict`` (the history and the pending chunks travel in
``state``) and executes by *temporal ensembling*: the action at step ``t`` is the weighted
mean of every chunk's prediction for ``t``, weights ``exp(-decay * i)`` with ``i = 0`` the
oldest prediction, as ACT does. ``history = chunk = 1`` is the memoryless clone.

:func:`windows` builds the training rows from DAgger's data: the inputs of row ``t`` are the
observations ``t - history + 1 .. t`` of its episode (the first repeated before the episode
starts), its targets the expert's labels of steps ``t .. t + chunk - 1`` (the learner's own
future states; a step beyond the episode's last label has weight 0).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import torch
from torch import nn

from purl_gym_agents.learning.imitation import Demonstrations

__all__ = ["ChunkedActor", "ChunkedPolicy", "windows"]


class ChunkedActor(nn.Module):
    """The last ``history`` observations to the next ``chunk`` actions in ``[-1, 1]``.

    Parameters
    ----------
    extractor
        Features of one observation (shared by every frame of the history).
    action_dim
        Entries of one action.
    net_arch
        Hidden layer widths (ReLU).
    """

    def __init__(self, extractor: nn.Module, action_dim: int, history: int, chunk: int,
                 net_arch: Sequence[int]) -> None:
        super().__init__()
        self.extractor, self.action_dim = extractor, action_dim
        self.history, self.chunk = history, chunk
        layers: list[nn.Module] = []
        width = extractor.features_dim * history
        for hidden in net_arch:
            layers += [nn.Linear(width, hidden), nn.ReLU()]
            width = hidden
        layers.append(nn.Linear(width, chunk * action_dim))
        self.net = nn.Sequential(*layers)

    def forward(self, frames: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """``frames[key]`` of shape ``(batch, history, ...)`` -> actions ``(batch, chunk, dim)``."""
        batch = next(iter(frames.values())).shape[0]
        flat = {k: v.reshape(batch * self.history, *v.shape[2:]) for k, v in frames.items()}
        features = self.extractor(flat).reshape(batch, -1)
        return torch.tanh(self.net(features)).reshape(batch, self.chunk, self.action_dim)


def windows(data: Demonstrations, history: int, chunk: int) -> tuple[np.ndarray, np.ndarray,
                                                                       np.ndarray]:
    """The rows of each training window of ``data`` (see the module docstring).

    Returns ``inputs`` ``(n, history)`` and ``targets`` ``(n, chunk)`` row indices into
    ``data``, and ``mask`` ``(n, chunk)``: whether a target lies in the row's episode.
    """
    n = len(data)
    episode = np.cumsum(data.starts) - 1
    first = np.flatnonzero(data.starts)[episode]
    rows = np.arange(n)
    inputs = np.maximum(rows[:, None] - np.arange(history - 1, -1, -1)[None, :], first[:, None])
    ahead = rows[:, None] + np.arange(chunk)[None, :]
    clipped = np.minimum(ahead, n - 1)
    mask = (ahead < n) & (episode[clipped] == episode[:, None])
    targets = np.where(mask, clipped, rows[:, None])
    return inputs, targets, mask


class ChunkedPolicy:
    """:class:`ChunkedActor` with stable-baselines3's ``predict`` and temporal ensembling.

    ``state`` is ``(frames, chunks)``: the last observations (oldest first) and the pending
    chunks with their ages; ``episode_start`` clears it.
    """

    def __init__(self, actor: ChunkedActor, decay: float) -> None:
        self.actor, self.decay = actor, decay

    def predict(self, observation: Mapping[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | Sequence[bool] | bool | None = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for one unbatched observation, and the state for the next step."""
        if state is None or bool(np.asarray(episode_start if episode_start is not None
                                            else False).reshape(-1)[0]):
            state = ([], [])
        frames, chunks = state
        one = {k: np.asarray(v, np.float32) for k, v in observation.items()}
        frames = [*(frames or [one] * self.actor.history)[1:], one]
        stacked = {k: torch.as_tensor(np.stack([f[k] for f in frames]))[None] for k in one}
        with torch.no_grad():
            predicted = self.actor(stacked)[0].numpy()
        chunks = [(age + 1, c) for age, c in chunks if age + 1 < self.actor.chunk]
        chunks.append((0, predicted))
        weights = np.exp(-self.decay * np.arange(len(chunks)))  # the oldest chunk first
        action = sum(w * c[age] for w, (age, c) in zip(weights, chunks, strict=True))
        return (action / weights.sum()).astype(np.float32), (frames, chunks)
