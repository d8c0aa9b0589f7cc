"""The environment: one junction of a simulation, a robot and a task.

The robot (:class:`~purl_gym.robots.protocol.Robot`; PURL-II's
:class:`~purl_gym.robots.purl2.Purl2Robot` by default) and the task class are passed in, as
in panda-gym's ``RobotTaskEnv``. ``step`` sets the robot's action, simulates, lets the task
read its bodies (:meth:`~purl_gym.tasks.base.Task.update`), observes, and evaluates success
once (:meth:`~purl_gym.tasks.base.Task.evaluate`), which ``info``, every reward term and
``compute_reward`` share. The semantics every id shares are documented once, on the
registered classes (:mod:`purl_gym.envs.purl`).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from operator import mul
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from purl_gym.envs.disturbances import Disturbances
from purl_gym.envs.meter import EpisodeMeter
from purl_gym.envs.randomisation import DynamicsRandomisation, ObservationNoise
from purl_gym.envs.rendering import CameraRig, RealTimePacer
from purl_gym.envs.replay import restore, snapshot
from purl_gym.envs.reward import GoalReward
from purl_gym.envs.spaces import (
    field_slices,
    goal_bounds,
    observation_bounds,
    observation_fields,
    observation_space,
)
from purl_gym.envs.watchdog import state_failure
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.rewards import RewardTerm
from purl_gym.robots.actions import ActionMapping, Command
from purl_gym.robots.protocol import Robot
from purl_gym.robots.purl2 import Purl2Robot
from purl_gym.robots.state import RobotState
from purl_gym.scenarios import get_scenario
from purl_gym.sim import Simulation
from purl_gym.tasks import TASKS
from purl_gym.tasks.base import Episode, Task
from purl_gym.validation import one_of

__all__ = ["OPTIONS", "REWARD_TYPES", "PurlEnv"]

REWARD_TYPES = ("sparse", "dense")
OPTIONS = ("scenario",)
_PURL2_OPTIONS = {"geometry": "purl2", "control_type": "joints", "base_model": "kinematic",
                  "wheel_control": "pid"}
"""The arguments that make the default robot, PURL-II, with their defaults."""


def _geometry(geometry: Any) -> RobotParameters:
    """The robot parameters ``geometry`` names, or ``ValueError`` naming the argument."""
    try:
        return get_parameters(geometry)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"geometry: {exc}") from None


def _task_class(task: Any) -> type[Task]:
    """The task class ``task`` names or is, or ``ValueError`` naming the argument."""
    if isinstance(task, type) and issubclass(task, Task):
        return task
    if isinstance(task, str) and task in TASKS:
        return TASKS[task]
    raise ValueError(f"task must be one of {tuple(TASKS)} or a Task subclass, got {task!r}")


def _robot(robot: Any, options: Mapping[str, Any]) -> Robot:
    """A robot of the environment's own: a copy of ``robot``, or PURL-II made from
    ``options`` (:data:`_PURL2_OPTIONS`) when ``robot`` is None."""
    if robot is None:
        return Purl2Robot(_geometry(options["geometry"]), options["base_model"],
                          options["wheel_control"], options["control_type"])
    given = [name for name, default in _PURL2_OPTIONS.items()
             if not (isinstance(options[name], str) and options[name] == default)]
    if given:
        raise ValueError(f"robot: with a robot given, {', '.join(given)} must keep the "
                         f"defaults (they configure PURL-II); configure the robot instead")
    if not isinstance(robot, Robot):
        raise ValueError(f"robot must implement purl_gym.robots.protocol.Robot, got "
                         f"{type(robot).__name__}")
    return copy.deepcopy(robot)


def _scenario_option(options: Any) -> str | None:
    """The scenario named by ``reset``'s ``options`` (None: a random episode).

    Raises
    ------
    ValueError
        If ``options`` is not a mapping, names an unknown option, or the scenario is not a name.
    """
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be None or a mapping such as {{'scenario': 'exp1'}}, "
                         f"got {options!r}")
    unknown = set(options) - set(OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset options {sorted(map(str, unknown))}; supported: "
                         f"{list(OPTIONS)}")
    name = options.get("scenario")
    if name is not None and not isinstance(name, str):
        raise ValueError(f"options['scenario'] must be a scenario name, got {name!r}")
    return name


class PurlEnv(gym.Env):
    """A robot (PURL-II by default) with a task: ``reach``, ``carry``, ``pick_and_place``,
    ``navigate`` or any :class:`~purl_gym.tasks.base.Task` subclass.

    The registered ids fix the task; their classes (:mod:`purl_gym.envs.purl`) document the
    spaces, rewards, episode end and every keyword argument. ``task`` is a name of
    :data:`~purl_gym.tasks.TASKS` or a task class; ``robot`` a
    :class:`~purl_gym.robots.protocol.Robot`, made but not built (the environment builds a
    copy of it), or None for PURL-II made from ``geometry``, ``control_type``, ``base_model``
    and ``wheel_control``. All random draws (starts, goals, domain randomisation, noise) come
    from ``np_random``, seeded by ``reset(seed=...)``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        task: str | type[Task] = "reach",
        geometry: str | RobotParameters = "purl2",
        control_type: str = "joints",
        base_model: str = "kinematic",
        wheel_control: str = "pid",
        reward_type: str = "sparse",
        reward_terms: Sequence[RewardTerm | tuple[str, float]] | None = None,
        friction_range: Sequence[float] | None = None,
        mass_scale_range: Sequence[float] | None = None,
        wheel_radius_error: float = 0.0,
        observation_noise: float | Mapping[str, float] = 0.0,
        render_mode: str | None = None,
        render_width: int = 480,
        render_height: int = 360,
        camera: str | Mapping[str, Any] = "fixed",
        robot: Robot | None = None,
        disturbances: Sequence[str] = (),
    ) -> None:
        self._init_kwargs = {k: copy.deepcopy(v) for k, v in locals().items()
                             if k not in ("self", "__class__")}
        task_class = _task_class(task)
        self.robot: Robot = _robot(robot, {"geometry": geometry, "control_type": control_type,
                                           "base_model": base_model,
                                           "wheel_control": wheel_control})
        self.params: RobotParameters = self.robot.params
        """The nominal robot parameters (geometry, limits) that policies may use."""
        one_of(reward_type, "reward_type", REWARD_TYPES)
        one_of(render_mode, "render_mode", (None, *self.metadata["render_modes"]))
        self.task_name, self.reward_type, self.render_mode = task_class.name, reward_type, render_mode
        self.base_model, self.wheel_control = base_model, wheel_control
        self.control_type = control_type
        self.task = task_class(self.params)
        self.disturbances = Disturbances(disturbances, task_class.name)
        self.randomisation = DynamicsRandomisation(friction_range, mass_scale_range,
                                                   wheel_radius_error)
        self.noise = ObservationNoise(observation_noise,
                                      field_slices(observation_fields(self.robot, self.task)))
        self.reward = GoalReward(self.task, reward_terms if reward_terms is not None else
                                 self.task.dense_terms if reward_type == "dense"
                                 else self.task.sparse_terms)
        self.reward_terms: list[RewardTerm] = self.reward.terms
        self.camera_rig = CameraRig(camera, render_width, render_height)
        self.observation_space = observation_space(self.robot, self.task)
        self.action_space = self.robot.action_space
        self._obs_low, self._obs_high = observation_bounds(self.robot, self.task)
        self._goal_low, self._goal_high = goal_bounds(self.task)
        self.meter = EpisodeMeter()
        self.sim: Simulation | None = None
        self._episode: Episode | None = None
        self._draws, self._actions, self._rng_after_draws, self._last = {}, [], None, None
        self._build_world(1.0)
        self._pacer = RealTimePacer(self.control_dt)

    @property
    def actions(self) -> ActionMapping:
        """PURL-II's action mapping (:class:`~purl_gym.robots.actions.ActionMapping`), the
        robot's ``actions``."""
        return self.robot.actions

    @property
    def action_scale(self) -> np.ndarray:
        """Physical value of action +1 per entry (the robot's)."""
        return self.robot.action_scale

    @property
    def action_fields(self) -> tuple[str, ...]:
        """Meaning of each action entry (the robot's)."""
        return self.robot.action_fields

    @property
    def control_dt(self) -> float:
        """Duration of one ``step`` (s): 10 sub-steps of 4 ms."""
        return self.sim.timestep * self.sim.substeps

    @property
    def camera(self):
        """The :class:`~purl_gym.sim.Camera` of ``rgb_array`` frames."""
        return self.camera_rig.camera

    def _build_world(self, wheel_radius_factor: float) -> None:
        """(Re)create the PyBullet world: simulation, robot, task bodies, the saved start state."""
        if self.sim is not None:
            self.sim.close()
        self.sim = Simulation(render_mode=self.render_mode)
        self.robot.build(self.sim, wheel_radius_factor)
        self.task.build(self.sim, self.robot.tool_pose)
        if self.disturbances:
            self.disturbances.build(self.sim)
        self.robot.rest()
        obj = self._object = self.task.object if self.task.has_object else None
        bodies = [self.robot.body] if obj is None else [self.robot.body, obj]
        surfaces = [self.sim.plane, *self.task.tables, *self.disturbances.surfaces]
        self.randomisation.record_nominal(self.sim, bodies, surfaces, obj)
        self._initial_state = self.sim.save_state()
        self._failed = False

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode: a random one from the seeded RNG, or with
        ``options={"scenario": name}`` a paper scenario (:mod:`purl_gym.scenarios`). Unknown
        options or names, or a scenario of another task or geometry, raise ``ValueError``."""
        super().reset(seed=seed)
        if self.sim is None:
            raise RuntimeError("the environment is closed")
        name = _scenario_option(options)
        episode = self.task.sample_episode(self.np_random) if name is None \
            else self.task.scenario_episode(get_scenario(name))
        draws = self.randomisation.draw(self.np_random)
        self._rng_after_draws = copy.deepcopy(self.np_random.bit_generator.state)
        self._start(episode, draws)
        if self.disturbances:
            self.disturbances.schedule(seed)
        return self._first_observation()

    def _start(self, episode: Episode, draws: dict[str, Any]) -> None:
        """Put the world in the episode's start state (no random draws here)."""
        factor = draws.get("wheel_radius_factor", 1.0)
        if not self.robot.set_wheel_radius_factor(factor) or self._failed:
            self._build_world(factor)
        self.sim.restore_state(self._initial_state)
        self.randomisation.apply(self.sim, draws)
        robot = self.robot
        robot.reset(episode.platform_pose, episode.arm_position, episode.gripper_opening)
        self.task.start(episode)
        for _ in range(self.task.settle_steps(episode)):  # hold still, the gripper closing
            robot.hold()
            robot.step()
        self.task.update()  # the task's bodies as the episode starts
        self.sim.detect_collisions()  # the contacts of the start state (info["collision"])
        self._episode, self._draws, self._actions, self._failed = episode, draws, [], False
        self.camera_rig.framed = False

    def _first_observation(self):
        state = self.robot.state()
        self.meter.start(state)
        contacts = self.robot.contacts(self._object)
        raw = self._raw_observation(state)
        failure = self._failure(raw, state)
        if failure is not None:  # a start state that is already broken cannot be used
            raise RuntimeError(f"physics failure at reset ({failure})")
        self._desired = np.clip(self.task.desired_goal(), self._goal_low,
                                self._goal_high).astype(np.float32)
        obs = self._observation(state, raw)
        still = [0.0] * self.action_space.shape[0]
        self._last = (obs, self._info(state, contacts, still, False, obs))
        return copy.deepcopy(self._last)

    # ------------------------------------------------------------------ actions
    def command_from_action(self, action: np.ndarray) -> Command:
        """The physical command an action produces in ``step``
        (:meth:`~purl_gym.robots.actions.ActionMapping.command_from_action`)."""
        return self.actions.command_from_action(action)

    def action_from_command(self, nu: float, omega: float, lift_rate: float = 0.0,
                            arm_rates: Sequence[float] = (0.0,) * 5,
                            gripper_opening: float | None = None) -> np.ndarray:
        """The action that commands a physical twist, lift and arm rates and gripper opening
        (:meth:`~purl_gym.robots.actions.ActionMapping.action_from_command`)."""
        return self.actions.action_from_command(nu, omega, lift_rate, arm_rates, gripper_opening)

    # ------------------------------------------------------------------ step
    def step(self, action):
        """Apply one action for ``control_dt``: ``(obs, reward, terminated, truncated, info)``.
        ``ValueError`` for a wrong shape or NaN/inf; entries beyond [-1, 1] are clipped."""
        if self.sim is None:
            raise RuntimeError("the environment is closed")
        if self._last is None:
            raise RuntimeError("call reset() before step()")
        a, clipped = self.robot.validate_action(action)
        if self._failed:  # the world is invalid until reset: repeat the terminal transition
            obs, info, reward = self._last_failure
            return copy.deepcopy(obs), reward, True, False, copy.deepcopy(info)
        self._actions.append(np.array(action, dtype=float))
        if self.disturbances:  # the events due at this step, before its action
            self.disturbances.happen(self, len(self._actions) - 1)
        self.robot.set_action(a)  # the robot's action mapping sets its motors
        self.robot.step()  # the physics sub-steps
        state = self.robot.state()
        self.task.update()  # the step's callback: the task reads its bodies
        return self._transition(state, a, clipped)

    def _transition(self, state: RobotState, action: list[float], clipped: bool):
        """The step's result from the robot's state after it: observation, reward, info; or
        the terminal transition of a physics failure."""
        raw = self._raw_observation(state)
        failure = self._failure(raw, state)
        if failure is not None:
            return self._fail(failure)
        self.meter.advance(state)
        contacts = self.robot.contacts(self._object)
        obs = self._observation(state, raw)
        info = self._info(state, contacts, action, clipped, obs)
        self._last = (obs, info)
        if self.render_mode == "human":
            self._pacer.wait()
        return obs, float(sum(info["reward_terms"].values())), False, False, info

    def _fail(self, reason: str):
        obs, info = copy.deepcopy(self._last)
        info["physics_failure"], info["physics_failure_reason"] = True, reason
        self._failed = True
        self._last_failure = (obs, info, float(sum(info["reward_terms"].values())))
        return copy.deepcopy(obs), self._last_failure[2], True, False, copy.deepcopy(info)

    # ------------------------------------------------------------------ read-out
    def _failure(self, raw: np.ndarray, state: RobotState) -> str | None:
        """Why the world is no longer valid (the watchdog, the robot's, the task's), or None."""
        return state_failure(raw) or self.robot.failure(state) or self.task.failure()

    def _raw_observation(self, state: RobotState) -> np.ndarray:
        """The ``observation`` vector before noise and clipping (float64)."""
        parts = self.robot.observe(state)
        if self.task.has_object:
            parts.append(self.task.observe(state))
        return np.concatenate(parts)

    def _observation(self, state: RobotState, raw: np.ndarray) -> dict[str, np.ndarray]:
        obs = self.noise(raw, self.np_random).astype(np.float32)
        np.maximum(obs, self._obs_low, out=obs)
        np.minimum(obs, self._obs_high, out=obs)
        achieved = self.task.achieved_goal(state).astype(np.float32)
        np.maximum(achieved, self._goal_low, out=achieved)
        np.minimum(achieved, self._goal_high, out=achieved)
        return {"observation": obs, "achieved_goal": achieved, "desired_goal": self._desired.copy()}

    def _info(self, state, contacts, action: list[float], clipped: bool,
              obs: dict[str, np.ndarray]) -> dict[str, Any]:
        info: dict[str, Any] = {
            **self.meter.info(),
            "action_cost": sum(map(mul, action, action)) / len(action),
            "action_clipped": clipped,
            "collision": float(contacts.collision),
            "physics_failure": False,
            "physics_failure_reason": "",
            "scenario": self._episode.scenario,
        }
        if self.disturbances:
            info["disturbances"] = [dict(e) for e in self.disturbances.events]
        info.update(self.task.measure(state, contacts))
        for term in self.reward.terms:
            measured = term.measure(state, info)
            if measured:
                info.update(measured)
        values, evaluation = self.reward.terms_and_evaluation(obs["achieved_goal"],
                                                              obs["desired_goal"], info)
        for key, value in evaluation.items():
            if key == "success":
                info["is_success"] = bool(value)
            else:
                info[key] = float(value)
        info["reward_terms"] = {name: float(v) for name, v in values.items()}
        return info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Mapping[str, Any] | Sequence[Mapping[str, Any]] | np.ndarray
                       ) -> np.ndarray | float:
        """The reward of ``step`` for goals of shape ``(goal_size,)`` or ``(batch, goal_size)``
        and one ``step`` info dict or a sequence of them (as ``HerReplayBuffer`` passes): a
        float for one pair, an array ``(batch,)`` for a batch
        (:class:`~purl_gym.envs.reward.GoalReward`)."""
        return self.reward(achieved_goal, desired_goal, info)

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """An RGB frame ``(render_height, render_width, 3)`` uint8 in ``rgb_array`` mode;
        ``None`` in ``human`` mode (the GUI shows the world) or without a render mode."""
        if self.sim is None:
            raise RuntimeError("the environment is closed")
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; make the env with "
                            "render_mode='rgb_array'")
            return None
        cam = self.camera
        if self._last is not None:
            cam = self.camera_rig.aim(self._last[0]["observation"][:2],
                                      self._episode.platform_pose[:2], self.task.desired_goal()[:2])
        if self.render_mode == "human":
            self.sim.point_gui_camera(cam)
            return None
        return self.sim.render(cam)

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        """Disconnect the PyBullet client (safe to call more than once)."""
        if self.sim is not None:
            self.sim.close()
            self.sim = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def __getstate__(self) -> dict[str, Any]:
        return snapshot(self)  # a copy rebuilds the world and replays the episode

    def __setstate__(self, state: dict[str, Any]) -> None:
        restore(self, state, PurlEnv.__init__)
