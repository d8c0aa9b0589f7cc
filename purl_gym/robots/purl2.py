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

import numpy as np
import pybullet as pb

from purl_gym import kinematics
from purl_gym.control import IncrementalPID
from purl_gym.parameters import RobotParameters, get_parameters
from purl_gym.robots.state import RobotState
from purl_gym.robots.urdf import build_urdf, urdf_path
from purl_gym.sim import Simulation

__all__ = ["BASE_MODELS", "WHEEL_CONTROLS", "Purl2Robot"]

BASE_MODELS = ("kinematic", "wheels")
WHEEL_CONTROLS = ("pid", "motor")

# Continuous PID gains of eq. (37) for the wheel-velocity loop (torque per rad/s of error).
WHEEL_PID_GAINS = {"kp": 2.0, "ki": 20.0, "kd": 0.0}


class Purl2Robot:
    """PURL-II loaded into a :class:`~purl_gym.sim.Simulation`.

    Parameters
    ----------
    sim
        The simulation to load into.
    params
        Parameter set (name or :class:`~purl_gym.parameters.RobotParameters`). A modified set
        (e.g. a randomised wheel radius) is written to a temporary URDF.
    base_model
        ``"kinematic"`` or ``"wheels"`` (see the module docstring).
    wheel_control
        ``"pid"`` or ``"motor"``; only used with ``base_model="wheels"``.
    control_dt
        Duration of one control step (s), ``sim.timestep * sim.substeps``.
    """

    def __init__(self, sim: Simulation, params: RobotParameters | str = "purl2",
                 base_model: str = "kinematic", wheel_control: str = "pid",
                 physical_params: RobotParameters | None = None) -> None:
        if base_model not in BASE_MODELS:
            raise ValueError(f"base_model must be one of {BASE_MODELS}, got {base_model!r}")
        if wheel_control not in WHEEL_CONTROLS:
            raise ValueError(f"wheel_control must be one of {WHEEL_CONTROLS}, got {wheel_control!r}")
        self.sim = sim
        self.params = get_parameters(params)
        # The simulated body may differ from the nominal parameters the controllers use.
        self.physical_params = physical_params or self.params
        self.base_model, self.wheel_control = base_model, wheel_control
        self.control_dt = sim.timestep * sim.substeps
        self._cid = sim.client
        base = "planar" if base_model == "kinematic" else "floating"
        fixed = base_model == "kinematic"
        try:
            self.body = sim.load_urdf(str(urdf_path(self.physical_params, base)), fixed)
        except ValueError:  # a modified parameter set has no shipped URDF: write one
            with tempfile.TemporaryDirectory() as tmp:
                path = os.path.join(tmp, "purl2.urdf")
                with open(path, "w") as f:
                    f.write(build_urdf(self.physical_params, base))
                self.body = sim.load_urdf(path, fixed)
        self.joints: dict[str, int] = {}
        self.links: dict[str, int] = {}
        for j in range(pb.getNumJoints(self.body, physicsClientId=self._cid)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self._cid)
            self.joints[info[1].decode()] = j
            self.links[info[12].decode()] = j
        self.links["chassis"] = self.joints["base_yaw"] if base_model == "kinematic" else -1
        self._arm = [self.joints[f"joint{i}"] for i in range(1, 6)]
        self._wheels = [self.joints["wheel_right_joint"], self.joints["wheel_left_joint"]]
        self._fingers = [self.joints["finger_a_joint"], self.joints["finger_b_joint"]]
        self._lift = self.joints["lift"]
        self._planar = [self.joints[n] for n in ("base_x", "base_y", "base_yaw")] \
            if base_model == "kinematic" else []
        self._tool = self.links["tool"]
        # State read in one call: lift, arm, fingers, wheels (+ planar base joints).
        self._read = [self._lift, *self._arm, *self._fingers, *self._wheels, *self._planar]
        self._position_joints = [self._lift, *self._arm, *self._fingers]
        p = self.params
        self._forces = [p.lift_effort_limit, *p.arm_effort_limit, p.finger_force, p.finger_force]
        self._configure_dynamics()
        # PyBullet places a floating base by its centre of mass, not by its link frame.
        self._com_offset = np.array(pb.getDynamicsInfo(self.body, -1, physicsClientId=self._cid)[3])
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
        self.gripper_velocity = 0.0
        """Rate of change of the finger opening at the last :meth:`state` read (m/s)."""
        self.base_height = 0.0
        """Height of the chassis frame above the floor at the last :meth:`state` read (m); 0
        for the kinematic base."""
        self.base_up = 1.0
        """z component of the chassis's up axis at the last :meth:`state` read (1: upright)."""
        self.finger_links = tuple(self._fingers)
        """Link indices of the two fingers."""
        self.ground_links = frozenset(self.links[n] for n in (
            "wheel_right", "wheel_left", "caster_front", "caster_rear"))
        """Link indices that touch the floor in normal driving (wheels and casters)."""

    # ------------------------------------------------------------------ set-up
    def _configure_dynamics(self) -> None:
        cid, body = self._cid, self.body
        for j in self.joints.values():
            pb.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        if self.base_model == "kinematic":
            # The planar joints carry the platform: nothing of it touches the floor.
            for name in ("chassis", "wheel_right", "wheel_left", "caster_front", "caster_rear"):
                pb.setCollisionFilterPair(body, self.sim.plane, self.links[name], -1, 0,
                                          physicsClientId=cid)
        else:
            # Torque control needs the default velocity motors switched off.
            pb.setJointMotorControlArray(body, self._wheels, pb.VELOCITY_CONTROL,
                                         forces=[0.0, 0.0], physicsClientId=cid)

    # ------------------------------------------------------------------ reset
    def reset(self, platform_pose: np.ndarray, arm_position: np.ndarray,
              gripper_opening: float) -> None:
        """Place the robot at rest at ``platform_pose = (x, y, z, theta)`` with arm ``q1..q5``."""
        x, y, z, theta = (float(v) for v in platform_pose)
        cid, body = self._cid, self.body
        if self.base_model == "kinematic":
            for j, v in zip(self._planar, (x, y, theta), strict=True):
                pb.resetJointState(body, j, v, 0.0, physicsClientId=cid)
        else:
            orn = pb.getQuaternionFromEuler((0, 0, theta))
            com = kinematics.rotation_z(theta) @ self._com_offset + (x, y, 0.0)
            pb.resetBasePositionAndOrientation(body, com, orn, physicsClientId=cid)
            pb.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=cid)
        for j in self._wheels:
            pb.resetJointState(body, j, 0.0, 0.0, physicsClientId=cid)
        half = gripper_opening / 2
        targets = [z, *(float(v) for v in arm_position), half, half]
        for j, v in zip(self._position_joints, targets, strict=True):
            pb.resetJointState(body, j, v, 0.0, physicsClientId=cid)
        self._targets = targets
        self._planar_read = None
        self._unicycle = (x, y, theta)
        self._command = np.zeros(8)
        self._wheel_target = [0.0, 0.0]
        self.wheel_pid.reset()
        self.gripper_velocity = 0.0
        self._set_position_motors([0.0] * len(targets))
        if self.base_model == "kinematic":
            pb.setJointMotorControlArray(body, self._planar + self._wheels, pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0] * 5,
                                         forces=[1e5, 1e5, 1e5, 1.0, 1.0], physicsClientId=cid)
        elif self.wheel_control == "motor":
            # Motor settings are not part of a saved state: set them, or an earlier episode's
            # wheel targets would drive the first step of this one.
            pb.setJointMotorControlArray(body, self._wheels, pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0, 0.0],
                                         forces=[self.params.wheel_effort_limit] * 2,
                                         physicsClientId=cid)
        else:
            pb.setJointMotorControlArray(body, self._wheels, pb.VELOCITY_CONTROL,
                                         forces=[0.0, 0.0], physicsClientId=cid)

    # ------------------------------------------------------------------ control
    def _set_position_motors(self, velocities: list[float]) -> None:
        # By position (targets, velocities, forces, gains, client), as in _step_wheel_pid.
        pb.setJointMotorControlArray(self.body, self._position_joints, pb.POSITION_CONTROL,
                                     self._targets, velocities, self._forces, self._gains,
                                     self._vgains, self._cid)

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
                pb.setJointMotorControlArray(
                    self.body, self._wheels, pb.VELOCITY_CONTROL,
                    targetVelocities=self._wheel_target,
                    forces=[p.wheel_effort_limit] * 2, physicsClientId=self._cid)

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
            actual = [s[0] for s in pb.getJointStates(self.body, self._planar, physicsClientId=self._cid)]
        # Velocities that land the planar joints on the reference at the step's end.
        ux, uy, uth = self._unicycle
        velocity = [(ux - actual[0]) / dt, (uy - actual[1]) / dt, (uth - actual[2]) / dt]
        pb.setJointMotorControlArray(
            self.body, self._planar + self._wheels, pb.VELOCITY_CONTROL,
            targetVelocities=[*velocity, qdot_r, qdot_l],
            forces=[1e5, 1e5, 1e5, 1.0, 1.0], physicsClientId=self._cid)

    def step(self) -> None:
        """Run one control step of physics (all sub-steps)."""
        self._planar_read = None
        if self.base_model == "wheels" and self.wheel_control == "pid":
            self._step_wheel_pid()
        else:
            self.sim.step()

    def _step_wheel_pid(self) -> None:
        """Sub-steps with the incremental wheel PID, eqs. (38)-(39), at every physics step.

        This is :class:`~purl_gym.control.IncrementalPID` unrolled into scalar arithmetic for
        the two wheels (same operations in the same order, so the same numbers); its state is
        written back to :attr:`wheel_pid` at the end. Arguments by position, as in :meth:`state`.
        """
        pid, body, cid, wheels = self.wheel_pid, self.body, self._cid, self._wheels
        n0, n1, n2 = pid.nu.tolist()
        lim_r, lim_l = pid.limit.tolist()
        m_r, m_l = pid.output.tolist()
        e1_r, e1_l = pid._e1.tolist()
        e2_r, e2_l = pid._e2.tolist()
        t_r, t_l = self._wheel_target
        get_states, set_motors, step = pb.getJointStates, pb.setJointMotorControlArray, \
            pb.stepSimulation
        # Positional arguments are parsed faster than keywords; torque control reads the
        # forces only, the target and gain entries are placeholders.
        torque_mode, zeros = pb.TORQUE_CONTROL, (0.0, 0.0)
        for _ in range(self.sim.substeps):
            (_, rate_r, _, _), (_, rate_l, _, _) = get_states(body, wheels, cid)
            e_r, e_l = t_r - rate_r, t_l - rate_l
            m_r += n0 * e_r + n1 * e1_r + n2 * e2_r  # eq. (39)
            m_l += n0 * e_l + n1 * e1_l + n2 * e2_l
            # The clamp by comparisons: min/max calls cost more than the PID arithmetic.
            m_r = -lim_r if m_r < -lim_r else lim_r if m_r > lim_r else m_r
            m_l = -lim_l if m_l < -lim_l else lim_l if m_l > lim_l else m_l
            e2_r, e1_r, e2_l, e1_l = e1_r, e_r, e1_l, e_l
            set_motors(body, wheels, torque_mode, zeros, zeros, (m_r, m_l), zeros, zeros, cid)
            step(cid)
        pid.output = np.array([m_r, m_l])
        pid._e1, pid._e2 = np.array([e1_r, e1_l]), np.array([e2_r, e2_l])

    # ------------------------------------------------------------------ read-out
    def state(self) -> RobotState:
        """Read the current :class:`~purl_gym.robots.state.RobotState`."""
        # The per-step PyBullet calls pass their arguments by position: keyword parsing costs
        # about 0.5 us a call, a tenth of a small call.
        cid, body = self._cid, self.body
        q, dq, _, _ = zip(*pb.getJointStates(body, self._read, cid), strict=True)
        if self.base_model == "kinematic":
            x, y, theta = q[10:13]
            xd, yd, thetad = dq[10:13]
            base_z, base_zd = 0.0, 0.0
            self._planar_read = (x, y, theta)  # reused by the next apply_command
        else:
            com, orn = pb.getBasePositionAndOrientation(body, cid)
            lin, ang = pb.getBaseVelocity(body, cid)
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
            thetad = wz
            self.base_height, self.base_up = base_z, r22
        nu = math.cos(theta) * xd + math.sin(theta) * yd  # eq. (4): J_p^+ = J_p^T
        link = pb.getLinkState(body, self._tool, 1, 1, cid)  # with velocity and forward kinematics
        self.gripper_velocity = dq[6] + dq[7]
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
        )

    def contact_bodies(self) -> set[int]:
        """Bodies other than the robot itself that touch it."""
        return {c[2] for c in pb.getContactPoints(bodyA=self.body, physicsClientId=self._cid)
                if c[2] != self.body}

    def finger_contacts(self, body: int) -> tuple[bool, bool]:
        """Whether each finger touches ``body``."""
        return tuple(bool(pb.getContactPoints(self.body, body, linkIndexA=f,
                                              physicsClientId=self._cid))
                     for f in self._fingers)
