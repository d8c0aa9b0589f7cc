"""URDF of PURL-II, generated from :mod:`purl_gym.parameters`.

The shipped files in ``envs_assets/`` are this module's output (``purl-gym`` tests regenerate
them and compare), so the URDF and the analytic kinematics share one parameter source.

Two base variants exist:

``floating``
    The chassis is the root link. Two driven wheels (continuous joints) and two passive,
    frictionless ball casters touch the floor: the platform moves through real wheel contact
    and can slip (``base_model="wheels"``).
``planar``
    Three virtual joints ``base_x``, ``base_y`` (prismatic) and ``base_yaw`` (revolute) from a
    fixed world link carry the chassis. The simulation drives them with the unicycle model,
    which is ideal rolling without slip (``base_model="kinematic"``).

The arm follows the corrected standard D-H table of docs/papers/purl2.md §2.2. Link ``i`` has the
D-H frame ``i`` after joint ``i``: joint ``i`` turns about the z axis of its origin frame by
``sign_i * q_i`` after a fixed rotation ``offset_i``. The ``tool`` link is the tool point
(``d5`` along the approach axis from the wrist centre), with the rotation of eq. (12).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np

from purl_gym.files import write_text
from purl_gym.parameters import PARAMETER_SETS, RobotParameters, get_parameters

__all__ = ["BASE_VARIANTS", "ROBOT_LINKS", "assets_dir", "build_urdf", "urdf_path", "write_urdfs"]

BASE_VARIANTS = ("floating", "planar")
ROBOT_LINKS = ("chassis", "lift_link", "link1", "link2", "link3", "link4", "link5", "tool")

# (alpha_{i-1}, a_{i-1}, d_{i-1}) placing joint i, then (sign_i, offset_i): docs/papers/purl2.md §2.2.
_DH_SIGNS = (1, 1, -1, -1, 1)
_DH_OFFSETS = (0.0, 0.0, 0.0, math.pi / 2, -math.pi / 2)
_DH_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, 0.0)

_COLORS = {
    "chassis": "0.20 0.24 0.30 1",
    "wheel": "0.08 0.08 0.08 1",
    "caster": "0.5 0.5 0.5 1",
    "lift": "0.75 0.75 0.78 1",
    "arm": "0.95 0.55 0.10 1",
    "gripper": "0.25 0.25 0.25 1",
}


def _rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _rpy(rot: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) of a rotation matrix."""
    pitch = math.asin(max(-1.0, min(1.0, -rot[2, 0])))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(rot[2, 1], rot[2, 2])
        yaw = math.atan2(rot[1, 0], rot[0, 0])
    else:  # gimbal lock: put everything in yaw
        roll, yaw = 0.0, math.atan2(-rot[0, 1], rot[1, 1])
    return roll, pitch, yaw


def _fmt(*values: float) -> str:
    # Shortest round-trip repr: the URDF carries the parameters to full double precision.
    return " ".join(repr(0.0 if abs(v) < 1e-15 else float(v)) for v in values)


def _origin(xyz: tuple[float, float, float] = (0, 0, 0), rpy: tuple[float, float, float] = (0, 0, 0)
            ) -> str:
    return f'<origin xyz="{_fmt(*xyz)}" rpy="{_fmt(*rpy)}"/>'


def _box_inertia(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12)


def _cylinder_inertia(m: float, radius: float, length: float) -> tuple[float, float, float]:
    """About the centre; the cylinder's axis is local z."""
    side = m * (3 * radius**2 + length**2) / 12
    return (side, side, m * radius**2 / 2)


def _inertial(mass: float, diag: tuple[float, float, float],
              xyz: tuple[float, float, float] = (0, 0, 0)) -> str:
    """Inertial block; ``diag`` holds the principal moments about the link axes."""
    ixx, iyy, izz = (max(v, 1e-6) for v in diag)
    return (f"<inertial>{_origin(xyz)}<mass value=\"{_fmt(mass)}\"/>"
            f'<inertia ixx="{_fmt(ixx)}" ixy="0" ixz="0" iyy="{_fmt(iyy)}" iyz="0" izz="{_fmt(izz)}"/>'
            "</inertial>")


def _shape(kind: str, geometry: str, xyz=(0, 0, 0), rpy=(0, 0, 0), color: str | None = None
           ) -> str:
    material = f'<material name="c{color.replace(" ", "_")}"><color rgba="{color}"/></material>' \
        if color else ""
    return f"<{kind}>{_origin(xyz, rpy)}<geometry>{geometry}</geometry>{material}</{kind}>"


