r"""Spatial closed chains: a generator of Gough-Stewart platforms as URDF open trees.

URDF has neither spherical nor universal joints, so a Stewart platform's UPS legs are
written as chains of one-DoF joints: a universal joint is two revolute joints with
perpendicular axes (a light cross between them), a spherical joint three (two light
links). As an open tree, the moving platform hangs off leg 1 (U + P + S + platform); legs
2..N are U + P and end at their platform attachment points, where a 3D point closure (the
spherical joint, all three rows independent) joins them to the platform::

    leg 1:      base -U(2R)- cylinder -P- rod -S(3R)- platform
    leg i > 1:  base -U(2R)- cylinder -P- rod . tip  ==(point closure)==  platform anchor i

So a platform with N legs has n = 6 + 3 (N - 1) joints, k = 3 (N - 1) closure rows,
m = 6 degrees of freedom and n_a = N prismatic actuators (r = N - 6). Writing these files
by hand is error-prone: :func:`stewart_urdf` writes them, and the bundled ``stewart`` (6
legs) and ``stewart_redundant`` (8 legs) are its output (``python -m pcontrol.robots
urdf/`` regenerates them, :mod:`pcontrol.robots.bundled`).

Geometry (:func:`stewart_geometry`): N = 2p legs in p pairs. Base attachment points on a
circle of radius ``base_radius`` in the plane z = 0, in pairs centred on the angles
2 pi j / p, ``base_separation`` apart; platform attachment points on a circle of radius
``platform_radius``, in pairs centred half-way between, ``platform_separation`` apart. Leg
2j + 1 goes from base pair j to the platform pair on its left, leg 2j + 2 from base pair
j + 1 to the same platform pair (the classical crossing of a 6-6 platform). At the home
pose the platform is level, centred above the base, at the height that makes every leg
``leg_length`` long.

Joint frames are chosen so that every revolute angle is 0 at home: each universal joint's
frame has its z axis along the leg at home (its first axis x is horizontal, the second y
perpendicular to both), the prismatic joint slides along that z (its position is the leg
length [m]: the distance between the universal joint's centre and the spherical one's),
and leg 1's spherical joint has world-aligned axes at home (x, then y, then z: far from
its gimbal singularity at +-pi/2 of the middle angle). The independent coordinates are
six of the leg lengths.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..model.urdf import SPEC_NAMESPACE
from ..validation import as_integer, as_scalar, as_text, as_vector, brief, check_magnitude

__all__ = [
    "StewartGeometry",
    "stewart_geometry",
    "stewart_urdf",
]


@dataclass(frozen=True)
class StewartGeometry:
    """Attachment points and home pose of a Stewart platform.

    Attributes:
        base_points: Base attachment points (universal joint centres) (N, 3) [m], world.
        platform_points: Platform attachment points (spherical joint centres) (N, 3) [m],
            in the platform frame (origin at its centre, axes parallel to the world's at
            home).
        home_height: Height of the platform's centre at home [m].
        leg_length: Length of every leg at home [m].
    """

    base_points: np.ndarray
    platform_points: np.ndarray
    home_height: float
    leg_length: float

    @property
    def n_legs(self) -> int:
        """Number of legs N."""
        return int(self.base_points.shape[0])

    def leg_directions(self) -> np.ndarray:
        """Unit vectors from base to platform attachment points at home (N, 3)."""
        tips = self.platform_points + np.array([0.0, 0.0, self.home_height])
        legs = tips - self.base_points
        return legs / np.linalg.norm(legs, axis=1, keepdims=True)


def stewart_geometry(
    n_legs: int = 6,
    *,
    base_radius: float = 0.5,
    platform_radius: float = 0.3,
    base_separation: float = math.radians(20.0),
    platform_separation: float = math.radians(20.0),
    leg_length: float = 0.8,
) -> StewartGeometry:
    """The attachment points and home pose of an N-leg Stewart platform.

    Args:
        n_legs: Number of legs N, even and >= 6 (N / 2 pairs).
        base_radius: Radius of the base attachment circle [m].
        platform_radius: Radius of the platform attachment circle [m].
        base_separation: Angle between the two base points of a pair [rad].
        platform_separation: Angle between the two platform points of a pair [rad].
        leg_length: Length of every leg at home [m].

    Returns:
        The geometry.

    Raises:
        InvalidInputError: An odd or too small number of legs, non-positive sizes, or legs
            too short to reach the platform.
    """
    n_legs = as_integer(n_legs, "n_legs", minimum=6, maximum=64)
    if n_legs % 2:
        raise InvalidInputError(
            f"a Stewart platform here has an even number of legs >= 6 (pairs), got {n_legs}",
            name="n_legs",
            expected="even, >= 6",
            received=n_legs,
        )
    base_radius = _size(base_radius, "base_radius")
    platform_radius = _size(platform_radius, "platform_radius")
    leg_length = _size(leg_length, "leg_length")
    base_separation = _angle(base_separation, "base_separation")
    platform_separation = _angle(platform_separation, "platform_separation")
    pairs = n_legs // 2
    base, platform = [], []
    for j in range(pairs):
        centre_base = 2.0 * math.pi * j / pairs
        centre_next = 2.0 * math.pi * (j + 1) / pairs
        centre_platform = centre_base + math.pi / pairs
        for angle_b, angle_p in (
            (centre_base + 0.5 * base_separation, centre_platform - 0.5 * platform_separation),
            (centre_next - 0.5 * base_separation, centre_platform + 0.5 * platform_separation),
        ):
            base.append([base_radius * math.cos(angle_b), base_radius * math.sin(angle_b), 0.0])
            platform.append(
                [platform_radius * math.cos(angle_p), platform_radius * math.sin(angle_p), 0.0]
            )
    base_points, platform_points = np.array(base), np.array(platform)
    reach = float(np.linalg.norm(base_points[0, :2] - platform_points[0, :2]))
    if leg_length <= reach:
        raise InvalidInputError(
            f"legs of {leg_length} m cannot reach the platform: the horizontal distance "
            f"between attachment points is {reach:.4g} m",
            name="leg_length",
            expected=f"> {reach:.4g}",
            received=leg_length,
        )
    height = math.sqrt(leg_length**2 - reach**2)
    return StewartGeometry(base_points, platform_points, height, float(leg_length))


def _size(value: float, name: str, *, zero: bool = False) -> float:
    """A length or a mass: a finite number > 0 (>= 0 with ``zero``), at most 1e6."""
    return as_scalar(value, name, minimum=0.0, strict=not zero, maximum=1e6)


def _angle(value: float, name: str) -> float:
    """An angle [rad] in [-2 pi, 2 pi]."""
    return as_scalar(value, name, minimum=-2.0 * math.pi, maximum=2.0 * math.pi)


# ---------------------------------------------------------------------- URDF text
def _num(x: float) -> str:
    """A number as URDF text: 12 significant digits, no negative zero (internal)."""
    text = f"{float(x):.12g}"
    return "0" if text in ("-0", "0") else text


def _vec(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _leg_frame(direction: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose z is the leg direction and x horizontal (internal)."""
    z = direction / np.linalg.norm(direction)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _rpy(rotation: np.ndarray) -> np.ndarray:
    return np.asarray(pin.rpy.matrixToRpy(rotation))


