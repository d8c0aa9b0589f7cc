"""Carry's and PickAndPlace's disturbances: ``cube-drop`` and ``goal-move`` happen at the step
and size their seed says, the same for every policy on a seed, and are recorded in ``info``."""

from __future__ import annotations

import copy
import math

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401
from purl_gym.envs.cube_drop import MIN_FALL, STAND_SHIFT
from purl_gym.tasks.base import CUBE_SIZE, TABLE_DEPTH, TABLE_SIZE, placement_reachable, support_under
from purl_gym_agents.loading.policies import load_policy

STILL = np.zeros(9, np.float32)


def planner(env):
    """The staged planner's actions."""
    policy = load_policy("planner", env)
    return lambda obs, info: policy.predict(obs)[0]


def drive(env):
    """Drive straight on at 0.3 m/s, the gripper closed (Carry's cube stays held)."""
    action = env.unwrapped.action_from_command(0.3, 0.0, gripper_opening=0.0)
    return lambda obs, info: action


def backing_off(env):
    """The planner until the cube is grasped and lifted, then back off and lift, closed."""
    policy, u = load_policy("planner", env), env.unwrapped
    back = u.action_from_command(-0.3, 0.0, lift_rate=0.05, gripper_opening=0.0)
    top, state = u._episode.supports[0][2], {"took": False}

    def act(obs, info):
        if info["object_grasped"] > 0.5 and obs["achieved_goal"][2] > top + 0.03:
            state["took"] = True
        return back if state["took"] else policy.predict(obs)[0]
    return act


def rollout(env_id, names, seed, make_policy, steps, **kwargs):
    """The env (open), its drawn schedule and ``(obs, info)`` of the reset and every step."""
    env = gym.make(env_id, disturbances=names, **kwargs)
    obs, info = env.reset(seed=seed)
    act = make_policy(env)
    rows = [(obs, info)]
    for _ in range(steps):
        obs, _, _, _, info = env.step(act(obs, info))
        rows.append((obs, info))
    return env, env.unwrapped.disturbances.drawn, rows


def event_of(rows):
    """The one event of the episode, and its row: the first whose info lists it."""
    event = rows[-1][1]["disturbances"][0]
    k = event["step"]
    assert rows[k][1]["disturbances"] == [] and rows[k + 1][1]["disturbances"] == [event]
    return event, k


def seeded_drop(env_id, seed, make_policy, steps, window):
    """A cube-drop rollout whose drop happens at its seeded step, drawn in ``window``: the env
    (open), the drawn schedule, the rows, the event and its step."""
    env, drawn, rows = rollout(env_id, ("cube-drop",), seed, make_policy, steps)
    event, k = event_of(rows)
    assert window[0] <= drawn[0]["step"] <= window[1]
    assert event["step"] == event["scheduled"] == drawn[0]["step"]
    return env, drawn, rows, event, k


# ---------------------------------------------------------------------- cube-drop
def test_carry_cube_drop_lands_on_a_stand_under_the_hand_at_its_seeded_step():
    records = []
    for make_policy in (planner, drive):
        env, drawn, rows, event, k = seeded_drop("PurlCarry-v0", 0, make_policy, 70, (10, 60))
        u = env.unwrapped
        held = rows[k][0]["achieved_goal"]
        np.testing.assert_allclose(event["from"], held, atol=1e-6)
        x, y, top = event["stand"]
        lo, hi = u.task.stand_heights
        bottom = event["from"][2] - CUBE_SIZE / 2
        assert top == pytest.approx(lo + (min(hi, bottom - MIN_FALL) - lo) * drawn[0]["draw"][0])
        assert event["fall"] >= MIN_FALL
        assert event["to"][2] == pytest.approx(top + CUBE_SIZE / 2 + 0.0005)
        # Under the hand, or as near it as the stand's top allows where the stand moved away.
        shift = math.dist((x, y), event["from"][:2])
        assert math.dist(event["to"][:2], event["from"][:2]) == pytest.approx(
            max(0.0, shift - STAND_SHIFT), abs=1e-9)
        assert max(abs(event["to"][0] - x), abs(event["to"][1] - y)) <= STAND_SHIFT + 1e-9
        pos = u.task.sim.body_state(u.disturbances.stand)[0]
        np.testing.assert_allclose(pos, (x, y, top - TABLE_DEPTH / 2), atol=1e-9)
        spot = np.array(event["to"]) - (0.0, 0.0, 0.0005)
        assert placement_reachable(spot, (x, y, top), u.params)
        landed = rows[k + 1]
        np.testing.assert_allclose(landed[0]["achieved_goal"], event["to"], atol=2e-3)
        assert landed[1]["object_released"] == 1.0 and landed[1]["collision"] == 0.0
        records.append(event)
        env.close()
    # The same seeded step and stand height rule for both policies; where it lands follows the hand.
    assert records[0]["scheduled"] == records[1]["scheduled"] and records[0]["to"] != records[1]["to"]


def test_carry_cube_drop_stand_clears_the_robot_over_seeds():
    size = (TABLE_SIZE, TABLE_SIZE, TABLE_DEPTH)
    for seed in range(1, 4):
        env = gym.make("PurlCarry-v0", disturbances=("cube-drop",))
        obs, info = env.reset(seed=seed)
        u, act = env.unwrapped, planner(env)
        while not info["disturbances"]:
            obs, _, _, _, info = env.step(act(obs, info))
        (event,) = info["disturbances"]
        x, y, top = event["stand"]
        assert not event["skipped"] and info["collision"] == 0.0
        # Placed 2 cm clear; one step later the robot has come at most a little nearer.
        assert u.task.sim.box_clearance(size, (x, y, top - TABLE_DEPTH / 2), u.robot.body) > 0.0
        env.close()