def _box(sx: float, sy: float, sz: float) -> str:
    return f'<box size="{_fmt(sx, sy, sz)}"/>'


def _cylinder(radius: float, length: float) -> str:
    return f'<cylinder radius="{_fmt(radius)}" length="{_fmt(length)}"/>'


def _link(name: str, body: str = "", contact: str = "") -> str:
    return f'  <link name="{name}">{body}{contact}</link>\n'


def _joint(name: str, kind: str, parent: str, child: str, xyz=(0, 0, 0), rpy=(0, 0, 0),
           axis: tuple[float, float, float] | None = None,
           limit: tuple[float, float, float, float] | None = None) -> str:
    out = f'  <joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
    out += _origin(xyz, rpy)
    if axis is not None:
        out += f'<axis xyz="{_fmt(*axis)}"/>'
    if limit is not None:
        lo, hi, effort, velocity = limit
        out += (f'<limit lower="{_fmt(lo)}" upper="{_fmt(hi)}" effort="{_fmt(effort)}" '
                f'velocity="{_fmt(velocity)}"/>')
    if kind != "fixed":
        out += '<dynamics damping="0.0" friction="0.0"/>'
    return out + "</joint>\n"


def _platform(p: RobotParameters) -> str:
    """Chassis, wheels, casters and mast. The chassis frame is on the yaw axis at floor level."""
    length, width, height = p.platform_size
    r, caster_r = p.wheel_radius, p.wheel_radius * 0.6
    bottom = r * 0.6
    box_centre = (0.0, 0.0, bottom + height / 2)
    mast_h = p.lift_range[0] - bottom - height
    mast = (f"<visual>{_origin((-0.06, 0, bottom + height + mast_h / 2))}"
            f"<geometry>{_box(0.06, 0.10, mast_h)}</geometry>"
            f'<material name="lift"><color rgba="{_COLORS["lift"]}"/></material></visual>') \
        if mast_h > 0 else ""
    body = (_inertial(p.platform_mass, _box_inertia(p.platform_mass, length, width, height),
                      box_centre)
            + _shape("visual", _box(length, width, height), box_centre, color=_COLORS["chassis"])
            + mast
            + _shape("collision", _box(length, width, height), box_centre))
    out = _link("chassis", body)
    wheel_w = 0.04
    for side, y in (("right", -p.half_track), ("left", p.half_track)):
        shape = _cylinder(r, wheel_w)
        # The spin inertia includes the reflected rotor; the radial moments are raised to
        # keep the tensor physical (triangle inequality), which only matters off-axis.
        spin = max(p.wheel_spin_inertia, p.wheel_mass * r**2 / 2)
        radial = max(_cylinder_inertia(p.wheel_mass, r, wheel_w)[0], 0.5 * spin + 1e-6)
        body = (_inertial(p.wheel_mass, (radial, spin, radial))
                + _shape("visual", shape, rpy=(math.pi / 2, 0, 0), color=_COLORS["wheel"])
                + _shape("collision", shape, rpy=(math.pi / 2, 0, 0)))
        contact = "<contact><lateral_friction value=\"1.0\"/><rolling_friction value=\"0.0\"/>" \
                  "<spinning_friction value=\"0.0\"/></contact>"
        out += _link(f"wheel_{side}", body, contact)
        # Joint axis +y: positive rate rolls the wheel forward (+x).
        out += _joint(f"wheel_{side}_joint", "continuous", "chassis", f"wheel_{side}",
                      xyz=(0, y, r), axis=(0, 1, 0),
                      limit=(0, 0, p.wheel_effort_limit, p.wheel_rate_limit))
    for name, x in (("caster_front", p.caster_offset), ("caster_rear", -p.caster_offset)):
        body = (_inertial(0.2, _box_inertia(0.2, caster_r, caster_r, caster_r))
                + _shape("visual", f'<sphere radius="{_fmt(caster_r)}"/>', color=_COLORS["caster"])
                + _shape("collision", f'<sphere radius="{_fmt(caster_r)}"/>'))
        contact = "<contact><lateral_friction value=\"0.0\"/><rolling_friction value=\"0.0\"/>" \
                  "<spinning_friction value=\"0.0\"/></contact>"
        out += _link(name, body, contact)
        out += _joint(f"{name}_joint", "fixed", "chassis", name, xyz=(x, 0, caster_r))
    return out


