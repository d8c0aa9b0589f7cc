"""The task interface of the PURL-II environments, and what tasks share.

A :class:`Task` owns everything an environment has beyond the robot: the goal, the object
and the static tables it stands on, how episodes start (seeded random draws or the paper's
scenarios), which observation fields it adds, and the single vectorised
:meth:`Task.evaluate` that decides success. ``step``'s ``info``, every reward term and
``compute_reward`` read success from that one function, so relabelled goals (HER) get exactly
the success that ``step`` would have reported.

Goal-independent conditions that success needs (Carry's "released" and "at rest") are
measured in ``step`` by :meth:`Task.measure` and stored in ``info``; :meth:`Task.evaluate`
reads them back from ``info`` for any goal.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from purl_gym.kinematics import planar_arm_inverse_kinematics
from purl_gym.parameters import RobotParameters
from purl_gym.rewards import info_values
from purl_gym.robots.state import ContactSummary, RobotState
from purl_gym.scenarios import Scenario
from purl_gym.sim import Simulation, rotation_matrix

ToolPose = Callable[[], tuple[np.ndarray, tuple[float, ...]]]
"""What a task may ask of the robot: the tool frame's world position and quaternion now."""

__all__ = [
    "CUBE_SIZE",
    "SETTLE_STEPS",
    "TABLE_SIZE",
    "ContactSummary",
    "Episode",
    "ObjectTask",
    "Task",
    "goal_distance",
    "is_single_pair",
    "placement_reachable",
    "sample_platform",
    "sample_target",
    "support_under",
]

CUBE_SIZE = 0.04
"""Edge of the cube that Carry and PickAndPlace move (m). The gripper opens to 0.08 m."""
CUBE_MASS = 0.1
"""Mass of the cube (kg)."""
SETTLE_STEPS = 4
"""Control steps run in ``reset`` with the gripper closing on a cube that starts held, so the
grasp has settled when the episode starts (the same steps every reset: deterministic)."""
TABLE_SIZE = 0.24
"""Side of the square top of every table and stand (m)."""
TABLE_DEPTH = 3.0
"""Height of the static table boxes (m). Tables are sunk into the floor so that one box serves
every top height without changing the number of bodies in the world (a saved PyBullet state
can then be restored on every reset); the floor hides the part below it."""
PARKED = (0.0, 0.0, -20.0)
"""Where unused tables wait, far below the floor."""


def is_single_pair(achieved_goal, desired_goal) -> bool:
    """Whether the goals are one pair of 1-D arrays (the step's case, evaluated in floats)."""
    return (isinstance(achieved_goal, np.ndarray) and isinstance(desired_goal, np.ndarray)
            and achieved_goal.ndim == 1 and desired_goal.ndim == 1)


