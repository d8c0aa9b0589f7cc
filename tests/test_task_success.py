"""Each task's rule of success, condition by condition, on hand-built goals and ``info``.

For every task a table of states: one that meets every condition (a success), and for each
condition one that meets all the others but misses that one by a small margin (not a
success), so dropping or loosening any condition fails a row. The same rows then go through
``compute_reward`` as one batch, which must have shape ``(N,)``, equal the single-pair calls
element by element and equal the reward written out by hand from the docs' formulas
(sparse ``-1 + success``; the Dense sums the environments document).

``MKMotionPattern-v0`` is a one-step bandit with no goal and no success, so it has no row here.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym.robots.state import ContactSummary
from purl_gym.tasks.base import goal_distance

# Margins around the thresholds: 0.05 m (position), 0.1 rad (heading), 0.05 m/s (cube speed).
NEAR, FAR = 0.049, 0.051
HEADING_OK, HEADING_OFF = 0.095, 0.105

UNIT = np.array([2.0, 3.0, 6.0]) / 7.0
"""A unit direction with all three components non-zero: the distance is a 3-D one."""


@pytest.fixture(scope="module")
def envs():
    made = {env_id: gym.make(env_id) for env_id in (
        "PurlReach-v0", "PurlReachDense-v0", "PurlCarry-v0", "PurlCarryDense-v0",
        "PurlPickAndPlace-v0", "PurlPickAndPlaceDense-v0", "PurlNavigate-v0",
        "PurlNavigateDense-v0")}
    yield {k: e.unwrapped for k, e in made.items()}
    for e in made.values():
        e.close()


def _check_batch(env, achieved, desired, infos, expected, atol=1e-12):
    """compute_reward on the whole batch: shape (N,), the single calls, the hand-written values."""
    achieved, desired = np.array(achieved, dtype=float), np.array(desired, dtype=float)
    for batch_infos in (list(infos), np.array(infos, dtype=object)):
        batch = env.compute_reward(achieved, desired, batch_infos)
        assert isinstance(batch, np.ndarray) and batch.shape == (len(infos),)
        singles = [env.compute_reward(a, d, i) for a, d, i in zip(achieved, desired, infos,
                                                                   strict=True)]
        assert all(isinstance(s, float) for s in singles)
        np.testing.assert_array_equal(batch, singles)
        np.testing.assert_allclose(batch, expected, rtol=0, atol=atol)


# ---------------------------------------------------------------------- Reach
GOAL = np.array([1.2, -0.7, 0.8])
REACH_ROWS = [
    # (what, offset of the tool point from the goal, success)
    ("inside the radius", NEAR * UNIT, True),
    ("on the goal", np.zeros(3), True),
    ("just outside the radius", FAR * UNIT, False),
    ("outside along z only", np.array([0.0, 0.0, FAR]), False),
    ("outside along x only", np.array([-FAR, 0.0, 0.0]), False),
]


def test_reach_success_is_a_3d_distance_below_5_cm(envs):
    task = envs["PurlReach-v0"].task
    for what, offset, success in REACH_ROWS:
        result = task.evaluate(GOAL + offset, GOAL, {})
        assert bool(result["success"]) is success, what
        assert result["distance"] == pytest.approx(np.linalg.norm(offset), abs=1e-12), what


@pytest.mark.parametrize("env_id", ["PurlReach-v0", "PurlReachDense-v0"])
def test_reach_compute_reward_on_a_mixed_batch(envs, env_id):
    achieved = [GOAL + offset for _, offset, _ in REACH_ROWS]
    distance = np.array([np.linalg.norm(offset) for _, offset, _ in REACH_ROWS])
    success = np.array([s for *_, s in REACH_ROWS], dtype=float)
    # Reach: sparse -1 + success; Dense -distance.
    expected = -distance if env_id.endswith("Dense-v0") else success - 1.0
    _check_batch(envs[env_id], achieved, [GOAL] * len(REACH_ROWS), [{}] * len(REACH_ROWS),
                 expected)


# ---------------------------------------------------------------------- Carry, PickAndPlace
TARGET = np.array([-0.4, 1.6, 0.62])
CUBE_ROWS = [
    # (what, cube offset from the target, object_released, object_speed m/s, success)
    ("placed, released, at rest", NEAR * UNIT, 1.0, 0.049, True),
    ("released and still but too far", FAR * UNIT, 1.0, 0.0, False),
    ("at the target and still but held", np.zeros(3), 0.0, 0.0, False),
    ("at the target and released but moving", np.zeros(3), 1.0, 0.051, False),
    ("far, held and moving", 2 * FAR * UNIT, 0.0, 0.5, False),
]


def _cube_info(released: float, speed: float, grasped: float, ee_distance: float) -> dict:
    return {"object_released": released, "object_speed": speed, "object_grasped": grasped,
            "ee_object_distance": ee_distance}


@pytest.mark.parametrize("env_id", ["PurlCarry-v0", "PurlPickAndPlace-v0"])
def test_cube_success_needs_distance_release_and_rest(envs, env_id):
    task = envs[env_id].task
    for what, offset, released, speed, success in CUBE_ROWS:
        info = _cube_info(released, speed, 1.0 - released, 0.0)
        result = task.evaluate(TARGET + offset, TARGET, info)
        assert bool(result["success"]) is success, (env_id, what)
        assert result["distance"] == pytest.approx(np.linalg.norm(offset), abs=1e-12)


@pytest.mark.parametrize("env_id", ["PurlCarry-v0", "PurlCarryDense-v0", "PurlPickAndPlace-v0",
                                    "PurlPickAndPlaceDense-v0"])
def test_cube_compute_reward_on_a_mixed_batch(envs, env_id):
    # Grasp and reach alternate over the rows so PickAndPlace's reach shaping meets both branches.
    grasped = [float(k % 2) for k in range(len(CUBE_ROWS))]
    ee_distance = [0.1 * (k + 1) for k in range(len(CUBE_ROWS))]
    infos = [_cube_info(r, s, g, e) for (_, _, r, s, _), g, e in
             zip(CUBE_ROWS, grasped, ee_distance, strict=True)]
    distance = np.array([np.linalg.norm(offset) for _, offset, *_ in CUBE_ROWS])
    success = np.array([row[-1] for row in CUBE_ROWS], dtype=float)
    reach = np.where(np.array(grasped) > 0.5, 0.0, -np.array(ee_distance))
    if not env_id.endswith("Dense-v0"):
        expected = success - 1.0
    elif env_id.startswith("PurlCarry"):
        expected = -distance - 1.0 + success  # docs: -distance - 1 + success
    else:  # docs: -distance - 0.5 d(tool, cube) [until grasped] - 1 + success
        expected = -distance + 0.5 * reach - 1.0 + success
    _check_batch(envs[env_id], [TARGET + offset for _, offset, *_ in CUBE_ROWS],
                 [TARGET] * len(CUBE_ROWS), infos, expected)


# ---------------------------------------------------------------------- Navigate
def _posture(x: float, y: float, theta: float) -> np.ndarray:
    return np.array([x, y, math.cos(theta), math.sin(theta)])


PLANAR = np.array([3.0, -4.0]) / 5.0
NAVIGATE_ROWS = [
    # (what, desired (x, y, theta), achieved (x, y, theta), position error, heading error, success)
    ("close in position and heading", (0.5, 1.0, 0.3),
     (0.5 + NEAR * PLANAR[0], 1.0 + NEAR * PLANAR[1], 0.3 + HEADING_OK), NEAR, HEADING_OK, True),
    ("close across the +-pi seam", (2.0, -1.0, math.pi - 0.04),
     (2.0, -1.0, -math.pi + 0.05), 0.0, 0.09, True),
    ("on the spot but turned too far", (0.5, 1.0, 0.3), (0.5, 1.0, 0.3 - HEADING_OFF),
     0.0, HEADING_OFF, False),
    ("on the spot facing backwards", (0.5, 1.0, 0.3), (0.5, 1.0, 0.3 + math.pi), 0.0, math.pi,
     False),
    ("heading right but too far away", (0.5, 1.0, 0.3),
     (0.5 - FAR * PLANAR[0], 1.0 - FAR * PLANAR[1], 0.3), FAR, 0.0, False),
    ("across the seam but too far away", (2.0, -1.0, math.pi - 0.04),
     (2.0 + FAR, -1.0, -math.pi + 0.05), FAR, 0.09, False),
]


def test_navigate_success_needs_position_and_heading(envs):
    task = envs["PurlNavigate-v0"].task
    for what, desired, achieved, distance, heading, success in NAVIGATE_ROWS:
        result = task.evaluate(_posture(*achieved), _posture(*desired), {})
        assert bool(result["success"]) is success, what
        assert result["distance"] == pytest.approx(distance, abs=1e-12), what
        assert result["heading_error"] == pytest.approx(heading, abs=1e-9), what


@pytest.mark.parametrize("env_id", ["PurlNavigate-v0", "PurlNavigateDense-v0"])
def test_navigate_compute_reward_on_a_mixed_batch(envs, env_id):
    distance = np.array([row[3] for row in NAVIGATE_ROWS])
    heading = np.array([row[4] for row in NAVIGATE_ROWS])
    success = np.array([row[5] for row in NAVIGATE_ROWS], dtype=float)
    # docs: sparse -1 + success; Dense -distance - 0.5 heading_error.
    expected = -distance - 0.5 * heading if env_id.endswith("Dense-v0") else success - 1.0
    _check_batch(envs[env_id], [_posture(*r[2]) for r in NAVIGATE_ROWS],
                 [_posture(*r[1]) for r in NAVIGATE_ROWS], [{}] * len(NAVIGATE_ROWS), expected,
                 atol=1e-9)  # headings through cos / sin and back: rounding of 1e-16 rad


# ---------------------------------------------------------------------- every task
# A state exactly on a threshold is not a success: the documented rules are strict (distance
# < 0.05 m, heading error < 0.1 rad, cube speed < 0.05 m/s). The offsets are exact in binary
# floating point from the origin, so the computed error is the threshold itself.
SIN_AT_THRESHOLD = float(np.nextafter(math.sin(0.1), 1.0))
"""With ``cos 0.1``, the heading whose computed error from heading 0 is exactly 0.1 rad."""
AT_THRESHOLD = [
    # (env id, achieved, desired, info, the quantity on its threshold, the threshold)
    ("PurlReach-v0", np.array([0.05, 0.0, 0.0]), np.zeros(3), {}, "distance", 0.05),
    ("PurlCarry-v0", np.array([0.05, 0.0, 0.0]), np.zeros(3), _cube_info(1.0, 0.0, 0.0, 0.0),
     "distance", 0.05),
    ("PurlCarry-v0", np.zeros(3), np.zeros(3), _cube_info(1.0, 0.05, 0.0, 0.0), "object_speed", 0.05),
    ("PurlPickAndPlace-v0", np.zeros(3), np.zeros(3), _cube_info(1.0, 0.05, 0.0, 0.0),
     "object_speed", 0.05),
    ("PurlNavigate-v0", np.array([0.05, 0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]), {},
     "distance", 0.05),
    ("PurlNavigate-v0", np.array([0.0, 0.0, math.cos(0.1), SIN_AT_THRESHOLD]),
     np.array([0.0, 0.0, 1.0, 0.0]), {}, "heading_error", 0.1),
]


@pytest.mark.parametrize(("env_id", "achieved", "desired", "info", "key", "threshold"), AT_THRESHOLD)
def test_a_state_on_a_threshold_is_not_a_success(envs, env_id, achieved, desired, info, key,
                                                 threshold):
    task = envs[env_id].task
    for a, d, i in ((achieved, desired, info), (achieved[None], desired[None], [info])):  # pair, batch
        result = task.evaluate(a, d, i)
        assert np.all((result[key] if key in result else info[key]) == threshold)
        assert not np.any(result["success"]), env_id


def _batch_rows(env_id):
    """(achieved, desired, infos) of the task's table above."""
    if env_id.startswith("PurlReach"):
        return [GOAL + o for _, o, _ in REACH_ROWS], [GOAL] * len(REACH_ROWS), [{}] * len(REACH_ROWS)
    if env_id.startswith("PurlNavigate"):
        return ([_posture(*r[2]) for r in NAVIGATE_ROWS], [_posture(*r[1]) for r in NAVIGATE_ROWS],
                [{}] * len(NAVIGATE_ROWS))
    return ([TARGET + o for _, o, *_ in CUBE_ROWS], [TARGET] * len(CUBE_ROWS),
            [_cube_info(r, s, 0.0, 0.0) for _, _, r, s, _ in CUBE_ROWS])


