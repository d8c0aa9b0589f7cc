"""Gymnasium environments of PURL-II: one :class:`PurlEnv` composing a simulation, the robot
and a task.

Layering (as in panda-gym): :class:`~purl_gym.sim.Simulation` (one PyBullet client) +
:class:`~purl_gym.robots.purl2.Purl2Robot` (loading, low-level control, state read-out) +
a :class:`~purl_gym.tasks.base.Task` (goal, object, tables, episode starts, success).
The four task environments :class:`PurlReachEnv`, :class:`PurlCarryEnv`,
:class:`PurlPickAndPlaceEnv` and :class:`PurlNavigateEnv` only fix the task; they are
registered as ``PurlReach-v0`` ... (and ``...Dense-v0``) when :mod:`purl_gym` is imported.

Semantics shared by every task
------------------------------
* Control at 25 Hz: one ``step`` is 10 PyBullet sub-steps of 4 ms (``control_dt = 0.04 s``).
* Actions are ``Box(-1, 1, (9,), float32)`` scaled to the physical limits
  (:data:`ACTION_FIELDS`, :meth:`PurlEnv.command_from_action`). Out-of-bound actions are
  clipped (``info["action_clipped"]`` says so); NaN or inf raises ``ValueError``.
* Observations are goal-conditioned dicts ``observation / achieved_goal / desired_goal`` of
  float32 with finite bounds. The layout of ``observation`` is public:
  :data:`OBSERVATION_FIELDS` and :func:`split_observation`. Values are clipped into the
  bounds (which only wide-open, physically meaningless states reach).
* ``terminated`` is true only on a physics failure (non-finite state, the object through the
  floor or out of the world, the robot tipped over or launched): ``info["physics_failure"]``
  is then true and ``info["physics_failure_reason"]`` names it; the returned observation is
  the last valid one, and further steps repeat that terminal transition until ``reset``.
  Success never terminates: benchmarks read success-once and success-at-end from
  ``info["is_success"]``. ``truncated`` comes from ``max_episode_steps`` (TimeLimit).
* ``info`` at every step (and after ``reset``): ``is_success``, ``distance``,
  ``platform_path_length``, ``joint_displacement_cost``, ``configuration_displacement``,
  ``action_cost``, ``action_clipped``, ``collision``, ``physics_failure``,
  ``physics_failure_reason``, ``scenario``, ``reward_terms`` (each term's weighted value),
  the raw measurements of the reward terms and the task's flags (see each task).
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Mapping, Sequence
from operator import mul, sub
from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
import pybullet as pb
from gymnasium import spaces

from purl_gym.kinematics import wrap_angle
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.rewards import RewardTerm, as_values, make_reward_terms
from purl_gym.robots.purl2 import BASE_MODELS, WHEEL_CONTROLS, Purl2Robot
from purl_gym.robots.state import RobotState
from purl_gym.scenarios import get_scenario
from purl_gym.sim import Camera, Simulation
from purl_gym.tasks.base import ContactSummary, Episode, Task
from purl_gym.tasks.carry import CarryTask
from purl_gym.tasks.navigate import NavigateTask
from purl_gym.tasks.pick_and_place import PickAndPlaceTask
from purl_gym.tasks.reach import ReachTask

__all__ = [
    "ACTION_FIELDS",
    "CONTROL_TYPES",
    "FIELD_DESCRIPTIONS",
    "OBSERVATION_FIELDS",
    "REWARD_TYPES",
    "ROBOT_OBSERVATION_FIELDS",
    "TASKS",
    "Command",
    "PurlCarryEnv",
    "PurlEnv",
    "PurlNavigateEnv",
    "PurlPickAndPlaceEnv",
    "PurlReachEnv",
    "observation_slices",
    "split_observation",
]

TASKS: dict[str, type[Task]] = {
    t.name: t for t in (ReachTask, CarryTask, PickAndPlaceTask, NavigateTask)
}
CONTROL_TYPES = ("joints", "twist")
REWARD_TYPES = ("sparse", "dense")
CAMERAS = ("fixed", "follow")
OPTIONS = ("scenario",)

ROBOT_OBSERVATION_FIELDS: dict[str, int] = {
    "platform_position": 2,
    "lift_height": 1,
    "heading_cos_sin": 2,
    "platform_velocity": 3,
    "wheel_rates": 2,
    "arm_position": 5,
    "arm_velocity": 5,
    "gripper_opening": 1,
    "gripper_velocity": 1,
    "ee_position": 3,
    "ee_velocity": 3,
}
"""The robot's observation fields, in order (name -> size); every task starts with these."""

OBSERVATION_FIELDS: dict[str, dict[str, int]] = {
    name: {**ROBOT_OBSERVATION_FIELDS, **task.object_fields} for name, task in TASKS.items()
}
"""Ordered layout of ``observation`` per task name (``reach``, ``carry``, ``pick_and_place``,
``navigate``): field name -> number of entries."""

FIELD_DESCRIPTIONS: dict[str, str] = {
    "platform_position": "x, y of the platform's yaw axis in the world (m)",
    "lift_height": "z, height of the platform frame {1} (top of the lift, arm base) (m)",
    "heading_cos_sin": "cos theta, sin theta of the platform heading",
    "platform_velocity": "nu forward speed (m/s), lift speed (m/s), omega yaw rate (rad/s)",
    "wheel_rates": "right, left wheel angular speed (rad/s)",
    "arm_position": "q1..q5: waist, shoulder, elbow flexion, wrist flexion, roll (rad)",
    "arm_velocity": "q1..q5 rates (rad/s)",
    "gripper_opening": "distance between the fingers (m), 0 closed .. 0.08 open",
    "gripper_velocity": "rate of the finger opening (m/s)",
    "ee_position": "tool point in the world (m)",
    "ee_velocity": "tool-point linear velocity in the world (m/s)",
    "object_position": "cube centre in the world (m)",
    "object_orientation": "cube quaternion (x, y, z, w), w >= 0",
    "object_linear_velocity": "cube linear velocity (m/s)",
    "object_angular_velocity": "cube angular velocity (rad/s)",
    "object_relative_position": "cube centre minus tool point (m)",
}