def goal_distance(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray | float:
    """Euclidean distance over the first three goal components, batched.

    Written as an explicit sum so that a batch and a single pair give bitwise-identical values
    (a reduction could change the summation order between the two). One pair of 1-D arrays is
    computed in Python floats, which is the same IEEE arithmetic, only without numpy's per-call
    cost; it returns a float.
    """
    if is_single_pair(achieved_goal, desired_goal):
        ax, ay, az = achieved_goal[:3].tolist()
        bx, by, bz = desired_goal[:3].tolist()
        dx, dy, dz = ax - bx, ay - by, az - bz
        return math.sqrt(dx * dx + dy * dy + dz * dz)
    a = np.asarray(achieved_goal, dtype=float)
    d = np.asarray(desired_goal, dtype=float)
    dx, dy, dz = a[..., 0] - d[..., 0], a[..., 1] - d[..., 1], a[..., 2] - d[..., 2]
    return np.sqrt(dx * dx + dy * dy + dz * dz)


def sample_platform(rng: np.random.Generator, params: RobotParameters,
                    around: tuple[float, float] = (0.0, 0.0), radius: float = 1.0,
                    lift: float | None = None) -> np.ndarray:
    """A platform pose ``(x, y, z, theta)``: position uniform in the disc of ``radius`` around
    ``around``, any heading, and the lift height ``lift`` or, for ``None``, any height."""
    r = radius * math.sqrt(rng.uniform())
    phi = rng.uniform(-math.pi, math.pi)
    z = rng.uniform(*params.lift_range) if lift is None else lift
    return np.array([around[0] + r * math.cos(phi), around[1] + r * math.sin(phi), z,
                     rng.uniform(-math.pi, math.pi)])


@dataclass
class Episode:
    """The start state and goal of one episode, in world coordinates (SI units, radians).

    Attributes
    ----------
    platform_pose
        ``(x, y, z, theta)`` of the platform: yaw-axis position, lift height, heading.
    arm_position
        ``q1..q5``.
    gripper_opening
        Finger opening at the start (m).
    goal
        The desired goal vector of the episode.
    object_pose
        ``(position (3,), quaternion (4,) x-y-z-w)`` of the cube at the start, or ``None``
        (no object, or the object starts in the gripper: then the task places it there).
    object_in_gripper
        The cube starts held by the gripper (Carry).
    supports
        ``(x, y, top height)`` of each table the task owns, in the task's table order;
        ``None`` parks that table below the floor.
    scenario
        Name of the paper's scenario the episode comes from, or ``None`` for a random one.
    """

    platform_pose: np.ndarray
    arm_position: np.ndarray
    gripper_opening: float
    goal: np.ndarray
    object_pose: tuple[np.ndarray, np.ndarray] | None = None
    object_in_gripper: bool = False
    supports: list[tuple[float, float, float] | None] = field(default_factory=list)
    scenario: str | None = None


class Task(ABC):
    """One task of the PURL-II suite.

    Subclasses set the class attributes below and implement the abstract methods.

    Parameters
    ----------
    params
        The nominal robot parameters (the geometry the environment was made with).
    """

    name: ClassVar[str] = "task"
    """Task name, the key of :data:`purl_gym.envs.OBSERVATION_FIELDS`."""
    goal_size: ClassVar[int] = 3
    goal_fields: ClassVar[tuple[str, ...]] = ("x", "y", "z")
    """Meaning of each goal component."""
    goal_bounds: ClassVar[tuple[tuple[float, ...], tuple[float, ...]]] = (
        (-50.0, -50.0, -5.0), (50.0, 50.0, 10.0))
    """Lower and upper bounds of the goal vectors (m)."""
    object_fields: ClassVar[dict[str, int]] = {}
    """Observation fields the task appends after the robot's, in order (name -> size)."""
    field_descriptions: ClassVar[dict[str, str]] = {}
    """Meaning and unit of each of :attr:`object_fields`."""
    field_bounds: ClassVar[dict[str, tuple[float, float]]] = {}
    """Observation bounds of each of :attr:`object_fields`."""
    has_object: ClassVar[bool] = False
    table_count: ClassVar[int] = 0
    scenario_task: ClassVar[str | None] = None
    """The :attr:`~purl_gym.scenarios.Scenario.task` this task accepts presets of."""
    distance_threshold: ClassVar[float] = 0.05
    """Success radius (m)."""
    sparse_terms: ClassVar[tuple[tuple[str, float], ...]] = (("success", 1.0),)
    dense_terms: ClassVar[tuple[tuple[str, float], ...]] = (("goal_distance", 1.0),)

    def __init__(self, params: RobotParameters) -> None:
        self.params = params
        self.sim: Simulation | None = None
        self._tool_pose: ToolPose | None = None
        self.goal = np.zeros(self.goal_size)
        self.tables: list[int] = []
        self.marker: int | None = None

    # ------------------------------------------------------------------ world
    def build(self, sim: Simulation, tool_pose: ToolPose) -> None:
        """Create the task's bodies in a fresh simulation (called once per world build).

        ``tool_pose`` reads the robot's tool frame (a grasp places the cube against it).
        """
        self.sim, self._tool_pose = sim, tool_pose
        self.tables = [sim.create_box((TABLE_SIZE, TABLE_SIZE, TABLE_DEPTH), PARKED,
                                      color=(0.62, 0.47, 0.32, 1.0), lateral_friction=1.0)
                       for _ in range(self.table_count)]
        self.marker = self._make_marker()

    def _make_marker(self) -> int:
        return self.sim.create_sphere_marker(0.025, PARKED, color=(0.1, 0.8, 0.1, 0.6))

    def place_tables(self, supports: Sequence[tuple[float, float, float] | None]) -> None:
        """Move the tables so that table ``i``'s top is at ``supports[i] = (x, y, height)``."""
        for body, support in zip(self.tables, supports, strict=True):
            if support is None:
                self.sim.set_pose(body, PARKED)
            else:
                x, y, top = support
                self.sim.set_pose(body, (x, y, top - TABLE_DEPTH / 2))

    # ------------------------------------------------------------------ episodes
    @abstractmethod
    def sample_episode(self, rng: np.random.Generator) -> Episode:
        """Draw a random episode from the seeded ``rng`` (reachable by construction)."""

    def scenario_episode(self, scenario: Scenario) -> Episode:
        """The episode of one of the paper's scenarios (start and goal exactly as given).

        Raises
        ------
        ValueError
            For a scenario of another task, or of another geometry than the task's.
        """
        if scenario.task != self.scenario_task:
            raise ValueError(f"scenario {scenario.name!r} is a {scenario.task!r} scenario; the "
                             f"{self.name!r} task cannot run it")
        if scenario.geometry != self.params.name:
            raise ValueError(f"scenario {scenario.name!r} uses the {scenario.geometry!r} geometry "
                             f"but this env was made with {self.params.name!r}; make the env with "
                             f"geometry={scenario.geometry!r}")
        return self.episode_of(scenario)

    def episode_of(self, scenario: Scenario) -> Episode:
        """The episode of a scenario this task accepts (tasks with scenarios override it)."""
        raise NotImplementedError

    def start(self, episode: Episode) -> None:
        """Place the task's bodies for ``episode`` (after the robot has been reset)."""
        self.goal = np.asarray(episode.goal, dtype=float).copy()
        self.place_tables(episode.supports or [None] * self.table_count)
        self.sim.set_pose(self.marker, self.goal[:3].tolist())

    def move_goal(self, goal: np.ndarray) -> None:
        """Give the episode the new goal ``goal`` mid-episode (the ``goal-move`` disturbance,
        :mod:`purl_gym.envs.goal_move`) and move its marker there."""
        self.goal = np.asarray(goal, dtype=float).copy()
        self.sim.set_pose(self.marker, self.goal[:3].tolist())

    def settle_steps(self, episode: Episode) -> int:
        """Control steps the robot holds still, gripper closed, before ``episode`` starts."""
        return 0

    def update(self) -> None:  # noqa: B027 (a hook: tasks without bodies to read keep it)
        """Read the task's bodies after a physics step (the step's callback)."""

    # ------------------------------------------------------------------ observation
    def observe(self, robot_state: RobotState) -> np.ndarray:
        """The task's observation fields (:attr:`object_fields`), concatenated, float64."""
        return np.zeros(0)

    @abstractmethod
    def achieved_goal(self, robot_state: RobotState) -> np.ndarray:
        """The achieved goal vector of the current state."""

    def desired_goal(self) -> np.ndarray:
        """The desired goal vector of the episode."""
        return self.goal

    # ------------------------------------------------------------------ step
    def measure(self, robot_state: RobotState, contacts: ContactSummary) -> dict[str, float]:
        """Goal-independent quantities that :meth:`evaluate` needs, stored in ``info``."""
        return {}

    @abstractmethod
    def evaluate(self, achieved_goal: np.ndarray, desired_goal: np.ndarray,
                 info: Mapping[str, Any] | Sequence[Mapping[str, Any]] | np.ndarray
                 ) -> dict[str, np.ndarray]:
        """Vectorised success evaluation: at least ``success`` (bool) and ``distance`` (m).

        Shapes follow ``achieved_goal.shape[:-1]``; ``info`` is one dict or a batch of them.
        """

    def failure(self) -> str | None:
        """A reason string when the task's bodies have left the valid world, else ``None``."""
        return None


# ---------------------------------------------------------------------- object tasks
class ObjectTask(Task):
    """A task with one cube: Carry and PickAndPlace. Success: the cube rests at the target.

    ``evaluate``: ``success = distance < 0.05 m and released and at rest``, with
    ``released = info["object_released"]`` (no robot link touches the cube) and
    ``at rest = info["object_speed"] < 0.05 m/s``: both measured in ``step``, so a relabelled
    goal keeps them.
    """

    goal_fields = ("object x", "object y", "object z")
    object_fields: ClassVar[dict[str, int]] = {
        "object_position": 3,
        "object_orientation": 4,
        "object_linear_velocity": 3,
        "object_angular_velocity": 3,
        "object_relative_position": 3,
    }
    field_descriptions: ClassVar[dict[str, str]] = {
        "object_position": "cube centre in the world (m)",
        "object_orientation": "cube quaternion (x, y, z, w), w >= 0",
        "object_linear_velocity": "cube linear velocity (m/s)",
        "object_angular_velocity": "cube angular velocity (rad/s)",
        "object_relative_position": "cube centre minus tool point (m)",
    }
    field_bounds: ClassVar[dict[str, tuple[float, float]]] = {
        "object_position": (-50.0, 50.0),
        "object_orientation": (-1.0, 1.0),
        "object_linear_velocity": (-50.0, 50.0),
        "object_angular_velocity": (-200.0, 200.0),
        "object_relative_position": (-100.0, 100.0),
    }
    has_object = True
    rest_speed = 0.05
    """Largest cube speed that counts as at rest (m/s)."""
    target_distance: ClassVar[tuple[float, float]]
    """Range of the target's distance from the platform's start (m); each task sets it."""
    stand_heights: ClassVar[tuple[float, float]] = (0.4, 0.95)
    """Range of the height of the target stand's top (m)."""
    dense_terms = (("goal_distance", 1.0), ("success", 1.0))

    def __init__(self, params: RobotParameters) -> None:
        super().__init__(params)
        self.object: int | None = None
        self._object_state: tuple = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, (0.0,) * 3)

    def build(self, sim, robot) -> None:
        super().build(sim, robot)
        self.object = sim.create_box((CUBE_SIZE,) * 3, PARKED, mass=CUBE_MASS,
                                     color=(0.85, 0.12, 0.10, 1.0), lateral_friction=1.0)

    def start(self, episode: Episode) -> None:
        super().start(episode)
        if episode.object_in_gripper:
            pos, orn = self.grasp_pose()
        else:
            pos, orn = episode.object_pose
        self.sim.set_pose(self.object, tuple(pos), tuple(orn))

    def settle_steps(self, episode: Episode) -> int:
        return SETTLE_STEPS if episode.object_in_gripper else 0

    def draw_target(self, rng: np.random.Generator, start: np.ndarray,
                    avoid: Sequence[np.ndarray] = ()) -> np.ndarray:
        """A target as random episodes draw it: a reachable cube centre on a stand,
        :attr:`target_distance` from the platform position ``start`` and 0.8 m from each
        point of ``avoid`` (:func:`sample_target`)."""
        return sample_target(rng, self.params, start, self.target_distance, self.stand_heights,
                             avoid=list(avoid))

    def move_goal(self, goal: np.ndarray) -> None:
        """The new target, its marker and its stand (the last table) moved there."""
        super().move_goal(goal)
        x, y, top = support_under(self.goal)
        self.sim.set_pose(self.tables[-1], (x, y, top - TABLE_DEPTH / 2))

    def grasp_pose(self) -> tuple[np.ndarray, tuple[float, ...]]:
        """Pose of a cube held between the fingers: its far face flush with the fingertips."""
        tool, orn = self._tool_pose()
        approach = rotation_matrix(orn)[:, 2]
        return tool - (CUBE_SIZE / 2) * approach, orn

    def update(self) -> None:
        """Read and cache the cube's position, orientation and velocities (one step's worth)."""
        self._object_state = self.sim.body_state(self.object)

    def observe(self, robot_state: RobotState) -> np.ndarray:
        pos, orn, lin, ang = self._object_state
        if orn[3] < 0:  # one of the two equal quaternions, w >= 0
            orn = tuple(-v for v in orn)
        ee = robot_state.ee_position
        rel = (pos[0] - ee[0], pos[1] - ee[1], pos[2] - ee[2])
        return np.array([*pos, *orn, *lin, *ang, *rel])

    def achieved_goal(self, robot_state: RobotState) -> np.ndarray:
        return np.array(self._object_state[0])

    def measure(self, robot_state: RobotState, contacts: ContactSummary) -> dict[str, float]:
        lin = self._object_state[2]
        return {
            "object_speed": math.sqrt(lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2]),
            "object_released": float(not contacts.object_links),
            "object_grasped": float(contacts.object_grasped),
        }

    def evaluate(self, achieved_goal, desired_goal, info):
        distance = goal_distance(achieved_goal, desired_goal)
        released = info_values(info, "object_released") > 0.5
        at_rest = info_values(info, "object_speed") < self.rest_speed
        return {"success": (distance < self.distance_threshold) & released & at_rest,
                "distance": distance}

    def failure(self) -> str | None:
        pos, _, lin, ang = self._object_state
        x, y, z = pos
        speed2 = lin[0] * lin[0] + lin[1] * lin[1] + lin[2] * lin[2]
        spin2 = ang[0] * ang[0] + ang[1] * ang[1] + ang[2] * ang[2]
        if not (math.isfinite(x + y + z) and math.isfinite(speed2 + spin2)):
            return "object_state_not_finite"
        if z < -0.05:
            return "object_below_floor"
        if abs(x) > 45.0 or abs(y) > 45.0 or z > 10.0:
            return "object_left_world"
        if speed2 > 30.0**2 or spin2 > 200.0**2:
            return "object_velocity_exploded"
        return None