EVALUATED = ["PurlReach-v0", "PurlCarry-v0", "PurlPickAndPlace-v0", "PurlNavigate-v0"]


@pytest.mark.parametrize("env_id", EVALUATED)
def test_a_float32_batch_is_evaluated_in_double_precision(envs, env_id):
    # Replay buffers (SB3's HER among them) hold goals in float32: a relabelled batch must get
    # the distances its rows get one by one, which are computed in double precision.
    task = envs[env_id].task
    achieved, desired, infos = _batch_rows(env_id)
    achieved, desired = np.array(achieved, np.float32), np.array(desired, np.float32)
    batch = task.evaluate(achieved, desired, infos)
    for key in ("distance", "heading_error") if env_id.startswith("PurlNavigate") else ("distance",):
        assert batch[key].dtype == np.float64
        singles = [task.evaluate(a, d, i)[key] for a, d, i in zip(achieved, desired, infos, strict=True)]
        np.testing.assert_array_equal(batch[key], singles)


@pytest.mark.parametrize("env_id", EVALUATED)
def test_one_desired_goal_broadcasts_over_a_batch_of_achieved_goals(envs, env_id):
    task = envs[env_id].task
    achieved, desired, infos = _batch_rows(env_id)
    one = desired[0]
    rows = [task.evaluate(a, one, i) for a, i in zip(achieved, infos, strict=True)]
    for batch in (task.evaluate(np.array(achieved), one, infos),   # many achieved, one desired
                  task.evaluate(one, np.array(achieved), infos)):  # and the other way round
        np.testing.assert_array_equal(batch["success"], [r["success"] for r in rows])
        np.testing.assert_allclose(batch["distance"], [r["distance"] for r in rows], rtol=0, atol=1e-15)


