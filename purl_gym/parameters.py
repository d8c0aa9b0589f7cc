"""Robot parameters of PURL-II: the single source of truth.

Every geometric, kinematic and physical constant of the robot lives here. The analytic
kinematics (:mod:`purl_gym.kinematics`), the URDF generator (:mod:`purl_gym.robots.urdf`)
and the simulation read these dataclasses; a test regenerates the shipped URDFs from them
so the two cannot drift.

Two named sets exist (``docs/papers/purl2.md`` §2.6):

``purl2``
    The "ROB3-like" physical robot: d1 = 0.10, a2 = a3 = 0.22, d5 = 0.10 m, lift
    z in [0.6, 1.3] m, wheel radius r = 0.075 m, half-track l = 0.225 m.
``paper-sim``
    The geometry of the paper's simulations (Figs. 10-12): a2 = a3 = 1 m, d1 = d5 = 0,
    lift z in [0.7, 1.3] m, on the same platform.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from purl_gym.validation import real_number

__all__ = ["COORDINATE_LIMIT", "PARAMETER_SETS", "RobotParameters", "get_parameters"]

_DEG = math.pi / 180.0

COORDINATE_LIMIT = 1e6
"""Largest magnitude of a position (m), an angle (rad) or a rate that the analytic functions
(kinematics, measures) accept: a thousand times the 100 m arena across, where float64 still
resolves 1.2e-10 (m or rad), below a nanometre, so a result near the limit keeps even the
robot's smallest part (the 0.075 m wheel) to 2e-9 of its size. Float64's spacing is the magnitude
times 2.2e-16: beyond about 1e16 m it loses the whole arm (a metre) in rounding, and at 1e30 m
it is 1.4e14 m, so a goal there is no place at all at the robot's scale."""

_LIMITS: dict[str, tuple[float, float, bool, str]] = {
    # field class: (low, high, low excluded, why)
    "length": (0.0, 10.0, True, "a length of a mobile manipulator, m"),
    "offset": (0.0, 10.0, False, "a D-H offset, m; 0 allowed"),
    "angle": (-2 * math.pi, 2 * math.pi, False, "a joint limit, rad"),
    "speed": (0.0, 100.0, True, "a motor speed limit, m/s or rad/s"),
    "effort": (0.0, 1e4, True, "a motor force or torque limit, N or N m"),
    "mass": (0.0, 1000.0, True, "the mass of a part, kg"),
    "inertia": (0.0, 10.0, True, "a wheel's spin inertia, kg m^2"),
}
"""Physically meaningful ranges of the parameters, per kind of field: a robot this library's
physics (PyBullet at 4 ms sub-steps, the 50 m arena) simulates faithfully. Zero or negative
lengths, masses and limits have no meaning; beyond these upper ends a typo is likelier than a
robot."""

_FIELD_KINDS: dict[str, str] = {
    "d1": "offset", "d5": "offset", "a2": "length", "a3": "length",
    "arm_lower": "angle", "arm_upper": "angle", "arm_velocity_limit": "speed",
    "arm_effort_limit": "effort", "lift_range": "offset", "lift_speed_limit": "speed",
    "lift_effort_limit": "effort", "wheel_radius": "length", "half_track": "length",
    "wheel_rate_limit": "speed", "wheel_effort_limit": "effort",
    "wheel_spin_inertia": "inertia", "platform_size": "length", "caster_offset": "length",
    "platform_mass": "mass", "wheel_mass": "mass", "lift_mass": "mass", "link_masses": "mass",
    "link_radius": "length", "finger_length": "length", "finger_travel": "length",
    "finger_force": "effort", "finger_mass": "mass",
}
"""The kind of every numeric field of :class:`RobotParameters` (its limits: :data:`_LIMITS`)."""


def _check_field(name: str, value: object) -> None:
    """Refuse a parameter field (a number or a tuple of numbers) outside its kind's limits."""
    low, high, open_low, why = _LIMITS[_FIELD_KINDS[name]]
    several = isinstance(value, tuple | list)
    for i, entry in enumerate(value if several else (value,)):
        label = f"{name}[{i}]" if several else name
        real_number(entry, label, low, high, why, open_low=open_low)


