"""``purl-gym bench env``: environment steps per second against the physics floor."""

from __future__ import annotations

import argparse
import functools
import platform
import statistics
import time
from collections.abc import Sequence
from contextlib import contextmanager

from purl_gym.commands.arguments import bounded_int, seed

DESCRIPTION = """\
Environment steps per second with seeded random actions, for each id and base model, and
the ratio of the env's time per step to the time PyBullet's stepSimulation takes for the
same sub-steps of the same rollout (the physics floor): inside every env step the calls to
stepSimulation are timed, so env and physics are measured on the same states in the same
run. Times are CPU times of this thread (time.thread_time), so other load on a shared
machine does not count; wall-clock rates are in the --json output too. A ratio of 1.15 means
the env adds 15 % on top of the physics. Resets happen outside the timed region. Medians over
--repeats, which go round-robin over all ids (and panda-gym), so a shared machine's drift
during the run affects them alike. Repeat r draws its own actions and starts its episodes at
seed S + 1000 r, so the figures cover several episodes of each id rather than one: where
random actions leave an object decides the physics cost of a whole episode.

When panda-gym is installed, PandaPickAndPlace-v3 is measured the same way in the same run.
Targets: ratio <= 1.2; steps per second >= panda-gym's on the same machine.
"""

PANDA_ID = "PandaPickAndPlace-v3"
SEED_STRIDE = 1000
"""Offset between the first episode seeds of successive repeats."""


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=bounded_int(1), default=500,
                        help="env steps per repeat (default 500)")
    parser.add_argument("--repeats", type=bounded_int(1), default=3,
                        help="repeats; medians reported (default 3)")
    parser.add_argument("--ids", nargs="+", metavar="ID", default=None,
                        help="ids to measure (default: the four sparse Purl tasks)")
    parser.add_argument("--base-model", choices=("kinematic", "wheels", "both"), default="both",
                        help="base model(s) of the Purl envs (default both)")
    parser.add_argument("--seed", type=seed, default=0,
                        help="seed of the first repeat's episodes; later repeats add "
                             f"{SEED_STRIDE}")
    parser.add_argument("--no-panda", action="store_true", help="skip the panda-gym reference")


@contextmanager
def _timed_step_simulation(totals: list[float], bullet_clients: Sequence = ()):
    """Replace ``pybullet.stepSimulation`` by a version that adds its CPU time to ``totals[0]``
    and counts its calls in ``totals[1]``.

    A ``pybullet_utils`` ``BulletClient`` (panda-gym steps through one) adds its client id only
    to built-in functions, so the replacement would step the default client instead of its
    own; each client in ``bullet_clients`` gets the timed call with its id bound.
    """
    import pybullet

    real = pybullet.stepSimulation
    clock = time.thread_time

    def timed(*args, **kwargs):
        t = clock()
        out = real(*args, **kwargs)
        totals[0] += clock() - t
        totals[1] += 1
        return out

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

    def timed(*args, **kwargs):
        t = clock()
        out = noop(*args, **kwargs)
        totals[0] += clock() - t
        totals[1] += 1
        return out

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
    import gymnasium as gym
    import numpy as np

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


def run(args: argparse.Namespace) -> dict:
    import purl_gym

    if args.steps < 10 or args.repeats < 1:
        raise ValueError("--steps must be >= 10 and --repeats >= 1")
    ids = list(args.ids or [i for i in purl_gym.ENV_IDS if i.startswith("Purl") and "Dense" not in i])
    unknown = [i for i in ids if i not in purl_gym.ENV_IDS]
    if unknown:
        raise ValueError(f"unknown ids {unknown}; registered: {list(purl_gym.ENV_IDS)}")
    analytic = [i for i in ids if not i.startswith("Purl")]
    if analytic:
        raise ValueError(f"{analytic} do not run on PyBullet, so they have no physics floor; "
                         "bench env measures the Purl* ids")
    models = ("kinematic", "wheels") if args.base_model == "both" else (args.base_model,)
    subjects = [(env_id, {"base_model": model}) for env_id in ids for model in models]
    panda = None
    if not args.no_panda:
        try:
            import panda_gym  # noqa: F401
        except ImportError:
            print(f"{PANDA_ID}: panda-gym is not installed (pip install panda-gym); skipped")
        else:
            subjects.append((PANDA_ID, {}))
    results = measure(subjects, args.steps, args.repeats, args.seed)
    if subjects[-1][0] == PANDA_ID:
        panda = results.pop()
    print(f"{'id':<26}{'base model':<12}{'steps/s':>9}{'floor/s':>9}{'ratio':>8}   (CPU time)")
    for r in [*results, *([panda] if panda else [])]:
        print(f"{r['id']:<26}{r.get('base_model', '-'):<12}{r['steps_per_second']:>9.0f}"
              f"{r['floor_steps_per_second']:>9.0f}{r['ratio']:>8.3f}")
    worst = max(r["ratio"] for r in results)
    slowest = min(r["steps_per_second"] for r in results)
    print(f"largest ratio {worst:.3f} (target <= 1.2)"
          + (f"; slowest {slowest:.0f} steps/s against panda-gym's {panda['steps_per_second']:.0f}"
             if panda else ""))
    return {
        "results": results,
        "panda_gym": panda,
        "targets": {"ratio_max": 1.2, "ratio_met": worst <= 1.2,
                    "steps_per_second_vs_panda_met": None if panda is None
                    else slowest >= panda["steps_per_second"]},
        "machine": {"python": platform.python_version(), "processor": platform.processor() or
                    platform.machine(), "system": platform.system()},
    }