_FIELD_BOUNDS: dict[str, tuple[float, float]] = {
    "platform_position": (-50.0, 50.0),
    "lift_height": (-1.0, 3.0),
    "heading_cos_sin": (-1.0, 1.0),
    "platform_velocity": (-20.0, 20.0),
    "wheel_rates": (-100.0, 100.0),
    "arm_position": (-4.0, 4.0),
    "arm_velocity": (-50.0, 50.0),
    "gripper_opening": (-0.05, 0.2),
    "gripper_velocity": (-5.0, 5.0),
    "ee_position": (-50.0, 50.0),
    "ee_velocity": (-50.0, 50.0),
    "object_position": (-50.0, 50.0),
    "object_orientation": (-1.0, 1.0),
    "object_linear_velocity": (-50.0, 50.0),
    "object_angular_velocity": (-200.0, 200.0),
    "object_relative_position": (-100.0, 100.0),
}
_Z_BOUNDS = (-5.0, 10.0)  # heights in position fields
_TIPPED = math.cos(math.radians(45.0))  # chassis up-axis z below this: tipped over

ACTION_FIELDS: dict[str, tuple[str, ...]] = {
    "joints": ("wheel_right_rate", "wheel_left_rate", "lift_rate", "q1_rate", "q2_rate",
               "q3_rate", "q4_rate", "q5_rate", "gripper"),
    "twist": ("nu", "omega", "lift_rate", "q1_rate", "q2_rate", "q3_rate", "q4_rate",
              "q5_rate", "gripper"),
}
"""Meaning of each action entry per ``control_type``. Entry ``i`` in [-1, 1] scales
:attr:`PurlEnv.action_scale` ``[i]``; ``gripper`` maps -1..1 to an opening target 0..0.08 m."""


class Command(NamedTuple):
    """A physical command of PURL-II for one control step (SI units).

    ``nu`` forward speed (m/s), ``omega`` yaw rate (rad/s), ``lift_rate`` (m/s),
    ``arm_rates`` q1..q5 rates (rad/s, shape (5,)), ``gripper_opening`` target (m).
    """

    nu: float
    omega: float
    lift_rate: float
    arm_rates: np.ndarray
    gripper_opening: float


def observation_slices(task: str) -> dict[str, slice]:
    """Slices of each field in the ``observation`` vector of ``task``."""
    try:
        fields = OBSERVATION_FIELDS[task]
    except KeyError:
        raise ValueError(f"unknown task {task!r}; expected one of {tuple(OBSERVATION_FIELDS)}") from None
    out, start = {}, 0
    for name, size in fields.items():
        out[name] = slice(start, start + size)
        start += size
    return out


def split_observation(observation: np.ndarray | Mapping[str, np.ndarray], task: str
                      ) -> dict[str, np.ndarray]:
    """Split an ``observation`` vector (or the env's dict) into its named fields.

    Works on a batch too: fields are taken from the last axis.

    >>> fields = split_observation(obs, "carry")   # doctest: +SKIP
    >>> x, y = fields["platform_position"]; q = fields["arm_position"]
    """
    if isinstance(observation, Mapping):
        observation = observation["observation"]
    obs = np.asarray(observation)
    slices = observation_slices(task)
    size = sum(OBSERVATION_FIELDS[task].values())
    if obs.shape[-1] != size:
        raise ValueError(f"a {task} observation has {size} entries, got shape {obs.shape}")
    return {name: obs[..., s] for name, s in slices.items()}


def _bounds(fields: Mapping[str, int]) -> tuple[np.ndarray, np.ndarray]:
    low, high = [], []
    for name, size in fields.items():
        lo, hi = _FIELD_BOUNDS[name]
        lows, highs = [lo] * size, [hi] * size
        if name in ("ee_position", "object_position"):
            lows[2], highs[2] = _Z_BOUNDS
        low += lows
        high += highs
    return np.array(low, dtype=np.float32), np.array(high, dtype=np.float32)


def _check_range(name: str, value: Sequence[float] | None, positive: bool = True
                 ) -> tuple[float, float] | None:
    if value is None:
        return None
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be None or a (low, high) pair, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi and (lo > 0 or not positive)):
        raise ValueError(f"{name} must be a finite (low, high) pair with 0 < low <= high, got {value!r}")
    return lo, hi


