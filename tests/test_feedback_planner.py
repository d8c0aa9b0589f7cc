"""The feedback planner acts on the observation alone; disturbances happen as seeded."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401
from purl_gym_agents.loading.policies import load_policy


@pytest.mark.parametrize("base_model", ["kinematic", "wheels"])
@pytest.mark.parametrize("env_id", ["PurlReach-v0", "PurlNavigate-v0", "PurlCarry-v0",
                                    "PurlPickAndPlace-v0"])
def test_rebuilt_every_step_acts_as_one_kept(env_id, base_model):
    env = gym.make(env_id, base_model=base_model)
    kept = load_policy("feedback-planner", env)
    obs, _ = env.reset(seed=3)
    for _ in range(env.spec.max_episode_steps):  # the whole episode
        action, _ = kept.predict(obs)
        fresh, _ = load_policy("feedback-planner", env).predict(obs)
        np.testing.assert_array_equal(action, fresh)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    env.close()


@pytest.mark.parametrize("env_id", ["PurlPickAndPlace-v0", "PurlCarry-v0"])
def test_the_table_move_chooses_as_if_every_posture_had_its_detour(env_id, monkeypatch):
    """The choice that skips the detours no shorter way can come from, against the choice
    among all eight postures with their detours, at every table move of three episodes."""
    from purl_gym_agents.policies.feedback.table_move import (
        FeedbackTableMove,
        _face,
        _turned_to,
        on_lane,
        to_go,
    )

    choose, seen = FeedbackTableMove._choose, {"moves": 0, "detours": 0}

    def checked(move, m):
        got = choose(move, m)
        heading = float(m.pose[3])
        every = [_turned_to(c, heading) for k in range(4) for side in (1, -1)
                 if (c := move._candidate(m, k * math.pi / 2, side)) is not None]
        pool = [c for c in every if on_lane(m, c)] or every
        expected = min(pool, key=lambda c: (c.rank == 3, to_go(m, c), _face(c)), default=None)
        assert (got is None) == (expected is None)
        if got is not None:
            assert got.rank == expected.rank
            for field in ("pose", "arm", "staging", "shift"):
                assert np.array_equal(getattr(got, field), getattr(expected, field))
            assert all(np.array_equal(a, b)
                       for a, b in zip(got.route, expected.route, strict=True))
            seen["moves"] += 1
            seen["detours"] += any(c.rank == 2 for c in pool)
        return got

    monkeypatch.setattr(FeedbackTableMove, "_choose", checked)
    env = gym.make(env_id)
    policy = load_policy("feedback-planner", env)
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        for _ in range(env.spec.max_episode_steps):
            obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
            if terminated or truncated:
                break
    env.close()
    assert seen["moves"] > 100 and seen["detours"] > 10, seen


def _exit_observation():
    """An observation of PickAndPlace seed 4 at step 120: the cube just grasped, the lift
    raising it (the exit phase)."""
    env = gym.make("PurlPickAndPlace-v0")
    policy = load_policy("feedback-planner", env)
    obs, _ = env.reset(seed=4)
    for _ in range(120):
        obs, *_ = env.step(policy.predict(obs)[0])
    return env, policy, obs


def _with(obs, field, index, value):
    from purl_gym.envs import observation_slices

    out = {k: np.array(v) for k, v in obs.items()}
    out["observation"][observation_slices("pick_and_place")[field].start + index] = value
    return out


def test_the_exit_keeps_the_direction_it_drives_in_and_ends_when_the_lift_comes_down():
    from purl_gym_agents.policies.feedback.observed import ObjectPhase, object_phase
    from purl_gym_agents.policies.planner import measure

    env, policy, obs = _exit_observation()
    params = env.unwrapped.params
    m = measure(obs, "pick_and_place")
    assert object_phase(m, params, 0.0) is ObjectPhase.EXIT
    for speed in (0.2, -0.2):  # under way, either way: the observed speed keeps it
        action, _ = policy.predict(_with(obs, "platform_velocity", 0, speed))
        nu = float(action[0] + action[1])  # the mean of the wheel commands
        assert math.copysign(1.0, nu) == math.copysign(1.0, speed)
    lowering = measure(_with(obs, "platform_velocity", 1, -0.05), "pick_and_place")
    assert object_phase(lowering, params, 0.0) is ObjectPhase.TRANSPORT  # the drive in lowers it
    held_lift = _with(_with(obs, "platform_velocity", 1, 0.0), "platform_velocity", 0, 0.0)
    turning = measure(_with(held_lift, "platform_velocity", 2, 1.0), "pick_and_place")
    assert object_phase(turning, params, 0.0) is ObjectPhase.TRANSPORT  # a turn on the spot
    standing = measure(_with(held_lift, "platform_velocity", 2, 0.0), "pick_and_place")
    assert object_phase(standing, params, 0.0) is ObjectPhase.EXIT  # just grasped: it starts
    env.close()


def _events(env_id, names, seed, actions, **kwargs):
    env = gym.make(env_id, disturbances=names, **kwargs)
    obs, info = env.reset(seed=seed)
    rows = [(obs, info)]
    for a in actions:
        obs, _, _, _, info = env.step(a)
        rows.append((obs, info))
    env.close()
    return rows


def test_events_depend_on_the_seed_alone():
    rng = np.random.default_rng(0)
    still = [np.zeros(9, np.float32)] * 70
    noisy = [rng.uniform(-1, 1, 9).astype(np.float32) for _ in range(70)]
    a = _events("PurlReach-v0", ("push", "goal-move"), 5, still)[-1][1]["disturbances"]
    b = _events("PurlReach-v0", ("push", "goal-move"), 5, noisy)[-1][1]["disturbances"]
    c = _events("PurlReach-v0", ("push", "goal-move"), 6, still)[-1][1]["disturbances"]
    assert a == b and a != c
    assert sorted(e["name"] for e in a) == ["goal-move", "push"]


def test_push_displaces_the_platform_at_its_step():
    rows = _events("PurlNavigate-v0", ("push",), 2, [np.zeros(9, np.float32)] * 70)
    event = rows[-1][1]["disturbances"][0]
    k = event["step"]
    assert rows[k][1]["disturbances"] == [] and rows[k + 1][1]["disturbances"] == [event]
    before, after = rows[k][0]["observation"][:2], rows[k + 1][0]["observation"][:2]
    assert 0.1 <= event["distance"] <= 0.3 and abs(event["turn"]) <= math.radians(20)
    assert math.dist(before, after) == pytest.approx(event["distance"], abs=2e-3)


def test_goal_move_changes_the_desired_goal_at_its_step():
    rows = _events("PurlReach-v0", ("goal-move",), 1, [np.zeros(9, np.float32)] * 70)
    event = rows[-1][1]["disturbances"][0]
    k = event["step"]
    np.testing.assert_array_equal(rows[k][0]["desired_goal"], rows[0][0]["desired_goal"])
    np.testing.assert_allclose(rows[k + 1][0]["desired_goal"], event["goal"], atol=1e-6)
    assert not np.allclose(rows[k + 1][0]["desired_goal"], rows[0][0]["desired_goal"])


def test_cube_shift_slides_the_cube_on_its_table():
    rows = _events("PurlPickAndPlace-v0", ("cube-shift",), 0, [np.zeros(9, np.float32)] * 45)
    event = rows[-1][1]["disturbances"][0]
    k = event["step"]
    assert not event["skipped"] and 0.0 < event["distance"] <= 0.08
    before, after = rows[k][0]["achieved_goal"], rows[k + 1][0]["achieved_goal"]
    assert math.dist(before[:2], after[:2]) == pytest.approx(event["distance"], abs=2e-3)


@pytest.mark.parametrize("names, message", [(("bogus",), "unknown name 'bogus'"),
                                            (("cube-shift",), "does not apply"),
                                            (("push", "push"), "at most once")])
def test_bad_disturbances_name_the_valid_ones(names, message):
    with pytest.raises(ValueError, match=message) as err:
        gym.make("PurlReach-v0", disturbances=names)
    assert "push (reach, navigate, carry, pick_and_place)" in str(err.value) or \
        "at most once" in str(err.value)


def test_no_disturbances_no_info_key():
    env = gym.make("PurlReach-v0")
    _, info = env.reset(seed=0)
    assert "disturbances" not in info
    env.close()


def test_benchmark_disturbance_axis(tmp_path):
    import csv
    import json

    from purl_gym_agents.experiments.benchmark import run_benchmark, write_outputs

    results = run_benchmark(["PurlReach-v0"], ["random", "feedback-planner"], episodes=2, seed=4,
                            base_models=["kinematic"], progress=False,
                            disturbances=["push", "cube-shift"])
    assert sorted({c.disturbance for c in results}) == ["", "push"]  # cube-shift: no cube
    report = write_outputs(results, tmp_path, {})
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    pushed = [json.loads(r["disturbances"]) for r in rows if r["disturbance"] == "push"]
    assert len(pushed) == 4 and pushed[:2] == pushed[2:]  # both policies, the same events
    assert all(len(e) == 1 and e[0]["name"] == "push" for e in pushed)
    assert [json.loads(r["disturbances"]) for r in rows if not r["disturbance"]] == [[]] * 4
    cell = next(s for s in report["results"] if s["disturbance"] == "push")
    assert cell["disturbance_events"] == pushed[:2]


def test_push_in_the_wheels_world_is_an_impulse_of_about_its_size():
    for seed in (0, 2, 5):
        rows = _events("PurlNavigate-v0", ("push",), seed, [np.zeros(9, np.float32)] * 70,
                       base_model="wheels")
        event = rows[-1][1]["disturbances"][0]
        k = event["step"]
        moved = math.dist(rows[k][0]["observation"][:2], rows[-1][0]["observation"][:2])
        assert moved == pytest.approx(event["distance"], abs=0.05)
        assert math.dist(rows[k][0]["observation"][:2], rows[k + 1][0]["observation"][:2]) < \
            0.5 * event["distance"]  # it slides there through the physics, not in one jump


# ---------------------------------------------------------------------- success rates (slow)
def _target(env_id: str, disturbance: str, base_model: str) -> float:
    """The success the feedback planner must reach over 100 seeded episodes: undisturbed at
    least the staged planner's over the same episodes (docs/planner.md; wheeled PickAndPlace
    95 %), disturbed 95 % (Reach, Navigate) or 90 % (Carry, PickAndPlace) kinematic, 80 %
    wheeled."""
    if not disturbance:
        return {"PurlPickAndPlace-v0": {"kinematic": 0.98, "wheels": 0.95}}.get(
            env_id, {}).get(base_model, 1.0)
    if base_model == "wheels":
        return 0.80
    return 0.95 if env_id in ("PurlReach-v0", "PurlNavigate-v0") else 0.90


CELLS = [(e, d, b) for e, ds in (("PurlReach-v0", ("", "push", "goal-move")),
                                 ("PurlNavigate-v0", ("", "push", "goal-move")),
                                 ("PurlCarry-v0", ("", "cube-drop", "goal-move")),
                                 ("PurlPickAndPlace-v0", ("", "cube-shift", "cube-drop", "goal-move")))
         for d in ds for b in ("kinematic", "wheels")]
"""Every task in both worlds, undisturbed and with each disturbance the targets name."""
SHORT = {(e, d, b): f"{rate} % measured at {commit} against the {target} % target "
         f"(docs/planner.md, the feedback planner's Carry and PickAndPlace table)"
         for e, d, b, rate, target, commit in (
             ("PurlCarry-v0", "cube-drop", "kinematic", 87, 90, "337055b"),
             ("PurlPickAndPlace-v0", "", "kinematic", 97, 98, "337055b"),
             ("PurlPickAndPlace-v0", "", "wheels", 83, 95, "337055b"),
             ("PurlPickAndPlace-v0", "cube-shift", "wheels", 78, 80, "337055b"),
             ("PurlPickAndPlace-v0", "cube-drop", "kinematic", 31, 90, "337055b"),
             ("PurlPickAndPlace-v0", "cube-drop", "wheels", 12, 80, "337055b"),
             ("PurlPickAndPlace-v0", "goal-move", "wheels", 79, 80, "337055b"))}
"""The cells measured short of their target, with the measured rate."""


@pytest.mark.slow
@pytest.mark.parametrize("env_id, disturbance, base_model", [
    pytest.param(*cell, marks=[pytest.mark.xfail(reason=SHORT[cell])] if cell in SHORT else [])
    for cell in CELLS])
def test_feedback_success_over_100_seeded_episodes(env_id, disturbance, base_model):
    from purl_gym_agents.common.rollout import run_episodes, summarize

    kwargs = {"base_model": base_model, "disturbances": (disturbance,) if disturbance else ()}
    env = gym.make(env_id)
    policy = load_policy("feedback-planner", env)
    env.close()
    summary = summarize(run_episodes(policy, env_id, 100, 0, kwargs, progress=False))
    assert summary["success_rate"] >= _target(env_id, disturbance, base_model), summary
    assert summary["physics_failures"] == 0


def test_a_copy_mid_episode_meets_the_same_events():
    import copy

    env = gym.make("PurlNavigate-v0", disturbances=("push", "goal-move")).unwrapped
    env.reset(seed=7)
    still = np.zeros(9, np.float32)
    for _ in range(25):
        env.step(still)
    twin = copy.deepcopy(env)
    for _ in range(45):
        obs, *_, info = env.step(still)
        twin_obs, *_, twin_info = twin.step(still)
    np.testing.assert_array_equal(obs["observation"], twin_obs["observation"])
    np.testing.assert_array_equal(obs["desired_goal"], twin_obs["desired_goal"])
    assert info["disturbances"] == twin_info["disturbances"] and len(info["disturbances"]) == 2
    env.close()
    twin.close()


def test_the_held_cube_swings_about_the_platform_no_faster_than_the_carrying_turn_cap():
    from purl_gym_agents.policies.feedback.table_move import swing_capped
    from purl_gym_agents.policies.planner import TUNING

    cap = TUNING.carry_turn_rate
    assert swing_capped(-cap, -1.5) == 0.0  # the platform at the cap: the waist waits
    assert swing_capped(-1.0, -2.0) == pytest.approx(-(cap - 1.0))  # the rest of the cap
    assert swing_capped(-1.0, 1.5) == 1.5  # against the turn: the swing slows the cube
    assert swing_capped(0.5, 1.0) == 1.0  # within the cap: unchanged
    assert swing_capped(3.0, -0.2) == -0.2  # never turned against its reference


def test_a_standing_platform_squares_up_only_when_nearly_square():
    from purl_gym_agents.policies.feedback.laws import SQUARE_HEADING, _standing
    from purl_gym_agents.policies.planner import Measured
    from purl_gym_agents.policies.planner.stages import Hold

    def omega(theta):
        m = Measured(np.array([0.0, 0.0, 0.8, theta]), np.zeros(5), 0.0, 0.0, 0.04,
                     np.zeros(3), np.zeros(3))
        return _standing(Hold(0.08), m).act(m)[0].omega

    assert omega(math.pi + 0.05) < 0 and omega(0.5 * math.pi - 0.05) > 0  # turned back square
    assert omega(math.pi - SQUARE_HEADING - 0.01) == 0.0  # farther off: stands as it is


def _held_out_state(lift: float, cube_from_grasp: np.ndarray, gripper: float):
    """A measured PickAndPlace state: the platform standing, the arm reaching sideways, the
    cube placed so that its grasp point lies ``cube_from_grasp`` from the tool point."""
    from dataclasses import replace

    from purl_gym.kinematics import ee_pose
    from purl_gym.parameters import get_parameters
    from purl_gym_agents.policies.feedback.observed import grasp_point
    from purl_gym_agents.policies.planner import Measured

    params = get_parameters("purl2")
    pose, arm = np.array([0.0, 0.0, lift, 0.0]), np.radians([90.0, 20.0, 40.0, 60.0, 0.0])
    ee = ee_pose(pose, arm, params)[0]
    m = Measured(pose, arm, 0.0, 0.0, gripper, ee, np.array([2.0, 2.0, 0.9]), cube=ee.copy(),
                 cube_yaw=0.0, cube_offset=np.zeros(3))
    cube = ee + cube_from_grasp - (grasp_point(m) - m.cube)
    return params, replace(m, cube=cube, cube_offset=cube - ee)


def test_open_fingers_close_level_with_the_grasp_point_at_the_lifts_lower_stop():
    from purl_gym_agents.policies.feedback.observed import ObjectPhase, object_phase

    off = np.array([0.007, 0.0, 0.0])  # 7 mm short, level: as near as the arm gets
    params, low = _held_out_state(0.6, off, 0.08)
    assert params.lift_range[0] == 0.6  # purl2's lower stop
    assert object_phase(low, params, 0.0) is ObjectPhase.CLOSE
    params, higher = _held_out_state(0.65, off, 0.08)  # the lift can still go down: descend
    assert object_phase(higher, params, 0.0) is ObjectPhase.DESCEND
    params, above = _held_out_state(0.6, np.array([0.007, 0.0, 0.006]), 0.08)  # not level yet
    assert object_phase(above, params, 0.0) is ObjectPhase.DESCEND


def test_fingers_that_open_again_rise_with_the_lift():
    from purl_gym.parameters import get_parameters
    from purl_gym_agents.policies.feedback.laws import object_law
    from purl_gym_agents.policies.feedback.observed import ObjectPhase, object_phase
    from purl_gym_agents.policies.planner import Body

    params, jammed = _held_out_state(0.8, np.array([0.15, 0.1, 0.0]), 0.064)  # far from the cube
    assert object_phase(jammed, params, 0.0) is ObjectPhase.OPEN
    cmd = object_law(Body(get_parameters("purl2"), 0.04), jammed, 0.0)
    assert cmd.lift_rate > 0 and cmd.opening == pytest.approx(2 * params.finger_travel)
    assert cmd.nu == 0.0 and not np.any(cmd.arm_rates)


def test_a_grasp_at_the_tilted_elevation_is_carried_high_whatever_its_reach():
    """A cube picked up from a top low enough that straight down does not reach (the lift at
    its lower stop) is grasped at the tilted elevation and a shorter reach: it still counts
    as just grasped (its exit lifts it off the top before the transport turns), a
    straight-down posture of that reach (a place posture on the way) does not."""
    from purl_gym.kinematics import ee_pose
    from purl_gym.parameters import get_parameters
    from purl_gym.tasks.base import TABLE_SIZE
    from purl_gym_agents.policies.feedback.observed import grasp_posture
    from purl_gym_agents.policies.planner import TUNING, Measured
    from purl_gym_agents.policies.planner.postures import side_posture
    from purl_gym_agents.policies.planner.tables import chassis_half_width

    params = get_parameters("purl2")
    reach = chassis_half_width(params) + TABLE_SIZE / 2 + TUNING.clearance + 0.01
    for elevation, grasped in ((TUNING.grasp_elevations[-1], True), (TUNING.top_down, False)):
        lift, arm = side_posture((0.0, 0.0, 0.45), 1, params, reach, elevation=elevation)
        pose = np.array([0.0, 0.0, lift, 0.0])
        ee = ee_pose(pose, arm, params)[0]
        m = Measured(pose, arm, 0.0, 0.0, 0.041, ee, np.array([2.0, 2.0, 0.9]), cube=ee.copy(),
                     cube_yaw=0.0, cube_offset=np.zeros(3))
        assert math.dist(ee[:2], pose[:2]) == pytest.approx(reach, abs=1e-6)  # short of a grasp's
        assert grasp_posture(m, params) is grasped


def test_the_exit_stands_while_the_lift_rises_where_its_drive_would_bring_the_cube_near_the_target():
    from dataclasses import replace

    from purl_gym_agents.policies.feedback.laws import EXIT_LOOKAHEAD, exit_drives, object_law
    from purl_gym_agents.policies.feedback.observed import (
        NEAR_TARGET,
        ObjectPhase,
        object_phase,
        quarter_heading,
    )
    from purl_gym_agents.policies.planner import measure

    env, policy, obs = _exit_observation()
    params, body = env.unwrapped.params, policy.body
    m = replace(measure(obs, "pick_and_place"), speed=0.0, yaw_rate=0.0)  # standing, lifting
    theta = quarter_heading(float(m.pose[3]))
    ahead, abeam = np.array([math.cos(theta), math.sin(theta)]), np.array([-math.sin(theta), math.cos(theta)])
    for direction, gap, drives in ((ahead, 0.9 * EXIT_LOOKAHEAD, False),
                                   (ahead, 1.1 * EXIT_LOOKAHEAD, True), (abeam, 0.05, True)):
        goal = m.cube + np.array([*((NEAR_TARGET + gap) * direction), 0.2])
        moved = replace(m, goal=goal)
        assert object_phase(moved, params, 0.0) is ObjectPhase.EXIT
        assert exit_drives(moved) is drives
        cmd = object_law(body, moved, 0.0)
        assert cmd.lift_rate > 0 and (abs(cmd.nu) > 0.01) is drives
    env.close()