# ---------------------------------------------------------------------- reachability
_APPROACHES = np.radians([-90.0, -60.0, -45.0, -30.0, 0.0])
"""Approach elevations tried by :func:`placement_reachable` (psi = q2 - q3 - q4)."""


def _rect_overlap(c1, yaw1, half1, c2, yaw2, half2) -> bool:
    """Separating-axis test of two rectangles (centre, yaw, half sizes) in the plane."""
    axes = []
    for yaw in (yaw1, yaw2):
        axes += [(math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))]
    d = (c2[0] - c1[0], c2[1] - c1[1])

    def radius(yaw, half, ax):
        ux, uy = math.cos(yaw), math.sin(yaw)
        return half[0] * abs(ux * ax[0] + uy * ax[1]) + half[1] * abs(-uy * ax[0] + ux * ax[1])

    return all(abs(d[0] * ax[0] + d[1] * ax[1]) <= radius(yaw1, half1, ax) + radius(yaw2, half2, ax)
               for ax in axes)


def placement_reachable(point: Sequence[float], support: tuple[float, float, float] | None,
                        params: RobotParameters, margin: float = 0.03) -> bool:
    """Whether the gripper can hold the cube with its centre at ``point`` (analytic IK).

    Tries platform poses around the point (8 bearings, 4 distances, facing the point or side
    on), lift heights over the lift range and the approach elevations -90..0 degrees, and asks
    the closed-form IK (docs/papers/purl2.md §2.5) for an arm configuration inside the joint limits with
    the tool point ``CUBE_SIZE / 2`` beyond the cube centre along the approach axis. With a
    ``support = (x, y, top)`` (a table), the chassis footprint must clear the table top by
    ``margin``, the wrist centre must not be below the table top and the elbow must be 5 cm
    above it.
    """
    p = params
    px, py, pz = (float(v) for v in point)
    lo, hi = (np.asarray(v) for v in p.arm_limits)
    chassis_half = (p.platform_size[0] / 2, p.platform_size[1] / 2)
    table_half = (TABLE_SIZE / 2 + margin, TABLE_SIZE / 2 + margin)
    lifts = np.linspace(p.lift_range[0], p.lift_range[1], 8)
    reach = p.a2 + p.a3 + p.d5
    distances = np.linspace(max(chassis_half) * 0.9, reach, 5)
    for bearing in np.linspace(0, 2 * math.pi, 8, endpoint=False):
        for dist in distances:
            bx, by = px + dist * math.cos(bearing), py + dist * math.sin(bearing)
            for turn in (math.pi, math.pi / 2, -math.pi / 2):
                theta = bearing + turn
                if support is not None and _rect_overlap(
                        (bx, by), theta, chassis_half, support[:2], 0.0, table_half):
                    continue
                c, s = math.cos(theta), math.sin(theta)
                rel_x = c * (px - bx) + s * (py - by)
                rel_y = -s * (px - bx) + c * (py - by)
                q1 = math.atan2(rel_y, rel_x)
                if not lo[0] <= q1 <= hi[0]:
                    continue
                rho_c = math.hypot(rel_x, rel_y)
                psi = _APPROACHES[:, None]
                # Tool point: half a cube beyond the centre along the approach axis.
                rho_tool = rho_c + CUBE_SIZE / 2 * np.cos(psi)
                z_tool = pz + CUBE_SIZE / 2 * np.sin(psi) - lifts[None, :]
                q2, q3, q4, c3, (_, zz) = planar_arm_inverse_kinematics(rho_tool, z_tool, psi, p)
                ok = np.abs(c3) <= 1.0
                if support is not None:  # the wrist centre is not below the table top
                    ok &= (zz + lifts[None, :] + p.d1) >= support[2]
                if not ok.any():
                    continue
                if support is not None:  # the elbow clears the table top: the forearm comes down
                    ok &= (lifts[None, :] + p.d1 + p.a2 * np.sin(q2)) > support[2] + 0.05
                ok &= (q2 >= lo[1]) & (q2 <= hi[1]) & (q3 >= lo[2]) & (q3 <= hi[2])
                ok &= (q4 >= lo[3]) & (q4 <= hi[3])
                if ok.any():
                    return True
    return False


def support_under(point: np.ndarray) -> tuple[float, float, float]:
    """The stand whose top carries a cube centred at ``point``."""
    return (float(point[0]), float(point[1]), float(point[2]) - CUBE_SIZE / 2)


def sample_target(rng: np.random.Generator, params: RobotParameters, origin: np.ndarray,
                  distance: tuple[float, float], height: tuple[float, float],
                  avoid: list[np.ndarray] = (), min_gap: float = 0.8) -> np.ndarray:
    """A reachable cube position on a stand, ``distance`` from ``origin`` (rejection sampling)."""
    for _ in range(1000):
        d, phi = rng.uniform(*distance), rng.uniform(-math.pi, math.pi)
        target = np.array([origin[0] + d * math.cos(phi), origin[1] + d * math.sin(phi),
                           rng.uniform(*height) + CUBE_SIZE / 2])
        if any(math.hypot(*(target[:2] - a[:2])) < min_gap for a in avoid):
            continue
        if placement_reachable(target, support_under(target), params):
            return target
    raise RuntimeError("no reachable target found in 1000 draws; check the geometry's ranges")
