r"""Planar parallel platforms: N RRR legs carrying a rigid platform (x, y, orientation).

N >= 3 RRR legs (actuated base revolute theta_i, passive elbow phi_i, passive revolute at
the platform) carrying a rigid platform. In the open tree the platform hangs from leg 1
through leg 1's third revolute joint psi1; legs 2..N end at their platform attachment
points and close onto the platform with planar point closures (a revolute joint in the
plane). n = 2N + 1, k = 2(N - 1), m = 3, n_a = N: **N legs give r = N - 3** (3RRR: r = 0,
4RRR: r = 1). As URDF (:func:`planar_platform_urdf`), MJCF (:func:`planar_platform_mjcf`)
and a loaded robot (:func:`planar_platform`: pivots and attachments on circles, every leg
in the pinwheel mode). Links and assembly modes: :mod:`pcontrol.robots.planar_parts`.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`, :mod:`pcontrol.model`,
:mod:`pcontrol.robots.planar_parts`, :mod:`pcontrol.robots.planar_xml`.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..model.robot import Robot
from ..model.urdf import SPEC_NAMESPACE
from ..validation import as_scalar, check_options
from .planar_parts import (
    PLATFORM_OFFSET,
    Body,
    Leg,
    bind_options,
    gravity_option,
    leg_count,
    legs_index,
    load_urdf_text,
    make_legs,
    plate_inertia,
    points_array,
    positive_float,
    reference_arrays,
    regular_pivots,
    rod_body,
    text_option,
    wrap_angle,
)
from .planar_parts import point as planar_point
from .planar_xml import (
    MJCF_NOTE,
    comment_block,
    mjcf_inertial,
    mjcf_leg_open,
    mjcf_tail,
    num,
    nums,
    spec_lines,
    urdf_fixed,
    urdf_inertial,
    urdf_leg,
    urdf_revolute,
    xml_head,
)

__all__ = ["planar_platform", "planar_platform_mjcf", "planar_platform_urdf"]


@dataclass(frozen=True)
class _PlanarPlatform:
    """A resolved planar platform mechanism (internal)."""

    name: str
    legs: list[Leg]
    points: np.ndarray  # attachment points in the platform frame (N, 2)
    position: np.ndarray  # platform centre at home (2,)
    orientation: float  # platform orientation at home [rad]
    psi1: float  # leg 1's platform joint at home [rad]
    platform: Body  # in the platform link's frame (origin at attachment 1)
    radius: float
    independent: tuple[str, ...]
    gravity: tuple[float, float, float]
    reference: tuple[np.ndarray, np.ndarray]
    description: str | None


def _planar_platform(
    pivots: Any,
    platform_points: Any,
    *,
    platform_position: Sequence[float],
    platform_orientation: float,
    proximal_length: Any,
    distal_length: Any,
    proximal_mass: Any,
    distal_mass: Any,
    platform_mass: float,
    platform_inertia: float | None,
    rod_radius: float,
    armature: Any,
    effort: Any,
    elbows: Sequence[int] | None,
    independent: Sequence[int] | None,
    reference_amplitude: Any,
    reference_frequency: Any,
    gravity: Sequence[float],
    name: str,
    description: str | None,
) -> _PlanarPlatform:
    base = points_array(pivots, "pivots", 3)
    n = base.shape[0]
    points = points_array(platform_points, "platform_points", 3)
    if points.shape[0] != n:
        raise InvalidInputError(
            f"platform_points must have one point per leg ({n}, 2), got {points.shape}",
            name="platform_points",
            expected=(n, 2),
            received=points.shape,
        )
    centre = planar_point(platform_position, "platform_position")
    alpha = as_scalar(platform_orientation, "platform_orientation", minimum=-1e6, maximum=1e6)
    rot = np.array([[math.cos(alpha), -math.sin(alpha)], [math.sin(alpha), math.cos(alpha)]])
    targets = centre + points @ rot.T
    legs = make_legs(
        base,
        targets,
        proximal_length,
        distal_length,
        proximal_mass,
        distal_mass,
        effort,
        armature,
        elbows,
    )
    mass = positive_float(platform_mass, "platform_mass")
    inertia = plate_inertia(points, mass)
    if platform_inertia is not None:
        izz = positive_float(platform_inertia, "platform_inertia")
        inertia = (izz / 2.0, izz / 2.0, izz)
    c1 = points[0]
    platform = Body(mass, (-c1[0], -c1[1], 0.0), inertia)
    chosen = None if independent is None else legs_index(independent, n, 3, "independent")
    return _PlanarPlatform(
        name=text_option(name, "name"),
        legs=legs,
        points=points,
        position=centre,
        orientation=alpha,
        psi1=wrap_angle(alpha - legs[0].theta - legs[0].phi),
        platform=platform,
        radius=positive_float(rod_radius, "rod_radius"),
        independent=() if chosen is None else tuple(f"theta{i + 1}" for i in chosen),
        gravity=gravity_option(gravity),
        reference=reference_arrays(reference_amplitude, reference_frequency, 3),
        description=text_option(description, "description", optional=True),
    )


def planar_platform_urdf(
    pivots: Sequence[Sequence[float]] | np.ndarray,
    platform_points: Sequence[Sequence[float]] | np.ndarray,
    *,
    platform_position: Sequence[float] = (0.0, 0.0),
    platform_orientation: float = 0.0,
    proximal_length: float | Sequence[float] = 0.25,
    distal_length: float | Sequence[float] = 0.25,
    proximal_mass: float | Sequence[float] = 0.3,
    distal_mass: float | Sequence[float] = 0.2,
    platform_mass: float = 0.4,
    platform_inertia: float | None = None,
    rod_radius: float = 0.005,
    armature: float | Sequence[float] = 0.002,
    effort: float | Sequence[float] = 1.0,
    elbows: Sequence[int] | None = None,
    independent: Sequence[int] | None = (0, 1, 2),
    reference_amplitude: float | Sequence[float] = 0.1,
    reference_frequency: float | Sequence[float] = (3.0, 5.0, 7.0),
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "planar_platform",
    description: str | None = None,
) -> str:
    """URDF text of a planar N-RRR parallel manipulator with a moving platform (N >= 3).

    Leg i (1-based) pivots at ``pivots[i-1]`` with the actuated joint ``theta{i}`` (link
    ``proximal{i}``), then the passive elbow ``phi{i}`` (link ``distal{i}``). Leg 1 carries
    the platform (link ``platform``) through its passive revolute joint ``psi1`` at its
    distal tip; the platform link's frame is parallel to the platform frame with its origin
    at leg 1's attachment point, so the platform orientation is theta1 + phi1 + psi1, and
    the frame ``platform_centre`` marks the platform's centre. Legs 2..N end at frames
    ``tip{i}``, pinned by closures ``loop{i}`` (rows ``x y``) to the platform frames
    ``attach{i}``. n = 2N + 1, k = 2(N - 1), m = 3, r = N - 3.

    Every per-leg argument is a number (all legs) or one value per leg (N,).

    Args:
        pivots: Base pivots (N, 2) [m].
        platform_points: Attachment point of each leg in the platform frame (N, 2) [m],
            whose origin is the platform's centre of mass.
        platform_position: Platform centre at the home pose (2,) [m].
        platform_orientation: Platform orientation at the home pose [rad].
        proximal_length: Proximal link lengths [m].
        distal_length: Distal link lengths [m].
        proximal_mass: Proximal rod masses [kg].
        distal_mass: Distal rod masses [kg].
        platform_mass: Platform mass [kg].
        platform_inertia: Platform moment of inertia about its centre, axis z [kg m^2];
            default a thin regular polygon plate through the attachment points,
            m R^2 (1 + 2 cos^2(pi / N)) / 6 (R the largest attachment radius).
        rod_radius: Rod radius [m] (Ixx = m rho^2 / 2).
        armature: Rotor inertia of each actuator [kg m^2].
        effort: Symmetric torque limit of each actuator [N m].
        elbows: Assembly mode, +1 or -1 per leg (see the module docstring); default +1.
        independent: The three legs (0-based) whose actuated joints are the independent
            coordinates; ``None`` leaves the choice to :class:`pcontrol.Robot` (the best
            conditioned at home).
        reference_amplitude: Amplitudes (3,) [rad] of the demonstration trajectory.
        reference_frequency: Its frequencies (3,) [rad/s].
        gravity: Gravity (3,) [m/s^2]; default normal to the plane.
        name: Robot name.
        description: Text of the file's leading comment (default a summary).

    Returns:
        The URDF text, with its ``pcontrol:closed_chain`` element.

    Raises:
        InvalidInputError: Fewer than 3 legs, malformed arrays, non-positive lengths or
            masses, bad elbow signs or leg indices, or a home platform pose a leg cannot
            reach (the error names the leg).
    """
    spec = _planar_platform(
        pivots,
        platform_points,
        platform_position=platform_position,
        platform_orientation=platform_orientation,
        proximal_length=proximal_length,
        distal_length=distal_length,
        proximal_mass=proximal_mass,
        distal_mass=distal_mass,
        platform_mass=platform_mass,
        platform_inertia=platform_inertia,
        rod_radius=rod_radius,
        armature=armature,
        effort=effort,
        elbows=elbows,
        independent=independent,
        reference_amplitude=reference_amplitude,
        reference_frequency=reference_frequency,
        gravity=gravity,
        name=name,
        description=description,
    )
    return _platform_urdf_text(spec)


def planar_platform_mjcf(
    pivots: Sequence[Sequence[float]] | np.ndarray,
    platform_points: Sequence[Sequence[float]] | np.ndarray,
    **options: Any,
) -> str:
    """MJCF text of the mechanism of :func:`planar_platform_urdf` (same arguments).

    Written at the assembled home pose with joint ``ref`` values equal to the home angles
    (MuJoCo's ``connect`` semantics); loads to the same numbers as the URDF.
    """
    arguments = bind_options(planar_platform_urdf, (pivots, platform_points), options)
    return _platform_mjcf_text(_planar_platform(**arguments))


def _platform_summary(spec: _PlanarPlatform) -> str:
    n = len(spec.legs)
    return (
        f"{spec.name}: planar {n}-RRR parallel manipulator with a moving platform "
        f"(r = {n - 3}),\n"
        "generated by pcontrol.robots.planar_platform_urdf, described as an OPEN TREE; the\n"
        "loops and the actuation are in the pcontrol:closed_chain element at the end.\n"
        f"Home platform centre ({num(spec.position[0])}, {num(spec.position[1])}) m, "
        f"orientation {num(spec.orientation)} rad."
    )


def _platform_urdf_text(spec: _PlanarPlatform) -> str:
    lines = xml_head(spec.description or _platform_summary(spec))
    lines.append(f'<robot name="{spec.name}" xmlns:pcontrol="{SPEC_NAMESPACE}">')
    lines.append('  <link name="base"/>')
    lines.append("")
    c1 = spec.points[0]
    for leg in spec.legs:
        i = leg.index
        lines += urdf_leg(leg, spec.radius)
        if i == 1:
            lines += [
                "  <!-- the platform hangs from leg 1 through psi1; its frame is parallel to the",
                "       platform frame, origin at leg 1's attachment point (platform orientation",
                "       = theta1 + phi1 + psi1) -->",
                *urdf_revolute("psi1", "distal1", "platform", (leg.distal, 0.0, 0.0), 0.0),
                '  <link name="platform">',
                *urdf_inertial(spec.platform, "    "),
                "  </link>",
                *urdf_fixed(
                    "platform_centre_joint", "platform", "platform_centre", (-c1[0], -c1[1], 0.0)
                ),
                '  <link name="platform_centre"/>',
            ]
            for j, point in enumerate(spec.points[1:], start=2):
                offset = point - c1
                lines += [
                    *urdf_fixed(
                        f"attach{j}_joint", "platform", f"attach{j}", (offset[0], offset[1], 0.0)
                    ),
                    f'  <link name="attach{j}"/>',
                ]
        else:
            lines += [
                *urdf_fixed(f"tip{i}_joint", f"distal{i}", f"tip{i}", (leg.distal, 0.0, 0.0)),
                f'  <link name="tip{i}"/>',
            ]
    lines.append("")
    home = []
    for leg in spec.legs:
        home += [(f"theta{leg.index}", leg.theta), (f"phi{leg.index}", leg.phi)]
        if leg.index == 1:
            home.append(("psi1", spec.psi1))
    signs = " ".join("+1" if leg.elbow > 0 else "-1" for leg in spec.legs)
    p = spec.position
    lines += spec_lines(
        loops=[
            (f"loop{leg.index}", f"attach{leg.index}", f"tip{leg.index}") for leg in spec.legs[1:]
        ],
        legs=spec.legs,
        independent=spec.independent,
        gravity=spec.gravity,
        home=home,
        home_comment=(
            f"assembly mode: platform centre at ({num(p[0])}, {num(p[1])}) m, orientation "
            f"{num(spec.orientation)} rad, elbows ({signs}) (+1: left of the line pivot -> "
            "attachment point); angles by closed-form inverse kinematics"
        ),
        reference=spec.reference,
        loop_comment=(
            "the tips of legs 2.. are pinned to their platform attachment points (revolute "
            "joints about z): planar point closures, rows x and y"
        ),
    )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _platform_mjcf_text(spec: _PlanarPlatform) -> str:
    lines = comment_block(
        f"{spec.name} in MJCF: the same robot as {spec.name}.urdf (generated by\n"
        "pcontrol.robots.planar_platform_mjcf), for MuJoCo and for Pinocchio's MJCF parser.\n\n"
        + MJCF_NOTE
        + "\nThe platform hangs from leg 1 (joint psi1); the loops pin the tips of legs 2.. to\n"
        "the platform (point closures; pcontrol drops their identically zero z rows)."
    )
    c1 = spec.points[0]
    lines += [
        f'<mujoco model="{spec.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option gravity="{nums(*spec.gravity)}" timestep="0.001"/>',
        "  <worldbody>",
        '    <body name="base">',
    ]
    for leg in spec.legs:
        lines += mjcf_leg_open(
            leg, spec.radius, rod_body(leg.distal, leg.distal_mass, spec.radius), "      "
        )
        if leg.index == 1:
            lines += [
                f'          <body name="platform" pos="{num(leg.distal)} 0 0" '
                f'euler="0 0 {num(spec.psi1)}">',
                f'            <joint name="psi1" type="hinge" axis="0 0 1" '
                f'ref="{num(spec.psi1)}"/>',
                mjcf_inertial(spec.platform, "            "),
                f'            <site name="platform_centre" pos="{nums(-c1[0], -c1[1], 0.0)}"/>',
            ]
            for j, point in enumerate(spec.points[1:], start=2):
                offset = point - c1
                lines.append(
                    f'            <site name="attach{j}" pos="{nums(offset[0], offset[1], 0.0)}"/>'
                )
            lines.append("          </body>")
        lines += ["        </body>", "      </body>"]
    lines += ["    </body>", "  </worldbody>"]
    qpos = []
    for leg in spec.legs:
        qpos += [leg.theta, leg.phi] + ([spec.psi1] if leg.index == 1 else [])
    connects = [
        (
            f"loop{leg.index}",
            "platform",
            f"distal{leg.index}",
            (*(spec.points[leg.index - 1] - c1), 0.0),
        )
        for leg in spec.legs[1:]
    ]
    lines += mjcf_tail(connects, spec.legs, qpos, spec.independent, spec.reference)
    return "\n".join(lines) + "\n"


def planar_platform(
    n_legs: int,
    *,
    base_radius: float = 0.35,
    platform_radius: float = 0.1,
    offset: float = PLATFORM_OFFSET,
    phase: float = -math.pi / 2,
    **options: Any,
) -> Robot:
    """A planar N-RRR platform mechanism with base pivots and attachments on circles.

    Attachment i is at ``platform_radius (cos a_i, sin a_i)`` in the platform frame, base
    pivot i at ``base_radius (cos(a_i + offset), sin(a_i + offset))``, with a_i = phase +
    2 pi (i - 1) / N; the platform is at the origin with orientation 0 at home, every leg in
    the pinwheel mode (+1). With the defaults (0.25 m links, pivots 50 degrees behind their
    attachments, the geometry of ``urdf/3rrr.urdf``) cond(A_d) stays below 10 and cond(J_a)
    below 3 along the default reference (0.1 rad at 3, 5, 7 rad/s), N = 3..8; the
    independent coordinates are chosen by :class:`pcontrol.Robot`. r = N - 3.

    Args:
        n_legs: N >= 3.
        base_radius: Base pivot circle radius [m].
        platform_radius: Attachment circle radius [m].
        offset: Angle of each base pivot ahead of its attachment point [rad] (default
            -50 degrees: behind it).
        phase: Angle of leg 1's attachment [rad].
        **options: Any keyword of :func:`planar_platform_urdf`; ``name`` defaults to
            ``"planar_platform_N"``, ``independent`` to ``None``.

    Returns:
        The robot, home pose assembled.
    """
    n = leg_count(n_legs, 3)
    check_options(options, _URDF_OPTIONS, "planar_platform")
    offset = as_scalar(offset, "offset", minimum=-1e6, maximum=1e6)
    phase = as_scalar(phase, "phase", minimum=-1e6, maximum=1e6)
    options.setdefault("name", f"planar_platform_{n}")
    options.setdefault("independent", None)
    points = regular_pivots(
        n, positive_float(platform_radius, "platform_radius"), (0.0, 0.0), phase
    )
    pivots = regular_pivots(
        n, positive_float(base_radius, "base_radius"), (0.0, 0.0), phase + offset
    )
    text = planar_platform_urdf(pivots, points, **options)
    return load_urdf_text(text, options["name"], f"pcontrol.robots.planar_platform({n})")


# the keyword options planar_platform passes on to planar_platform_urdf
_URDF_OPTIONS = tuple(inspect.signature(planar_platform_urdf).parameters)[3:]
