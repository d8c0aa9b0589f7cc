"""Control-affine systems with outputs, the objects the endogenous measures are defined on.

A system is ``z' = f(z) + g(z) u``, ``y = h(z)`` (measures paper, eq. 6). Besides the vector
field, a :class:`ControlAffineSystem` provides what the variational system (8) needs: the state
Jacobian ``A = d(f + g u)/dz``, the input matrix ``B = g(z)`` and the output Jacobian
``C = dh/dz``. Every method broadcasts over leading batch dimensions (``z`` of shape
``(..., n)``, ``u`` of shape ``(..., m)``).

Systems defined here:

* :class:`WheeledJack`: the unicycle with a vertical one-DOF jack of eq. (5), the paper's
  example of a controllable robot whose classical Jacobian is singular everywhere;
* :class:`KinematicPurl2`: the kinematic PURL-II, a unicycle platform with the lift and the arm
  joints as integrators, the output the tool-point position or pose from
  :mod:`purl_gym.kinematics`.

Both are :class:`UnicycleSystem` instances, whose transition matrix is known in closed form
(``docs/papers/measures.md`` §8.5); :mod:`purl_gym.metrics.endogenous` then computes the
Gramian by quadrature instead of integrating the Lyapunov equation. The dynamic MK robot lives
in :mod:`purl_gym.metrics.mk`, whose :func:`~purl_gym.metrics.mk.make_system` builds any of them
by name.
"""

from __future__ import annotations

import abc
import functools
from typing import ClassVar

import numpy as np

from purl_gym.kinematics import as_array, ee_pose, ee_position, whole_body_jacobian
from purl_gym.parameters import RobotParameters, get_parameters

__all__ = [
    "ControlAffineSystem",
    "KinematicPurl2",
    "UnicycleSystem",
    "WheeledJack",
]


