"""Soak: resident memory and live PyBullet clients over a long run of env steps with resets.

An env is stepped with actions its seeded action space draws and reset whenever an episode
ends (terminated or truncated); every ``sample_every`` steps the process's resident set size
(``VmRSS`` of ``/proc/self/status``) and the number of connected PyBullet clients
(:func:`purl_gym.sim.live_clients`) are read. Memory counts as flat when no sample after the
warm-up exceeds the RSS at the end of the warm-up by more than :data:`GROWTH_MAX`; clients
are flat when every sample holds the same number and closing the env gives back every one
it connected. Repeated make / reset / close cycles are checked the same way.

All subjects of one call share the process, so memory one env freed can be reused by the
next one; for figures free of that, soak one subject per process (docs/performance.md).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from purl_gym import ENV_IDS
from purl_gym.robots.purl2 import BASE_MODELS
from purl_gym.sim import live_clients

__all__ = ["CYCLE_STEPS", "GROWTH_MAX", "bench_soak", "make_close_cycles", "resident_bytes",
           "soak", "soak_subjects"]

GROWTH_MAX = 0.05
"""Largest growth of the resident set after the warm-up, as a fraction of its size then."""
CYCLE_STEPS = 5
"""Env steps of each make / reset / close cycle."""
_STATUS = Path("/proc/self/status")


def resident_bytes() -> int:
    """Resident set size of this process (bytes), ``VmRSS`` of ``/proc/self/status``.

    Raises
    ------
    RuntimeError
        Where ``/proc/self/status`` does not exist (not Linux).
    """
    if not _STATUS.is_file():
        raise RuntimeError("the soak reads resident memory from /proc/self/status, which this "
                           "system does not have (Linux only)")
    for line in _STATUS.read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024  # kB
    raise RuntimeError("/proc/self/status has no VmRSS line")


def _growth_percent(now: float, then: float) -> float:
    return 100.0 * (now / then - 1.0)


def soak(make: Callable[[], gym.Env], steps: int, sample_every: int, warm_up: int, seed: int,
         progress: Callable[[int, int], object] | None = None) -> dict[str, Any]:
    """Step the env ``make()`` returns ``steps`` times with seeded random actions, resetting it
    whenever an episode ends, and sample its memory and PyBullet clients.

    Parameters
    ----------
    make : callable
        Makes the env (called once; the env is closed at the end).
    steps : int
        Env steps, resets not counted.
    sample_every : int
        Steps between samples; samples are also taken at step 0, at ``warm_up`` and at the end.
    warm_up : int
        Steps after which the RSS is the reference of the growth, in ``[0, steps)``.
    seed : int
        Seed of the action space and of the first reset; later resets draw from the env's RNG.
    progress : callable or None
        Called with ``(steps since the last call, current RSS in bytes)`` at every sample.

    Returns
    -------
    dict
        ``steps``, ``episodes`` (ended episodes), ``samples`` (``[step, rss bytes, clients]``
        rows), ``rss_warm_up_bytes``, ``rss_final_bytes``, ``rss_peak_bytes`` (largest sample
        from the warm-up on), ``rss_growth_percent`` (final against warm-up),
        ``rss_peak_growth_percent``, ``rss_slope_bytes_per_100k_steps`` (least-squares over
        the samples from the warm-up on), ``memory_flat`` (peak growth at most
        :data:`GROWTH_MAX`), ``connections_before`` (live clients before ``make``),
        ``connections_min``, ``connections_max``, ``connections_after_close``,
        ``connections_flat``, ``steps_per_second`` (CPU time of this thread, resets and
        sampling included) and ``wall_steps_per_second``.
    """
    if not 0 <= warm_up < steps or not 1 <= sample_every <= steps:
        raise ValueError(f"need 0 <= warm_up < steps and 1 <= sample_every <= steps, got "
                         f"warm_up={warm_up}, sample_every={sample_every}, steps={steps}")
    before = live_clients()
    env = make()
    samples: list[list[int]] = []
    episodes = 0
    last = 0
    try:
        env.action_space.seed(seed)
        env.reset(seed=seed)
        cpu, wall = time.thread_time(), time.perf_counter()
        for step in range(steps + 1):
            if step % sample_every == 0 or step in (warm_up, steps):
                samples.append([step, resident_bytes(), live_clients()])
                if progress is not None:
                    progress(step - last, samples[-1][1])
                last = step
            if step == steps:
                break
            _, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                episodes += 1
                env.reset()
        cpu, wall = time.thread_time() - cpu, time.perf_counter() - wall
    finally:
        env.close()
    after = live_clients()
    return {"steps": steps, "episodes": episodes, "seed": seed, "sample_every": sample_every,
            "warm_up_steps": warm_up, **_memory(samples, warm_up),
            **_connections(samples, before, after),
            "steps_per_second": steps / cpu, "wall_steps_per_second": steps / wall,
            "samples": samples}


def _memory(samples: list[list[int]], warm_up: int) -> dict[str, Any]:
    """The RSS figures of :func:`soak` from its samples."""
    settled = np.array([[step, rss] for step, rss, _ in samples if step >= warm_up], float)
    reference, final, peak = settled[0, 1], settled[-1, 1], settled[:, 1].max()
    slope = np.polyfit(settled[:, 0], settled[:, 1], 1)[0] if len(settled) > 1 else 0.0
    peak_growth = _growth_percent(peak, reference)
    return {"rss_warm_up_bytes": int(reference), "rss_final_bytes": int(final),
            "rss_peak_bytes": int(peak), "rss_growth_percent": _growth_percent(final, reference),
            "rss_peak_growth_percent": peak_growth,
            "rss_slope_bytes_per_100k_steps": float(slope * 100_000),
            "memory_flat": bool(peak_growth <= 100.0 * GROWTH_MAX)}


def _connections(samples: list[list[int]], before: int, after: int) -> dict[str, Any]:
    """The live-client figures of :func:`soak` from its samples."""
    counts = [clients for *_, clients in samples]
    return {"connections_before": before, "connections_min": min(counts),
            "connections_max": max(counts), "connections_after_close": after,
            "connections_flat": min(counts) == max(counts) and after == before}


def make_close_cycles(make: Callable[[], gym.Env], cycles: int, seed: int) -> dict[str, Any]:
    """Make, reset, step :data:`CYCLE_STEPS` times and close an env ``cycles`` times.

    Returns
    -------
    dict
        ``cycles``, ``connections_before``, ``connections_after`` (live clients after each
        close), ``connections_flat`` (every close gave back every client),
        ``rss_after_first_bytes``, ``rss_after_last_bytes`` (after the first and the last
        close) and ``rss_growth_percent`` between them.
    """
    if cycles < 2:
        raise ValueError(f"cycles must be at least 2 (the first one is the reference), got {cycles}")
    before = live_clients()
    after, rss = [], []
    for cycle in range(cycles):
        env = make()
        try:
            env.action_space.seed(seed + cycle)
            env.reset(seed=seed + cycle)
            for _ in range(CYCLE_STEPS):
                env.step(env.action_space.sample())
        finally:
            env.close()
        after.append(live_clients())
        rss.append(resident_bytes())
    return {"cycles": cycles, "connections_before": before, "connections_after": after,
            "connections_flat": all(n == before for n in after),
            "rss_after_first_bytes": rss[0], "rss_after_last_bytes": rss[-1],
            "rss_growth_percent": _growth_percent(rss[-1], rss[0])}


def soak_subjects(ids: Sequence[str] | None, base_models: Sequence[str]) -> list[tuple[str, dict]]:
    """The ``(env id, make kwargs)`` pairs of ``ids`` (default: every registered id) in each
    of ``base_models``; an id without a base model (``MKMotionPattern-v0``) once, with none.

    Raises
    ------
    ValueError
        On an unknown id or base model, a name given twice, or no base model.
    """
    ids = list(ENV_IDS if ids is None else ids)
    for option, names in (("--envs", ids), ("--base-models", base_models)):
        twice = sorted({n for n in names if list(names).count(n) > 1})
        if twice:
            raise ValueError(f"{option} names {', '.join(map(repr, twice))} more than once")
    unknown = [i for i in ids if i not in ENV_IDS]
    if unknown:
        raise ValueError(f"unknown environment ids {unknown}; expected some of {list(ENV_IDS)}")
    bad = [b for b in base_models if b not in BASE_MODELS]
    if bad or not base_models:
        raise ValueError(f"unknown base models {bad}; expected 'kinematic' and/or 'wheels'")
    return [(env_id, {"base_model": model} if env_id.startswith("Purl") else {})
            for env_id in ids
            for model in (base_models if env_id.startswith("Purl") else base_models[:1])]


def bench_soak(ids: Sequence[str] | None, base_models: Sequence[str], steps: int,
               sample_every: int, warm_up: int, cycles: int, seed: int,
               progress: bool = True) -> dict[str, Any]:
    """Soak each subject of :func:`soak_subjects`, then make and close it ``cycles`` times.

    Parameters
    ----------
    ids : sequence of str or None
        Env ids; None: every registered id.
    base_models : sequence of str
        ``"kinematic"`` and/or ``"wheels"`` (the ids that take a base model).
    steps, sample_every, warm_up, seed
        As :func:`soak`, the same for every subject.
    cycles : int
        Make / close cycles of each subject (:func:`make_close_cycles`).
    progress : bool
        Show a progress bar (stderr) over all subjects' steps.

    Returns
    -------
    dict
        ``results``: one row per subject (``id``, ``base_model`` (None for an id without
        one), the :func:`soak` figures and ``make_close`` (:func:`make_close_cycles`));
        ``targets``: ``growth_max_percent``, ``memory_flat`` and ``connections_flat`` (every
        subject's soak and cycles).
    """
    subjects = soak_subjects(ids, base_models)
    bar = tqdm(total=steps * len(subjects), desc="bench soak", unit="step", disable=not progress)
    results = []
    try:
        for env_id, kwargs in subjects:
            bar.set_description(f"{env_id} {kwargs.get('base_model', '')}".strip())
            make = functools.partial(gym.make, env_id, **kwargs)

            def advance(done: int, rss: int) -> None:
                bar.set_postfix_str(f"RSS {rss / 2**20:.0f} MiB", refresh=False)
                bar.update(done)

            row = soak(make, steps, sample_every, warm_up, seed, advance)
            row["make_close"] = make_close_cycles(make, cycles, seed)
            results.append({"id": env_id, "base_model": kwargs.get("base_model"), **row})
    finally:
        bar.close()
    return {"results": results,
            "targets": {"growth_max_percent": 100.0 * GROWTH_MAX,
                        "memory_flat": all(r["memory_flat"] for r in results),
                        "connections_flat": all(r["connections_flat"]
                                                and r["make_close"]["connections_flat"]
                                                for r in results)}}
