r"""Planar mechanisms with a point end effector: N two-link RR legs meeting at one point.

N >= 2 legs (actuated base revolute theta_i, passive elbow phi_i) whose tips meet at one
point. Leg 1 carries the end-effector point mass; the tips of legs 2..N are pinned to
leg 1's tip by planar point closures (rows ``x y``). n = 2N, k = 2(N - 1), m = 2,
n_a = N: **N legs give r = N - 2** (N = 2: a five-bar; N = 3: the paper's kind of robot).
As URDF text with its ``pcontrol:closed_chain`` element (:func:`planar_legs_urdf`), as MJCF
(:func:`planar_legs_mjcf`) and as a loaded :class:`pcontrol.Robot` (:func:`planar_legs`:
the pivots evenly on a circle around the end effector, every leg ``+1`` (a "pinwheel",
symmetric under a rotation by 2 pi / N, which keeps it well conditioned), except N = 2,
where the pinwheel puts both distal links on one line (a singularity) and the legs take
``(+1, -1)``, both elbows outside). Links and assembly modes:
:mod:`pcontrol.robots.planar_parts`.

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

from ..model.robot import Robot
from ..model.urdf import SPEC_NAMESPACE
from ..validation import check_options
from .planar_parts import (
    Body,
    Leg,
    bind_options,
    gravity_option,
    leg_count,
    legs_index,
    load_urdf_text,
    make_legs,
    merge_bodies,
    per_leg,
    point,
    points_array,
    positive_float,
    reference_arrays,
    regular_pivots,
    rod_body,
    text_option,
)
from .planar_xml import (
    MJCF_NOTE,
    comment_block,
    mjcf_leg_open,
    mjcf_tail,
    num,
    nums,
    spec_lines,
    urdf_fixed,
    urdf_inertial,
    urdf_leg,
    xml_head,
)

__all__ = ["planar_legs", "planar_legs_mjcf", "planar_legs_urdf"]


@dataclass(frozen=True)
class _PlanarLegs:
    """A resolved point-end-effector mechanism (internal)."""

    name: str
    legs: list[Leg]
    end_effector: np.ndarray
    end_effector_mass: float
    radius: float
    independent: tuple[str, ...]
    gravity: tuple[float, float, float]
    reference: tuple[np.ndarray, np.ndarray]
    description: str | None


def _planar_legs(
    pivots: Any,
    *,
    end_effector: np.ndarray | Sequence[float],
    proximal_length: Any,
    distal_length: Any,
    proximal_mass: Any,
    distal_mass: Any,
    end_effector_mass: float,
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
) -> _PlanarLegs:
    pts = points_array(pivots, "pivots", 2)
    n = pts.shape[0]
    ee = point(end_effector, "end_effector")
    legs = make_legs(
        pts,
        np.tile(ee, (n, 1)),
        proximal_length,
        distal_length,
        proximal_mass,
        distal_mass,
        effort,
        armature,
        elbows,
    )
    chosen = None if independent is None else legs_index(independent, n, 2, "independent")
    return _PlanarLegs(
        name=text_option(name, "name"),
        legs=legs,
        end_effector=ee,
        end_effector_mass=per_leg(
            end_effector_mass, 1, "end_effector_mass", positive=False, per="robot"
        )[0],
        radius=positive_float(rod_radius, "rod_radius"),
        independent=() if chosen is None else tuple(f"theta{i + 1}" for i in chosen),
        gravity=gravity_option(gravity),
        reference=reference_arrays(reference_amplitude, reference_frequency, 2),
        description=text_option(description, "description", optional=True),
    )


def planar_legs_urdf(
    pivots: Sequence[Sequence[float]] | np.ndarray,
    *,
    end_effector: np.ndarray | Sequence[float] = (0.0, 0.0),
    proximal_length: float | Sequence[float] = 0.25,
    distal_length: float | Sequence[float] = 0.25,
    proximal_mass: float | Sequence[float] = 0.3,
    distal_mass: float | Sequence[float] = 0.2,
    end_effector_mass: float = 0.3,
    rod_radius: float = 0.005,
    armature: float | Sequence[float] = 0.002,
    effort: float | Sequence[float] = 1.0,
    elbows: Sequence[int] | None = None,
    independent: Sequence[int] | None = (0, 1),
    reference_amplitude: float | Sequence[float] = 0.1,
    reference_frequency: float | Sequence[float] = (3.0, 5.0),
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "planar_legs",
    description: str | None = None,
) -> str:
    """URDF text of a planar point-end-effector mechanism with N >= 2 RR legs.

    Leg i (1-based) pivots at ``pivots[i-1]`` about z with the actuated joint ``theta{i}``
    (link ``proximal{i}``), then the passive elbow ``phi{i}`` (link ``distal{i}``, tip frame
    ``tip{i}``). Leg 1 carries the end-effector point mass (link ``end_effector`` at its
    tip); closures ``loop1{i}`` pin ``tip{i}`` to ``tip1`` (rows ``x y``). N legs give
    n = 2N joints, k = 2(N - 1), m = 2 and r = N - 2.

    Every per-leg argument is a number (all legs) or one value per leg (N,).

    Args:
        pivots: Base pivots A_i (N, 2) [m].
        end_effector: End-effector position at the home pose (2,) [m]; every leg must reach
            it (strictly inside its annulus).
        proximal_length: Proximal link lengths [m].
        distal_length: Distal link lengths [m].
        proximal_mass: Proximal rod masses [kg].
        distal_mass: Distal rod masses [kg].
        end_effector_mass: End-effector point mass [kg] (>= 0).
        rod_radius: Rod radius [m] (Ixx = m rho^2 / 2).
        armature: Rotor inertia of each actuator [kg m^2].
        effort: Symmetric torque limit of each actuator [N m].
        elbows: Assembly mode, +1 or -1 per leg (see the module docstring); default +1 for
            every leg (N >= 3) or (+1, -1) for N = 2.
        independent: The two legs (0-based) whose actuated joints are the independent
            coordinates; ``None`` leaves the choice to :class:`pcontrol.Robot` (the best
            conditioned at home).
        reference_amplitude: Amplitudes (2,) [rad] of the demonstration trajectory.
        reference_frequency: Its frequencies (2,) [rad/s].
        gravity: Gravity (3,) [m/s^2]; default normal to the plane.
        name: Robot name.
        description: Text of the file's leading comment (default a summary).

    Returns:
        The URDF text, with its ``pcontrol:closed_chain`` element.

    Raises:
        InvalidInputError: Fewer than 2 legs, malformed arrays, non-positive lengths or
            masses, bad elbow signs or leg indices, or a home end-effector position a leg
            cannot reach (the error names the leg).
    """
    spec = _planar_legs(
        pivots,
        end_effector=end_effector,
        proximal_length=proximal_length,
        distal_length=distal_length,
        proximal_mass=proximal_mass,
        distal_mass=distal_mass,
        end_effector_mass=end_effector_mass,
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
    return _legs_urdf_text(spec)


def planar_legs_mjcf(pivots: Sequence[Sequence[float]] | np.ndarray, **options: Any) -> str:
    """MJCF text of the mechanism of :func:`planar_legs_urdf` (same arguments).

    The bodies are written at the assembled home pose and every joint's ``ref`` is its home
    angle, so that MuJoCo's ``connect`` semantics hold and joint values mean what they mean
    in the URDF; leg 1's distal body carries its rod and the end-effector point mass as one
    inertial. Loads to the same numbers as the URDF (checked to 1e-12 by the tests).
    """
    return _legs_mjcf_text(_planar_legs(**bind_options(planar_legs_urdf, (pivots,), options)))


def _legs_summary(spec: _PlanarLegs) -> str:
    n = len(spec.legs)
    ee = spec.end_effector
    return (
        f"{spec.name}: planar point-end-effector mechanism with {n} RR legs (r = {n - 2}),\n"
        "generated by pcontrol.robots.planar_legs_urdf, described as an OPEN TREE; the\n"
        "loops and the actuation are in the pcontrol:closed_chain element at the end.\n"
        f"Home end effector ({num(ee[0])}, {num(ee[1])}) m."
    )


def _legs_urdf_text(spec: _PlanarLegs) -> str:
    lines = xml_head(spec.description or _legs_summary(spec))
    lines.append(f'<robot name="{spec.name}" xmlns:pcontrol="{SPEC_NAMESPACE}">')
    lines.append('  <link name="base"/>')
    lines.append("")
    for leg in spec.legs:
        lines += urdf_leg(leg, spec.radius)
        lines += urdf_fixed(
            f"tip{leg.index}_joint", f"distal{leg.index}", f"tip{leg.index}", (leg.distal, 0.0, 0.0)
        )
        lines.append(f'  <link name="tip{leg.index}"/>')
    first = spec.legs[0]
    lines += [
        "",
        "  <!-- end-effector point mass carried at the tip of leg 1 -->",
        *urdf_fixed("end_effector_joint", "distal1", "end_effector", (first.distal, 0.0, 0.0)),
        '  <link name="end_effector">',
        *urdf_inertial(Body(spec.end_effector_mass, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), "    "),
        "  </link>",
        "",
    ]
    ee = spec.end_effector
    home = [
        (n, v)
        for leg in spec.legs
        for n, v in ((f"theta{leg.index}", leg.theta), (f"phi{leg.index}", leg.phi))
    ]
    signs = " ".join("+1" if leg.elbow > 0 else "-1" for leg in spec.legs)
    lines += spec_lines(
        loops=[(f"loop1{leg.index}", "tip1", f"tip{leg.index}") for leg in spec.legs[1:]],
        legs=spec.legs,
        independent=spec.independent,
        gravity=spec.gravity,
        home=home,
        home_comment=(
            f"assembly mode: end effector at ({num(ee[0])}, {num(ee[1])}) m, elbows ({signs}) "
            "(+1: left of the line pivot -> end effector); angles by closed-form inverse "
            "kinematics"
        ),
        reference=spec.reference,
        loop_comment=(
            "the tips of legs 2.. are pinned to the tip of leg 1 (revolute joints about z at "
            "the end effector): planar point closures, rows x and y"
        ),
    )
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def _legs_mjcf_text(spec: _PlanarLegs) -> str:
    lines = comment_block(
        f"{spec.name} in MJCF: the same robot as {spec.name}.urdf (generated by\n"
        "pcontrol.robots.planar_legs_mjcf), for MuJoCo and for Pinocchio's MJCF parser.\n\n"
        + MJCF_NOTE
        + "\nThe loops pin the tips of legs 2.. to the tip of leg 1 (point closures; pcontrol\n"
        "drops their identically zero z rows)."
    )
    g = spec.gravity
    lines += [
        f'<mujoco model="{spec.name}">',
        '  <compiler angle="radian" autolimits="true"/>',
        f'  <option gravity="{nums(*g)}" timestep="0.001"/>',
        "  <worldbody>",
        '    <body name="base">',
    ]
    for leg in spec.legs:
        distal = rod_body(leg.distal, leg.distal_mass, spec.radius)
        if leg.index == 1:
            point = Body(spec.end_effector_mass, (leg.distal, 0.0, 0.0), (0.0, 0.0, 0.0))
            distal = merge_bodies(distal, point)
        lines += mjcf_leg_open(leg, spec.radius, distal, "      ")
        if leg.index == 1:
            lines.append(f'          <site name="end_effector" pos="{num(leg.distal)} 0 0"/>')
        lines += ["        </body>", "      </body>"]
    lines += ["    </body>", "  </worldbody>"]
    qpos = [x for leg in spec.legs for x in (leg.theta, leg.phi)]
    connects = [
        (f"loop1{leg.index}", "distal1", f"distal{leg.index}", (spec.legs[0].distal, 0.0, 0.0))
        for leg in spec.legs[1:]
    ]
    lines += mjcf_tail(connects, spec.legs, qpos, spec.independent, spec.reference)
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- moving platform


def planar_legs(
    n_legs: int,
    *,
    radius: float = 0.3,
    end_effector: Sequence[float] = (0.0, 0.0),
    phase: float = math.pi,
    **options: Any,
) -> Robot:
    """A planar point-end-effector mechanism with N legs, pivots evenly on a circle.

    Pivot i is at ``end_effector + radius (cos a_i, sin a_i)``, a_i = phase + 2 pi (i - 1) / N
    (:func:`regular_pivots`; by default leg 1 is on the left). With the default 0.25 m links
    and 0.3 m radius every leg's elbow makes about 74 degrees, and the pinwheel assembly
    mode keeps cond(A_d) below 1.5 N at home and 2 N along the default reference (0.1 rad
    at 3 and 5 rad/s), cond(J_a) below 3 (N = 3..8); the independent coordinates are chosen
    by :class:`pcontrol.Robot` (the best conditioned pair at home). r = N - 2.

    Args:
        n_legs: N >= 2.
        radius: Pivot circle radius [m].
        end_effector: Home end-effector position and circle centre (2,) [m].
        phase: Angle of leg 1's pivot on the circle [rad].
        **options: Any keyword of :func:`planar_legs_urdf` (link lengths, masses, elbows,
            limits, reference...); ``name`` defaults to ``"planar_legs_N"``, ``independent``
            to ``None``.

    Returns:
        The robot, home pose assembled.

    Raises:
        InvalidInputError: Fewer than 2 legs or any bad builder input (see
            :func:`planar_legs_urdf`).
    """
    n = leg_count(n_legs, 2)
    check_options(options, _URDF_OPTIONS, "planar_legs")
    options.setdefault("name", f"planar_legs_{n}")
    options.setdefault("independent", None)
    centre = point(end_effector, "end_effector")
    pivots = regular_pivots(n, positive_float(radius, "radius"), centre, phase)
    text = planar_legs_urdf(pivots, end_effector=centre, **options)
    return load_urdf_text(text, options["name"], f"pcontrol.robots.planar_legs({n})")


# the keyword options planar_legs passes on to planar_legs_urdf
_URDF_OPTIONS = tuple(inspect.signature(planar_legs_urdf).parameters)[2:]
