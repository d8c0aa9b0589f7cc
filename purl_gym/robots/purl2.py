"""PURL-II in PyBullet: loading, resetting, low-level control and state read-out.

The robot takes one physical command per control step (:meth:`Purl2Robot.apply_command`)
and turns it into joint-motor settings for the physics sub-steps:

* platform, ``base_model="kinematic"``: the virtual planar joints of the ``planar`` URDF
  follow the unicycle model exactly at every control step (ideal rolling, no slip; the
  wheels only spin for show and do not touch the floor);
* platform, ``base_model="wheels"``: the floating chassis moves on its two driven wheels
  through real contact and friction. Wheel speeds are tracked either by the paper's
  incremental PID on motor torque (``wheel_control="pid"``, eqs. 38-39, run at every physics
  sub-step) or by PyBullet's velocity motors (``wheel_control="motor"``);
* lift and arm: speed commands are integrated into position targets, clipped to the joint
  limits, and tracked by PyBullet's position motors;
* gripper: a finger-opening target tracked by force-limited position motors, so closing on
  an object squeezes it with at most ``finger_force``.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from purl_gym import kinematics
from purl_gym.control import IncrementalPID
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.robots.actions import ActionMapping
from purl_gym.robots.observation import (
    ROBOT_FIELD_BOUNDS,
    ROBOT_FIELD_DESCRIPTIONS,
    ROBOT_OBSERVATION_FIELDS,
    robot_observation,
)
from purl_gym.robots.state import ContactSummary, RobotState
from purl_gym.robots.urdf import build_urdf, urdf_path
from purl_gym.sim import Simulation, quaternion_from_euler

__all__ = ["BASE_MODELS", "TIPPED", "WHEEL_CONTROLS", "Purl2Robot"]

BASE_MODELS = ("kinematic", "wheels")
WHEEL_CONTROLS = ("pid", "motor")

# Continuous PID gains of eq. (37) for the wheel-velocity loop (torque per rad/s of error).
WHEEL_PID_GAINS = {"kp": 2.0, "ki": 20.0, "kd": 0.0}
_PLANAR_FORCES = [1e5, 1e5, 1e5, 1.0, 1.0]
"""Force limits of the kinematic base's planar joints (stiff) and its show-only wheels."""
_START_ARM = np.radians([0.0, 60.0, 120.0, 30.0, 0.0])
"""The arm of :meth:`Purl2Robot.rest` (clipped to the geometry's limits)."""
TIPPED = math.cos(math.radians(45.0))
"""Chassis up-axis z below this: tipped over (:meth:`Purl2Robot.failure`)."""
PUSH_SLIDE = 4.0
"""Deceleration of the wheeled chassis sliding sideways after a push (m/s^2)."""
PUSH_SPIN = 20.0
"""Yaw deceleration of the wheeled chassis spun by a push (rad/s^2)."""