@dataclass(frozen=True)
class RobotParameters:
    """All constants of one PURL-II variant. Lengths in metres, angles in radians, SI units.

    Frames (docs/papers/purl2.md §0): world {0} z up, heading theta counter-clockwise about +z. The
    platform frame {1} sits on the platform's yaw axis at the top of the lift (height ``z``);
    the arm base is at the {1} origin. The right wheel is on the body -y side.
    """

    name: str
    # --- task robot, standard D-H table of docs/papers/purl2.md §2.2 ---
    d1: float
    """Waist-to-shoulder height (m)."""
    a2: float
    """Upper-arm length (m)."""
    a3: float
    """Forearm length (m)."""
    d5: float
    """Wrist centre to tool point along the approach axis (m)."""
    arm_lower: tuple[float, float, float, float, float]
    """Lower joint limits of q1..q5 (rad)."""
    arm_upper: tuple[float, float, float, float, float]
    """Upper joint limits of q1..q5 (rad)."""
    arm_velocity_limit: tuple[float, float, float, float, float]
    """Joint-speed limits of q1..q5 (rad/s)."""
    arm_effort_limit: tuple[float, float, float, float, float]
    """Joint-torque limits of q1..q5 (N m)."""
    # --- ball-screw lift ---
    lift_range: tuple[float, float]
    """Height of the platform frame {1} above the floor (m)."""
    lift_speed_limit: float
    """Lift speed limit (m/s)."""
    lift_effort_limit: float
    """Lift force limit (N)."""
    # --- differential-drive platform ---
    wheel_radius: float
    """Driven-wheel radius r (m)."""
    half_track: float
    """Half the distance between the driven wheels, l (m)."""
    wheel_rate_limit: float
    """Wheel angular-speed limit (rad/s)."""
    wheel_effort_limit: float
    """Wheel torque limit (N m)."""
    wheel_spin_inertia: float
    """Inertia about the wheel axle, motor rotor reflected through the gearbox included (kg m^2)."""
    platform_size: tuple[float, float, float]
    """Chassis box (length, width, height) (m)."""
    caster_offset: float
    """Distance of the front and rear casters from the yaw axis (m)."""
    # --- masses (kg) ---
    platform_mass: float
    wheel_mass: float
    lift_mass: float
    link_masses: tuple[float, float, float, float, float]
    """Masses of the links moved by q1..q5 (kg)."""
    link_radius: float
    """Radius of the cylinders drawn for the arm links (m)."""
    # --- gripper ---
    finger_length: float
    """Length of each finger along the approach axis (m); the fingertips end at the tool point."""
    finger_travel: float
    """Opening of one finger from the closed position (m); full stroke is twice this."""
    finger_force: float
    """Force limit of each finger (N)."""
    finger_mass: float

    def __post_init__(self) -> None:
        for name in _FIELD_KINDS:
            _check_field(name, getattr(self, name))
        if not self.lift_range[0] < self.lift_range[1]:
            raise ValueError(f"lift_range must be (low, high) with low < high, got {self.lift_range}")
        if any(lo >= hi for lo, hi in zip(self.arm_lower, self.arm_upper, strict=True)):
            raise ValueError("every arm_lower limit must be below its arm_upper limit")

    # ------------------------------------------------------------------ derived values
    @property
    def arm_reach(self) -> float:
        """Largest distance from the shoulder to the tool point, a2 + a3 + d5 (m)."""
        return self.a2 + self.a3 + self.d5

    @property
    def max_speed(self) -> float:
        """Platform forward speed with both wheels at their rate limit, r * qdot_max (m/s)."""
        return self.wheel_radius * self.wheel_rate_limit

    @property
    def arm_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """Arm joint limits as two float arrays of shape (5,)."""
        return np.asarray(self.arm_lower, float), np.asarray(self.arm_upper, float)

    def replace(self, **changes: object) -> RobotParameters:
        """Return a copy with some fields changed (used for domain randomisation)."""
        return dataclasses.replace(self, **changes)

    def as_dict(self) -> dict[str, object]:
        """Plain-dict view (for ``purl-gym info`` and saved configs)."""
        return dataclasses.asdict(self)


def _deg(*values: float) -> tuple[float, ...]:
    return tuple(v * _DEG for v in values)


PURL2 = RobotParameters(
    name="purl2",
    d1=0.10,
    a2=0.22,
    a3=0.22,
    d5=0.10,
    arm_lower=_deg(-150, -30, 0, -120, -180),
    arm_upper=_deg(150, 120, 150, 120, 180),
    arm_velocity_limit=(1.5, 1.5, 1.5, 2.0, 2.0),
    arm_effort_limit=(40.0, 40.0, 25.0, 10.0, 5.0),
    lift_range=(0.6, 1.3),
    lift_speed_limit=0.25,
    lift_effort_limit=400.0,
    wheel_radius=0.075,
    half_track=0.225,
    wheel_rate_limit=12.0,
    wheel_effort_limit=20.0,
    wheel_spin_inertia=0.02,
    platform_size=(0.60, 0.40, 0.30),
    caster_offset=0.22,
    platform_mass=40.0,
    wheel_mass=1.0,
    lift_mass=4.0,
    link_masses=(1.5, 1.2, 0.8, 0.3, 0.2),
    link_radius=0.025,
    finger_length=0.06,
    finger_travel=0.04,
    finger_force=40.0,
    finger_mass=0.05,
)

PAPER_SIM = PURL2.replace(
    name="paper-sim",
    d1=0.0,
    a2=1.0,
    a3=1.0,
    d5=0.0,
    arm_lower=_deg(-180, -90, -180, -180, -180),
    arm_upper=_deg(180, 180, 180, 180, 180),
    lift_range=(0.7, 1.3),
    # One-metre links: light links and a heavier chassis keep the robot standing.
    link_masses=(1.0, 0.8, 0.5, 0.1, 0.1),
    platform_mass=80.0,
    arm_effort_limit=(120.0, 200.0, 80.0, 10.0, 5.0),
)

PARAMETER_SETS: dict[str, RobotParameters] = {p.name: p for p in (PURL2, PAPER_SIM)}


def get_parameters(name: str | RobotParameters = "purl2") -> RobotParameters:
    """Return the parameter set called ``name`` (``"purl2"`` or ``"paper-sim"``).

    A :class:`RobotParameters` instance passes through unchanged, so every function that
    takes ``params`` accepts either a name or a set.

    Raises
    ------
    ValueError
        If ``name`` is not a known parameter-set name.
    """
    if isinstance(name, RobotParameters):
        return name
    try:
        return PARAMETER_SETS[name]
    except (KeyError, TypeError):
        known = ", ".join(repr(k) for k in PARAMETER_SETS)
        raise ValueError(f"unknown robot parameter set {name!r}; expected one of {known}") from None
