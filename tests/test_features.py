"""The egocentric goal features against a rotation done by hand, on real purl-gym spaces."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

import purl_gym  # noqa: F401  (registers the ids)
from purl_gym_agents.learning.features import HEADING_SLICE, EgocentricGoalExtractor, egocentric_goal
from purl_gym_agents.learning.hyperparams import parse_zoo_value


def _observation(theta: float, size: int = 33) -> torch.Tensor:
    obs = torch.zeros(1, size)
    obs[0, HEADING_SLICE] = torch.tensor([math.cos(theta), math.sin(theta)])
    return obs


def test_heading_slice_points_at_cos_sin_of_the_heading():
    env = gym.make("PurlReach-v0")
    try:
        obs, _ = env.reset(seed=3)
        theta = env.unwrapped.robot.state().platform_pose[3]
        np.testing.assert_allclose(obs["observation"][HEADING_SLICE],
                                   [math.cos(theta), math.sin(theta)], atol=1e-6)
    finally:
        env.close()


@pytest.mark.parametrize("theta", [0.0, 0.7, -2.5, math.pi])
def test_point_goals_are_rotated_into_the_platform_frame(theta):
    rng = np.random.default_rng(1)
    achieved, desired = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
    got = egocentric_goal(_observation(theta), torch.tensor(achieved, dtype=torch.float32),
                          torch.tensor(desired, dtype=torch.float32)).numpy()[0]
    d = (desired - achieved)[0]
    rot = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    np.testing.assert_allclose(got[:2], rot.T @ d[:2], atol=1e-6)  # world -> platform
    np.testing.assert_allclose(got[2], d[2], atol=1e-6)
    # Ahead of a robot heading theta is (cos, sin): forward 1, left 0.
    ahead = egocentric_goal(_observation(theta), torch.zeros(1, 3),
                            torch.tensor([[math.cos(theta), math.sin(theta), 0.0]]))
    np.testing.assert_allclose(ahead.numpy()[0], [1.0, 0.0, 0.0], atol=1e-6)


def test_pose_goals_give_the_remaining_turn():
    theta, goal_heading = 0.4, -1.9
    pose = torch.tensor([[1.0, 2.0, math.cos(theta), math.sin(theta)]])
    goal = torch.tensor([[1.0, 3.0, math.cos(goal_heading), math.sin(goal_heading)]])
    got = egocentric_goal(_observation(theta), pose, goal).numpy()[0]
    turn = goal_heading - theta
    np.testing.assert_allclose(got, [math.sin(theta), math.cos(theta), math.cos(turn),
                                     math.sin(turn)], atol=1e-6)


@pytest.mark.parametrize("env_id", ["PurlReach-v0", "PurlPickAndPlace-v0", "PurlNavigate-v0"])
def test_extractor_runs_on_every_goal_space(env_id):
    env = gym.make(env_id)
    try:
        space = env.observation_space
        extractor = EgocentricGoalExtractor(space)
        obs, _ = env.reset(seed=0)
        batch = {k: torch.as_tensor(np.stack([v, v])) for k, v in obs.items()}
        features = extractor(batch)
        goal = space["desired_goal"].shape[0]
        assert features.shape == (2, space["observation"].shape[0] + 3 * goal)
        assert extractor.features_dim == features.shape[1]
        assert torch.isfinite(features).all()
    finally:
        env.close()


def test_extractor_rejects_other_spaces():
    with pytest.raises(ValueError, match="Dict space"):
        EgocentricGoalExtractor(gym.spaces.Box(-1, 1, (4,)))


def test_hyperparameter_files_may_name_the_extractor_and_nothing_else():
    kwargs = parse_zoo_value("dict(features_extractor_class=EgocentricGoalExtractor)")
    assert kwargs["features_extractor_class"] is EgocentricGoalExtractor
    with pytest.raises(ValueError, match="allowed"):
        parse_zoo_value("dict(features_extractor_class=FlattenExtractor)")


def test_standardised_features_have_zero_mean_unit_spread_and_survive_save_and_load(tmp_path):
    from stable_baselines3 import SAC

    from purl_gym_agents.learning.features import StandardisedEgocentricExtractor

    env = gym.make("PurlCarry-v0")
    batch = [env.reset(seed=s)[0] for s in range(16)]
    obs = {k: torch.as_tensor(np.stack([b[k] for b in batch])) for k in batch[0]}
    model = SAC("MultiInputPolicy", env, buffer_size=1, seed=0, device="cpu",
                policy_kwargs={"features_extractor_class": StandardisedEgocentricExtractor})
    extractor = model.policy.actor.features_extractor
    plain = EgocentricGoalExtractor(env.observation_space)(obs)
    torch.testing.assert_close(extractor(obs), plain)  # the identity before standardise
    extractor.standardise(obs)
    features = extractor(obs)
    varying = plain.std(dim=0) > StandardisedEgocentricExtractor.SCALE_FLOOR
    torch.testing.assert_close(features.mean(dim=0), torch.zeros(features.shape[1]),
                               atol=1e-4, rtol=0)
    assert features.abs().max() <= StandardisedEgocentricExtractor.CLIP
    torch.testing.assert_close(features.std(dim=0)[varying],
                               torch.ones(int(varying.sum())), atol=1e-4, rtol=0)
    model.save(tmp_path / "m.zip")
    loaded = SAC.load(tmp_path / "m.zip", env=env, device="cpu")
    torch.testing.assert_close(loaded.policy.actor.features_extractor(obs), features)
    env.close()


def _poses(rows: np.ndarray) -> torch.Tensor:
    """``(x, y, phi)`` rows as the ``(x, y, cos phi, sin phi)`` of a Navigate goal."""
    return torch.tensor(np.c_[rows[:, :2], np.cos(rows[:, 2]), np.sin(rows[:, 2])])


def test_posture_features_are_the_posture_laws_polar_errors():
    from purl_gym_agents.control.posture import posture_errors
    from purl_gym_agents.learning.features import posture_features

    rng = np.random.default_rng(4)
    pose, goal = rng.uniform(-3, 3, (64, 3)), rng.uniform(-3, 3, (64, 3))
    e, alpha, theta = posture_errors(pose, goal)
    got = posture_features(_poses(pose), _poses(goal)).numpy()
    np.testing.assert_allclose(got[:, [0, 2, 3]], np.c_[e, alpha, theta], atol=1e-12)
    np.testing.assert_allclose(got[:, 1], np.log(e + 1e-3), atol=1e-12)


def test_robot_frame_features_do_not_change_when_the_world_moves_under_the_robot():
    from purl_gym_agents.learning.features import RobotFrameExtractor

    env = gym.make("PurlNavigate-v0", base_model="kinematic", control_type="twist")
    obs, _ = env.reset(seed=2)
    extractor = RobotFrameExtractor(env.observation_space)
    env.close()
    batch = {k: torch.as_tensor(v[None]) for k, v in obs.items()}
    turn, shift = 1.1, np.array([2.0, -0.5])
    c, s = math.cos(turn), math.sin(turn)
    moved = {k: v.clone() for k, v in batch.items()}
    for key in ("achieved_goal", "desired_goal"):  # both poses turned about the origin, shifted
        x, y, co, si = batch[key][0].tolist()
        moved[key][0] = torch.tensor([c * x - s * y + shift[0], s * x + c * y + shift[1],
                                      c * co - s * si, s * co + c * si])
    moved["observation"][0, HEADING_SLICE] = moved["achieved_goal"][0, 2:]
    moved["observation"][0, :2] = moved["achieved_goal"][0, :2]
    np.testing.assert_allclose(extractor(moved).numpy(), extractor(batch).numpy(), atol=1e-5)
    assert extractor.features_dim == 7 + 4 + 6  # lift, arm, gripper; egocentric; polar


@pytest.mark.parametrize("env_id", ["PurlCarry-v0", "PurlPickAndPlace-v0"])
def test_object_frame_features_hold_the_cube_and_target_as_the_robot_sees_them(env_id):
    from purl_gym_agents.learning.features import ObjectFrameExtractor, RobotFrameExtractor

    env = gym.make(env_id)
    env.reset(seed=5)
    env.action_space.seed(5)
    for _ in range(3):  # under way: every rate non-zero
        obs, *_ = env.step(env.action_space.sample())
    sim = env.unwrapped
    theta = sim.robot.state().platform_pose[3]
    cube, quaternion = (np.asarray(v) for v in sim.sim.body_state(sim.task.object)[:2])
    ee = sim.robot.state().ee_position
    extractor = ObjectFrameExtractor(env.observation_space)
    env.close()
    batch = {k: torch.as_tensor(v[None], dtype=torch.float64) for k, v in obs.items()}
    got = extractor.raw(batch).numpy()[0]
    robot = RobotFrameExtractor.raw(extractor, batch).numpy()[0]
    c, s = math.cos(theta), math.sin(theta)
    rotate = lambda v: np.r_[c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2:]]  # noqa: E731
    platform = obs["observation"][:2]
    goal = obs["desired_goal"]
    yaw = math.atan2(2 * (quaternion[3] * quaternion[2] + quaternion[0] * quaternion[1]),
                     1 - 2 * (quaternion[1] ** 2 + quaternion[2] ** 2))
    want = np.r_[robot, rotate(cube - ee), rotate(np.r_[cube[:2] - platform, cube[2]]),
                 rotate(goal[:2] - platform), goal[:2] - platform, goal[2], c, s,
                 math.cos(4 * (yaw - theta)), math.sin(4 * (yaw - theta)),
                 obs["observation"][5:8], obs["observation"][21]]  # speed, lift, yaw; fingers
    np.testing.assert_allclose(got, want, atol=2e-5)
    assert np.all(got[-4:] != 0)
    assert extractor.features_dim == want.size == 33


def test_object_frame_features_do_not_change_when_the_world_shifts_under_the_robot():
    from purl_gym_agents.learning.features import CUBE_FIELDS, ObjectFrameExtractor

    env = gym.make("PurlPickAndPlace-v0")
    obs, _ = env.reset(seed=1)
    extractor = ObjectFrameExtractor(env.observation_space)
    env.close()
    batch = {k: torch.as_tensor(v[None], dtype=torch.float64) for k, v in obs.items()}
    shift = torch.tensor([3.0, -1.5], dtype=torch.float64)
    moved = {k: v.clone() for k, v in batch.items()}
    for key in ("achieved_goal", "desired_goal"):
        moved[key][0, :2] += shift
    for where in (slice(0, 2), CUBE_FIELDS[1], slice(22, 25)):  # platform, cube, tool point
        moved["observation"][0, where.start:where.start + 2] += shift
    np.testing.assert_allclose(extractor.raw(moved).numpy(), extractor.raw(batch).numpy(),
                               atol=1e-12)
    turned = {k: v.clone() for k, v in batch.items()}
    turned["observation"][0, HEADING_SLICE] = torch.tensor([0.0, 1.0], dtype=torch.float64)
    assert not np.allclose(extractor.raw(turned).numpy(), extractor.raw(batch).numpy())


def test_object_frame_extractor_refuses_an_env_without_the_cube():
    from purl_gym_agents.learning.features import ObjectFrameExtractor

    env = gym.make("PurlReach-v0")
    space = env.observation_space
    env.close()
    with pytest.raises(ValueError, match=r"needs the observation of Carry or PickAndPlace "
                                         r"\(44 entries, a 3-entry goal\), got an observation "
                                         r"of 28 entries"):
        ObjectFrameExtractor(space)


def test_lift_stop_features_are_zero_at_each_stop_and_one_a_centimetre_away():
    from purl_gym.parameters import get_parameters
    from purl_gym_agents.learning.features import LiftStopExtractor, RobotFrameExtractor

    env = gym.make("PurlReach-v0")
    space = env.observation_space
    env.close()
    stops, plain = LiftStopExtractor(space), RobotFrameExtractor(space)
    assert stops.features_dim == plain.features_dim + 2
    low, high = get_parameters().lift_range
    heights = [low, low + 0.005, low + 0.01, 0.5 * (low + high), high - 0.0025, high]
    obs = {k: torch.as_tensor(np.stack([s.sample()] * len(heights))) for k, s in
           space.spaces.items()}
    obs["observation"][:, LiftStopExtractor.LIFT] = torch.tensor(heights)[:, None]
    features = stops.raw(obs)
    torch.testing.assert_close(features[:, :-2], plain.raw(obs))
    np.testing.assert_allclose(features[:, -2:].numpy(),
                               [[0, 1], [0.5, 1], [1, 1], [1, 1], [1, 0.25], [1, 0]], atol=1e-4)
    assert parse_zoo_value("dict(features_extractor_class=LiftStopExtractor)") == \
        {"features_extractor_class": LiftStopExtractor}
