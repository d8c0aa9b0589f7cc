"""The PURL-II environment: one junction of a simulation, the robot and a task.

``step`` is the template of Gymnasium-Robotics' ``robot_env``: set the action
(:class:`~purl_gym.robots.purl2.Purl2Robot`), simulate, let the task read its bodies
(:meth:`~purl_gym.tasks.base.Task.update`), observe, and evaluate success once
(:meth:`~purl_gym.tasks.base.Task.evaluate`), which ``info``, every reward term and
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
from gymnasium import spaces

from purl_gym.envs.disturbances import Disturbances, apply_event
from purl_gym.envs.meter import EpisodeMeter
from purl_gym.envs.randomisation import DynamicsRandomisation, ObservationNoise
from purl_gym.envs.rendering import CameraRig, RealTimePacer
from purl_gym.envs.replay import restore, snapshot
from purl_gym.envs.reward import GoalReward
from purl_gym.envs.spaces import goal_bounds, observation_bounds, observation_slices, observation_space
from purl_gym.envs.watchdog import robot_failure
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.rewards import RewardTerm
from purl_gym.robots.actions import Command
from purl_gym.robots.observation import robot_observation
from purl_gym.robots.purl2 import BASE_MODELS, WHEEL_CONTROLS, Purl2Robot
from purl_gym.robots.state import RobotState
from purl_gym.scenarios import get_scenario
from purl_gym.sim import Simulation
from purl_gym.tasks import TASKS
from purl_gym.tasks.base import Episode

__all__ = ["OPTIONS", "REWARD_TYPES", "PurlEnv"]

REWARD_TYPES = ("sparse", "dense")
OPTIONS = ("scenario",)
_START_ARM = np.radians([0.0, 60.0, 120.0, 30.0, 0.0])  # the saved start state's arm


def _geometry(geometry: Any) -> RobotParameters:
    """The robot parameters ``geometry`` names, or ``ValueError`` naming the argument."""
    try:
        return get_parameters(geometry)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"geometry: {exc}") from None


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
    """PURL-II with one of the tasks ``reach``, ``carry``, ``pick_and_place``, ``navigate``.

    The registered ids fix the task; their classes (:mod:`purl_gym.envs.purl`) document the
    spaces, rewards, episode end and every keyword argument. All random draws (starts,
    goals, domain randomisation, noise) come from ``np_random``, seeded by
    ``reset(seed=...)``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 25}

    def __init__(
        self,
        task: str = "reach",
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
        disturbances: Sequence[str] = (),
    ) -> None:
        self._init_kwargs = {k: copy.deepcopy(v) for k, v in locals().items()
                             if k not in ("self", "__class__")}
        if task not in TASKS:
            raise ValueError(f"task must be one of {tuple(TASKS)}, got {task!r}")
        self.params: RobotParameters = _geometry(geometry)
        """The nominal robot parameters (geometry, limits) that policies may use."""
        for name, value, allowed in (("base_model", base_model, BASE_MODELS),
                                     ("wheel_control", wheel_control, WHEEL_CONTROLS),
                                     ("reward_type", reward_type, REWARD_TYPES)):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
        self.task_name, self.reward_type, self.render_mode = task, reward_type, render_mode
        self.base_model, self.wheel_control = base_model, wheel_control
        self.task = TASKS[task](self.params)
        self.disturbances = Disturbances(disturbances, task)
        self.randomisation = DynamicsRandomisation(friction_range, mass_scale_range,
                                                   wheel_radius_error)
        self.noise = ObservationNoise(observation_noise, observation_slices(task))
        self.reward = GoalReward(self.task, reward_terms if reward_terms is not None else
                                 self.task.dense_terms if reward_type == "dense"
                                 else self.task.sparse_terms)
        self.reward_terms: list[RewardTerm] = self.reward.terms
        self.camera_rig = CameraRig(camera, render_width, render_height)
        self.observation_space = observation_space(self.task)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(9,), dtype=np.float32)
        self._obs_low, self._obs_high = observation_bounds(task)
        self._goal_low, self._goal_high = goal_bounds(self.task)
        self.meter = EpisodeMeter()
        self.control_type = control_type
        self.sim: Simulation | None = None
        self.robot: Purl2Robot | None = None
        self._world_factor: float | None = None  # wheel-radius factor the world was built with
        self._episode: Episode | None = None
        self._draws, self._actions, self._rng_after_draws, self._last = {}, [], None, None
        self._build_world(1.0)
        self._pacer = RealTimePacer(self.control_dt)
        self.actions = self.robot.actions
        """The action mapping (:class:`~purl_gym.robots.actions.ActionMapping`)."""
        self.action_scale, self.action_fields = self.actions.action_scale, self.actions.action_fields

    @property
    def control_dt(self) -> float:
        """Duration of one ``step`` (s): 10 sub-steps of 4 ms."""
        return self.sim.timestep * self.sim.substeps

    @property
    def camera(self):
        """The :class:`~purl_gym.sim.Camera` of ``rgb_array`` frames."""
        return self.camera_rig.camera

    def _build_world(self, radius_factor: float) -> None:
        """(Re)create the PyBullet world: simulation, robot, task bodies, the saved start state."""
        if self.sim is not None:
            self.sim.close()
        self.sim = Simulation(render_mode=self.render_mode)
        physical = None
        if radius_factor != 1.0 and self.base_model == "wheels":
            physical = self.params.replace(wheel_radius=self.params.wheel_radius * radius_factor,
                                           name=f"{self.params.name}-wheel-{radius_factor:.6f}")
        self.robot = Purl2Robot(self.sim, self.params, self.base_model, self.wheel_control,
                                physical_params=physical, control_type=self.control_type)
        self.task.build(self.sim, self.robot.tool_pose)
        # The saved start state has the robot standing legally at the origin (nothing in the
        # floor), so the contacts restored with it are harmless.
        self.robot.reset((0.0, 0.0, self.params.lift_range[0], 0.0),
                         np.clip(_START_ARM, *self.params.arm_limits), 0.0)
        self._world_factor = radius_factor if self.base_model == "wheels" else 1.0
        obj = self._object = self.task.object if self.task.has_object else None
        bodies = [self.robot.body] if obj is None else [self.robot.body, obj]
        self.randomisation.record_nominal(self.sim, bodies, [self.sim.plane, *self.task.tables], obj)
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
        if self._failed or (factor if self.base_model == "wheels" else 1.0) != self._world_factor:
            self._build_world(factor)
        self._radius_factor = factor
        self.sim.restore_state(self._initial_state)
        self.randomisation.apply(self.sim, draws)
        robot = self.robot
        robot.reset(episode.platform_pose, episode.arm_position, episode.gripper_opening)
        self.task.start(episode)
        for _ in range(self.task.settle_steps(episode)):  # hold still, the gripper closing
            robot.apply_command(0.0, 0.0, 0.0, np.zeros(5), 0.0)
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
        self._last = (obs, self._info(state, contacts, [0.0] * 9, False, obs))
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
        a, clipped = self.actions.validate(action)
        if self._failed:  # the world is invalid until reset: repeat the terminal transition
            obs, info, reward = self._last_failure
            return copy.deepcopy(obs), reward, True, False, copy.deepcopy(info)
        self._actions.append(np.array(action, dtype=float))
        if self.disturbances:  # the events due at this step, before its action
            for event in self.disturbances.due(len(self._actions) - 1):
                self.disturbances.events.append(apply_event(self, event))
        nu, omega, lift, arm, grip = self.actions.command_values(a)
        if self._radius_factor != 1.0 and self.base_model == "kinematic":  # odometry error
            nu, omega = nu * self._radius_factor, omega * self._radius_factor
        robot = self.robot
        robot.apply_command(nu, omega, lift, arm, grip)
        robot.step()
        state = robot.state()
        self.task.update()
        raw = self._raw_observation(state)
        failure = self._failure(raw, state)
        if failure is not None:
            return self._fail(failure)
        self.meter.advance(state)
        contacts = robot.contacts(self._object)
        obs = self._observation(state, raw)
        info = self._info(state, contacts, a, clipped, obs)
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
        """Why the world is no longer valid (the robot's watchdog, then the task's), or None."""
        return robot_failure(raw, state, self.base_model == "wheels") or self.task.failure()

    def _raw_observation(self, state: RobotState) -> np.ndarray:
        """The ``observation`` vector before noise and clipping (float64)."""
        parts = robot_observation(state)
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
            "action_cost": sum(map(mul, action, action)) / 9.0,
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
            self.robot = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    def __getstate__(self) -> dict[str, Any]:
        return snapshot(self)  # a copy rebuilds the world and replays the episode

    def __setstate__(self, state: dict[str, Any]) -> None:
        restore(self, state, PurlEnv.__init__)