def _arm(p: RobotParameters) -> str:
    """Lift carriage, the five arm links, the tool frame and the two-finger gripper."""
    rad = p.link_radius
    lift_plate = (0.16, 0.16, 0.02)
    # The ball-screw column under the carriage slides inside the chassis mast (visual only);
    # long enough to reach the chassis top at the highest lift position.
    column = p.lift_range[1] - (p.wheel_radius * 0.6 + p.platform_size[2])
    body = (_inertial(p.lift_mass, _box_inertia(p.lift_mass, *lift_plate), (0, 0, -0.01))
            + _shape("visual", _box(*lift_plate), (0, 0, -0.01), color=_COLORS["lift"])
            + _shape("visual", _box(0.04, 0.07, column), (-0.06, 0, -column / 2),
                     color=_COLORS["lift"])
            + _shape("collision", _box(*lift_plate), (0, 0, -0.01)))
    out = _link("lift_link", body)
    out += _joint("lift", "prismatic", "chassis", "lift_link", axis=(0, 0, 1),
                  limit=(*p.lift_range, p.lift_effort_limit, p.lift_speed_limit))

    # Link geometry in each link's own D-H frame: (length along local x, offset along local z).
    a = (0.0, p.a2, p.a3, 0.0, 0.0)
    d_next = (p.d1, 0.0, 0.0, 0.0, p.d5)
    parent = "lift_link"
    for i in range(5):
        mass = p.link_masses[i]
        body = ""
        if i == 0:  # waist column, along the vertical local z up to the shoulder
            length = max(p.d1, 2 * rad)
            geom = _cylinder(rad * 1.4, length)
            body = (_inertial(mass, _cylinder_inertia(mass, rad * 1.4, length), (0, 0, length / 2))
                    + _shape("visual", geom, (0, 0, length / 2), color=_COLORS["arm"])
                    + _shape("collision", geom, (0, 0, length / 2)))
        elif a[i] > 0:  # upper arm / forearm along local x
            geom = _cylinder(rad, a[i])
            body = (_inertial(mass, _cylinder_inertia(mass, rad, a[i]), (a[i] / 2, 0, 0))
                    + _shape("visual", geom, (a[i] / 2, 0, 0), (0, math.pi / 2, 0), _COLORS["arm"])
                    + _shape("collision", geom, (a[i] / 2 + rad, 0, 0), (0, math.pi / 2, 0)))
        else:  # wrist links: a small joint housing
            geom = f'<sphere radius="{_fmt(rad)}"/>'
            body = (_inertial(mass, (0.4 * mass * rad**2,) * 3)
                    + _shape("visual", geom, color=_COLORS["arm"]))
        out += _link(f"link{i + 1}", body)
        if i == 0:
            xyz, rot = (0.0, 0.0, 0.0), _rot_z(_DH_OFFSETS[0])
        else:
            # Fixed part of A_i (standard D-H): Tz(d_i) Tx(a_i) Rx(alpha_i), then Rz(offset_{i+1}).
            xyz = (a[i - 1], 0.0, d_next[i - 1])
            rot = _rot_x(_DH_ALPHA[i - 1]) @ _rot_z(_DH_OFFSETS[i])
        out += _joint(f"joint{i + 1}", "revolute", parent, f"link{i + 1}", xyz=xyz, rpy=_rpy(rot),
                      axis=(0, 0, _DH_SIGNS[i]),
                      limit=(p.arm_lower[i], p.arm_upper[i], p.arm_effort_limit[i],
                             p.arm_velocity_limit[i]))
        parent = f"link{i + 1}"

    # Tool frame: Tz(d5) from the wrist centre; its z axis is the approach axis u.
    # Inertial origin at the link frame, so PyBullet's COM frame is the tool frame.
    out += _link("tool", _inertial(1e-3, (1e-7,) * 3))
    out += _joint("tool_joint", "fixed", "link5", "tool", xyz=(0, 0, p.d5), rpy=_rpy(_rot_x(0.0)))

    # Gripper: a palm finger_length behind the tool point; fingers slide along tool x.
    fl, ft = p.finger_length, 0.012
    palm = (2 * p.finger_travel + 2 * ft + 0.02, 0.05, 0.015)
    body = (_inertial(0.1, _box_inertia(0.1, *palm))
            + _shape("visual", _box(*palm), color=_COLORS["gripper"])
            + _shape("collision", _box(*palm)))
    out += _link("palm", body)
    out += _joint("palm_joint", "fixed", "tool", "palm", xyz=(0, 0, -fl - palm[2] / 2))
    finger = (ft, 0.03, fl)
    for name, sign in (("finger_a", 1.0), ("finger_b", -1.0)):
        centre = (sign * ft / 2, 0.0, palm[2] / 2 + fl / 2)
        body = (_inertial(p.finger_mass, _box_inertia(p.finger_mass, *finger), centre)
                + _shape("visual", _box(*finger), centre, color=_COLORS["gripper"])
                + _shape("collision", _box(*finger), centre))
        # Coulomb friction only: a finger face touches the cube at several points, whose lateral
        # friction already resists a twist; torsional (spinning) friction rows would add about
        # a tenth to the physics of a step with the cube held, for no change in the grasps.
        contact = "<contact><lateral_friction value=\"1.5\"/></contact>"
        out += _link(name, body, contact)
        out += _joint(f"{name}_joint", "prismatic", "palm", name, axis=(sign, 0, 0),
                      limit=(0.0, p.finger_travel, p.finger_force, 0.2))
    return out


