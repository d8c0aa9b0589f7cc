"""Environment steps per second of off-policy training: the project's fast pipeline (the JAX
learner) against stock stable-baselines3 + torch with the same hyperparameters, in one run.

Both are built and warmed up first; then rounds alternate between them, so a drift of the
machine's speed affects both alike. Each step's wall time is split into the environment,
replay sampling, the gradient update and the rest. stable-baselines3, torch and JAX are
optional extras: they are imported where used.
"""

from __future__ import annotations

import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

PARTS = ("env", "sample", "update", "rest")
"""The parts of a training step's wall time."""


class _PartClock:
    """Wall seconds spent in the wrapped calls of one model, by part."""

    def __init__(self) -> None:
        self.wall = dict.fromkeys(PARTS, 0.0)

    def wrap(self, part: str, call: Callable[..., Any]) -> Callable[..., Any]:
        """``call``, adding its wall time to ``part``."""
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            out = call(*args, **kwargs)
            self.wall[part] += time.perf_counter() - start
            return out

        return timed


def _instrument(model: Any) -> _PartClock:
    """Wrap ``model``'s env step, replay sampling and update so their wall time is counted.

    The update's time includes its sampling; :func:`_round` takes it off.
    """
    clock = _PartClock()
    model.env.step = clock.wrap("env", model.env.step)
    model.replay_buffer.sample = clock.wrap("sample", model.replay_buffer.sample)
    model.train = clock.wrap("update", model.train)
    return clock


def _settle(model: Any) -> None:
    """Wait for the updates still running beside collection (the fast pipeline's), so that a
    round's time includes them and the next pipeline's round starts on an idle machine."""
    state = getattr(model.policy, "actor_state", None)
    if state is not None:
        import jax

        jax.block_until_ready(state.params)


def _round(model: Any, clock: _PartClock, steps: int) -> dict[str, float]:
    """Train ``steps`` more steps; the CPU and wall time and the per-part wall time of each step."""
    before = dict(clock.wall)
    cpu, wall = time.process_time(), time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    _settle(model)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    spent = {part: clock.wall[part] - before[part] for part in PARTS}
    spent["update"] -= spent["sample"]
    spent["rest"] = wall - spent["env"] - spent["sample"] - spent["update"]
    return {"cpu_s": cpu, "wall_s": wall, **{f"{p}_ms_per_step": 1e3 * spent[p] / steps for p in PARTS}}


def _build(env_id: str, algo: str, learner: str, her: bool | None, seed: int) -> tuple[Any, Any]:
    """A model of ``learner`` with the file's hyperparameters for ``env_id``, and its env."""
    from stable_baselines3.common.env_util import make_vec_env

    from purl_gym_agents.learning.hyperparams import load_hyperparams, set_replay_buffer
    from purl_gym_agents.learning.learners import make_learner

    params = load_hyperparams(env_id, algo)
    kwargs = params.pop("env_kwargs", {})
    for key in ("n_timesteps", "n_envs", "normalize"):
        params.pop(key, None)
    set_replay_buffer(params, her)
    env = make_vec_env(env_id, n_envs=1, seed=seed, env_kwargs=kwargs)
    return make_learner(algo, learner, env, seed, params), env


def _summary(rounds: list[dict[str, float]], steps: int) -> dict[str, Any]:
    median = {key: statistics.median(r[key] for r in rounds) for key in rounds[0]}
    rates = [steps / r["wall_s"] for r in rounds]
    return {"steps_per_second": statistics.median(rates), "steps_per_second_range": [min(rates), max(rates)],
            "cpu_steps_per_second": statistics.median(steps / r["cpu_s"] for r in rounds),
            "ms_per_step": {p: median[f"{p}_ms_per_step"] for p in PARTS}, "rounds": rounds}


def measure(env_id: str, algo: str, her: bool | None, steps: int, rounds: int, warmup: int,
            seed: int) -> dict[str, Any]:
    """Steps per second and per-part split of the project's pipeline and of stock SB3."""
    import torch

    from purl_gym_agents.learning.hyperparams import load_hyperparams
    from purl_gym_agents.learning.learners import resolve_learner

    torch.set_num_threads(1)
    subjects = {"ours": resolve_learner("jax", algo, load_hyperparams(env_id, algo)),
                "stock": "torch"}
    models, envs, clocks = {}, [], {}
    try:
        for name, learner in subjects.items():
            model, env = _build(env_id, algo, learner, her, seed)
            envs.append(env)
            model.learn(model.learning_starts + warmup)
            models[name], clocks[name] = model, _instrument(model)
        samples: dict[str, list] = {name: [] for name in subjects}
        for _ in range(rounds):
            for name, model in models.items():
                samples[name].append(_round(model, clocks[name], steps))
    finally:
        for env in envs:
            env.close()
    results = {name: {"backend": subjects[name], **_summary(samples[name], steps)} for name in subjects}
    results["ratio"] = results["ours"]["steps_per_second"] / results["stock"]["steps_per_second"]
    return results


def bench_train(env_id: str, algo: str, her: bool | None, steps: int, rounds: int, warmup: int,
                seed: int) -> dict[str, Any]:
    """Training steps per second of the fast pipeline and of stock SB3, and their ratio.

    Parameters
    ----------
    env_id : str
        A Purl task id.
    algo : str
        An algorithm the JAX learner implements.
    her : bool or None
        Hindsight experience replay; None: as the hyperparameter file says.
    steps, rounds, warmup : int
        Timed training steps per pipeline and round, rounds (medians reported), untimed
        steps after ``learning_starts``.
    seed : int
        Seed of the models and their envs.

    Returns
    -------
    dict
        The arguments, ``ours`` and ``stock`` (see :func:`measure`), ``ratio`` and ``machine``.
    """
    results = measure(env_id, algo, her, steps, rounds, warmup, seed)
    return {"env": env_id, "algo": algo, "her": her, "steps": steps, "rounds": rounds,
            "seed": seed, **results,
            "machine": {"python": platform.python_version(),
                        "processor": platform.processor() or platform.machine()}}
