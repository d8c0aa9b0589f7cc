"""Measure-based reward terms: values, HER batches, bad input, and every environment."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import purl_gym
from purl_gym.kinematics import twist_to_wheel_rates
from purl_gym.metrics.band_limited import BandLimitedControl
from purl_gym.metrics.endogenous import endogenous_measures
from purl_gym.metrics.manipulability import (
    arm_manipulability,
    max_arm_manipulability,
    whole_body_manipulability,
)
from purl_gym.metrics.mobility import normalized_mobility
from purl_gym.metrics.systems import KinematicPurl2
from purl_gym.parameters import get_parameters
from purl_gym.rewards import REWARD_TERMS, make_reward_terms
from purl_gym.rewards import measure_terms as reward_terms
from purl_gym.robots.state import RobotState

NAMES = ("mobility", "manipulability", "agility", "condition_number", "distortion")


def _state(command=(0.3, 0.2, 0.05, 0.1, -0.1, 0.2, 0.0, 0.0), params="purl2",
           arm=(10.0, 60.0, 90.0, 20.0, 0.0), pose=(0.5, 0.2, 0.7, 0.3)) -> RobotState:
    cmd = np.asarray(command, float)
    return RobotState(platform_pose=np.asarray(pose, float),
                      platform_velocity=np.array([cmd[0], cmd[2], cmd[1]]),
                      wheel_rates=np.zeros(2), arm_position=np.radians(arm),
                      arm_velocity=cmd[3:], gripper_opening=0.0, ee_position=np.zeros(3),
                      ee_velocity=np.zeros(3), command=cmd, params=get_parameters(params))


def _measure(terms, state) -> dict:
    info: dict = {}
    for term in terms:
        info.update(term.measure(state, info))
    return info


@pytest.fixture(scope="module")
def terms():
    return make_reward_terms([(name, 1.0) for name in NAMES])


def test_terms_are_registered(terms):
    assert set(NAMES) <= set(REWARD_TERMS)
    assert [t.name for t in terms] == list(NAMES)
    assert all(t.keys == (t.name,) for t in terms)


@pytest.mark.parametrize("params", ["purl2", "paper-sim"])
def test_term_values_follow_their_formulas(terms, params):
    state = _state(params=params)
    info = _measure(terms, state)
    assert set(info) == set(NAMES) and all(isinstance(v, float) for v in info.values())
    p = state.params
    qdot = np.hypot(*twist_to_wheel_rates(0.3, 0.2, p))
    assert info["mobility"] == pytest.approx(float(normalized_mobility(0.2 / qdot, p)))
    assert info["manipulability"] == pytest.approx(
        float(arm_manipulability(state.arm_position, p)) / max_arm_manipulability(p))
    z0 = np.r_[state.platform_pose, state.arm_position]
    direct = endogenous_measures(KinematicPurl2(p), BandLimitedControl.constant(state.command, 1.0),
                                 z0)
    assert info["agility"] == pytest.approx(float(direct.agility), rel=1e-12)
    assert info["condition_number"] == pytest.approx(float(direct.kappa), rel=1e-12)
    assert info["distortion"] == pytest.approx(float(direct.distortion), rel=1e-12)
    rewards = {t.name: float(t.reward(np.zeros(3), np.zeros(3), info, {})) for t in terms}
    assert rewards["agility"] == pytest.approx(info["agility"] ** (1 / 3))
    assert rewards["distortion"] == pytest.approx(info["distortion"] / 3)
    for name in ("mobility", "manipulability", "condition_number"):
        assert 0 <= rewards[name] <= 1 + 1e-12
    assert all(0.05 < v < 5 for k, v in rewards.items() if k in ("agility", "distortion"))


def test_agility_at_rest_is_the_whole_body_manipulability(terms):
    # u = 0: D = T J J^T, so a = T^(3/2) sqrt(det J J^T), the classical measure (eq. 3-4).
    state = _state(command=np.zeros(8))
    horizon = 0.6
    term = REWARD_TERMS["agility"](1.0, horizon=horizon)
    agility = term.measure(state, {})["agility"]
    w = whole_body_manipulability(state.platform_pose, state.arm_position, state.params)
    assert agility == pytest.approx(horizon**1.5 * float(w), rel=1e-10)
    assert _measure(terms, state)["mobility"] == pytest.approx(1.0)  # full mobility at rest


def test_mobility_term_reads_the_motion_direction():
    term = REWARD_TERMS["mobility"]()
    straight = term.measure(_state(command=(0.4, 0.0, 0, 0, 0, 0, 0, 0)), {})["mobility"]
    spin = term.measure(_state(command=(0.0, 0.5, 0, 0, 0, 0, 0, 0)), {})["mobility"]
    # the same direction at any speed: mobility depends on omega per unit input only
    slow = term.measure(_state(command=(0.1, 0.05, 0, 0, 0, 0, 0, 0)), {})["mobility"]
    fast = term.measure(_state(command=(0.4, 0.2, 0, 0, 0, 0, 0, 0)), {})["mobility"]
    assert straight == pytest.approx(1.0) and spin == pytest.approx(0.0, abs=1e-7)
    assert slow == pytest.approx(fast, rel=1e-12) and 0 < slow < 1


def test_rewards_are_vectorised_for_her(terms):
    infos = [_measure(terms, _state(command=(0.1 * i, 0.05 * i, 0, 0.1, 0, 0, 0, 0)))
             for i in range(4)]
    goals = np.zeros((4, 3))
    for term in terms:
        batch = term.reward(goals, goals, np.array(infos, dtype=object), {})
        assert batch.shape == (4,)
        single = [float(term.reward(goals[0], goals[0], info, {})) for info in infos]
        np.testing.assert_allclose(batch, single)


def test_shared_evaluation_follows_the_state():
    a, b = _state(), _state(arm=(0.0, 30.0, 120.0, 0.0, 0.0))
    first = reward_terms.kinematic_measures(a)
    assert reward_terms.kinematic_measures(a) is first  # reused within a step
    assert reward_terms.kinematic_measures(b).agility != first.agility
    assert reward_terms.kinematic_measures(a, horizon=0.5).agility != first.agility


def test_bad_input():
    with pytest.raises(ValueError, match="horizon"):
        REWARD_TERMS["agility"](1.0, horizon=0.0)
    with pytest.raises(ValueError, match="horizon"):
        REWARD_TERMS["distortion"](1.0, horizon=math.nan)
    with pytest.raises(ValueError, match="weight"):
        REWARD_TERMS["mobility"](math.inf)
    with pytest.raises(KeyError, match="agility"):
        REWARD_TERMS["agility"]().reward(np.zeros(3), np.zeros(3), {}, {})


@pytest.mark.parametrize("env_id", [i for i in purl_gym.ENV_IDS if i.startswith("Purl") and "Dense" not in i])
def test_terms_run_in_every_environment(env_id):
    spec = [("goal_distance", 1.0)] + [(name, 0.1) for name in NAMES]
    env = gym.make(env_id, reward_terms=spec)
    try:
        obs, info = env.reset(seed=3)
        for _ in range(3):
            obs, reward, _, _, info = env.step(env.action_space.sample())
            for name in NAMES:
                assert name in info and math.isfinite(info[name])
            assert env.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"],
                                                info) == pytest.approx(reward)
    finally:
        env.close()
