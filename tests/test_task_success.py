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

import gymnasium as gym
import numpy as np
import pytest

import purl_gym  # noqa: F401  (registers the ids)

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
