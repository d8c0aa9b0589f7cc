"""Seeded episodes and the per-episode metrics every evaluation and benchmark reports.

Episode ``i`` of a run with seed ``S`` is reset with ``seed=S + i``, so every policy meets the
same starts and goals. The metrics come from the environments' ``info`` (see
``docs/envs/index.md``), so a trained agent and the planner are scored identically.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

__all__ = ["METRICS", "EpisodeRecord", "format_metric", "run_episode", "run_episodes", "strict_json",
           "summarize"]


@dataclass
class EpisodeRecord:
    """Metrics of one episode.

    Attributes
    ----------
    success
        ``is_success`` at the last step (success at the end).
    success_once
        Whether ``is_success`` was true at any step.
    steps_to_success
        First step with ``is_success`` (``None`` if never).
    final_distance
        ``info["distance"]`` at the end (m; for Navigate the task's pose error).
    path_length
        Platform path length (m), ``info["platform_path_length"]``.
    joint_displacement_cost
        The paper's ``sum Delta q^T Delta q`` since reset, ``info["joint_displacement_cost"]``.
    energy
        Energy proxy: ``sum_k ||a_k||^2 dt`` over the normalised actions (s).
    compute_time_per_action
        Mean wall time of one ``predict`` call (s).
    disturbances
        The episode's disturbance events, ``info["disturbances"]`` at the end (name, step
        and size of each); empty without disturbances.
    """

    episode: int
    seed: int
    success: bool
    success_once: bool
    steps: int
    steps_to_success: int | None
    final_distance: float
    path_length: float
    joint_displacement_cost: float
    energy: float
    compute_time_per_action: float
    episode_return: float
    physics_failure: bool
    disturbances: list[dict[str, Any]] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def run_episode(policy: Any, env: gym.Env, seed: int, episode: int = 0,
                options: dict[str, Any] | None = None, recorder: Any = None) -> EpisodeRecord:
    """Run one episode of ``policy`` in ``env`` from ``reset(seed=seed, options=options)``.

    ``recorder``, if given, sees the transitions: ``recorder.reset(obs)`` after the reset and
    ``recorder.step(action, obs, reward, terminated, truncated, info)`` after every step.
    """
    obs, info = env.reset(seed=seed, options=options)
    if recorder is not None:
        recorder.reset(obs)
    if hasattr(policy, "seed_episode"):  # stochastic baselines follow the episode seed
        policy.seed_episode(seed)
    dt = float(getattr(env.unwrapped, "control_dt", 0.04))
    state, start = None, True
    success_once, first_success = False, None
    energy = ret = think = 0.0
    steps = 0
    while True:
        tic = time.perf_counter()
        action, state = policy.predict(obs, state=state, episode_start=np.array([start]),
                                       deterministic=True)
        think += time.perf_counter() - tic
        start = False
        action = np.asarray(action, dtype=np.float32).reshape(env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(action)
        if recorder is not None:
            recorder.step(action, obs, reward, terminated, truncated, info)
        steps += 1
        ret += float(reward)
        energy += float(np.sum(np.clip(action, -1, 1) ** 2)) * dt
        if info.get("is_success") and not success_once:
            success_once, first_success = True, steps
        if terminated or truncated:
            break
    return EpisodeRecord(
        episode=episode, seed=seed, success=bool(info.get("is_success", False)),
        success_once=success_once, steps=steps, steps_to_success=first_success,
        final_distance=float(info["distance"]), path_length=float(info["platform_path_length"]),
        joint_displacement_cost=float(info["joint_displacement_cost"]), energy=energy,
        compute_time_per_action=think / steps, episode_return=ret,
        physics_failure=bool(info.get("physics_failure", False)),
        disturbances=list(info.get("disturbances", [])),
    )


def run_episodes(policy: Any, env_id: str | Callable[[], gym.Env], episodes: int, seed: int,
                 env_kwargs: dict[str, Any] | None = None, progress: bool = True,
                 options: dict[str, Any] | None = None,
                 recorder: Any | None = None) -> list[EpisodeRecord]:
    """Run ``episodes`` seeded episodes (seeds ``seed, seed + 1, ...``) in a fresh env (made
    from ``env_id``, or returned by it when it is a callable), closed at the end;
    ``recorder`` as in :func:`run_episode`."""
    from tqdm.auto import tqdm

    if episodes < 1:
        raise ValueError(f"episodes must be positive, got {episodes}")
    env = gym.make(env_id, **(env_kwargs or {})) if isinstance(env_id, str) else env_id()
    try:
        return [run_episode(policy, env, seed + i, i, options, recorder)
                for i in tqdm(range(episodes), desc="episodes", disable=not progress,
                              leave=False)]
    finally:
        env.close()


def summarize(records: list[EpisodeRecord]) -> dict[str, float]:
    """Success rate with a 95 % Wilson interval, and the means of the episode metrics."""
    n = len(records)
    if n == 0:
        raise ValueError("no episodes to summarise")
    k = sum(r.success for r in records)
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    reached = [r.steps_to_success for r in records if r.steps_to_success is not None]
    return {
        "episodes": n,
        "success_rate": p,
        # The Wilson bounds at k = 0 and k = n are exactly 0 and 1 (the formula's rounding
        # leaves ~1e-17 there).
        "success_ci95": [0.0 if k == 0 else max(0.0, centre - half),
                         1.0 if k == n else min(1.0, float(centre + half))],
        "success_once_rate": float(np.mean([r.success_once for r in records])),
        "final_distance": float(np.mean([r.final_distance for r in records])),
        "steps_to_success": float(np.mean(reached)) if reached else None,
        "path_length": float(np.mean([r.path_length for r in records])),
        "joint_displacement_cost": float(np.mean([r.joint_displacement_cost for r in records])),
        "energy": float(np.mean([r.energy for r in records])),
        "compute_time_per_action_ms": 1e3 * float(np.mean([r.compute_time_per_action
                                                           for r in records])),
        "physics_failures": int(sum(r.physics_failure for r in records)),
    }


METRICS = ("success_once_rate", "final_distance", "steps_to_success", "path_length",
           "joint_displacement_cost", "energy", "compute_time_per_action_ms")
"""The episode metrics of :func:`summarize` that the tables show after the success rate."""


def format_metric(key: str, value: float | None) -> str:
    """A value of :func:`summarize` as every table prints it, one rule for all: a rate
    (``*_rate``) or a bound of its interval (``success_ci95``) with 3 decimals, any other metric
    with 4 significant digits, trailing zeros kept (``18.00``, ``0.001234``); ``None`` as ``-``."""
    if value is None:
        return "-"
    if key.endswith("_rate") or key == "success_ci95":
        return f"{value:.3f}"
    text = np.format_float_positional(value, precision=4, unique=False, fractional=False, trim="k")
    return text.removesuffix(".")


def _finite(value: Any, pointer: str, undefined: dict[str, str]) -> Any:
    """``value`` with every non-finite float replaced by None, recorded in ``undefined``."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    elif isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        undefined[pointer] = "NaN" if math.isnan(value) else \
            ("Infinity" if value > 0 else "-Infinity")
        return None
    if isinstance(value, Mapping):
        return {k: _finite(v, f"{pointer}/{k}", undefined) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v, f"{pointer}/{i}", undefined) for i, v in enumerate(value)]
    return value


def strict_json(report: Mapping[str, Any], indent: int | None = None) -> str:
    """``report`` as JSON that strict parsers accept (RFC 8259: no ``NaN``, no ``Infinity``).

    numpy arrays and scalars become lists and numbers. A non-finite float is written as
    ``null``, and the object gets an ``"undefined"`` member mapping the JSON pointer of each
    such value to what it was (``"NaN"``, ``"Infinity"`` or ``"-Infinity"``), e.g.
    ``{"kappa": null, "undefined": {"/kappa": "Infinity"}}``. Values that are ``None``
    already (a step to success that never came) stay ``null`` without an entry.

    Raises
    ------
    TypeError
        On a value JSON has no form for.
    """
    undefined: dict[str, str] = {}
    clean = _finite(dict(report), "", undefined)
    if undefined:
        clean["undefined"] = undefined
    return json.dumps(clean, indent=indent, allow_nan=False)
