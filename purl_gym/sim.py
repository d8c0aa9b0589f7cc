"""A thin wrapper around one PyBullet physics client: lifecycle, bodies, joints, motors,
contacts and rendering. It is the only module of purl-gym that imports ``pybullet``.

Every call carries this client's id, so many simulations can live in one process.
``close()`` disconnects the client and is idempotent; the object also disconnects when it is
garbage-collected. The methods that run at every control step (joint states, motors, base
and link states, contacts, stepping) pass PyBullet their arguments by position: keyword
parsing costs about 0.5 us a call, a tenth of a small call.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

import numpy as np
import pybullet as pb

from purl_gym.parameters import COORDINATE_LIMIT
from purl_gym.validation import real_array, real_number, whole_number

__all__ = ["Camera", "Simulation", "quaternion_from_euler", "rotation_matrix"]


def quaternion_from_euler(euler: Sequence[float]) -> tuple[float, float, float, float]:
    """PyBullet's quaternion ``(x, y, z, w)`` of roll, pitch, yaw angles (rad)."""
    return pb.getQuaternionFromEuler(euler)


def rotation_matrix(quaternion: Sequence[float]) -> np.ndarray:
    """The 3x3 rotation matrix of a quaternion ``(x, y, z, w)`` (PyBullet's arithmetic)."""
    return np.asarray(pb.getMatrixFromQuaternion(quaternion)).reshape(3, 3)


CAMERA_DISTANCE_LIMIT = 1000.0
"""Farthest camera (m): ten times the 100 m arena across, beyond which the robot is below a
pixel."""


class Camera:
    """Camera placement for ``rgb_array`` frames.

    Parameters
    ----------
    distance, yaw, pitch
        Orbit distance (m) and angles (degrees) around the target, PyBullet's convention.
    target
        Point the camera looks at.
    follow
        If true, the target follows the robot's platform (set by the environment each frame).
    width, height
        Frame size in pixels.
    """

    def __init__(
        self,
        distance: float = 3.2,
        yaw: float = 45.0,
        pitch: float = -30.0,
        target: Sequence[float] = (0.5, 0.5, 0.5),
        follow: bool = False,
        width: int = 480,
        height: int = 360,
        fov: float = 50.0,
    ) -> None:
        width = whole_number(width, "frame width", 1)
        height = whole_number(height, "frame height", 1)
        self.distance = real_number(distance, "camera['distance']", 0.0, CAMERA_DISTANCE_LIMIT,
                                    "m, the arena in view", open_low=True)
        self.yaw = real_number(yaw, "camera['yaw']", -360.0, 360.0, "deg, a turn either way")
        self.pitch = real_number(pitch, "camera['pitch']", -360.0, 360.0,
                                 "deg, a turn either way")
        self.fov = real_number(fov, "camera['fov']", 0.0, 180.0, "deg", open_low=True,
                               open_high=True)
        self.target = real_array(target, "camera['target']", 3, COORDINATE_LIMIT,
                                 "the coordinate limit")
        if self.target.shape != (3,):
            raise ValueError(f"camera['target'] must be 3 finite numbers, got shape "
                             f"{self.target.shape}")
        self.follow, self.width, self.height = follow, width, height


