"""Resumable checkpoints: everything a training run continues from, in one file.

A checkpoint of a reinforcement-learning run (:func:`capture`, :class:`ResumeCheckpoint`) is
taken where the learning loop of stable-baselines3 stands between two of its iterations (as a
rollout starts: the last step is stored in the replay buffer and its gradient steps are done),
and holds

* the learner: its networks and optimiser states (torch: SB3's ``get_parameters``; the JAX
  learner: :meth:`~purl_gym_agents.learning.jax_sac.EgocentricSAC.learner_state`, its keys
  included), and SB3's counters and episode bookkeeping (:data:`MODEL_STATE`: steps, episodes,
  updates, the last observation, the episode statistics, the action space's generator);
* the replay buffer, the demonstration buffer inside it included, cut to the transitions it
  holds (:func:`buffer_state`);
* the training and evaluation environments in their current episodes, in this process or in
  ``SubprocVecEnv`` workers (:mod:`~purl_gym_agents.learning.resumable_env`): each env pickles
  as its keyword arguments, its RNG states, the episode's start and the actions since, and is
  rebuilt by replaying them (:mod:`purl_gym.envs.replay`; the simulation is deterministic, so
  the copy is in the same state, bit for bit), with its wrappers' counters (time limit, monitor);
* Python's, numpy's and torch's global generators (:func:`random_states`);
* the callbacks' state (evaluation history, wall clock, the checkpoints' own cadence).

The file is a pickle (protocol 5) written atomically (:mod:`purl_gym.files`): the earlier
checkpoint is replaced only once the new one is whole, and only the latest is kept. A pickle
runs code when it is read: resume only runs of your own.
"""

from __future__ import annotations

import pickle
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import BaseBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.save_util import recursive_getattr
from stable_baselines3.common.utils import get_device
from stable_baselines3.common.vec_env import VecEnv

from purl_gym.files import atomic_path
from purl_gym_agents.common.run_directory import (
    CHECKPOINT_FILE,
    CHECKPOINT_MODEL_FILE,
    library_versions,
)

__all__ = ["FORMAT", "MODEL_STATE", "ResumeCheckpoint", "buffer_state", "capture", "env_state",
           "random_states", "read_checkpoint", "restore", "restore_buffer", "restore_env",
           "set_random_states", "write_checkpoint"]

FORMAT = 1
"""The layout of a checkpoint file; a file of another layout is refused."""
MODEL_STATE = ("num_timesteps", "_episode_num", "_n_updates", "_last_obs",
               "_last_episode_starts", "_last_original_obs", "ep_info_buffer",
               "ep_success_buffer", "_current_progress_remaining", "action_noise")
"""The attributes of an SB3 model, besides its networks, that the rest of a run depends on."""


def random_states() -> dict[str, Any]:
    """Python's, numpy's and torch's global generators (SB3 draws from all three)."""
    return {"python": random.getstate(), "numpy": np.random.get_state(),  # noqa: NPY002
            "torch": torch.get_rng_state()}


def set_random_states(states: dict[str, Any]) -> None:
    """Put the generators of :func:`random_states` back."""
    random.setstate(states["python"])
    np.random.set_state(states["numpy"])  # noqa: NPY002
    torch.set_rng_state(states["torch"])


def _is_rows(value: Any, size: int) -> bool:
    return isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == size


def buffer_state(buffer: BaseBuffer) -> dict[str, Any]:
    """A replay buffer's content: its arrays cut to the transitions held (so the size grows
    with the steps stored, up to ``buffer_size``), its counters and any buffer inside it (a
    demonstration buffer). The spaces, the device and the env are the rebuilt buffer's."""
    held = buffer.buffer_size if buffer.full else buffer.pos
    state: dict[str, Any] = {}
    for name, value in vars(buffer).items():
        if isinstance(value, BaseBuffer):
            state[name] = ("buffer", buffer_state(value))
        elif _is_rows(value, buffer.buffer_size):
            state[name] = ("rows", value[:held])
        elif isinstance(value, dict) and all(_is_rows(v, buffer.buffer_size)
                                             for v in value.values()):
            state[name] = ("row dict", {k: v[:held] for k, v in value.items()})
        elif isinstance(value, bool | int | float | np.ndarray):
            state[name] = ("value", value)
    return state


def _rows_into(existing: Any, rows: np.ndarray, size: int) -> np.ndarray:
    """``rows`` written into ``existing`` (or a new zero array of ``size`` rows)."""
    if not (isinstance(existing, np.ndarray) and existing.shape[1:] == rows.shape[1:]
            and existing.shape[0] == size and existing.dtype == rows.dtype):
        existing = np.zeros((size, *rows.shape[1:]), dtype=rows.dtype)
    existing[:len(rows)] = rows
    return existing


def restore_buffer(buffer: BaseBuffer, state: dict[str, Any]) -> None:
    """Fill a freshly built replay buffer of the same configuration from :func:`buffer_state`."""
    for name, (kind, value) in state.items():
        current = getattr(buffer, name, None)
        if kind == "buffer":
            restore_buffer(current, value)
        elif kind == "rows":
            setattr(buffer, name, _rows_into(current, value, buffer.buffer_size))
        elif kind == "row dict":
            current = current if isinstance(current, dict) else {}
            setattr(buffer, name, {k: _rows_into(current.get(k), v, buffer.buffer_size)
                                   for k, v in value.items()})
        else:
            setattr(buffer, name, value)