def _cylinder_inertia(mass: float, radius: float, length: float) -> tuple[float, float]:
    """(I about a diameter, I about the axis) of a uniform cylinder [kg m^2] (internal)."""
    return mass * (3.0 * radius**2 + length**2) / 12.0, 0.5 * mass * radius**2


def _inertial(mass: float, com: Sequence[float], ixx: float, iyy: float, izz: float) -> list[str]:
    return [
        "    <inertial>",
        f'      <origin xyz="{_vec(com)}" rpy="0 0 0"/>',
        f'      <mass value="{_num(mass)}"/>',
        f'      <inertia ixx="{_num(ixx)}" ixy="0" ixz="0" iyy="{_num(iyy)}" iyz="0" '
        f'izz="{_num(izz)}"/>',
        "    </inertial>",
    ]


def _joint_body(mass: float, inertia: float) -> list[str]:
    """The inertial of a link inside a universal or spherical joint (internal)."""
    return _inertial(mass, [0, 0, 0], inertia, inertia, inertia)


def _revolute(name: str, parent: str, child: str, axis: str, xyz="0 0 0", rpy="0 0 0") -> list:
    return [
        f'  <joint name="{name}" type="revolute">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{xyz}" rpy="{rpy}"/>',
        f'    <axis xyz="{axis}"/>',
        '    <limit lower="-1.5707963267949" upper="1.5707963267949" effort="0" velocity="10"/>',
        "  </joint>",
    ]


