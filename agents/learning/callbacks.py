"""The stable-baselines3 callbacks of a training run: its periodic evaluation (with the wall
clock of each) and its progress bar."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from tqdm.auto import tqdm

from purl_gym.files import atomic_path, write_text
from purl_gym_agents.common.run_directory import (
    BEST_MODEL_FILE,
    EVAL_DIR,
    EVALUATIONS_FILE,
    WALL_TIME_FILE,
    WALL_TIME_HEADER,
)

__all__ = ["ProgressBar", "RunEvaluation"]

_EVALUATION_STATE = ("n_calls", "num_timesteps", "evaluations_results", "evaluations_timesteps",
                     "evaluations_length", "evaluations_successes", "_is_success_buffer",
                     "best_mean_reward", "last_mean_reward")
"""The attributes of SB3's ``EvalCallback`` that a resumed run continues from."""


class RunEvaluation(EvalCallback):
    """SB3's ``EvalCallback`` writing a run directory's evaluation files, each atomically
    (:mod:`purl_gym.files`): ``eval/evaluations.npz``, ``eval/best_model.zip`` and
    ``eval/wall_time.csv`` (``timesteps,seconds since training started`` after each
    evaluation), and able to hand over and take back its whole state (:meth:`state`,
    :meth:`restore`) so that a resumed run's records continue without a gap or a repeat.

    Parameters
    ----------
    eval_env, n_eval_episodes, eval_freq
        As ``EvalCallback``'s (deterministic actions, no output of its own).
    out
        The run directory.
    """

    def __init__(self, eval_env: Any, n_eval_episodes: int, eval_freq: int, out: Path) -> None:
        super().__init__(eval_env, n_eval_episodes=n_eval_episodes, eval_freq=eval_freq,
                         log_path=str(out / EVALUATIONS_FILE), deterministic=True, verbose=0)
        self.out = out
        # EvalCallback keeps its records only with a log path; its own write (in place) goes
        # to a hidden scratch file, removed once the run's file is written atomically here
        self.log_path = str(out / EVAL_DIR / ".evaluations.scratch")
        self.wall_rows: list[str] = []
        self._saved_best = self.best_mean_reward
        self._elapsed_before = 0.0
        self._start = time.perf_counter()

    def elapsed(self) -> float:
        """Seconds of training so far, those before a resume included."""
        return self._elapsed_before + time.perf_counter() - self._start

    def _on_training_start(self) -> None:
        self._start = time.perf_counter()
        self._write_records()

    def _on_step(self) -> bool:
        continue_training = super()._on_step()
        if self.n_calls % self.eval_freq == 0:  # EvalCallback evaluated at this step
            self._after_evaluation()
        return continue_training

    def _after_evaluation(self) -> None:
        """The best model when it improved, then the records."""
        if self.best_mean_reward != self._saved_best:
            with atomic_path(self.out / BEST_MODEL_FILE) as tmp:
                self.model.save(tmp)
            self._saved_best = self.best_mean_reward
        self.wall_rows.append(f"{self.num_timesteps},{self.elapsed():.3f}\n")
        self._write_records()
        Path(self.log_path + ".npz").unlink(missing_ok=True)

    def _write_records(self) -> None:
        (self.out / EVALUATIONS_FILE).parent.mkdir(parents=True, exist_ok=True)
        if self.evaluations_timesteps:
            successes = {"successes": self.evaluations_successes} \
                if self.evaluations_successes else {}
            with atomic_path(self.out / EVALUATIONS_FILE) as tmp:
                np.savez(tmp, timesteps=self.evaluations_timesteps,
                         results=self.evaluations_results, ep_lengths=self.evaluations_length,
                         **successes)
        write_text(self.out / WALL_TIME_FILE, WALL_TIME_HEADER + "".join(self.wall_rows))

    def state(self) -> dict[str, Any]:
        """Everything a resumed run's evaluation continues from (plain values)."""
        return {**{name: getattr(self, name) for name in _EVALUATION_STATE},
                "wall_rows": list(self.wall_rows), "saved_best": self._saved_best,
                "elapsed": self.elapsed()}

    def restore(self, state: dict[str, Any]) -> None:
        """Continue from :meth:`state`; the files are rewritten from it as training starts,
        so records written after that state (by a run killed later) are dropped."""
        for name in _EVALUATION_STATE:
            setattr(self, name, state[name])
        self.wall_rows = list(state["wall_rows"])
        self._saved_best = state["saved_best"]
        self._elapsed_before = state["elapsed"]


class ProgressBar(BaseCallback):
    """A tqdm bar over the ``total`` environment steps of a run."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = total

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, initial=self.model.num_timesteps, unit="step",
                        desc="training", dynamic_ncols=True)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()
