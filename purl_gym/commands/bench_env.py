"""``purl-gym bench env``: environment steps per second against the physics floor."""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from contextlib import contextmanager

DESCRIPTION = """\
Environment steps per second with seeded random actions, for each id and base model, and
the ratio of the env's time per step to the time PyBullet's stepSimulation takes for the
same sub-steps of the same rollout (the physics floor): inside every env step the calls to
stepSimulation are timed, so env and physics are measured on the same states in the same
run. Times are CPU times of this thread (time.thread_time), so other load on a shared
machine does not count; wall-clock rates are in the --json output too. A ratio of 1.15 means
the env adds 15 % on top of the physics. Resets happen outside the timed region. Medians over
--repeats.

When panda-gym is installed, PandaPickAndPlace-v3 is measured the same way in the same run.
Targets: ratio <= 1.2; steps per second >= panda-gym's on the same machine.
"""

PANDA_ID = "PandaPickAndPlace-v3"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--steps", type=int, default=500, help="env steps per repeat (default 500)")
    parser.add_argument("--repeats", type=int, default=3, help="repeats; medians reported (default 3)")
    parser.add_argument("--ids", nargs="+", metavar="ID", default=None,
                        help="ids to measure (default: the four sparse Purl tasks)")
    parser.add_argument("--base-model", choices=("kinematic", "wheels", "both"), default="both",
                        help="base model(s) of the Purl envs (default both)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-panda", action="store_true", help="skip the panda-gym reference")


@contextmanager
def _timed_step_simulation(totals: list[float]):
    """Replace ``pybullet.stepSimulation`` by a version that adds its CPU time to ``totals[0]``
    and counts its calls in ``totals[1]``."""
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
    try:
        yield
    finally:
        pybullet.stepSimulation = real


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


def measure(env_id: str, steps: int, repeats: int, seed: int, **kwargs) -> dict:
    """Median steps per second and physics-floor ratio of one env configuration."""
    import gymnasium as gym
    import numpy as np

    env = gym.make(env_id, **kwargs)
    try:
        rng = np.random.default_rng(seed)
        low, high = env.action_space.low, env.action_space.high
        actions = rng.uniform(low, high, (steps, *env.action_space.shape)).astype(env.action_space.dtype)
        _rollout(env, actions[: min(50, steps)], seed)  # warm-up
        rates, wall_rates, ratios, floors = [], [], [], []
        substeps = 0
        overhead = _instrument_cost()
        for _ in range(repeats):
            spent, wall = _rollout(env, actions, seed)
            totals = [0.0, 0]
            with _timed_step_simulation(totals):
                timed_spent, _ = _rollout(env, actions, seed)
            rates.append(steps / spent)
            wall_rates.append(steps / wall)
            ratios.append((timed_spent - overhead * totals[1]) / totals[0])
            floors.append(steps / totals[0])
            substeps = totals[1] // steps
        return {"id": env_id, **kwargs, "steps": steps, "repeats": repeats,
                "substeps_per_step": substeps,
                "steps_per_second": statistics.median(rates),
                "wall_steps_per_second": statistics.median(wall_rates),
                "floor_steps_per_second": statistics.median(floors),
                "ratio": statistics.median(ratios),
                "ratio_range": [min(ratios), max(ratios)]}
    finally:
        env.close()


def run(args: argparse.Namespace) -> dict:
    import purl_gym

    if args.steps < 10 or args.repeats < 1:
        raise ValueError("--steps must be >= 10 and --repeats >= 1")
    ids = list(args.ids or [i for i in purl_gym.ENV_IDS if i.startswith("Purl") and "Dense" not in i])
    unknown = [i for i in ids if i not in purl_gym.ENV_IDS]
    if unknown:
        raise ValueError(f"unknown ids {unknown}; registered: {list(purl_gym.ENV_IDS)}")
    models = ("kinematic", "wheels") if args.base_model == "both" else (args.base_model,)
    results = []
    print(f"{'id':<26}{'base model':<12}{'steps/s':>9}{'floor/s':>9}{'ratio':>8}   (CPU time)")
    for env_id in ids:
        variants = models if env_id.startswith("Purl") else (None,)
        for model in variants:
            kwargs = {"base_model": model} if model else {}
            r = measure(env_id, args.steps, args.repeats, args.seed, **kwargs)
            results.append(r)
            print(f"{env_id:<26}{model or '-':<12}{r['steps_per_second']:>9.0f}"
                  f"{r['floor_steps_per_second']:>9.0f}{r['ratio']:>8.3f}")
    panda = None
    if not args.no_panda:
        try:
            import panda_gym  # noqa: F401
        except ImportError:
            print(f"{PANDA_ID}: panda-gym is not installed (pip install panda-gym); skipped")
        else:
            panda = measure(PANDA_ID, args.steps, args.repeats, args.seed)
            print(f"{PANDA_ID:<26}{'-':<12}{panda['steps_per_second']:>9.0f}"
                  f"{panda['floor_steps_per_second']:>9.0f}{panda['ratio']:>8.3f}")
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