def _fixed(name: str, parent: str, child: str, xyz: str = "0 0 0") -> list[str]:
    return [
        f'  <joint name="{name}" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{xyz}" rpy="0 0 0"/>',
        "  </joint>",
    ]


def stewart_urdf(
    n_legs: int = 6,
    *,
    name: str | None = None,
    base_radius: float = 0.5,
    platform_radius: float = 0.3,
    base_separation: float = math.radians(20.0),
    platform_separation: float = math.radians(20.0),
    leg_length: float = 0.8,
    stroke: float = 0.15,
    platform_mass: float = 5.0,
    platform_thickness: float = 0.02,
    cylinder_mass: float = 0.3,
    cylinder_length: float = 0.4,
    cylinder_radius: float = 0.025,
    rod_mass: float = 0.2,
    rod_length: float = 0.4,
    rod_radius: float = 0.012,
    joint_mass: float = 0.05,
    joint_radius: float = 0.02,
    force_limit: float = 100.0,
    armature: float = 10.0,
    independent: Sequence[int] | None = None,
    reference_amplitude: float | Sequence[float] = (0.02, 0.02, 0.02, 0.03, 0.03, 0.03),
    reference_frequencies: Sequence[float] | None = None,
) -> str:
    """The URDF (with its ``pcontrol:closed_chain`` element) of a Stewart platform.

    Args:
        n_legs: Number of UPS legs N (even, >= 6); N > 6 is redundantly actuated.
        name: Robot name (default ``stewart`` for 6 legs, ``stewart_N`` otherwise).
        base_radius: Radius of the base attachment circle [m].
        platform_radius: Radius of the platform attachment circle [m].
        base_separation: Angle between the two base points of a pair [rad].
        platform_separation: Angle between the two platform points of a pair [rad].
        leg_length: Length of every leg at home [m].
        stroke: Travel of each prismatic joint either side of the home length [m].
        platform_mass: Mass of the platform, a uniform disc of radius
            ``platform_radius`` [kg].
        platform_thickness: Its thickness [m].
        cylinder_mass: Mass of each leg's cylinder, a uniform tube from the universal
            joint's centre along the leg [kg].
        cylinder_length: Its length [m].
        cylinder_radius: Its radius [m].
        rod_mass: Mass of each leg's rod (piston), a uniform bar ending at the spherical
            joint's centre [kg].
        rod_length: Its length [m].
        rod_radius: Its radius [m].
        joint_mass: Mass of each link between the revolutes of a universal or spherical
            joint (the cross of a universal joint, the rings of a spherical one), a uniform
            sphere centred on the joint [kg]. It must be > 0: a massless body has no
            dynamic parameters Pinocchio can convert back (its centre of mass is 0 / 0).
        joint_radius: Radius of that sphere [m].
        force_limit: Symmetric limit of each prismatic actuator [N], finite (a URDF
            ``effort``), >= 0.
        armature: Reflected rotor inertia of each prismatic actuator [kg]; default 10 kg,
            a 1.6e-5 kg m^2 servo rotor through an 8 mm lead ball screw,
            1.6e-5 (2 pi / 0.008)^2. It dominates the legs' axial inertia, as in real
            electric Stewart platforms, and keeps the default adaptation gain's loop slow
            enough for a 10 ms sampling period (with 0.5 kg the adaptive loop's frequency,
            about g sqrt(20 m_p^2 / M_bar) for the platform mass m_p, exceeds 1 / period).
        independent: The six legs (1-based) whose lengths are the independent
            coordinates; default legs 1..6.
        reference_amplitude: Amplitudes of the demonstration trajectory, sinusoids of the
            platform's pose (frame ``platform_center``) about its home pose: x, y, z [m]
            (world axes) and the rotation vector [rad] (six values >= 0, or one for all).
        reference_frequencies: Their six frequencies [rad/s], >= 0; default 2.0, 2.5, ...,
            4.5.

    Returns:
        The URDF text.

    Raises:
        InvalidInputError: Inconsistent sizes (see :func:`stewart_geometry`), a stroke that
            reaches zero length, or not six distinct independent legs.
    """
    geometry = stewart_geometry(
        n_legs,
        base_radius=base_radius,
        platform_radius=platform_radius,
        base_separation=base_separation,
        platform_separation=platform_separation,
        leg_length=leg_length,
    )
    stroke = as_scalar(stroke, "stroke")
    leg_length = geometry.leg_length
    platform_mass = _size(platform_mass, "platform_mass")
    platform_thickness = _size(platform_thickness, "platform_thickness")
    cylinder_length = _size(cylinder_length, "cylinder_length")
    cylinder_radius = _size(cylinder_radius, "cylinder_radius")
    rod_length = _size(rod_length, "rod_length")
    rod_radius = _size(rod_radius, "rod_radius")
    joint_radius = _size(joint_radius, "joint_radius")
    cylinder_mass = _size(cylinder_mass, "cylinder_mass", zero=True)
    rod_mass = _size(rod_mass, "rod_mass", zero=True)
    joint_mass = as_scalar(joint_mass, "joint_mass", maximum=1e6)
    force_limit = as_scalar(force_limit, "force_limit", minimum=0.0)  # URDF efforts are finite
    armature = _size(armature, "armature", zero=True)
    name = None if name is None else as_text(name, "name")
    if not (0.0 < stroke < leg_length):
        raise InvalidInputError(
            f"stroke must be in (0, leg_length) [m], got {stroke}",
            name="stroke",
            expected=f"(0, {leg_length})",
            received=stroke,
        )
    if independent is None:
        independent = tuple(range(1, 7))
    elif isinstance(independent, (list, tuple)) or (
        isinstance(independent, np.ndarray) and independent.ndim == 1
    ):
        independent = tuple(as_integer(i, "independent") for i in independent)
    else:
        raise InvalidInputError(
            f"independent must be six leg numbers (1-based), got {type(independent).__name__}",
            name="independent",
            expected=f"6 distinct in 1..{n_legs}",
            received=type(independent).__name__,
        )
    if (
        len(independent) != 6
        or len(set(independent)) != 6
        or not all(1 <= i <= n_legs for i in independent)
    ):
        raise InvalidInputError(
            f"give six distinct legs among 1..{n_legs} as independent coordinates, "
            f"got {independent}",
            name="independent",
            expected=f"6 distinct in 1..{n_legs}",
            received=independent,
        )
    frequencies = (
        tuple(2.0 + 0.5 * i for i in range(6))
        if reference_frequencies is None
        else tuple(
            check_magnitude(
                as_vector(reference_frequencies, 6, "reference_frequencies"),
                "reference_frequencies",
            )
        )
    )
    if isinstance(reference_amplitude, (list, tuple, np.ndarray)):
        amplitudes = as_vector(reference_amplitude, 6, "reference_amplitude")
    else:
        amplitudes = np.full(6, as_scalar(reference_amplitude, "reference_amplitude"))
    check_magnitude(amplitudes, "reference_amplitude")
    for values, what in (
        (amplitudes, "reference_amplitude"),
        (frequencies, "reference_frequencies"),
    ):
        if min(values) < 0:
            raise InvalidInputError(
                f"{what} must be >= 0 (as for the planar robots), got {brief(values)}",
                name=what,
                expected=">= 0",
                received=tuple(values),
            )
    name = name or ("stewart" if n_legs == 6 else f"stewart_{n_legs}")
    directions = geometry.leg_directions()
    cyl_d, cyl_a = _cylinder_inertia(cylinder_mass, cylinder_radius, cylinder_length)
    rod_d, rod_a = _cylinder_inertia(rod_mass, rod_radius, rod_length)
    plate_izz = 0.5 * platform_mass * platform_radius**2
    plate_ixx = platform_mass * (3.0 * platform_radius**2 + platform_thickness**2) / 12.0
    if not (joint_mass > 0 and joint_radius > 0):
        raise InvalidInputError(
            f"joint_mass and joint_radius must be > 0, got {joint_mass}, {joint_radius}",
            name="joint_mass",
            expected="> 0",
            received=(joint_mass, joint_radius),
        )
    ball = 0.4 * joint_mass * joint_radius**2
    lower, upper = leg_length - stroke, leg_length + stroke
    r = n_legs - 6
    deg = 180.0 / math.pi

    out = [
        '<?xml version="1.0"?>',
        "<!--",
        f"  {name}: a Gough-Stewart platform with {n_legs} UPS legs (prismatic actuators), "
        "written as an",
        "  OPEN TREE. GENERATED by pcontrol.robots.stewart.stewart_urdf",
        "  (python -m pcontrol.robots urdf/):",
        "  edit the generator, not this file. The loops and the actuation are in the",
        "  pcontrol:closed_chain element at the end (format: pcontrol/model/urdf.py).",
        "",
        f"  Base attachment circle radius {_num(base_radius)} m, platform circle radius "
        f"{_num(platform_radius)} m, points in",
        f"  {n_legs // 2} pairs {_num(base_separation * deg)} deg (base) and "
        f"{_num(platform_separation * deg)} deg (platform) apart; legs {_num(leg_length)} m "
        f"at home (stroke +-{_num(stroke)} m),",
        f"  the platform level at height {_num(geometry.home_height)} m. Platform "
        f"{_num(platform_mass)} kg (uniform disc), each leg a",
        f"  {_num(cylinder_mass)} kg cylinder and a {_num(rod_mass)} kg rod; "
        f"actuators +-{_num(force_limit)} N, armature {_num(armature)} kg.",
        f"  n = {6 + 3 * (n_legs - 1)}, k = {3 * (n_legs - 1)}, m = 6, n_a = {n_legs}, "
        f"r = {r}. Gravity along -z.",
        "",
        "  Every revolute angle is 0 at home: universal joints (u1 about x, u2 about y) have",
        "  z along the leg at home and x horizontal; the prismatic joint's position is the",
        "  leg length; leg 1's spherical joint (s1, s2, s3 about x, y, z) is world-aligned",
        f"  at home. The links between the revolutes of a joint are {_num(joint_mass)} kg spheres.",
        "-->",
        f'<robot name="{name}" xmlns:pcontrol="{SPEC_NAMESPACE}">',
        '  <link name="base"/>',
    ]
    for i in range(n_legs):
        leg = f"leg{i + 1}"
        frame = _leg_frame(directions[i])
        b, p = geometry.base_points[i], geometry.platform_points[i]
        out += [
            "",
            f"  <!-- {leg}: base point ({_vec(b)}) m, platform point ({_vec(p)}) m "
            "(platform frame) -->",
        ]
        out += _revolute(f"{leg}_u1", "base", f"{leg}_cross", "1 0 0", _vec(b), _vec(_rpy(frame)))
        out += [f'  <link name="{leg}_cross">', *_joint_body(joint_mass, ball), "  </link>"]
        out += _revolute(f"{leg}_u2", f"{leg}_cross", f"{leg}_cylinder", "0 1 0")
        out += [f'  <link name="{leg}_cylinder">']
        out += _inertial(cylinder_mass, [0, 0, 0.5 * cylinder_length], cyl_d, cyl_d, cyl_a)
        out += [
            "    <visual>",
            f'      <origin xyz="0 0 {_num(0.5 * cylinder_length)}" rpy="0 0 0"/>',
            f'      <geometry><cylinder radius="{_num(cylinder_radius)}" '
            f'length="{_num(cylinder_length)}"/></geometry>',
            "    </visual>",
            "  </link>",
            f'  <joint name="{leg}_length" type="prismatic">',
            f'    <parent link="{leg}_cylinder"/>',
            f'    <child link="{leg}_rod"/>',
            '    <origin xyz="0 0 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_num(lower)}" upper="{_num(upper)}" effort="{_num(force_limit)}" '
            'velocity="1"/>',
            "  </joint>",
            f'  <link name="{leg}_rod">',
        ]
        out += _inertial(rod_mass, [0, 0, -0.5 * rod_length], rod_d, rod_d, rod_a)
        out += [
            "    <visual>",
            f'      <origin xyz="0 0 {_num(-0.5 * rod_length)}" rpy="0 0 0"/>',
            f'      <geometry><cylinder radius="{_num(rod_radius)}" '
            f'length="{_num(rod_length)}"/></geometry>',
            "    </visual>",
            "  </link>",
        ]
        out += _fixed(f"{leg}_tip_joint", f"{leg}_rod", f"{leg}_tip")
        out += [f'  <link name="{leg}_tip"/>']
        if i == 0:
            out += [
                "  <!-- leg 1's spherical joint carries the platform: its frame is "
                "world-aligned at home -->"
            ]
            out += _revolute(
                f"{leg}_s1", f"{leg}_rod", f"{leg}_ball1", "1 0 0", "0 0 0", _vec(_rpy(frame.T))
            )
            out += [f'  <link name="{leg}_ball1">', *_joint_body(joint_mass, ball), "  </link>"]
            out += _revolute(f"{leg}_s2", f"{leg}_ball1", f"{leg}_ball2", "0 1 0")
            out += [f'  <link name="{leg}_ball2">', *_joint_body(joint_mass, ball), "  </link>"]
            out += _revolute(f"{leg}_s3", f"{leg}_ball2", "platform", "0 0 1")
            out += [
                '  <link name="platform"/>',
                "  <!-- the platform's centre and its mass (a uniform disc) -->",
            ]
            out += _fixed("platform_center_joint", "platform", "platform_center", _vec(-p))
            out += ['  <link name="platform_center">']
            out += _inertial(platform_mass, [0, 0, 0], plate_ixx, plate_ixx, plate_izz)
            out += [
                "    <visual>",
                '      <origin xyz="0 0 0" rpy="0 0 0"/>',
                f'      <geometry><cylinder radius="{_num(platform_radius)}" '
                f'length="{_num(platform_thickness)}"/></geometry>',
                "    </visual>",
                "  </link>",
            ]
            out += [
                "  <!-- the platform's attachment points of legs 2..N (the spherical "
                "joints' centres) -->"
            ]
            for j in range(1, n_legs):
                out += _fixed(
                    f"platform_anchor{j + 1}_joint",
                    "platform_center",
                    f"platform_anchor{j + 1}",
                    _vec(geometry.platform_points[j]),
                )
                out += [f'  <link name="platform_anchor{j + 1}"/>']

    out += [
        "",
        "  <!-- pcontrol closed-chain description: loops, actuation, coordinates, home pose -->",
        "  <pcontrol:closed_chain>",
        "    <!-- the spherical joints of legs 2..N: point closures, all three rows; the "
        "multipliers",
        "         are the forces the legs apply to the platform [N], world axes -->",
    ]
    for i in range(1, n_legs):
        out.append(
            f'    <pcontrol:loop name="loop{i + 1}" type="point" frame1="leg{i + 1}_tip" '
            f'frame2="platform_anchor{i + 1}"/>'
        )
    for i in range(n_legs):
        out.append(
            f'    <pcontrol:actuator joint="leg{i + 1}_length" effort="{_num(force_limit)}" '
            f'armature="{_num(armature)}"/>'
        )
    names = " ".join(f"leg{i}_length" for i in independent)
    out += [
        f'    <pcontrol:independent joints="{names}"/>',
        '    <pcontrol:gravity xyz="0 0 -9.81"/>',
        "    <!-- the platform level and centred: every leg at its home length, every "
        "revolute at 0 -->",
        "    <pcontrol:home>",
    ]
    for i in range(n_legs):
        out.append(
            f'      <pcontrol:joint name="leg{i + 1}_length" position="{_num(leg_length)}"/>'
        )
    out += [
        "    </pcontrol:home>",
        "    <!-- sinusoids of the platform's pose about home: x y z [m], rotation vector "
        "[rad]; [rad/s] -->",
        f'    <pcontrol:reference frame="platform_center" amplitude="{_vec(amplitudes)}" '
        f'frequency="{_vec(frequencies)}"/>',
        "  </pcontrol:closed_chain>",
        "</robot>",
        "",
    ]
    return "\n".join(out)
