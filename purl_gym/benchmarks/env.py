"""Environment steps per second against the physics floor (PyBullet's ``stepSimulation``).

Inside every env step the calls to ``stepSimulation`` are timed, so env and physics are
measured on the same states in the same run; times are CPU times of this thread.
"""

from __future__ import annotations

import functools
import platform
import statistics
import time
from collections.abc import Sequence
from contextlib import contextmanager
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet

from purl_gym import ENV_IDS

PANDA_ID = "PandaPickAndPlace-v3"
"""The panda-gym reference, measured the same way when panda-gym is installed."""
SEED_STRIDE = 1000
"""Offset between the first episode seeds of successive repeats."""
RATIO_MAX = 1.2
"""Largest ratio of the env's time per step to the physics floor's."""


def _timed(call, totals: list[float]):
    """``call`` wrapped to add its CPU time to ``totals[0]`` and count its calls in
    ``totals[1]``: the wrapper :func:`_timed_step_simulation` installs and
    :func:`_instrument_cost` measures."""
    clock = time.thread_time

    def timed(*args, **kwargs):
        t = clock()
        out = call(*args, **kwargs)
        totals[0] += clock() - t
        totals[1] += 1
        return out

    return timed


@contextmanager
def _timed_step_simulation(totals: list[float], bullet_clients: Sequence = ()):
    """Replace ``pybullet.stepSimulation`` by a version that adds its CPU time to ``totals[0]``
    and counts its calls in ``totals[1]``.

    A ``pybullet_utils`` ``BulletClient`` (panda-gym steps through one) adds its client id only
    to built-in functions, so the replacement would step the default client instead of its
    own; each client in ``bullet_clients`` gets the timed call with its id bound.
    """
    real = pybullet.stepSimulation
    timed = _timed(real, totals)
    pybullet.stepSimulation = timed
    for client in bullet_clients:
        client.stepSimulation = functools.partial(timed, physicsClientId=client._client)
    try:
        yield
    finally:
        pybullet.stepSimulation = real
        for client in bullet_clients:
            del client.stepSimulation


def _bullet_clients(env) -> list:
    """The ``BulletClient`` an env steps through, if any (panda-gym's ``sim.physics_client``)."""
    client = getattr(getattr(env.unwrapped, "sim", None), "physics_client", None)
    return [] if client is None else [client]


def _instrument_cost(samples: int = 20000) -> float:
    """CPU seconds the timing wrapper of :func:`_timed_step_simulation` adds per call.

    The timed rollout's env time includes the wrapper; this is subtracted so that the ratio
    compares the env with the physics, not with the measurement.
    """
    clock = time.thread_time
    totals = [0.0, 0]

    def noop(*args, **kwargs):
        return None

    timed = _timed(noop, totals)
    t = clock()
    for _ in range(samples):
        noop(physicsClientId=0)
    bare = clock() - t
    t = clock()
    for _ in range(samples):
        timed(physicsClientId=0)
    wrapped = clock() - t
    # The wrapper's own time minus what it measured inside (that part counts as physics).
    return max(0.0, (wrapped - bare - totals[0]) / samples)


def _rollout(env, actions, seed: int) -> tuple[float, float]:
    """CPU and wall-clock seconds spent in ``env.step`` over ``actions`` (resets excluded)."""
    cpu, wall = time.thread_time, time.perf_counter
    env.reset(seed=seed)
    spent_cpu = spent_wall = 0.0
    episode = 0
    for action in actions:
        t, w = cpu(), wall()
        _, _, terminated, truncated, _ = env.step(action)
        spent_cpu += cpu() - t
        spent_wall += wall() - w
        if terminated or truncated:
            episode += 1
            env.reset(seed=seed + episode)
    return spent_cpu, spent_wall