class PurlEnv(gym.Env):
    """PURL-II mobile manipulator: one of the tasks ``reach``, ``carry``, ``pick_and_place``,
    ``navigate`` (the registered ids fix it; see the task classes for each task's details).

    Parameters
    ----------
    task
        Task name (:data:`TASKS`).
    geometry
        Robot parameter set: ``"purl2"`` (the physical robot, default) or ``"paper-sim"``
        (the paper's Figs. 10-12 arm, a2 = a3 = 1 m), or a
        :class:`~purl_gym.parameters.RobotParameters`.
    control_type
        ``"joints"`` (wheel rates, default) or ``"twist"`` (platform ``(nu, omega)``).
    base_model
        ``"kinematic"`` (default: the virtual planar joints follow the unicycle exactly, ideal
        rolling without slip, the model the paper's planner and controller assume, and about
        twice as fast to simulate) or ``"wheels"`` (the chassis rolls on its two wheels
        through contact and friction; slip can happen, as in the paper's experiments).
    wheel_control
        With ``base_model="wheels"``: ``"pid"`` (default; the paper's incremental PID, eqs.
        38-39, on motor torque at every 4 ms sub-step) or ``"motor"`` (PyBullet's velocity
        motors).
    reward_type
        ``"sparse"`` (default) or ``"dense"``; chooses the default ``reward_terms``.
    reward_terms
        Sequence of :class:`~purl_gym.rewards.RewardTerm` objects or ``(name, weight)`` pairs;
        the reward is their weighted sum. ``None``: the task's sparse or dense default.
    friction_range
        ``(low, high)``: at each reset, the lateral friction coefficient of the floor and
        tables, and separately that of the cube, are drawn uniformly from it. ``None``: off.
    mass_scale_range
        ``(low, high)``: at each reset, every robot link's mass and inertia and the cube's
        are multiplied by factors drawn independently from it. ``None``: off.
    wheel_radius_error
        ``e >= 0``: at each reset the simulated wheel radius is ``r (1 + u)``, ``u`` uniform
        in ``[-e, e]``, while the controllers and action scaling keep the nominal ``r``
        (odometry error). With the wheeled base the robot is rebuilt for it (about 20 ms per
        reset); with the kinematic base the realised twist is scaled by ``1 + u``. 0: off.
    observation_noise
        Standard deviation of Gaussian noise added to ``observation`` (not to the goals), in
        each field's units: a float for all fields or a mapping field name -> std. 0: off.
    render_mode
        ``None``, ``"rgb_array"`` (TinyRenderer, works headless) or ``"human"`` (PyBullet GUI;
        needs a display: a clear ``RuntimeError`` otherwise).
    render_width, render_height
        Frame size of ``rgb_array`` frames (pixels).
    camera
        ``"fixed"`` (default: frames the start and the goal of each episode), ``"follow"``
        (looks at the platform wherever it goes) or a dict of
        :class:`~purl_gym.sim.Camera` arguments (``distance``, ``yaw``, ``pitch``,
        ``target``, ``follow``, ``fov``).

    All random draws (starts, goals, domain randomisation, noise) come from the env's
    ``np_random``, seeded by ``reset(seed=...)``.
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
    ) -> None:
        self._init_kwargs = {k: copy.deepcopy(v) for k, v in locals().items()
                             if k not in ("self", "__class__")}
        if task not in TASKS:
            raise ValueError(f"task must be one of {tuple(TASKS)}, got {task!r}")
        self.params: RobotParameters = get_parameters(geometry)
        """The nominal robot parameters (geometry, limits) that policies may use."""
        for name, value, allowed in (("control_type", control_type, CONTROL_TYPES),
                                     ("base_model", base_model, BASE_MODELS),
                                     ("wheel_control", wheel_control, WHEEL_CONTROLS),
                                     ("reward_type", reward_type, REWARD_TYPES)):
            if value not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
        self.task_name = task
        self.control_type, self.base_model, self.wheel_control = control_type, base_model, wheel_control
        self.reward_type = reward_type
        self.render_mode = render_mode
        self.task: Task = TASKS[task](self.params)

        # --- domain randomisation
        self.friction_range = _check_range("friction_range", friction_range)
        self.mass_scale_range = _check_range("mass_scale_range", mass_scale_range)
        if not (isinstance(wheel_radius_error, int | float) and 0 <= wheel_radius_error < 0.5):
            raise ValueError(f"wheel_radius_error must be a number in [0, 0.5), got {wheel_radius_error!r}")
        self.wheel_radius_error = float(wheel_radius_error)
        self._fields = OBSERVATION_FIELDS[task]
        obs_size = sum(self._fields.values())
        self._noise = np.zeros(obs_size)
        if isinstance(observation_noise, Mapping):
            slices = observation_slices(task)
            for name, std in observation_noise.items():
                if name not in slices:
                    raise ValueError(f"observation_noise names unknown field {name!r}; "
                                     f"fields: {tuple(slices)}")
                self._noise[slices[name]] = float(std)
        else:
            self._noise[:] = float(observation_noise)
        if not np.all(np.isfinite(self._noise)) or np.any(self._noise < 0):
            raise ValueError(f"observation_noise must be finite and >= 0, got {observation_noise!r}")
        self._noisy = bool(np.any(self._noise > 0))

        # --- reward
        if reward_terms is None:
            reward_terms = self.task.dense_terms if reward_type == "dense" else self.task.sparse_terms
        self.reward_terms: list[RewardTerm] = make_reward_terms(list(reward_terms))
        self._term_names = []
        for term in self.reward_terms:
            name, k = term.name, 2
            while name in self._term_names:
                name, k = f"{term.name}#{k}", k + 1
            self._term_names.append(name)

        # --- rendering
        if not (isinstance(render_width, int) and isinstance(render_height, int)
                and render_width > 0 and render_height > 0):
            raise ValueError(f"render_width and render_height must be positive ints, got "
                             f"{render_width!r}, {render_height!r}")
        if isinstance(camera, Mapping):
            allowed = {"distance", "yaw", "pitch", "target", "follow", "fov"}
            unknown = set(camera) - allowed
            if unknown:
                raise ValueError(f"unknown camera arguments {sorted(unknown)}; allowed: {sorted(allowed)}")
            self._camera_mode = "custom"
            self.camera = Camera(**camera, width=render_width, height=render_height)
        elif camera in CAMERAS:
            self._camera_mode = camera
            self.camera = Camera(width=render_width, height=render_height, follow=camera == "follow")
        else:
            raise ValueError(f"camera must be one of {CAMERAS} or a dict of Camera arguments, got {camera!r}")

        # --- spaces
        low, high = _bounds(self._fields)
        self._obs_low, self._obs_high = low, high
        g = self.task.goal_size
        if self.task_name == "navigate":
            g_low = np.array([-50, -50, -1, -1], dtype=np.float32)
            g_high = np.array([50, 50, 1, 1], dtype=np.float32)
        else:
            g_low = np.array([-50, -50, _Z_BOUNDS[0]], dtype=np.float32)
            g_high = np.array([50, 50, _Z_BOUNDS[1]], dtype=np.float32)
        self._goal_low, self._goal_high = g_low[:g], g_high[:g]
        self.observation_space = spaces.Dict({
            "observation": spaces.Box(low, high, dtype=np.float32),
            "achieved_goal": spaces.Box(self._goal_low, self._goal_high, dtype=np.float32),
            "desired_goal": spaces.Box(self._goal_low, self._goal_high, dtype=np.float32),
        })
        self.action_space = spaces.Box(-1.0, 1.0, shape=(9,), dtype=np.float32)
        p = self.params
        omega_max = p.max_speed / p.half_track
        first = [p.wheel_rate_limit] * 2 if control_type == "joints" else [p.max_speed, omega_max]
        self.action_scale = np.array([*first, p.lift_speed_limit, *p.arm_velocity_limit,
                                      2 * p.finger_travel])
        """Physical value of action +1 per entry (:data:`ACTION_FIELDS`): rad/s or m/s; the
        gripper entry is the full opening (m), reached at +1 (-1: closed)."""
        self._scale = self.action_scale.tolist()
        self.action_fields = ACTION_FIELDS[control_type]

        self.sim: Simulation | None = None
        self.robot: Purl2Robot | None = None
        self._radius_factor = 1.0
        self._world_factor = None  # wheel-radius factor the current world was built with
        self._failed = False
        self._episode: Episode | None = None
        self._actions: list[np.ndarray] = []
        self._rng_after_draws: dict | None = None
        self._build_world(1.0)
        self._last = None

    # ------------------------------------------------------------------ world
    @property
    def control_dt(self) -> float:
        """Duration of one ``step`` (s): 10 sub-steps of 4 ms."""
        return self.sim.timestep * self.sim.substeps

    def _build_world(self, radius_factor: float) -> None:
        """(Re)create the PyBullet world: simulation, robot, task bodies, the saved start state."""
        if self.sim is not None:
            self.sim.close()
        self.sim = Simulation(render_mode=self.render_mode)
        physical = None
        if radius_factor != 1.0 and self.base_model == "wheels":
            physical = self.params.replace(
                wheel_radius=self.params.wheel_radius * radius_factor,
                name=f"{self.params.name}-wheel-{radius_factor:.6f}")
        self.robot = Purl2Robot(self.sim, self.params, self.base_model, self.wheel_control,
                                physical_params=physical)
        self.task.build(self.sim, self.robot)
        # The saved start state has the robot standing legally at the origin (nothing in the
        # floor), so the contacts restored with it are harmless.
        lo, hi = self.params.arm_limits
        self.robot.reset((0.0, 0.0, self.params.lift_range[0], 0.0),
                         np.clip(np.radians([0.0, 60.0, 120.0, 30.0, 0.0]), lo, hi), 0.0)
        self._world_factor = radius_factor if self.base_model == "wheels" else 1.0
        cid = self.sim.client
        # Bodies and links whose dynamics domain randomisation changes, with their nominal values.
        self._dynamics: list[tuple[int, int, float, tuple]] = []
        bodies = [self.robot.body] + ([self.task.object] if self.task.has_object else [])
        for body in bodies:
            for link in range(-1, pb.getNumJoints(body, physicsClientId=cid)):
                info = pb.getDynamicsInfo(body, link, physicsClientId=cid)
                if info[0] > 0.02:  # skip the virtual planar links and the tool frame
                    self._dynamics.append((body, link, info[0], info[2]))
        self._frictions = [(b, pb.getDynamicsInfo(b, -1, physicsClientId=cid)[1])
                           for b in (self.sim.plane, *self.task.tables)]
        self._initial_state = self.sim.save_state()
        self._failed = False

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode: a random one from the seeded RNG, or a paper scenario.

        ``options={"scenario": name}`` with ``name`` in ``fig10``, ``fig11``, ``fig12`` (Reach,
        ``geometry="paper-sim"``) or ``exp1``, ``exp2`` (Carry, ``geometry="purl2"``) sets the
        start and goal exactly as :mod:`purl_gym.scenarios` gives them. Unknown options, unknown
        scenario names, or a scenario of another task or geometry raise ``ValueError``.
        """
        super().reset(seed=seed)
        if self.sim is None:
            raise RuntimeError("the environment is closed")
        options = dict(options or {})
        unknown = set(options) - set(OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}; supported: {list(OPTIONS)}")
        name = options.get("scenario")
        if name is not None:
            episode = self._scenario_episode(name)
        else:
            episode = self.task.sample_episode(self.np_random)
        draws = self._draw_randomisation()
        self._rng_after_draws = copy.deepcopy(self.np_random.bit_generator.state)
        self._start(episode, draws)
        return self._first_observation()

    def _scenario_episode(self, name: str) -> Episode:
        scenario = get_scenario(name)  # ValueError on an unknown name
        if scenario.task != self.task.scenario_task:
            raise ValueError(f"scenario {name!r} is a {scenario.task!r} scenario; the "
                             f"{self.task_name!r} task cannot run it")
        if scenario.geometry != self.params.name:
            raise ValueError(f"scenario {name!r} uses the {scenario.geometry!r} geometry but this "
                             f"env was made with {self.params.name!r}; make the env with "
                             f"geometry={scenario.geometry!r}")
        return self.task.scenario_episode(scenario)

    def _draw_randomisation(self) -> dict[str, Any]:
        rng, draws = self.np_random, {}
        if self.friction_range is not None:
            draws["ground_friction"] = float(rng.uniform(*self.friction_range))
            draws["object_friction"] = float(rng.uniform(*self.friction_range))
        if self.mass_scale_range is not None:
            draws["mass_scales"] = rng.uniform(*self.mass_scale_range, size=len(self._dynamics))
        if self.wheel_radius_error > 0:
            draws["wheel_radius_factor"] = 1.0 + float(rng.uniform(-self.wheel_radius_error,
                                                                   self.wheel_radius_error))
        return draws

    def _start(self, episode: Episode, draws: dict[str, Any]) -> None:
        """Put the world in the episode's start state (no random draws here)."""
        factor = draws.get("wheel_radius_factor", 1.0)
        wanted_world = factor if self.base_model == "wheels" else 1.0
        if self._failed or wanted_world != self._world_factor:
            self._build_world(factor)
        self._radius_factor = factor
        self.sim.restore_state(self._initial_state)
        self._apply_dynamics(draws)
        self.robot.reset(episode.platform_pose, episode.arm_position, episode.gripper_opening)
        self.task.start(episode)
        # Contacts of the start state itself (for info["collision"] at reset).
        pb.performCollisionDetection(physicsClientId=self.sim.client)
        self._episode, self._draws = episode, draws
        self._actions = []
        self._failed = False
        self._steps = 0
        self._path_length = 0.0
        self._joint_cost = 0.0
        self._camera_framed = False

    def _apply_dynamics(self, draws: dict[str, Any]) -> None:
        if not (self.friction_range or self.mass_scale_range):
            return
        cid = self.sim.client
        if self.mass_scale_range is not None:
            for (body, link, mass, inertia), k in zip(self._dynamics, draws["mass_scales"], strict=True):
                pb.changeDynamics(body, link, mass=mass * k,
                                  localInertiaDiagonal=[v * k for v in inertia], physicsClientId=cid)
        if self.friction_range is not None:
            for body, _ in self._frictions:
                pb.changeDynamics(body, -1, lateralFriction=draws["ground_friction"], physicsClientId=cid)
            if self.task.has_object:
                pb.changeDynamics(self.task.object, -1, lateralFriction=draws["object_friction"],
                                  physicsClientId=cid)

    def _first_observation(self):
        state = self.robot.state()
        q = self._configuration(state)
        self._q_prev, self._q0, self._heading = q, list(q), q[3]
        contacts = self._contacts()
        raw = self._raw_observation(state)
        failure = self._physics_failure(raw)
        if failure is not None:  # a start state that is already broken cannot be used
            raise RuntimeError(f"physics failure at reset ({failure})")
        self._desired = np.clip(self.task.desired_goal(), self._goal_low,
                                self._goal_high).astype(np.float32)
        obs = self._observation(state, raw)
        info = self._info(state, contacts, [0.0] * 9, False, obs)
        self._last = (obs, info)
        return copy.deepcopy(obs), copy.deepcopy(info)

    # ------------------------------------------------------------------ actions
    def _validate_action(self, action) -> tuple[list[float], bool]:
        """The action as 9 floats clipped to [-1, 1], and whether clipping changed it."""
        if isinstance(action, np.ndarray) and action.shape == (9,) and action.dtype.kind == "f":
            values = action.tolist()
        else:
            a = np.asarray(action, dtype=float)
            if a.shape != (9,):
                raise ValueError(f"action must have shape (9,), got {a.shape}")
            values = a.tolist()
        isfinite = math.isfinite
        if not all(isfinite(v) for v in values):
            raise ValueError(f"action must be finite (no NaN or inf), got {values}")
        clipped = False
        for i, v in enumerate(values):
            if v > 1.0 or v < -1.0:
                values[i] = 1.0 if v > 1.0 else -1.0
                clipped = True
        return values, clipped

    def command_from_action(self, action: np.ndarray) -> Command:
        """The physical command an action produces in ``step`` (after clipping to [-1, 1]).

        ``joints``: wheel rates ``a[0:2] * wheel_rate_limit`` give ``(nu, omega)`` by eq. (26).
        ``twist``: ``nu = a[0] * max_speed``, ``omega = a[1] * max_speed / half_track``; when
        that needs a wheel faster than its limit, ``(nu, omega)`` are scaled down together
        (the path curvature is kept). Lift and arm rates: ``a * limit``; gripper opening
        target ``(a[8] + 1) * finger_travel``.
        """
        a, _ = self._validate_action(action)
        nu, omega, lift, arm, grip = self._command_values(a)
        return Command(nu, omega, lift, np.array(arm), grip)

    def _command_values(self, a: list[float]) -> tuple[float, float, float, list[float], float]:
        """:meth:`command_from_action` on a clipped action as plain floats (the step's path)."""
        p, s = self.params, self._scale
        if self.control_type == "joints":
            qr, ql = a[0] * s[0], a[1] * s[1]
            nu = p.wheel_radius * (qr + ql) / 2  # eq. (26a)
            omega = p.wheel_radius * (qr - ql) / (2 * p.half_track)  # eq. (26b)
        else:
            nu, omega = self._saturate(a[0] * s[0], a[1] * s[1])
        arm = [a[3] * s[3], a[4] * s[4], a[5] * s[5], a[6] * s[6], a[7] * s[7]]
        return nu, omega, a[2] * s[2], arm, (a[8] + 1.0) * p.finger_travel

    def _saturate(self, nu: float, omega: float) -> tuple[float, float]:
        p = self.params
        fastest = max(abs(nu + omega * p.half_track), abs(nu - omega * p.half_track)) / p.wheel_radius
        if fastest > p.wheel_rate_limit:
            k = p.wheel_rate_limit / fastest
            return nu * k, omega * k
        return nu, omega

    def action_from_command(self, nu: float, omega: float, lift_rate: float = 0.0,
                            arm_rates: Sequence[float] = (0.0,) * 5,
                            gripper_opening: float | None = None) -> np.ndarray:
        """The action that commands the physical ``(nu, omega, lift_rate, arm_rates, opening)``.

        The inverse of :meth:`command_from_action` within the limits: a platform twist that
        needs a wheel beyond its rate limit is scaled down with its curvature kept, every other
        entry is clipped to [-1, 1]. ``gripper_opening=None`` keeps the gripper closed (-1).
        Returns a float32 action of shape (9,).
        """
        p, s = self.params, self.action_scale
        nu, omega = self._saturate(float(nu), float(omega))
        if self.control_type == "joints":
            first = [(nu + omega * p.half_track) / p.wheel_radius / s[0],  # eq. (27c, d)
                     (nu - omega * p.half_track) / p.wheel_radius / s[1]]
        else:
            first = [nu / s[0], omega / s[1]]
        arm = np.asarray(arm_rates, dtype=float)
        if arm.shape != (5,):
            raise ValueError(f"arm_rates must have 5 entries, got shape {arm.shape}")
        grip = -1.0 if gripper_opening is None else gripper_opening / p.finger_travel - 1.0
        a = np.array([*first, lift_rate / s[2], *(arm / s[3:8]), grip])
        if not np.all(np.isfinite(a)):
            raise ValueError(f"command must be finite, got {a}")
        return np.clip(a, -1.0, 1.0).astype(np.float32)

    # ------------------------------------------------------------------ step
    def step(self, action):
        """Apply one action for ``control_dt`` and return ``(obs, reward, terminated, truncated, info)``.

        Raises ``ValueError`` for an action of the wrong shape or with NaN/inf entries;
        out-of-bound entries are clipped to [-1, 1] (``info["action_clipped"]``).
        """
        if self.sim is None:
            raise RuntimeError("the environment is closed")
        if self._last is None:
            raise RuntimeError("call reset() before step()")
        a, clipped = self._validate_action(action)
        if self._failed:  # the world is invalid until reset: repeat the terminal transition
            obs, info, reward = self._last_failure
            return copy.deepcopy(obs), reward, True, False, copy.deepcopy(info)
        self._actions.append(np.array(action, dtype=float))
        nu, omega, lift, arm, grip = self._command_values(a)
        if self._radius_factor != 1.0 and self.base_model == "kinematic":
            nu, omega = nu * self._radius_factor, omega * self._radius_factor
        robot = self.robot
        robot.apply_command(nu, omega, lift, arm, grip)
        robot.step()
        self._steps += 1
        state = robot.state()
        if self.task.has_object:
            self.task.read_object()
        raw = self._raw_observation(state)
        failure = self._physics_failure(raw)
        if failure is not None:
            return self._fail(failure)
        self._accumulate(state)
        contacts = self._contacts()
        obs = self._observation(state, raw)
        info = self._info(state, contacts, a, clipped, obs)
        reward = float(sum(info["reward_terms"].values()))
        self._last = (obs, info)
        if self.render_mode == "human":
            self._pace()
        return obs, reward, False, False, info

    def _fail(self, reason: str):
        obs, info = copy.deepcopy(self._last)
        info["physics_failure"] = True
        info["physics_failure_reason"] = reason
        reward = float(sum(info["reward_terms"].values()))
        self._failed = True
        self._last_failure = (obs, info, reward)
        return copy.deepcopy(obs), reward, True, False, copy.deepcopy(info)

    def _pace(self) -> None:
        now = time.perf_counter()
        wait = getattr(self, "_next_frame", now) - now
        if wait > 0:
            time.sleep(wait)
        self._next_frame = max(now, getattr(self, "_next_frame", now)) + self.control_dt

    # ------------------------------------------------------------------ read-out
    @staticmethod
    def _configuration(state: RobotState) -> list[float]:
        """The paper's configuration ``q = (x, y, z, theta, q1..q5)`` (eq. 19)."""
        return state.platform_pose.tolist() + state.arm_position.tolist()

    def _accumulate(self, state: RobotState) -> None:
        # map() over the lists: the same float operations in the same order as a comprehension,
        # at a third of its cost (this runs every step).
        q = self._configuration(state)
        dq = list(map(sub, q, self._q_prev))
        dq[3] = wrap_angle(dq[3])  # heading increment
        self._heading += dq[3]
        self._path_length += math.hypot(dq[0], dq[1])
        self._joint_cost += sum(map(mul, dq, dq))
        self._q_prev = q

    def _contacts(self) -> ContactSummary:
        robot, plane = self.robot, self.sim.plane
        obj = self.task.object if self.task.has_object else -2
        ground, collision, links = robot.ground_links, False, set()
        for c in pb.getContactPoints(bodyA=robot.body, physicsClientId=self.sim.client):
            other, link = c[2], c[3]
            if other == obj:
                links.add(link)
            elif other != robot.body and not (other == plane and link in ground):
                collision = True
        return ContactSummary(collision, frozenset(links))

    def _raw_observation(self, state: RobotState) -> np.ndarray:
        """The ``observation`` vector before noise and clipping (float64)."""
        theta = state.platform_pose[3]
        parts = [state.platform_pose[:3], (math.cos(theta), math.sin(theta)),
                 state.platform_velocity, state.wheel_rates, state.arm_position, state.arm_velocity,
                 (state.gripper_opening, self.robot.gripper_velocity), state.ee_position,
                 state.ee_velocity]
        if self.task.has_object:
            parts.append(self.task.observe(state))
        return np.concatenate(parts)

    def _physics_failure(self, raw: np.ndarray) -> str | None:
        """Why the world is no longer valid, or ``None``. ``raw`` holds every robot (and cube)
        state value, so one pass checks them all."""
        square = float(raw @ raw)  # NaN or inf in any entry, or a huge one, shows here
        if not math.isfinite(square) or square > 1e6:
            if not np.all(np.isfinite(raw)):
                return "state_not_finite"
            if np.max(np.abs(raw)) > 1e3:
                return "state_exploded"
        if self.base_model == "wheels":
            robot = self.robot
            if robot.base_height < -0.05:
                return "robot_below_floor"
            if robot.base_height > 0.5:
                return "robot_left_floor"
            if robot.base_up < _TIPPED:
                return "robot_tipped_over"
        return self.task.failure()

    def _observation(self, state: RobotState, raw: np.ndarray) -> dict[str, np.ndarray]:
        if self._noisy:
            raw = raw + self.np_random.normal(0.0, 1.0, raw.shape) * self._noise
        obs = raw.astype(np.float32)
        np.maximum(obs, self._obs_low, out=obs)
        np.minimum(obs, self._obs_high, out=obs)
        achieved = self.task.achieved_goal(state).astype(np.float32)
        np.maximum(achieved, self._goal_low, out=achieved)
        np.minimum(achieved, self._goal_high, out=achieved)
        return {"observation": obs, "achieved_goal": achieved, "desired_goal": self._desired.copy()}

    def _info(self, state: RobotState, contacts: ContactSummary, action: list[float],
              clipped: bool, obs: dict[str, np.ndarray]) -> dict[str, Any]:
        q, q0 = self._q_prev, self._q0
        dq0 = list(map(sub, q, q0))
        dq0[3] = self._heading - q0[3]
        info: dict[str, Any] = {
            "platform_path_length": self._path_length,
            "joint_displacement_cost": self._joint_cost,
            "configuration_displacement": sum(map(mul, dq0, dq0)),
            "action_cost": sum(map(mul, action, action)) / 9.0,
            "action_clipped": clipped,
            "collision": float(contacts.collision),
            "physics_failure": False,
            "physics_failure_reason": "",
            "scenario": self._episode.scenario,
        }
        info.update(self.task.measure(state, contacts))
        for term in self.reward_terms:
            measured = term.measure(state, info)
            if measured:
                info.update(measured)
        values, evaluation = self._terms(obs["achieved_goal"], obs["desired_goal"], info)
        for key, value in evaluation.items():
            if key == "success":
                info["is_success"] = bool(value)
            else:
                info[key] = float(value)
        info["reward_terms"] = {name: float(v) for name, v in values.items()}
        return info

    # ------------------------------------------------------------------ reward
    def _terms(self, achieved_goal, desired_goal, info) -> tuple[dict[str, np.ndarray | float], dict]:
        evaluation = self.task.evaluate(achieved_goal, desired_goal, info)
        values = {name: term.weight * as_values(term.reward(achieved_goal, desired_goal, info,
                                                            evaluation))
                  for name, term in zip(self._term_names, self.reward_terms, strict=True)}
        return values, evaluation

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                       info: Mapping[str, Any] | Sequence[Mapping[str, Any]] | np.ndarray
                       ) -> np.ndarray | float:
        """The reward of ``step`` for any (batch of) goals, vectorised.

        ``achieved_goal`` and ``desired_goal`` have shape ``(goal_size,)`` or
        ``(batch, goal_size)``; ``info`` is one ``step`` info dict or a sequence / object array
        of them (as stable-baselines3's ``HerReplayBuffer`` passes). Returns a float for one
        pair, an array of shape ``(batch,)`` for a batch. Success comes from the task's
        ``evaluate``, which reads the goal-independent flags (e.g. Carry's ``object_released``)
        from ``info``.
        """
        try:
            values, _ = self._terms(achieved_goal, desired_goal, info)
        except KeyError as exc:
            raise KeyError(f"{exc.args[0]}. compute_reward needs the info dicts that step() returned "
                           "(with stable-baselines3's HerReplayBuffer pass "
                           "replay_buffer_kwargs={'copy_info_dict': True})") from None
        total = sum(values.values())
        total = np.asarray(total, dtype=float)
        return float(total) if total.ndim == 0 else total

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
        self._update_camera()
        if self.render_mode == "human":
            cam = self.camera
            pb.resetDebugVisualizerCamera(cam.distance, cam.yaw, cam.pitch, cam.target.tolist(),
                                          physicsClientId=self.sim.client)
            return None
        return self.sim.render(self.camera)

    def _update_camera(self) -> None:
        if self._last is None:
            return
        cam = self.camera
        obs = self._last[0]["observation"]
        platform = np.array([obs[0], obs[1], 0.6])
        if cam.follow:
            cam.target = platform
            if self._camera_mode == "follow":
                cam.distance, cam.pitch = 2.6, -25.0
        elif self._camera_mode == "fixed" and not self._camera_framed:
            start = np.asarray(self._episode.platform_pose[:2], dtype=float)
            goal = np.asarray(self.task.desired_goal()[:2], dtype=float)
            cam.target = np.array([*(start + goal) / 2, 0.5])
            cam.distance = 2.2 + 0.9 * float(np.linalg.norm(goal - start))
            self._camera_framed = True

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

    # Pickling and deepcopy: the PyBullet world cannot be copied, so a copy rebuilds it and
    # replays the episode so far (start state + actions; the simulation is deterministic, so
    # the copy is in the same state, bit for bit).
    def __getstate__(self) -> dict[str, Any]:
        rng = self._np_random
        return {
            "kwargs": self._init_kwargs,
            "rng_state": None if rng is None else rng.bit_generator.state,
            "rng_seed": self._np_random_seed,
            "episode": self._episode,
            "draws": getattr(self, "_draws", None),
            "rng_after_draws": self._rng_after_draws,
            "actions": list(self._actions),
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        PurlEnv.__init__(self, **state["kwargs"])
        if state["episode"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng_after_draws"]
            self._rng_after_draws = copy.deepcopy(state["rng_after_draws"])
            self._start(state["episode"], state["draws"])
            self._first_observation()
            for action in state["actions"]:
                self.step(action)
        if state["rng_state"] is not None:
            self._np_random = np.random.Generator(np.random.PCG64())
            self._np_random.bit_generator.state = state["rng_state"]
        self._np_random_seed = state["rng_seed"]


# ---------------------------------------------------------------------- the four tasks
_COMMON_DOC = """
    **Action space** ``Box(-1, 1, (9,), float32)``, scaled to the physical limits of the
    geometry (:attr:`PurlEnv.action_scale`; ``purl2`` values):

    ====  ===========================================  ==========================================
    i     ``control_type="joints"`` (default)           ``control_type="twist"``
    ====  ===========================================  ==========================================
    0     right wheel rate, +-12 rad/s                  forward speed nu, +-0.9 m/s
    1     left wheel rate, +-12 rad/s                   yaw rate omega, +-4 rad/s (*)
    2     lift speed, +-0.25 m/s                        same
    3-7   q1..q5 rates, +-(1.5, 1.5, 1.5, 2, 2) rad/s   same
    8     gripper opening target, -1 closed .. +1 0.08 m open                 same
    ====  ===========================================  ==========================================

    (*) a twist that needs a wheel beyond 12 rad/s is scaled down, curvature kept. Entries
    outside [-1, 1] are clipped; NaN or inf raises ``ValueError``. Wheel-rate targets are
    tracked by the paper's incremental PID on motor torque (``wheel_control="pid"``) or by
    PyBullet's velocity motors (``"motor"``) with the wheeled base; lift and arm rates are
    integrated into joint-limited position targets. Convert physical commands with
    :meth:`PurlEnv.action_from_command` / :meth:`PurlEnv.command_from_action`.

    **Observation space** ``Dict(observation, achieved_goal, desired_goal)``, float32, finite
    bounds. ``observation`` starts with the robot's 28 entries
    (:data:`ROBOT_OBSERVATION_FIELDS`): platform x, y (m); lift height z (m); cos, sin of the
    heading; forward speed (m/s), lift speed (m/s), yaw rate (rad/s); right, left wheel rates
    (rad/s); q1..q5 (rad); their rates (rad/s); finger opening (m) and its rate (m/s); tool
    point (m); tool-point velocity (m/s). Tasks with the cube add its position (3), quaternion
    (4), linear (3) and angular (3) velocity and its position relative to the tool point (3).
    Use :func:`split_observation` to read fields by name.

    **Episode end** ``terminated`` only on a physics failure (``info["physics_failure"]``);
    success does not end an episode. ``truncated`` after ``max_episode_steps``.

    **Info** ``is_success``, ``distance``, ``platform_path_length`` (m, sum of the platform's
    (x, y) displacement per step), ``joint_displacement_cost`` (sum over steps of
    ``dq^T dq`` with ``dq`` the change of the paper's configuration
    ``q = (x, y, z, theta, q1..q5)`` in one step, metres and radians, heading change wrapped),
    ``configuration_displacement`` (``(q - q_0)^T (q - q_0)``: the paper's cost (20) with unit
    weights between the reset state ``q_0`` and now, heading unwrapped), ``action_cost``
    (mean squared clipped action), ``action_clipped``, ``collision`` (1 when the robot
    touches anything but the cube, or the floor with a link other than its wheels and
    casters), ``physics_failure``, ``physics_failure_reason``, ``scenario``,
    ``reward_terms`` ({name: weighted value}) and the task's flags.

    **Arguments** see :class:`PurlEnv` (``geometry``, ``control_type``, ``base_model``,
    ``wheel_control``, ``reward_type``, ``reward_terms``, ``friction_range``,
    ``mass_scale_range``, ``wheel_radius_error``, ``observation_noise``, ``render_mode``,
    ``render_width``, ``render_height``, ``camera``).

    **Version history** v0: first release.
"""


class PurlReachEnv(PurlEnv):
    """``PurlReach-v0`` / ``PurlReachDense-v0``: bring the tool point to a 3-D goal point.

    **Description** The paper's simulations (Figs. 10-12) as a task: the whole body (platform,
    lift and arm) moves the tool point to ``desired_goal``.

    **Goals** ``achieved_goal`` = tool point (m), ``desired_goal`` = goal point (m).

    **Rewards** sparse (default): 0 on success (distance < 0.05 m), else -1. Dense:
    ``-distance`` (m).

    **Starting state** random: platform within 1 m of the origin, any heading and lift height,
    a random bent-elbow arm; goal: the tool point of a second random whole-body configuration
    0.5-2 m away (reachable by construction), at least 0.3 m above the floor. Presets
    ``reset(options={"scenario": "fig10" | "fig11" | "fig12"})`` with ``geometry="paper-sim"``.

    **Episode length** 150 steps (6 s).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="reach", **kwargs)


class PurlCarryEnv(PurlEnv):
    """``PurlCarry-v0`` / ``PurlCarryDense-v0``: the paper's experiments.

    **Description** The 4 cm cube (0.1 kg) starts held in the gripper; carry it to the target
    and set it down on the 0.24 m stand under the target, released and at rest.

    **Goals** ``achieved_goal`` = cube centre (m), ``desired_goal`` = target (m).

    **Rewards** success when the cube centre is within 0.05 m of the target, no robot link
    touches it (``info["object_released"]``) and it moves slower than 0.05 m/s
    (``info["object_speed"]``). Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 1 + success``.

    **Starting state** random: platform within 1 m of the origin, any heading and lift height,
    the arm around the experiments' posture (18, 60, 90, 0, 0) deg, the cube grasped (the
    gripper is closed on it during ``reset``: keep action[8] at -1 to hold it); target on a
    stand 1-3 m away, 0.42-0.97 m high, reachable (analytic IK). Presets
    ``reset(options={"scenario": "exp1" | "exp2"})``: platform at the origin heading +x, the
    arm at (18, 60, 90, 0, 0) deg, the lift setting the tool point to 1.30 m; target
    (1, 1.5, 0.5) or (3, 3, 0.5).

    **Episode length** 500 steps (20 s), enough for a planner to finish exp2 (4.2 m away).

    **Task flags in info** ``object_released``, ``object_grasped`` (both fingers touch the
    cube), ``object_speed`` (m/s).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="carry", **kwargs)