class Purl2Robot:
    """PURL-II, made once and built into every :class:`~purl_gym.sim.Simulation` of an
    environment (:meth:`build`); the :class:`~purl_gym.robots.protocol.Robot` of the
    ``Purl*`` ids.

    Parameters
    ----------
    params
        Parameter set (name or :class:`~purl_gym.parameters.RobotParameters`): the nominal
        parameters that the action mapping and the controllers use.
    base_model
        ``"kinematic"`` or ``"wheels"`` (see the module docstring).
    wheel_control
        ``"pid"`` or ``"motor"``; only used with ``base_model="wheels"``.
    control_type
        ``"joints"`` or ``"twist"``: the meaning of actions (:attr:`actions`).
    """

    observation_fields = ROBOT_OBSERVATION_FIELDS
    field_descriptions = ROBOT_FIELD_DESCRIPTIONS
    field_bounds = ROBOT_FIELD_BOUNDS

    def __init__(self, params: RobotParameters | str = "purl2", base_model: str = "kinematic",
                 wheel_control: str = "pid", control_type: str = "joints") -> None:
        if base_model not in BASE_MODELS:
            raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
        if wheel_control not in WHEEL_CONTROLS:
            raise ValueError(f"wheel_control must be one of {WHEEL_CONTROLS}, got {wheel_control!r}")
        self.params = get_parameters(params)
        self.base_model, self.wheel_control = base_model, wheel_control
        self.actions = ActionMapping(self.params, control_type)
        """The meaning of actions: :class:`~purl_gym.robots.actions.ActionMapping`."""
        self.action_space = spaces.Box(-1.0, 1.0, shape=(len(self.actions.action_fields),),
                                       dtype=np.float32)
        self.action_fields, self.action_scale = self.actions.action_fields, self.actions.action_scale
        self.wheel_radius_factor = 1.0
        """The simulated wheel radius over the nominal one: the body's with the wheeled base;
        with the kinematic base the realised twist is scaled by it."""
        self.physical_params = self.params
        """The parameters of the simulated body (the nominal ones with a randomised wheel
        radius on the wheeled base)."""
        self.body: int | None = None
        """The body in the simulation last built into (None before :meth:`build`)."""

    def build(self, sim: Simulation, wheel_radius_factor: float = 1.0) -> None:
        """Load PURL-II into a fresh simulation; with the wheeled base its wheels have
        ``wheel_radius_factor`` times the nominal radius (a body written to a temporary URDF)."""
        self.sim = sim
        self.wheel_radius_factor = wheel_radius_factor
        self.physical_params = self.params
        if wheel_radius_factor != 1.0 and self.base_model == "wheels":
            self.physical_params = self.params.replace(
                wheel_radius=self.params.wheel_radius * wheel_radius_factor,
                name=f"{self.params.name}-wheel-{wheel_radius_factor:.6f}")
        self.control_dt = sim.timestep * sim.substeps
        self.body = self._load_body()
        self._index_joints()
        p = self.params
        self._forces = [p.lift_effort_limit, *p.arm_effort_limit, p.finger_force, p.finger_force]
        self._configure_dynamics()
        # PyBullet places a floating base by its centre of mass, not by its link frame.
        self._com_offset = np.array(sim.centre_of_mass_offset(self.body))
        self.wheel_pid = IncrementalPID(**WHEEL_PID_GAINS, sample_time=sim.timestep,
                                        limit=p.wheel_effort_limit, channels=2)
        # Position-target limits of (lift, q1..q5, finger a, finger b), as plain floats: the
        # control path runs every step, and scalar arithmetic is much cheaper than numpy here.
        self._lower = [p.lift_range[0], *map(float, p.arm_lower), 0.0, 0.0]
        self._upper = [p.lift_range[1], *map(float, p.arm_upper), p.finger_travel, p.finger_travel]
        self._gains = [0.3] * len(self._forces)
        self._vgains = [1.0] * len(self._forces)
        self._com_offset_list = [float(v) for v in self._com_offset]
        self._command = np.zeros(8)
        self._wheel_target = [0.0, 0.0]
        self._targets = [0.0] * len(self._position_joints)
        self._planar_read = None

    def _load_body(self) -> int:
        """The body of :attr:`physical_params`: a shipped URDF, or one written for a modified
        parameter set."""
        base = "planar" if self.base_model == "kinematic" else "floating"
        fixed = self.base_model == "kinematic"
        try:
            return self.sim.load_urdf(str(urdf_path(self.physical_params, base)), fixed)
        except ValueError:  # a modified parameter set has no shipped URDF: write one
            with tempfile.TemporaryDirectory() as tmp:
                path = os.path.join(tmp, "purl2.urdf")
                with open(path, "w") as f:
                    f.write(build_urdf(self.physical_params, base))
                return self.sim.load_urdf(path, fixed)

    def _index_joints(self) -> None:
        """Joint and link indices of the body by name, and the groups the control path uses."""
        self.joints, self.links = self.sim.joint_names(self.body)
        self.links["chassis"] = self.joints["base_yaw"] if self.base_model == "kinematic" else -1
        self._arm = [self.joints[f"joint{i}"] for i in range(1, 6)]
        self._wheels = [self.joints["wheel_right_joint"], self.joints["wheel_left_joint"]]
        self._fingers = [self.joints["finger_a_joint"], self.joints["finger_b_joint"]]
        self._lift = self.joints["lift"]
        self._planar = [self.joints[n] for n in ("base_x", "base_y", "base_yaw")] \
            if self.base_model == "kinematic" else []
        self._tool = self.links["tool"]
        # State read in one call: lift, arm, fingers, wheels (+ planar base joints).
        self._read = [self._lift, *self._arm, *self._fingers, *self._wheels, *self._planar]
        self._position_joints = [self._lift, *self._arm, *self._fingers]
        self.finger_links = tuple(self._fingers)
        """Link indices of the two fingers."""
        self.ground_links = frozenset(self.links[n] for n in (
            "wheel_right", "wheel_left", "caster_front", "caster_rear"))
        """Link indices that touch the floor in normal driving (wheels and casters)."""

    def set_wheel_radius_factor(self, factor: float) -> bool:
        """Simulate wheels ``factor`` times the nominal radius from the next episode on: the
        kinematic base scales its realised twist; the wheeled base needs a body of that radius
        (False unless it has one: build it anew)."""
        if self.base_model == "wheels":
            return factor == self.wheel_radius_factor
        self.wheel_radius_factor = factor
        return True

    # ------------------------------------------------------------------ set-up
    def _configure_dynamics(self) -> None:
        sim, body = self.sim, self.body
        for j in self.joints.values():
            sim.change_dynamics(body, j, linearDamping=0.0, angularDamping=0.0)
        if self.base_model == "kinematic":
            # The planar joints carry the platform: nothing of it touches the floor.
            for name in ("chassis", "wheel_right", "wheel_left", "caster_front", "caster_rear"):
                sim.disable_collision(body, sim.plane, self.links[name], -1)
        else:
            # Torque control needs the default velocity motors switched off.
            sim.set_velocity_motors(body, self._wheels, [0.0, 0.0])

    # ------------------------------------------------------------------ reset
    def reset(self, platform_pose: np.ndarray, arm_position: np.ndarray,
              gripper_opening: float) -> None:
        """Place the robot at rest at ``platform_pose = (x, y, z, theta)`` with arm ``q1..q5``."""
        x, y, z, theta = (float(v) for v in platform_pose)
        sim, body = self.sim, self.body
        if self.base_model == "kinematic":
            for j, v in zip(self._planar, (x, y, theta), strict=True):
                sim.reset_joint(body, j, v)
        else:
            com = kinematics.rotation_z(theta) @ self._com_offset + (x, y, 0.0)
            sim.set_pose(body, com, quaternion_from_euler((0, 0, theta)))
        for j in self._wheels:
            sim.reset_joint(body, j, 0.0)
        half = gripper_opening / 2
        targets = [z, *(float(v) for v in arm_position), half, half]
        for j, v in zip(self._position_joints, targets, strict=True):
            sim.reset_joint(body, j, v)
        self._targets = targets
        self._planar_read = None
        self._unicycle = (x, y, theta)
        self._command = np.zeros(8)
        self._wheel_target = [0.0, 0.0]
        self.wheel_pid.reset()
        self._set_position_motors([0.0] * len(targets))
        if self.base_model == "kinematic":
            sim.set_velocity_motors(body, self._planar + self._wheels, _PLANAR_FORCES, [0.0] * 5)
        elif self.wheel_control == "motor":
            # Motor settings are not part of a saved state: set them, or an earlier episode's
            # wheel targets would drive the first step of this one.
            sim.set_velocity_motors(body, self._wheels, [self.params.wheel_effort_limit] * 2,
                                    [0.0, 0.0])
        else:
            sim.set_velocity_motors(body, self._wheels, [0.0, 0.0])

    def rest(self) -> None:
        """Stand at the origin, the lift lowest and the arm folded: the start state each world
        is saved in (nothing in the floor, so the contacts saved with it are harmless)."""
        self.reset((0.0, 0.0, self.params.lift_range[0], 0.0),
                   np.clip(_START_ARM, *self.params.arm_limits), 0.0)

    # ------------------------------------------------------------------ control
    def _set_position_motors(self, velocities: list[float]) -> None:
        self.sim.set_position_motors(self.body, self._position_joints, self._targets, velocities,
                                     self._forces, self._gains, self._vgains)

    def apply_command(self, nu: float, omega: float, lift_rate: float, arm_rates: np.ndarray,
                      gripper_opening: float) -> None:
        """Set the motors for the next control step.

        Parameters
        ----------
        nu, omega
            Platform forward speed (m/s) and yaw rate (rad/s). With ``base_model="wheels"``
            they are turned into wheel-rate targets with eq. (27) and the nominal parameters.
        lift_rate, arm_rates
            Lift speed (m/s) and arm joint speeds (rad/s); integrated into position targets
            that stay within the joint limits.
        gripper_opening
            Target distance between the fingers (m), in ``[0, 2 * finger_travel]``.
        """
        p, dt = self.params, self.control_dt
        nu, omega = float(nu), float(omega)
        old, lower, upper = self._targets, self._lower, self._upper
        arm = arm_rates.tolist() if isinstance(arm_rates, np.ndarray) else list(arm_rates)
        if len(arm) != 5:
            raise ValueError(f"arm_rates must have 5 entries, got {len(arm)}")
        wanted = [float(lift_rate), *arm]
        half = gripper_opening / 2
        new, rates = [], []
        for i in range(6):  # integrate the rates into targets inside the limits
            v = old[i] + dt * wanted[i]
            if v < lower[i]:
                v = lower[i]
            elif v > upper[i]:
                v = upper[i]
            new.append(v)
            rates.append((v - old[i]) / dt)
        for i in (6, 7):
            new.append(lower[i] if half < lower[i] else upper[i] if half > upper[i] else half)
        self._targets = new
        self._set_position_motors([*rates, 0.0, 0.0])
        self._command = np.array([nu, omega, *rates])
        # Eq. (27c, d) with the nominal parameters.
        qdot_r = (nu + omega * p.half_track) / p.wheel_radius
        qdot_l = (nu - omega * p.half_track) / p.wheel_radius
        if self.base_model == "kinematic":
            self._drive_unicycle(nu, omega, qdot_r, qdot_l)
        else:
            self._wheel_target = [qdot_r, qdot_l]
            if self.wheel_control == "motor":
                self.sim.set_velocity_motors(self.body, self._wheels, [p.wheel_effort_limit] * 2,
                                             self._wheel_target)

    def validate_action(self, action: object) -> tuple[list[float], bool]:
        """:meth:`~purl_gym.robots.actions.ActionMapping.validate`: 9 floats in [-1, 1]."""
        return self.actions.validate(action)

    def set_action(self, action: Sequence[float]) -> None:
        """Set the motors from a validated action (:meth:`validate_action`): its command
        (:meth:`~purl_gym.robots.actions.ActionMapping.command_values`), the twist scaled by
        :attr:`wheel_radius_factor` on the kinematic base."""
        nu, omega, lift, arm, grip = self.actions.command_values(action)
        if self.wheel_radius_factor != 1.0 and self.base_model == "kinematic":  # odometry error
            nu, omega = nu * self.wheel_radius_factor, omega * self.wheel_radius_factor
        self.apply_command(nu, omega, lift, arm, grip)

    def hold(self) -> None:
        """Command standing still with the gripper closing, for the next control step."""
        self.apply_command(0.0, 0.0, 0.0, np.zeros(5), 0.0)

    def push(self, dx: float, dy: float, dtheta: float) -> None:
        """Displace the platform by ``(dx, dy)`` (m) and turn it by ``dtheta`` (rad).

        The kinematic base's reference unicycle jumps (its planar joints catch up within the
        next step). The wheeled chassis gets an impulse, the base velocity that friction
        brings to rest after that displacement and turn at :data:`PUSH_SLIDE` and
        :data:`PUSH_SPIN` (decelerations measured on the floor with the wheels held); the
        contact decides the rest, so the realised push only approximates the one asked for.
        """
        if self.base_model == "kinematic":
            x, y, th = self._unicycle
            self._unicycle = (x + dx, y + dy, th + dtheta)
            return
        distance = math.hypot(dx, dy)
        scale = math.sqrt(2 * PUSH_SLIDE * distance) / distance if distance > 0 else 0.0
        spin = math.copysign(math.sqrt(2 * PUSH_SPIN * abs(dtheta)), dtheta)
        self.sim.set_base_velocity(self.body, (dx * scale, dy * scale, 0.0), (0.0, 0.0, spin))

    def _drive_unicycle(self, nu: float, omega: float, qdot_r: float, qdot_l: float) -> None:
        """Advance the reference unicycle exactly (an arc) and steer the planar joints onto it."""
        x, y, th = self._unicycle
        dt = self.control_dt
        half = omega * dt / 2
        chord = nu * dt * (math.sin(half) / half if abs(half) > 1e-9 else 1.0)
        self._unicycle = (x + chord * math.cos(th + half), y + chord * math.sin(th + half),
                          th + omega * dt)
        actual = self._planar_read
        if actual is None:
            actual = [s[0] for s in self.sim.joint_states(self.body, self._planar)]
        # Velocities that land the planar joints on the reference at the step's end.
        ux, uy, uth = self._unicycle
        velocity = [(ux - actual[0]) / dt, (uy - actual[1]) / dt, (uth - actual[2]) / dt]
        self.sim.set_velocity_motors(self.body, self._planar + self._wheels, _PLANAR_FORCES,
                                     [*velocity, qdot_r, qdot_l])

    def step(self) -> None:
        """Run one control step of physics (all sub-steps)."""
        self._planar_read = None
        if self.base_model == "wheels" and self.wheel_control == "pid":
            self._step_wheel_pid()
        else:
            self.sim.step()

    def _step_wheel_pid(self) -> None:
        """Sub-steps with the incremental wheel PID, eqs. (38)-(39), at every physics step."""
        sim, body, wheels = self.sim, self.body, self._wheels

        def wheel_rates() -> tuple[float, float]:
            (_, rate_r, _, _), (_, rate_l, _, _) = sim.joint_states(body, wheels)
            return rate_r, rate_l

        def drive(torques: list[float]) -> None:
            sim.set_torques(body, wheels, torques)
            sim.step_once()

        self.wheel_pid.run(self._wheel_target, wheel_rates, drive, sim.substeps)

    # ------------------------------------------------------------------ read-out
    def state(self) -> RobotState:
        """Read the current :class:`~purl_gym.robots.state.RobotState`."""
        sim, body = self.sim, self.body
        q, dq, _, _ = zip(*sim.joint_states(body, self._read), strict=True)
        if self.base_model == "kinematic":
            x, y, theta = q[10:13]
            xd, yd, thetad = dq[10:13]
            base_z, base_zd, base_up = 0.0, 0.0, 1.0
            self._planar_read = (x, y, theta)  # reused by the next apply_command
        else:
            com, orn, lin, ang = sim.body_state(body)
            # Rotation matrix of the quaternion (x, y, z, w), and R @ com_offset.
            qx, qy, qz, qw = orn
            r00, r01, r02 = 1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)
            r10, r11, r12 = 2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)
            r20, r21, r22 = 2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)
            ox, oy, oz = self._com_offset_list
            rx, ry, rz = (r00 * ox + r01 * oy + r02 * oz, r10 * ox + r11 * oy + r12 * oz,
                          r20 * ox + r21 * oy + r22 * oz)
            x, y, base_z = com[0] - rx, com[1] - ry, com[2] - rz
            theta = math.atan2(r10, r00)
            # Velocity of the link-frame origin: v_com - omega x (R offset).
            wx, wy, wz = ang
            xd = lin[0] - (wy * rz - wz * ry)
            yd = lin[1] - (wz * rx - wx * rz)
            base_zd = lin[2] - (wx * ry - wy * rx)
            thetad, base_up = wz, r22
        nu = math.cos(theta) * xd + math.sin(theta) * yd  # eq. (4): J_p^+ = J_p^T
        link = sim.link_state(body, self._tool)
        return RobotState(
            platform_pose=np.array([x, y, base_z + q[0], theta]),
            platform_velocity=np.array([nu, base_zd + dq[0], thetad]),
            wheel_rates=np.array(dq[8:10]),
            arm_position=np.array(q[1:6]),
            arm_velocity=np.array(dq[1:6]),
            gripper_opening=q[6] + q[7],
            ee_position=np.array(link[4]),
            ee_velocity=np.array(link[6]),
            command=self._command.copy(),
            params=self.params,
            gripper_velocity=dq[6] + dq[7],
            base_height=base_z,
            base_up=base_up,
        )

    def observe(self, state: RobotState) -> list:
        """The robot's 28 observation entries in pieces
        (:func:`~purl_gym.robots.observation.robot_observation`)."""
        return robot_observation(state)

    def failure(self, state: RobotState) -> str | None:
        """Why the floating chassis of the wheeled base is no longer valid, or None (always
        None for the kinematic base)."""
        if self.base_model != "wheels":
            return None
        if state.base_height < -0.05:
            return "robot_below_floor"
        if state.base_height > 0.5:
            return "robot_left_floor"
        if state.base_up < TIPPED:
            return "robot_tipped_over"
        return None

    def tool_pose(self) -> tuple[np.ndarray, tuple[float, ...]]:
        """World position and quaternion ``(x, y, z, w)`` of the tool frame now."""
        link = self.sim.link_state(self.body, self._tool)
        return np.asarray(link[4]), link[5]

    def contacts(self, obj: int | None = None) -> ContactSummary:
        """What the robot touches now: a collision, the links on the object ``obj``, a grasp."""
        body, plane, ground = self.body, self.sim.plane, self.ground_links
        target = -2 if obj is None else obj
        collision, links = False, set()
        for other, link in self.sim.contacts(body):
            if other == target:
                links.add(link)
            elif other != body and not (other == plane and link in ground):
                collision = True
        grasped = all(f in links for f in self._fingers)
        return ContactSummary(collision, frozenset(links), grasped)
