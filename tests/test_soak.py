"""The soak: resident memory and PyBullet clients flat over long runs with resets, and over
repeated make / close cycles; the measurement itself finds a leaked client and leaked memory."""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from typing import ClassVar

import gymnasium as gym
import numpy as np
import pytest

import purl_gym
from purl_gym.benchmarks.soak import GROWTH_MAX, make_close_cycles, resident_bytes, soak, soak_subjects
from purl_gym.robots.purl2 import BASE_MODELS
from purl_gym.sim import Simulation, live_clients


def test_live_clients_counts_each_connection_until_it_closes():
    before = live_clients()
    first, second = Simulation(), Simulation()
    assert live_clients() == before + 2
    first.close()
    assert live_clients() == before + 1
    second.close()
    assert live_clients() == before


class _Leaky(gym.Env):
    """An env that connects a PyBullet client at every reset and keeps ``chunk`` bytes at
    every step, freeing neither: what the soak must report as not flat."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))
    kept: ClassVar[list] = []
    chunk = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.kept.append(Simulation())
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.kept.append(b"\x01" * self.chunk)  # written, so resident
        self.t = getattr(self, "t", 0) + 1
        return np.zeros(1, np.float32), 0.0, self.t % 5 == 0, False, {}


@pytest.fixture
def leaky():
    _Leaky.chunk = resident_bytes() // 100  # 1 % of this process a step, however big it is
    yield _Leaky
    for item in _Leaky.kept:
        if isinstance(item, Simulation):
            item.close()
    _Leaky.kept.clear()


def test_soak_reports_a_leaked_client_and_leaked_memory(leaky):
    r = soak(leaky, steps=40, sample_every=10, warm_up=10, seed=0)
    assert r["episodes"] == 8
    before = r["connections_before"]
    assert r["connections_min"] == before + 1  # the first reset's client
    assert r["connections_max"] == r["connections_after_close"] == before + 9  # one a reset
    assert not r["connections_flat"]
    # 30 steps of 1 % after the warm-up: about 30 % on top of the RSS then
    assert r["rss_final_bytes"] - r["rss_warm_up_bytes"] >= 0.9 * 30 * leaky.chunk
    assert r["rss_slope_bytes_per_100k_steps"] >= 0.9 * leaky.chunk * 100_000
    assert r["rss_peak_growth_percent"] > 100 * GROWTH_MAX and not r["memory_flat"]
    cycles = make_close_cycles(leaky, cycles=3, seed=0)
    assert cycles["connections_after"] == [cycles["connections_before"] + n for n in (1, 2, 3)]
    assert not cycles["connections_flat"]


def test_soak_of_a_purl_env_holds_one_client_and_reports_its_samples():
    make = functools.partial(gym.make, "PurlReach-v0", base_model="wheels")
    before = live_clients()
    r = soak(make, steps=450, sample_every=100, warm_up=150, seed=3)
    assert live_clients() == before
    assert [s[0] for s in r["samples"]] == [0, 100, 150, 200, 300, 400, 450]
    assert [s[2] for s in r["samples"]] == [before + 1] * 7  # the env's one client throughout
    assert r["connections_flat"] and r["connections_after_close"] == before
    assert r["episodes"] >= 3  # 150-step time limit; a success ends an episode sooner
    rss = {step: value for step, value, _ in r["samples"]}
    assert r["rss_warm_up_bytes"] == rss[150] and r["rss_final_bytes"] == rss[450]
    assert r["rss_peak_bytes"] == max(v for step, v in rss.items() if step >= 150)
    assert r["rss_growth_percent"] == pytest.approx(100 * (rss[450] / rss[150] - 1))
    assert 2**20 < min(rss.values()) and max(rss.values()) < resident_bytes() * 2
    assert r["steps_per_second"] > 0 and r["wall_steps_per_second"] > 0
    cycles = make_close_cycles(make, cycles=3, seed=0)
    assert cycles["connections_after"] == [before] * 3 and cycles["connections_flat"]


def test_a_world_rebuilt_at_every_reset_keeps_one_client():
    """A wheeled env with a randomised wheel radius rebuilds its world at each reset: the old
    client must go as the new one comes."""
    before = live_clients()
    env = gym.make("PurlReach-v0", base_model="wheels", wheel_radius_error=0.2)
    try:
        worlds = []
        for seed in range(4):
            env.reset(seed=seed)
            worlds.append(env.unwrapped.sim)
            assert live_clients() == before + 1
        assert len(set(map(id, worlds))) == 4  # a new Simulation each time
    finally:
        env.close()
    assert live_clients() == before


def test_soak_refuses_a_warm_up_that_leaves_nothing_to_measure():
    with pytest.raises(ValueError, match="warm_up=10"):
        soak(_Leaky, steps=10, sample_every=5, warm_up=10, seed=0)


def test_soak_subjects_give_each_purl_id_both_worlds_and_the_bandit_one():
    subjects = soak_subjects(None, BASE_MODELS)
    assert ("PurlCarryDense-v0", {"base_model": "wheels"}) in subjects
    assert ("MKMotionPattern-v0", {}) in subjects
    assert len(subjects) == 2 * sum(i.startswith("Purl") for i in purl_gym.ENV_IDS) + 1


def test_bench_soak_command(capsys):
    from purl_gym.cli import main

    assert main(["bench", "soak", "--steps", "40", "--envs", "PurlNavigate-v0", "--sample-every",
                 "20", "--cycles", "2", "--no-progress", "--json"]) == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [(r["id"], r["base_model"]) for r in out["results"]] == \
        [("PurlNavigate-v0", "kinematic"), ("PurlNavigate-v0", "wheels")]
    for r in out["results"]:
        assert r["warm_up_steps"] == 4 and [s[0] for s in r["samples"]] == [0, 4, 20, 40]
        assert r["connections_min"] == r["connections_max"] == r["connections_before"] + 1
    assert out["targets"]["connections_flat"] is True
    assert out["targets"]["memory_flat"] is all(r["memory_flat"] for r in out["results"])


SOAK_STEPS = 1_000_000
"""Steps of the slow soak of each Purl id and world."""
BANDIT_SOAK_STEPS = 20_000
"""Steps of the slow soak of ``MKMotionPattern-v0``: each of its steps solves the MK robot's
ODE (tens of steps a second), so a million would take hours."""


@pytest.mark.slow
@pytest.mark.parametrize(("env_id", "kwargs"), soak_subjects(None, BASE_MODELS),
                         ids=lambda v: v if isinstance(v, str) else v.get("base_model", "-"))
def test_a_million_steps_with_resets_keep_memory_and_clients_flat(env_id, kwargs):
    """The full soak, each subject in a process of its own (nothing another env freed to
    reuse): RSS at most 5 % above its size after the warm-up, clients flat."""
    steps = SOAK_STEPS if kwargs else BANDIT_SOAK_STEPS
    argv = [sys.executable, "-m", "purl_gym.cli", "bench", "soak", "--steps", str(steps),
            "--envs", env_id, "--base-models", kwargs.get("base_model", "kinematic"),
            "--no-progress", "--json"]
    done = subprocess.run(argv, capture_output=True, text=True, check=True,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    (r,) = json.loads(done.stdout.strip().splitlines()[-1])["results"]
    assert r["steps"] == steps and r["episodes"] > 0
    assert r["rss_peak_growth_percent"] <= 100 * GROWTH_MAX, r["rss_peak_growth_percent"]
    assert r["connections_flat"] and r["make_close"]["connections_flat"]
