"""docs/architecture.md's "a new task" and "a new robot", followed step by step.

Each recipe writes its class into a module of its own outside the package (a temporary
directory on ``sys.path``), registers an id the way the document says, makes it with
``gym.make`` (with Gymnasium's passive checker), passes Gymnasium's and SB3's env checkers
without a warning and runs an episode to its end.
"""

from __future__ import annotations

import pickle
import sys
import textwrap
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from purl_gym.envs import PurlEnv
from purl_gym.robots.protocol import Robot
from purl_gym.robots.purl2 import Purl2Robot

# A new task: a Task subclass (reach.py copied and cut down) in a module of its own.
HOVER_TASK = '''
import numpy as np

from purl_gym.tasks.base import Episode, Task, goal_distance, sample_platform
from purl_gym.tasks.reach import sample_arm


class HoverTask(Task):
    """Bring the tool point to a point 1 m above the floor, within 1.5 m of the origin."""

    name = "hover"
    goal_fields = ("tool x", "tool y", "tool z")

    def sample_episode(self, rng):
        p = self.params
        goal = np.array([*rng.uniform(-1.5, 1.5, size=2), 1.0])
        return Episode(platform_pose=sample_platform(rng, p), arm_position=sample_arm(rng, p),
                       gripper_opening=p.finger_travel, goal=goal)

    def achieved_goal(self, robot_state):
        return robot_state.ee_position

    def evaluate(self, achieved_goal, desired_goal, info):
        distance = goal_distance(achieved_goal, desired_goal)
        return {"success": distance < self.distance_threshold, "distance": distance}
'''

# A new robot: the members of purl_gym.robots.protocol.Robot, on the simulation wrapper alone.
POINT_ROBOT = '''
import numpy as np
from gymnasium import spaces

from purl_gym.parameters import get_parameters
from purl_gym.robots.state import ContactSummary, RobotState


class PointRobot:
    """A point that flies at the velocity its action gives, up to 1 m/s on each axis."""

    action_fields = ("vx", "vy", "vz")
    action_scale = np.ones(3)
    action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
    observation_fields = {"point_position": 3, "point_velocity": 3}
    field_descriptions = {"point_position": "the point in the world (m)",
                          "point_velocity": "its velocity (m/s)"}
    field_bounds = {"point_position": (-50.0, 50.0), "point_velocity": (-1.0, 1.0)}

    def __init__(self):
        self.params = get_parameters("purl2")  # what the tasks sample their episodes with
        self.body = None
        self._position, self._velocity = np.zeros(3), np.zeros(3)

    def build(self, sim, wheel_radius_factor=1.0):
        self.sim, self.dt = sim, sim.timestep * sim.substeps
        self.body = sim.create_box((0.05, 0.05, 0.05), (0.0, 0.0, 1.0), collision=False)

    def set_wheel_radius_factor(self, factor):
        return True  # no wheels

    def rest(self):
        self.reset(np.array([0.0, 0.0, 1.0, 0.0]), np.zeros(0), 0.0)

    def reset(self, platform_pose, arm_position, gripper_opening):
        self._position, self._velocity = np.array(platform_pose[:3], dtype=float), np.zeros(3)
        self.sim.set_pose(self.body, self._position.tolist())

    def validate_action(self, action):
        a = np.asarray(action, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be 3 finite numbers, got {action!r}")
        clipped = np.clip(a, -1.0, 1.0)
        return clipped.tolist(), bool(np.any(clipped != a))

    def set_action(self, action):
        self._velocity = np.asarray(action) * self.action_scale

    def hold(self):
        self._velocity = np.zeros(3)

    def step(self):
        self._position = self._position + self.dt * self._velocity
        self.sim.set_pose(self.body, self._position.tolist())
        self.sim.step()

    def state(self):
        x, y, z = self._position
        return RobotState(platform_pose=np.array([x, y, z, 0.0]),
                          platform_velocity=self._velocity.copy(), wheel_rates=np.zeros(2),
                          arm_position=np.zeros(0), arm_velocity=np.zeros(0), gripper_opening=0.0,
                          ee_position=self._position.copy(), ee_velocity=self._velocity.copy(),
                          command=self._velocity.copy(), params=self.params)

    def observe(self, state):
        return [state.ee_position, state.ee_velocity]

    def failure(self, state):
        return None

    def contacts(self, obj=None):
        return ContactSummary(False, frozenset())

    def tool_pose(self):
        return self._position.copy(), (0.0, 0.0, 0.0, 1.0)
'''