class PurlPickAndPlaceEnv(PurlEnv):
    """``PurlPickAndPlace-v0`` / ``PurlPickAndPlaceDense-v0``: grasp, carry and place the cube.

    **Description** The cube lies on a table at a random place; grasp it, carry it to the
    second table and set it down at the target, released and at rest. The ``purl2`` lift
    (0.6-1.3 m) cannot bring the tool to the floor, so with that geometry the cube always
    starts on a table (0.45-0.8 m high); with ``geometry="paper-sim"``, whose arm reaches the
    floor, it starts on the floor in half the episodes.

    **Goals** ``achieved_goal`` = cube centre (m), ``desired_goal`` = target (m).

    **Rewards** success as in Carry. Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 0.5 d(tool, cube) [until grasped] - 1 + success``.

    **Starting state** random: platform within 1 m of the origin, any heading and lift
    height, a random arm configuration, the gripper open; cube on a table 1.2-2.5 m away,
    target on another table 1-2.5 m away and 0.8 m or more from the first, both reachable
    (analytic IK). No paper scenario.

    **Episode length** 400 steps (16 s).

    **Task flags in info** ``object_released``, ``object_grasped``, ``object_speed``,
    ``ee_object_distance`` (m).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="pick_and_place", **kwargs)


class PurlNavigateEnv(PurlEnv):
    """``PurlNavigate-v0`` / ``PurlNavigateDense-v0``: platform posture stabilisation.

    **Description** Drive the platform to the posture ``(x, y, theta)``: the job of the
    paper's Lyapunov controller (Aicardi et al.). Lift and arm still take actions.

    **Goals** ``(x, y, cos theta, sin theta)`` of the platform, achieved and desired.

    **Rewards** success when the position error is below 0.05 m and the heading error below
    0.1 rad. Sparse (default): 0 on success, else -1. Dense:
    ``-distance - 0.5 heading_error`` (m, rad).

    **Starting state** random: platform within 1 m of the origin, any heading, lift at its
    lowest, arm stowed; goal 0.5-2.5 m away with any heading. No paper scenario.

    **Episode length** 250 steps (10 s).

    **Task flags in info** ``heading_error`` (rad).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(task="navigate", **kwargs)


for _cls in (PurlReachEnv, PurlCarryEnv, PurlPickAndPlaceEnv, PurlNavigateEnv):
    _cls.__doc__ = (_cls.__doc__ or "") + _COMMON_DOC
