"""The stable-baselines3 callbacks of a training run: its wall clock and its progress bar."""

from __future__ import annotations

import time
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback
from tqdm.auto import tqdm

from purl_gym_agents.common.run_directory import WALL_TIME_HEADER

__all__ = ["ProgressBar", "WallClock"]


class WallClock(BaseCallback):
    """Appends ``(timesteps, seconds since training started)`` to a CSV after each evaluation
    (pass it as ``EvalCallback(callback_after_eval=...)``; the run's ``eval/wall_time.csv``)."""

    def __init__(self, path: str | Path) -> None:
        super().__init__()
        self.path = Path(path)
        self._start = time.perf_counter()

    def _on_training_start(self) -> None:
        self._start = time.perf_counter()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.path.write_text(WALL_TIME_HEADER)

    def _on_step(self) -> bool:
        with self.path.open("a") as f:
            f.write(f"{self.num_timesteps},{time.perf_counter() - self._start:.3f}\n")
        return True


class ProgressBar(BaseCallback):
    """A tqdm bar over the ``total`` environment steps of a run."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = total

    def _on_training_start(self) -> None:
        self.bar = tqdm(total=self.total, unit="step", desc="training", dynamic_ncols=True)

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()