def test_goal_distance_reads_the_first_three_components():
    achieved, desired = np.array([0.3, 0.4, 1.2, 9.0]), np.array([0.0, 0.0, 0.0, -9.0])
    assert goal_distance(achieved, desired) == pytest.approx(1.3, abs=1e-15)
    np.testing.assert_allclose(goal_distance(achieved[None], desired[None]), [1.3], rtol=0, atol=1e-15)


# ---------------------------------------------------------------------- what step measures
def _measured(env, velocity, links, grasped, cube, tool):
    """The task's ``measure`` after ``update`` read a cube state from a stand-in simulation."""
    task = type(env.task)(env.task.params)
    task.sim = SimpleNamespace(body_state=lambda body: (cube, (0.0, 0.0, 0.0, 1.0), velocity,
                                                         (0.0, 0.0, 0.0)))
    task.update()
    return task.measure(SimpleNamespace(ee_position=np.array(tool)),
                        ContactSummary(collision=False, object_links=frozenset(links),
                                       object_grasped=grasped))


@pytest.mark.parametrize("env_id", ["PurlCarry-v0", "PurlPickAndPlace-v0"])
def test_cube_measures_are_its_speed_and_the_contacts(envs, env_id):
    # A 3-4-12-13 velocity: every component counts in the speed.
    cube, tool = (1.0, 2.0, 0.5), (1.2, 2.3, 1.1)
    held = _measured(envs[env_id], (0.03, -0.04, 0.12), {7, 8}, True, cube, tool)
    assert held["object_speed"] == pytest.approx(0.13, abs=1e-12)
    assert (held["object_released"], held["object_grasped"]) == (0.0, 1.0)
    touched = _measured(envs[env_id], (0.0, 0.0, 0.0), {7}, False, cube, tool)
    assert (touched["object_speed"], touched["object_released"], touched["object_grasped"]) == (0.0, 0.0, 0.0)
    free = _measured(envs[env_id], (0.0, 0.0, 0.0), set(), False, cube, tool)
    assert (free["object_released"], free["object_grasped"]) == (1.0, 0.0)
    if env_id.startswith("PurlPickAndPlace"):  # the reach shaping's distance: (0.2, 0.3, 0.6) -> 0.7
        assert held["ee_object_distance"] == pytest.approx(0.7, abs=1e-12)