@pytest.fixture
def recipe_modules(tmp_path, monkeypatch):
    """The two modules written outside the package and importable; they and the ids they
    register are removed again afterwards."""
    (tmp_path / "hover_task.py").write_text(textwrap.dedent(HOVER_TASK))
    (tmp_path / "point_robot.py").write_text(textwrap.dedent(POINT_ROBOT))
    monkeypatch.syspath_prepend(str(tmp_path))
    before = set(gym.registry)
    yield
    for env_id in set(gym.registry) - before:
        del gym.registry[env_id]
    for name in ("hover_task", "point_robot"):
        sys.modules.pop(name, None)


def check(env: gym.Env) -> None:
    """Gymnasium's and SB3's env checkers, every warning an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


def run_episode(env: gym.Env, seed: int) -> tuple[int, dict]:
    """Random actions from ``reset(seed)`` to the episode's end: (steps, last info)."""
    env.reset(seed=seed)
    env.action_space.seed(seed)
    steps, done, info = 0, False, {}
    while not done:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(reward)
        steps, done = steps + 1, terminated or truncated
    return steps, info


def test_a_new_task(recipe_modules):
    from hover_task import HoverTask

    gym.register("PurlHover-v0", entry_point="purl_gym.envs:PurlEnv",
                 kwargs={"task": HoverTask}, max_episode_steps=40)
    env = gym.make("PurlHover-v0")
    check(env)
    assert env.unwrapped.task_name == "hover"
    assert env.observation_space["desired_goal"].shape == (3,)
    steps, info = run_episode(env, seed=2)
    assert steps == 40 and set(info["reward_terms"]) == {"success"}
    goal = env.unwrapped.task.desired_goal()
    assert goal[2] == 1.0 and np.all(np.abs(goal[:2]) <= 1.5)
    dense = gym.make("PurlHover-v0", reward_type="dense")
    assert run_episode(dense, seed=2)[0] == 40
    copy = pickle.loads(pickle.dumps(env.unwrapped))  # the task class travels by reference
    assert copy.task_name == "hover"
    for e in (env, dense, copy):
        e.close()


def test_a_new_robot(recipe_modules):
    from point_robot import PointRobot

    gym.register("PointReach-v0", entry_point="purl_gym.envs:PurlEnv",
                 kwargs={"task": "reach", "robot": PointRobot()}, max_episode_steps=30)
    env = gym.make("PointReach-v0")
    check(env)
    assert isinstance(env.unwrapped.robot, Robot)
    assert env.action_space.shape == (3,) and env.unwrapped.action_fields == ("vx", "vy", "vz")
    assert env.observation_space["observation"].shape == (6,)
    obs, _ = env.reset(seed=1)
    start = obs["observation"][:3].copy()
    obs, *_ = env.step(np.array([1.0, 0.0, -0.5], np.float32))
    np.testing.assert_allclose(obs["observation"][:3] - start, [0.04, 0.0, -0.02], atol=1e-6)
    np.testing.assert_array_equal(obs["achieved_goal"], obs["observation"][:3])
    steps, info = run_episode(env, seed=3)
    assert steps == 30 and info["collision"] == 0.0
    with pytest.raises(ValueError, match="3 finite numbers"):
        env.step(np.zeros(9))
    env.close()


def test_the_robot_given_is_the_robot_configured():
    assert isinstance(Purl2Robot(), Robot)
    with pytest.raises(ValueError, match="robot: with a robot given, base_model must keep"):
        PurlEnv(robot=Purl2Robot(base_model="wheels"), base_model="wheels")
    with pytest.raises(ValueError, match="robot must implement"):
        PurlEnv(robot=object())
    with pytest.raises(ValueError, match="task must be one of"):
        PurlEnv(task=int)