def build_urdf(params: RobotParameters | str = "purl2", base: str = "floating") -> str:
    """Return the URDF text of PURL-II for a parameter set and a base variant.

    Raises
    ------
    ValueError
        On an unknown parameter set or base variant.
    """
    p = get_parameters(params)
    if base not in BASE_VARIANTS:
        raise ValueError(f"unknown base variant {base!r}; expected one of {BASE_VARIANTS}")
    out = f'<?xml version="1.0"?>\n<!-- Generated by purl_gym.robots.urdf from the "{p.name}" ' \
          f'parameter set ({base} base). Do not edit by hand. -->\n<robot name="purl2">\n'
    if base == "planar":
        out += _link("world")
        out += _link("base_x_link", _inertial(0.01, (1e-5,) * 3))
        out += _link("base_y_link", _inertial(0.01, (1e-5,) * 3))
        big = 1e3
        out += _joint("base_x", "prismatic", "world", "base_x_link", axis=(1, 0, 0),
                      limit=(-big, big, 1e5, 10.0))
        out += _joint("base_y", "prismatic", "base_x_link", "base_y_link", axis=(0, 1, 0),
                      limit=(-big, big, 1e5, 10.0))
        out += _joint("base_yaw", "continuous", "base_y_link", "chassis", axis=(0, 0, 1),
                      limit=(0, 0, 1e5, 10.0))
    out += _platform(p) + _arm(p)
    return out + "</robot>\n"


def _file_name(name: str, base: str) -> str:
    return f"{name}.urdf" if base == "floating" else f"{name}_{base}.urdf"


def assets_dir() -> Path:
    """Directory of the shipped URDFs.

    Installed, it is the ``purl_gym.assets`` package (``envs_assets/`` of the source tree,
    shipped as package data). When the source tree itself is imported (a Python started in
    the checkout's root puts it ahead of the installed package), ``envs_assets/`` beside it.
    """
    try:
        return Path(str(resources.files("purl_gym.assets")))
    except ModuleNotFoundError:
        return Path(__file__).resolve().parents[2] / "envs_assets"


def urdf_path(params: RobotParameters | str = "purl2", base: str = "floating") -> Path:
    """Path of the shipped URDF for a named parameter set and base variant (see :func:`assets_dir`).

    Raises
    ------
    ValueError
        On an unknown base variant, or a modified parameter set (which has no shipped file).
    """
    p = get_parameters(params)
    if base not in BASE_VARIANTS:
        raise ValueError(f"unknown base variant {base!r}; expected one of {BASE_VARIANTS}")
    if p.name not in PARAMETER_SETS or PARAMETER_SETS[p.name] != p:
        raise ValueError(f"no shipped URDF for a modified parameter set {p.name!r}; "
                         "write one with build_urdf()")
    return assets_dir() / _file_name(p.name, base)


def write_urdfs(directory: Path | str) -> list[Path]:
    """Write the URDFs of every named parameter set and base variant into ``directory``."""
    directory = Path(directory)
    paths = []
    for name in PARAMETER_SETS:
        for base in BASE_VARIANTS:
            path = directory / _file_name(name, base)
            write_text(path, build_urdf(name, base))
            paths.append(path)
    return paths


if __name__ == "__main__":  # python -m purl_gym.robots.urdf envs_assets
    import sys

    for written in write_urdfs(sys.argv[1] if len(sys.argv) > 1 else "envs_assets"):
        print(written)