class ControlAffineSystem(abc.ABC):
    """``z' = f(z) + g(z) u``, ``y = h(z)`` with the derivatives of the variational system (8).

    Subclasses set :attr:`state_names`, :attr:`input_names`, :attr:`output_names` and
    :attr:`platform_inputs`, and implement :meth:`drift`, :meth:`input_matrix`,
    :meth:`state_jacobian`, :meth:`output` and :meth:`output_jacobian`.
    """

    name: ClassVar[str] = "system"
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    platform_inputs: tuple[int, ...] = ()
    """Indices of the platform's controls; the platform mobility varies only these."""

    @property
    def platform_outputs(self) -> tuple[int, ...]:
        """Indices of the outputs the platform itself owns (all of them by default)."""
        return tuple(range(self.output_dim))

    @property
    def state_dim(self) -> int:
        """Dimension ``n`` of the state."""
        return len(self.state_names)

    @property
    def input_dim(self) -> int:
        """Number ``m`` of controls."""
        return len(self.input_names)

    @property
    def output_dim(self) -> int:
        """Dimension ``r`` of the output."""
        return len(self.output_names)

    def initial_state(self) -> np.ndarray:
        """The default initial state ``z0`` (the origin), shape ``(n,)``."""
        return np.zeros(self.state_dim)

    def check_state(self, z: object) -> np.ndarray:
        """``z`` as a finite float array of shape ``(..., n)``; raises ValueError otherwise."""
        return as_array(z, self.state_dim, f"{self.name} state")

    def check_input(self, u: object) -> np.ndarray:
        """``u`` as a finite float array of shape ``(..., m)``; raises ValueError otherwise."""
        return as_array(u, self.input_dim, f"{self.name} input")

    @abc.abstractmethod
    def drift(self, z: np.ndarray) -> np.ndarray:
        """Drift ``f(z)``, shape ``(..., n)``."""

    @abc.abstractmethod
    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        """Input matrix ``g(z)`` (``B(t)`` of the variational system), shape ``(..., n, m)``."""

    @abc.abstractmethod
    def state_jacobian(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``A = d(f(z) + g(z) u)/dz``, shape ``(..., n, n)``."""

    @abc.abstractmethod
    def output(self, z: np.ndarray) -> np.ndarray:
        """Output ``y = h(z)``, shape ``(..., r)``."""

    @abc.abstractmethod
    def output_jacobian(self, z: np.ndarray) -> np.ndarray:
        """Output Jacobian ``C = dh/dz``, shape ``(..., r, n)``."""

    def vector_field(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``f(z) + g(z) u``, shape ``(..., n)``."""
        return self.drift(z) + np.einsum("...ij,...j->...i", self.input_matrix(z), u)

    def field(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``f(z) + g(z) u`` on arrays the integrators have already validated, shape ``(..., n)``.

        The Runge-Kutta trajectory pass calls this at every stage; systems with a cheaper
        unchecked field override it.
        """
        return self.vector_field(z, u)

    def linearize(
        self, z: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(F, A, B)``: the vector field, its state Jacobian and the input matrix at ``(z, u)``.

        The integrators call this once per stage with arrays they have already validated;
        systems override it to share work and may skip validation there.
        """
        return self.vector_field(z, u), self.state_jacobian(z, u), self.input_matrix(z)

    def classical_jacobian(self, z: np.ndarray) -> np.ndarray:
        """The mobile-manipulator Jacobian of eq. (3), ``J = C(z) g(z)``, shape ``(..., r, m)``.

        For a kinematic system this is ``[dk/dq G(q), dk/dx]``: the output rate per unit
        control at ``z``. For a dynamic system with a position output it is 0 (forces do not
        move positions instantaneously).
        """
        z = self.check_state(z)
        return self.output_jacobian(z) @ self.input_matrix(z)


class UnicycleSystem(ControlAffineSystem):
    """A unicycle platform plus integrators, with no drift: the systems of docs/papers/measures.md §8.5.

    The state holds the platform position ``(x, y)`` at indices :attr:`x_index`,
    :attr:`y_index`, the heading at :attr:`theta_index` and integrators ``s_i`` elsewhere.
    The controls are ``(nu, omega, v_1, ..., v_p)``::

        x' = nu cos(theta),  y' = nu sin(theta),  theta' = omega,  s_i' = v_i

    The variational system has the closed-form transition matrix (docs/papers/measures.md §8.5)::

        Phi(T, s) = I + (x(T) - x(s)) e_y e_theta^T - (y(T) - y(s)) e_x e_theta^T

    which :meth:`transported_input_matrix` applies to the input matrix.
    """

    x_index: ClassVar[int] = 0
    y_index: ClassVar[int] = 1
    theta_index: ClassVar[int] = 2

    @functools.cached_property
    def integrator_indices(self) -> tuple[int, ...]:
        """State indices of the integrators, in the order of the controls ``v_i``."""
        skip = {self.x_index, self.y_index, self.theta_index}
        return tuple(i for i in range(self.state_dim) if i not in skip)

    @functools.cached_property
    def unicycle_order(self) -> np.ndarray:
        """Permutation taking ``(x, y, theta, s_1..s_p)`` to the state order."""
        return np.argsort([self.x_index, self.y_index, self.theta_index, *self.integrator_indices])

    @functools.cached_property
    def _constant_inputs(self) -> np.ndarray:
        """The constant entries of ``g``: the heading and integrator rows."""
        g = np.zeros((self.state_dim, self.input_dim))
        g[self.theta_index, 1] = 1.0
        g[list(self.integrator_indices), range(2, self.input_dim)] = 1.0
        return g

    def drift(self, z: np.ndarray) -> np.ndarray:
        return np.zeros_like(self.check_state(z))

    def input_matrix(self, z: np.ndarray) -> np.ndarray:
        return self._input_matrix(self.check_state(z))

    def _input_matrix(self, z: np.ndarray) -> np.ndarray:
        theta = z[..., self.theta_index]
        g = np.empty((*theta.shape, self.state_dim, self.input_dim))
        g[...] = self._constant_inputs
        g[..., self.x_index, 0] = np.cos(theta)
        g[..., self.y_index, 0] = np.sin(theta)
        return g

    def vector_field(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        z, u = self.check_state(z), self.check_input(u)
        theta = z[..., self.theta_index]
        rate = np.zeros(np.broadcast_shapes(z.shape, (*u.shape[:-1], self.state_dim)))
        rate[..., self.x_index] = u[..., 0] * np.cos(theta)
        rate[..., self.y_index] = u[..., 0] * np.sin(theta)
        rate[..., self.theta_index] = u[..., 1]
        rate[..., list(self.integrator_indices)] = u[..., 2:]
        return rate

    def state_jacobian(self, z: np.ndarray, u: np.ndarray) -> np.ndarray:
        z, u = self.check_state(z), self.check_input(u)
        theta = z[..., self.theta_index]
        batch = np.broadcast_shapes(z.shape[:-1], u.shape[:-1])
        a = np.zeros((*batch, self.state_dim, self.state_dim))
        a[..., self.x_index, self.theta_index] = -u[..., 0] * np.sin(theta)
        a[..., self.y_index, self.theta_index] = u[..., 0] * np.cos(theta)
        return a

    def transported_input_matrix(self, z_end: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``Phi(T, s) B(s)`` in closed form from the states ``z(T)`` and ``z(s)``.

        ``Phi(T, s) = I + ((x(T) - x(s)) e_y - (y(T) - y(s)) e_x) e_theta^T`` and the heading
        row of ``B`` is the yaw-rate control, so only the ``omega`` column changes::

            Phi B = B + (-(y(T) - y(s)), x(T) - x(s)) in rows (x, y) of column omega

        Shape ``(..., n, m)``. The arrays are trusted (the quadrature loop validated them).
        """
        g = self._input_matrix(z)
        g[..., self.x_index, 1] -= z_end[..., self.y_index] - z[..., self.y_index]
        g[..., self.y_index, 1] += z_end[..., self.x_index] - z[..., self.x_index]
        return g


class WheeledJack(UnicycleSystem):
    """The wheeled jack of eq. (5): a unicycle with a vertical one-DOF jack.

    State ``(q1, q2, q3, x)``, controls ``(u1, u2, v)``, output ``y = (q1, q2, x)``::

        q1' = u1 cos q3,  q2' = u1 sin q3,  q3' = u2,  x' = v

    Its classical Jacobian ``J = [[cos q3, 0, 0], [sin q3, 0, 0], [0, 0, 1]]`` is singular at
    every state although the jack reaches every point of its task space.
    """

    name = "wheeled-jack"
    state_names = ("q1", "q2", "q3", "x")
    input_names = ("u1", "u2", "v")
    output_names = ("q1", "q2", "x")
    platform_inputs = (0, 1)

    @property
    def platform_outputs(self) -> tuple[int, ...]:
        """The unicycle owns ``(q1, q2)``; the jack's height is the manipulator's."""
        return (0, 1)

    def output(self, z: np.ndarray) -> np.ndarray:
        return self.check_state(z)[..., [0, 1, 3]]

    def output_jacobian(self, z: np.ndarray) -> np.ndarray:
        z = self.check_state(z)
        c = np.zeros((*z.shape[:-1], 3, 4))
        c[..., 0, 0] = c[..., 1, 1] = c[..., 2, 3] = 1.0
        return c


class KinematicPurl2(UnicycleSystem):
    """The kinematic PURL-II: unicycle platform, lift and arm joints as integrators.

    State ``z = (x, y, z, theta, q1..q5)`` (the pose-rate columns of
    :func:`purl_gym.kinematics.whole_body_jacobian`), controls
    ``u = (nu, omega, nu_z, qdot_1..qdot_5)`` (:attr:`purl_gym.robots.state.RobotState.command`).
    The output is the world position of the tool point (``output="position"``, r = 3) or its
    position and orientation (``output="pose"``, r = 6; rows ``(v; omega)`` of the geometric
    Jacobian, the paper's ``[J1; J2]`` of eq. 18).

    Parameters
    ----------
    params
        PURL-II parameter set (name or :class:`~purl_gym.parameters.RobotParameters`).
    output
        ``"position"`` or ``"pose"``.
    """

    name = "purl2"
    theta_index = 3
    state_names = ("x", "y", "z", "theta", "q1", "q2", "q3", "q4", "q5")
    input_names = ("nu", "omega", "nu_z", "qdot1", "qdot2", "qdot3", "qdot4", "qdot5")
    platform_inputs = (0, 1, 2)

    def __init__(self, params: RobotParameters | str = "purl2", output: str = "position") -> None:
        if output not in ("position", "pose"):
            raise ValueError(f"output must be 'position' or 'pose', got {output!r}")
        self.params = get_parameters(params)
        self.output_kind = output
        self.output_names = ("x", "y", "z") + (("rx", "ry", "rz") if output == "pose" else ())

    def initial_state(self) -> np.ndarray:
        """Platform at the origin heading +x, lift at its lowest, arm ``(0, 60, 90, 0, 0)`` deg
        (elbow bent, away from the arm's singularities, inside both sets' joint limits)."""
        z = np.zeros(self.state_dim)
        z[2] = self.params.lift_range[0]
        z[5], z[6] = np.pi / 3, np.pi / 2
        return z

    @property
    def platform_outputs(self) -> tuple[int, ...]:
        """The platform (with its lift) moves the tool point in x, y, z and yaws it."""
        return (0, 1, 2) if self.output_kind == "position" else (0, 1, 2, 5)

    def output(self, z: np.ndarray) -> np.ndarray:
        """Tool-point position, followed for ``output="pose"`` by the rotation vector of R.

        The pose rows of :meth:`output_jacobian` are the spatial angular velocity
        ``]dR/dz R^T[`` (eq. 17), which is the derivative of the rotation vector only at
        ``R = I``: the task space is SE(3), the rotation vector merely a chart of it (singular
        at rotations by pi, where the axis is not recovered).
        """
        z = self.check_state(z)
        if self.output_kind == "position":
            return ee_position(z[..., :4], z[..., 4:], self.params)
        pos, rot = ee_pose(z[..., :4], z[..., 4:], self.params)
        # Rotation vector of R (log map), so that the pose output is a vector in R^6.
        angle = np.arccos(np.clip((np.trace(rot, axis1=-2, axis2=-1) - 1) / 2, -1.0, 1.0))
        axis = np.stack([rot[..., 2, 1] - rot[..., 1, 2], rot[..., 0, 2] - rot[..., 2, 0],
                         rot[..., 1, 0] - rot[..., 0, 1]], axis=-1)
        scale = np.where(angle > 1e-12, angle / (2 * np.sin(np.maximum(angle, 1e-12))), 0.5)
        return np.concatenate([pos, scale[..., None] * axis], axis=-1)

    def output_jacobian(self, z: np.ndarray) -> np.ndarray:
        z = self.check_state(z)
        jac = whole_body_jacobian(z[..., :4], z[..., 4:], self.params)
        return jac[..., :3, :] if self.output_kind == "position" else jac