def env_state(vec_env: VecEnv) -> dict[str, Any]:
    """A vectorised env's environments (pickled where they live: rebuilt by replaying their
    episodes) and its pending reset seeds and options; its envs are
    :class:`~purl_gym_agents.learning.resumable_env.Resumable`."""
    return {"envs": vec_env.env_method("snapshot"),
            "seeds": list(vec_env._seeds), "options": list(vec_env._options),
            "reset_infos": list(vec_env.reset_infos)}


def restore_env(vec_env: VecEnv, state: dict[str, Any]) -> None:
    """Replace ``vec_env``'s environments by those of :func:`env_state` (the old ones closed)."""
    for index, data in enumerate(state["envs"]):
        vec_env.env_method("load_snapshot", data, indices=index)
    vec_env._seeds, vec_env._options = list(state["seeds"]), list(state["options"])
    vec_env.reset_infos = list(state["reset_infos"])


def _torch_learner_state(model: Any) -> dict[str, Any]:
    _, variables = model._get_torch_save_params()
    return {"parameters": model.get_parameters(),
            "variables": {name: recursive_getattr(model, name).detach().clone()
                          for name in variables}}


def _restore_torch_learner(model: Any, state: dict[str, Any]) -> None:
    model.set_parameters(state["parameters"], exact_match=True, device=get_device(model.device))
    for name, value in state["variables"].items():
        recursive_getattr(model, name).data.copy_(value)


def _space_generator(model: Any) -> Any:
    rng = model.action_space._np_random
    return None if rng is None else rng.bit_generator.state


def capture(model: Any, eval_env: VecEnv | None, callbacks: dict[str, Any],
            run: dict[str, Any]) -> dict[str, Any]:
    """A reinforcement-learning run's whole state, between two iterations of SB3's loop.

    ``eval_env`` is the run's evaluation env (None for a run that evaluates in envs of its
    own), ``callbacks`` the callbacks' states by name, ``run`` what the run itself needs to
    continue (its plan, its recorded options).
    """
    learner = model.learner_state() if hasattr(model, "learner_state") \
        else _torch_learner_state(model)
    return {"format": FORMAT, "kind": "rl", "versions": library_versions(), **run,
            "model": {name: getattr(model, name, None) for name in MODEL_STATE},
            "action_space": _space_generator(model), "learner": learner,
            "replay_buffer": buffer_state(model.replay_buffer)
            if getattr(model, "replay_buffer", None) is not None else None,
            "env": env_state(model.get_env()),
            "eval_env": None if eval_env is None else env_state(eval_env),
            "callbacks": callbacks, "random": random_states()}


def restore(model: Any, eval_env: VecEnv | None, state: dict[str, Any]) -> None:
    """Put a freshly built model and its envs in the state :func:`capture` took (the
    callbacks are the caller's); the global generators last, as they were."""
    for name, value in state["model"].items():
        setattr(model, name, value)
    if state["action_space"] is not None:
        model.action_space._np_random.bit_generator.state = state["action_space"]
    if hasattr(model, "restore_learner_state"):
        model.restore_learner_state(state["learner"])
    else:
        _restore_torch_learner(model, state["learner"])
    if state["replay_buffer"] is not None:
        restore_buffer(model.replay_buffer, state["replay_buffer"])
    restore_env(model.get_env(), state["env"])
    if eval_env is not None:
        restore_env(eval_env, state["eval_env"])
    set_random_states(state["random"])


def write_checkpoint(out: Path, state: dict[str, Any], model: Any | None = None) -> None:
    """Write ``state`` as the run's checkpoint (atomically, over the earlier one), then
    ``model`` beside it as a loadable SB3 zip (``checkpoints/model.zip``)."""
    path = out / CHECKPOINT_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        pickle.dump(state, f, protocol=5)
    if model is not None:
        with atomic_path(out / CHECKPOINT_MODEL_FILE) as tmp:
            model.save(tmp)


def read_checkpoint(out: Path) -> dict[str, Any]:
    """The checkpoint of the run in ``out``.

    Raises
    ------
    ValueError
        If there is none, it is of another layout, or it was written with other versions of
        the libraries its numbers depend on (a resumed run is bit-identical only on the
        versions it started with).
    """
    path = out / CHECKPOINT_FILE
    if not path.is_file():
        raise ValueError(f"--resume {out}: no checkpoint ({CHECKPOINT_FILE}) to resume from")
    try:
        with path.open("rb") as f:
            state = pickle.load(f)
    except (pickle.UnpicklingError, EOFError, AttributeError, ImportError, TypeError) as exc:
        raise ValueError(f"--resume {out}: {path} is not a checkpoint ({exc})") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise ValueError(f"--resume {out}: {path} is not a checkpoint of layout {FORMAT}")
    here = library_versions()
    changed = sorted(k for k, v in state["versions"].items() if here.get(k) != v)
    if changed:
        name = changed[0]
        raise ValueError(f"--resume {out}: the run started with {name} "
                         f"{state['versions'][name]}, this is {here.get(name)}; resume it "
                         f"where it started")
    return state


class ResumeCheckpoint(BaseCallback):
    """Writes the run's checkpoint as a rollout starts once ``freq`` more environment steps
    have passed (and at the first rollout, so that a run killed early resumes after its
    set-up and demonstrations); ``take`` gives the state (:func:`capture`).

    The rollout's start is the one point of SB3's loop where nothing of a step is pending.
    """

    def __init__(self, freq: int, out: Path, take: Callable[[], dict[str, Any]]) -> None:
        super().__init__()
        self.freq, self.out, self.take = freq, out, take
        self.last: int | None = None

    def _on_rollout_start(self) -> None:
        steps = self.model.num_timesteps
        if self.last is None or steps // self.freq > self.last // self.freq:
            self.last = steps
            write_checkpoint(self.out, self.take(), self.model)

    def _on_step(self) -> bool:
        return True