def test_pick_and_place_cube_drop_lands_on_the_pick_table_the_same_for_both_policies():
    records = []
    for make_policy in (planner, backing_off):
        env, drawn, rows, event, k = seeded_drop("PurlPickAndPlace-v0", 2, make_policy, 160,
                                                 (100, 180))
        u = env.unwrapped
        assert rows[k][1]["object_grasped"] == 1.0 and "stand" not in event
        px, py, top = u._episode.supports[0]
        spread = TABLE_SIZE / 2 - CUBE_SIZE / 2 - 0.03
        draw = drawn[0]["draw"]
        np.testing.assert_allclose(event["to"], (px + spread * (2 * draw[0] - 1),
                                                 py + spread * (2 * draw[1] - 1),
                                                 top + CUBE_SIZE / 2 + 0.0005))
        np.testing.assert_allclose(rows[k + 1][0]["achieved_goal"], event["to"], atol=2e-3)
        assert rows[k + 1][1]["object_released"] == 1.0
        records.append(event)
        env.close()
    assert records[0]["to"] == records[1]["to"] and records[0]["from"] != records[1]["from"]


def test_cube_drop_that_never_finds_the_cube_held_is_recorded_as_skipped():
    env, drawn, rows = rollout("PurlPickAndPlace-v0", ("cube-drop",), 1, lambda e: lambda o, i: STILL,
                               321)
    assert all(info["disturbances"] == [] for _, info in rows[:321])
    assert rows[321][1]["disturbances"] == [{"name": "cube-drop", "step": 320,
                                             "scheduled": drawn[0]["step"], "skipped": True}]
    env.close()


def test_a_copy_before_the_drop_meets_the_same_drop():
    env, _, _ = rollout("PurlCarry-v0", ("cube-drop", "goal-move"), 0, drive, 5)
    twin, act = copy.deepcopy(env), drive(env)
    ends = [[e.step(act(None, None)) for _ in range(60)][-1] for e in (env, twin)]
    np.testing.assert_array_equal(ends[0][0]["observation"], ends[1][0]["observation"])
    assert ends[0][-1]["disturbances"] == ends[1][-1]["disturbances"]
    assert sorted(e["name"] for e in ends[0][-1]["disturbances"]) == ["cube-drop", "goal-move"]
    for e in (env, twin):
        e.close()


def test_cube_drop_applies_to_the_object_tasks_only():
    with pytest.raises(ValueError, match="'cube-drop' does not apply to the 'reach' task") as err:
        gym.make("PurlReach-v0", disturbances=("cube-drop",))
    assert "cube-drop (carry, pick_and_place)" in str(err.value)


# ---------------------------------------------------------------------- goal-move
@pytest.mark.parametrize("env_id, steps", [("PurlCarry-v0", 61), ("PurlPickAndPlace-v0", 161)])
def test_goal_move_moves_the_target_and_its_stand_the_same_for_both_policies(env_id, steps):
    records = []
    for make_policy in (planner, lambda e: lambda o, i: STILL):
        env, drawn, rows = rollout(env_id, ("goal-move",), 3, make_policy, steps)
        u = env.unwrapped
        event, k = event_of(rows)
        assert event["step"] == drawn[0]["step"] and not event["skipped"]
        old, new = rows[k][0]["desired_goal"], np.array(event["goal"])
        np.testing.assert_array_equal(old, rows[0][0]["desired_goal"])
        np.testing.assert_allclose(rows[k + 1][0]["desired_goal"], new, atol=1e-6)
        x, y, top = support_under(new)
        np.testing.assert_allclose(u.task.sim.body_state(u.task.tables[-1])[0],
                                   (x, y, top - TABLE_DEPTH / 2), atol=1e-9)
        np.testing.assert_allclose(u.task.sim.body_state(u.task.marker)[0], new, atol=1e-9)
        # A placement the task's sampler draws: its distance from the start and stand height,
        # reachable, 0.8 m from the old target and from where the cube started.
        start = u._episode.platform_pose
        lo, hi = u.task.target_distance
        assert lo <= math.dist(new[:2], start[:2]) <= hi
        assert u.task.stand_heights[0] <= top <= u.task.stand_heights[1]
        assert placement_reachable(new, (x, y, top), u.params)
        assert math.dist(new[:2], old[:2]) >= 0.8
        if u._episode.object_pose is not None:
            assert math.dist(new[:2], u._episode.object_pose[0][:2]) >= 0.8
        records.append(event)
        env.close()
    assert records[0] == records[1]


def test_goal_move_leaves_a_cube_resting_on_the_target_and_its_stand_alone():
    env = gym.make("PurlCarry-v0", disturbances=("goal-move",))
    obs, _ = env.reset(seed=3)
    u = env.unwrapped
    goal = u.task.goal.copy()
    u.task.sim.set_pose(u.task.object, tuple(goal + np.array([0.0, 0.0, 0.0005])))
    stand = u.task.sim.body_state(u.task.tables[-1])[0]
    open_hand = u.action_from_command(0.0, 0.0, gripper_opening=0.08)
    for _ in range(61):
        obs, _, _, _, info = env.step(open_hand)
    (event,) = info["disturbances"]
    assert event["skipped"] and event["goal"] == pytest.approx(list(goal))
    np.testing.assert_array_equal(obs["desired_goal"], goal.astype(np.float32))
    assert u.task.sim.body_state(u.task.tables[-1])[0] == stand
    env.close()