def measure(subjects: list[tuple[str, dict]], steps: int, repeats: int, seed: int) -> list[dict]:
    """Median steps per second and physics-floor ratio of each ``(env id, make kwargs)``.

    The repeats go round-robin over all subjects (every env is made once, up front), so a
    shared machine that speeds up or slows down during the run affects every subject alike.
    Repeat ``r`` uses the actions of ``default_rng(seed + r)`` and episode seeds from
    ``seed + SEED_STRIDE * r`` on, the same for every subject; within a repeat the plain and
    the timed rollout replay the same episodes.
    """
    envs, action_sets = [], []
    try:
        for env_id, kwargs in subjects:
            env = gym.make(env_id, **kwargs)
            envs.append(env)
            space = env.action_space
            action_sets.append([np.random.default_rng(seed + r).uniform(
                space.low, space.high, (steps, *space.shape)).astype(space.dtype)
                for r in range(repeats)])
            _rollout(env, action_sets[-1][0][: min(50, steps)], seed)  # warm-up
        overhead = _instrument_cost()
        episode_seeds = [seed + SEED_STRIDE * r for r in range(repeats)]
        samples: list[list[tuple[float, float, float, list]]] = [[] for _ in subjects]
        for r, episode_seed in enumerate(episode_seeds):
            for env, actions, sample in zip(envs, action_sets, samples, strict=True):
                spent, wall = _rollout(env, actions[r], episode_seed)
                totals = [0.0, 0]
                with _timed_step_simulation(totals, _bullet_clients(env)):
                    timed_spent, _ = _rollout(env, actions[r], episode_seed)
                sample.append((spent, wall, timed_spent, totals))
    finally:
        for env in envs:
            env.close()
    results = []
    for (env_id, kwargs), sample in zip(subjects, samples, strict=True):
        ratios = [(timed - overhead * totals[1]) / totals[0] for _, _, timed, totals in sample]
        rates = [steps / spent for spent, *_ in sample]
        results.append({
            "id": env_id, **kwargs, "steps": steps, "repeats": repeats,
            "substeps_per_step": sample[0][3][1] // steps,
            "first_episode_seeds": list(episode_seeds),
            "steps_per_second": statistics.median(rates),
            "steps_per_second_range": [min(rates), max(rates)],
            "wall_steps_per_second": statistics.median(steps / wall for _, wall, *_ in sample),
            "floor_steps_per_second": statistics.median(steps / t[0] for *_, t in sample),
            "ratio": statistics.median(ratios),
            "ratio_range": [min(ratios), max(ratios)],
        })
    return results


def _subjects(ids: Sequence[str] | None, base_model: str) -> list[tuple[str, dict]]:
    """The ``(env id, make kwargs)`` pairs of ``ids`` (default: the sparse Purl tasks) and the
    base model(s); ``ValueError`` for an unknown id or one that does not run on PyBullet."""
    ids = list(ids or [i for i in ENV_IDS if i.startswith("Purl") and "Dense" not in i])
    unknown = [i for i in ids if i not in ENV_IDS]
    if unknown:
        raise ValueError(f"unknown ids {unknown}; registered: {list(ENV_IDS)}")
    analytic = [i for i in ids if not i.startswith("Purl")]
    if analytic:
        raise ValueError(f"{analytic} do not run on PyBullet, so they have no physics floor; "
                         "bench env measures the Purl* ids")
    models = ("kinematic", "wheels") if base_model == "both" else (base_model,)
    return [(env_id, {"base_model": model}) for env_id in ids for model in models]


def _panda_installed() -> bool:
    try:
        import panda_gym  # noqa: F401
    except ImportError:
        return False
    return True


def bench_env(ids: Sequence[str] | None, base_model: str, steps: int, repeats: int, seed: int,
              panda: bool = True) -> dict[str, Any]:
    """Steps per second and physics-floor ratio of the Purl envs, with panda-gym's beside them.

    Parameters
    ----------
    ids : sequence of str or None
        Purl env ids to measure; None: the sparse Purl tasks.
    base_model : {"kinematic", "wheels", "both"}
        Base model(s) of the Purl envs.
    steps, repeats : int
        Env steps per repeat and repeats (medians reported).
    seed : int
        Seed of the first repeat's episodes; repeat ``r`` adds ``SEED_STRIDE * r``.
    panda : bool
        Measure :data:`PANDA_ID` too when panda-gym is installed.

    Returns
    -------
    dict
        ``results`` (one row per Purl subject, see :func:`measure`), ``panda_gym`` (its row, or
        None where not measured), ``targets`` and ``machine``.
    """
    subjects = _subjects(ids, base_model)
    with_panda = panda and _panda_installed()
    results = measure(subjects + ([(PANDA_ID, {})] if with_panda else []), steps, repeats, seed)
    reference = results.pop() if with_panda else None
    worst = max(r["ratio"] for r in results)
    slowest = min(r["steps_per_second"] for r in results)
    return {
        "results": results,
        "panda_gym": reference,
        "targets": {"ratio_max": RATIO_MAX, "ratio_met": worst <= RATIO_MAX,
                    "steps_per_second_vs_panda_met": None if reference is None
                    else slowest >= reference["steps_per_second"]},
        "machine": {"python": platform.python_version(), "processor": platform.processor() or
                    platform.machine(), "system": platform.system()},
    }