class Simulation:
    """One PyBullet client with gravity, a fixed time step and a ground plane.

    Parameters
    ----------
    render_mode
        ``None`` or ``"rgb_array"`` connect in ``DIRECT`` mode (headless, TinyRenderer);
        ``"human"`` opens PyBullet's GUI and needs a display.
    timestep
        Physics step (s).
    substeps
        Physics steps per :meth:`step`.

    Raises
    ------
    RuntimeError
        For ``render_mode="human"`` when no display is available.
    """

    def __init__(self, render_mode: str | None = None, timestep: float = 1 / 250,
                 substeps: int = 10) -> None:
        if render_mode not in (None, "rgb_array", "human"):
            raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
        if timestep <= 0 or substeps < 1:
            raise ValueError(f"timestep must be > 0 and substeps >= 1, got {timestep}, {substeps}")
        if render_mode == "human" and sys.platform.startswith("linux") and \
                not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RuntimeError(
                "render_mode='human' opens PyBullet's GUI, which needs a display, and none is set "
                "(DISPLAY is empty). Use render_mode='rgb_array' for headless frames, or run under "
                "a display (for example xvfb-run)."
            )
        self.render_mode = render_mode
        self.timestep, self.substeps = timestep, substeps
        self._query_boxes: dict[tuple[float, ...], int] = {}
        self.client = pb.connect(pb.GUI if render_mode == "human" else pb.DIRECT)
        if self.client < 0:
            raise RuntimeError("could not connect to a PyBullet physics server")
        if render_mode == "human":
            pb.configureDebugVisualizer(pb.COV_ENABLE_GUI, 0, physicsClientId=self.client)
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)
        pb.setTimeStep(timestep, physicsClientId=self.client)
        # Pyramidal friction (two independent Coulomb rows per contact, as in MuJoCo's default
        # cone="pyramidal") instead of PyBullet's default cone: about a tenth less physics for
        # the wheeled base, with the same success rates of the planner policy (docs/performance.md).
        pb.setPhysicsEngineParameter(deterministicOverlappingPairs=1, enableConeFriction=0,
                                     physicsClientId=self.client)
        # 100 m square: the environments' observation bounds (+-50 m) stay on the floor.
        self.plane = self.create_box((100.0, 100.0, 0.1), (0, 0, -0.05), mass=0.0,
                                     color=(0.86, 0.86, 0.82, 1.0))

    # ------------------------------------------------------------------ lifecycle
    @property
    def connected(self) -> bool:
        """Whether the client is still connected."""
        return self.client >= 0 and pb.isConnected(physicsClientId=self.client)

    def close(self) -> None:
        """Disconnect the client (safe to call more than once)."""
        if self.client >= 0:
            if pb.isConnected(physicsClientId=self.client):
                pb.disconnect(physicsClientId=self.client)
            self.client = -1

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: pybullet may already be gone
            pass

    def step(self) -> None:
        """Advance the physics by ``substeps`` time steps."""
        for _ in range(self.substeps):
            pb.stepSimulation(self.client)

    def step_once(self) -> None:
        """Advance the physics by one time step (a controller that acts at every sub-step)."""
        pb.stepSimulation(self.client)

    def save_state(self) -> int:
        """Snapshot the whole world in memory (positions, velocities, contacts)."""
        return pb.saveState(physicsClientId=self.client)

    def restore_state(self, state_id: int) -> None:
        """Restore a snapshot from :meth:`save_state`, contact caches included.

        ``restoreState`` leaves the broadphase pairs of the current world alone, so two bodies
        that touched before the restore (say a cube held in the gripper) would keep their
        cached contact manifold and warm-start the next step from it. A collision pass right
        after the restore drops the pairs that do not overlap in the restored state, so what
        follows depends on the snapshot only.
        """
        pb.restoreState(stateId=state_id, physicsClientId=self.client)
        pb.performCollisionDetection(physicsClientId=self.client)

    # ------------------------------------------------------------------ scene objects
    def load_urdf(self, path: str, fixed_base: bool = False,
                  position: Sequence[float] = (0, 0, 0)) -> int:
        """Load a URDF and return its body id."""
        flags = pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_MAINTAIN_LINK_ORDER
        return pb.loadURDF(path, basePosition=position, useFixedBase=fixed_base, flags=flags,
                           physicsClientId=self.client)

    def create_box(self, size: Sequence[float], position: Sequence[float], mass: float = 0.0,
                   color: Sequence[float] = (0.6, 0.6, 0.6, 1.0), collision: bool = True,
                   lateral_friction: float | None = None) -> int:
        """Create a box body (``mass=0``: static). ``collision=False`` makes a visual-only marker."""
        half = [s / 2 for s in size]
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=self.client) \
            if collision else -1
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=color,
                                   physicsClientId=self.client)
        body = pb.createMultiBody(mass, col, vis, position, physicsClientId=self.client)
        if lateral_friction is not None:
            pb.changeDynamics(body, -1, lateralFriction=lateral_friction,
                              physicsClientId=self.client)
        return body

    def create_sphere_marker(self, radius: float, position: Sequence[float],
                             color: Sequence[float] = (0.1, 0.8, 0.1, 0.5)) -> int:
        """Create a visual-only sphere (a goal marker)."""
        vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=color,
                                   physicsClientId=self.client)
        return pb.createMultiBody(0.0, -1, vis, position, physicsClientId=self.client)

    def set_pose(self, body: int, position: Sequence[float],
                 orientation: Sequence[float] = (0, 0, 0, 1)) -> None:
        """Teleport a body and zero its velocity."""
        pb.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=self.client)
        pb.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)

    def set_base_velocity(self, body: int, linear: Sequence[float],
                          angular: Sequence[float]) -> None:
        """Set a body's base velocity (an impulse: the physics carries it on)."""
        pb.resetBaseVelocity(body, tuple(linear), tuple(angular), physicsClientId=self.client)

    def create_visual_box(self, half_extents: Sequence[float], position: Sequence[float],
                          frame_offset: Sequence[float] = (0.0, 0.0, 0.0),
                          color: Sequence[float] = (0.1, 0.8, 0.1, 0.7)) -> int:
        """Create a visual-only box whose shape is offset by ``frame_offset`` from its frame."""
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half_extents,
                                   visualFramePosition=frame_offset, rgbaColor=color,
                                   physicsClientId=self.client)
        return pb.createMultiBody(0.0, -1, vis, position, physicsClientId=self.client)

    def box_clearance(self, size: Sequence[float], position: Sequence[float], body: int,
                      orientation: Sequence[float] = (0, 0, 0, 1), within: float = 0.1) -> float:
        """Distance (m) from a box of ``size`` at ``position`` to the nearest link of ``body``,
        or ``within`` when no link is nearer (negative: they overlap). A query: no body is
        created or moved (the box is a collision shape of its own, made once per size)."""
        key = tuple(float(v) for v in size)
        if key not in self._query_boxes:
            self._query_boxes[key] = pb.createCollisionShape(
                pb.GEOM_BOX, halfExtents=[v / 2 for v in key], physicsClientId=self.client)
        points = pb.getClosestPoints(-1, body, within, collisionShapeA=self._query_boxes[key],
                                     collisionShapePositionA=tuple(position),
                                     collisionShapeOrientationA=tuple(orientation),
                                     physicsClientId=self.client)
        return min((point[8] for point in points), default=within)

    def body_state(self, body: int) -> tuple[tuple[float, ...], ...]:
        """Position, quaternion (x, y, z, w), linear and angular velocity of a body's base
        (PyBullet places a base by its centre of mass), as tuples of floats."""
        pos, orn = pb.getBasePositionAndOrientation(body, self.client)
        lin, ang = pb.getBaseVelocity(body, self.client)
        return pos, orn, lin, ang

    # ------------------------------------------------------------------ bodies and joints
    def joint_names(self, body: int) -> tuple[dict[str, int], dict[str, int]]:
        """``(joint name -> index, child link name -> index)`` of a multibody."""
        joints, links = {}, {}
        for j in range(pb.getNumJoints(body, physicsClientId=self.client)):
            info = pb.getJointInfo(body, j, physicsClientId=self.client)
            joints[info[1].decode()] = j
            links[info[12].decode()] = j
        return joints, links

    def links(self, body: int) -> range:
        """Link indices of a body, base (-1) included."""
        return range(-1, pb.getNumJoints(body, physicsClientId=self.client))

    def mass_and_inertia(self, body: int, link: int) -> tuple[float, tuple[float, float, float]]:
        """Mass (kg) and local inertia diagonal (kg m^2) of a link (-1: the base)."""
        info = pb.getDynamicsInfo(body, link, physicsClientId=self.client)
        return info[0], info[2]

    def friction(self, body: int, link: int = -1) -> float:
        """Lateral friction coefficient of a link (-1: the base)."""
        return pb.getDynamicsInfo(body, link, physicsClientId=self.client)[1]

    def centre_of_mass_offset(self, body: int) -> tuple[float, float, float]:
        """Offset of the base's centre of mass from its link frame, in the link frame (m)."""
        return pb.getDynamicsInfo(body, -1, physicsClientId=self.client)[3]

    def change_dynamics(self, body: int, link: int, **properties: object) -> None:
        """Set dynamics properties of a link (PyBullet's ``changeDynamics`` keywords)."""
        pb.changeDynamics(body, link, physicsClientId=self.client, **properties)

    def disable_collision(self, body_a: int, body_b: int, link_a: int, link_b: int) -> None:
        """Never let ``link_a`` of ``body_a`` collide with ``link_b`` of ``body_b``."""
        pb.setCollisionFilterPair(body_a, body_b, link_a, link_b, 0, physicsClientId=self.client)

    def reset_joint(self, body: int, joint: int, value: float, velocity: float = 0.0) -> None:
        """Teleport a joint to ``value`` with ``velocity``."""
        pb.resetJointState(body, joint, value, velocity, physicsClientId=self.client)

    def joint_states(self, body: int, joints: Sequence[int]) -> list[tuple]:
        """``(position, velocity, reaction forces, applied torque)`` of each joint."""
        return pb.getJointStates(body, joints, self.client)

    def link_state(self, body: int, link: int) -> tuple:
        """PyBullet's link state with velocities, forward kinematics computed now: world
        position [4], orientation [5], linear velocity [6], angular velocity [7]."""
        return pb.getLinkState(body, link, 1, 1, self.client)

    # ------------------------------------------------------------------ motors
    def set_velocity_motors(self, body: int, joints: Sequence[int], forces: Sequence[float],
                            velocities: Sequence[float] | None = None) -> None:
        """Velocity motors on ``joints`` with the given force limits; ``velocities=None``
        leaves the targets at zero (zero forces switch the motors off)."""
        if velocities is None:
            pb.setJointMotorControlArray(body, joints, pb.VELOCITY_CONTROL, forces=forces,
                                         physicsClientId=self.client)
        else:
            pb.setJointMotorControlArray(body, joints, pb.VELOCITY_CONTROL,
                                         targetVelocities=velocities, forces=forces,
                                         physicsClientId=self.client)

    def set_position_motors(self, body: int, joints: Sequence[int], targets: Sequence[float],
                            velocities: Sequence[float], forces: Sequence[float],
                            position_gains: Sequence[float], velocity_gains: Sequence[float]
                            ) -> None:
        """Position motors on ``joints``: targets, target velocities, force limits, gains."""
        pb.setJointMotorControlArray(body, joints, pb.POSITION_CONTROL, targets, velocities,
                                     forces, position_gains, velocity_gains, self.client)

    def set_torques(self, body: int, joints: Sequence[int], torques: Sequence[float],
                    _zeros: tuple[float, float] = (0.0, 0.0)) -> None:
        """Apply ``torques`` to two joints for the next time step (torque control reads the
        forces only; the target and gain entries are placeholders)."""
        pb.setJointMotorControlArray(body, joints, pb.TORQUE_CONTROL, _zeros, _zeros, torques,
                                     _zeros, _zeros, self.client)

    # ------------------------------------------------------------------ contacts
    def detect_collisions(self) -> None:
        """Compute the contacts of the current state without stepping."""
        pb.performCollisionDetection(physicsClientId=self.client)

    def contacts(self, body: int) -> list[tuple[int, int]]:
        """``(other body, link of body)`` of every contact point of ``body``."""
        return [(c[2], c[3]) for c in pb.getContactPoints(bodyA=body, physicsClientId=self.client)]

    # ------------------------------------------------------------------ GUI
    def point_gui_camera(self, camera: Camera) -> None:
        """Point the GUI's camera (``render_mode="human"``) like ``camera``."""
        pb.resetDebugVisualizerCamera(camera.distance, camera.yaw, camera.pitch,
                                      camera.target.tolist(), physicsClientId=self.client)

    # ------------------------------------------------------------------ rendering
    def render(self, camera: Camera) -> np.ndarray:
        """Render an RGB frame ``(height, width, 3)`` uint8 with TinyRenderer."""
        view = pb.computeViewMatrixFromYawPitchRoll(
            cameraTargetPosition=camera.target.tolist(), distance=camera.distance,
            yaw=camera.yaw, pitch=camera.pitch, roll=0, upAxisIndex=2,
            physicsClientId=self.client)
        proj = pb.computeProjectionMatrixFOV(fov=camera.fov, aspect=camera.width / camera.height,
                                             nearVal=0.05, farVal=50.0,
                                             physicsClientId=self.client)
        renderer = pb.ER_BULLET_HARDWARE_OPENGL if self.render_mode == "human" \
            else pb.ER_TINY_RENDERER
        _, _, rgba, _, _ = pb.getCameraImage(camera.width, camera.height, view, proj,
                                             renderer=renderer, physicsClientId=self.client)
        return np.asarray(rgba, dtype=np.uint8).reshape(camera.height, camera.width, 4)[..., :3]
