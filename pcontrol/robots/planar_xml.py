"""Writing the planar builders' URDF and MJCF text: numbers, comments, links, joints.

Imports: :mod:`pcontrol.robots.planar_parts`.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence

import numpy as np

from .planar_parts import JOINT_RANGE, JOINT_VELOCITY, Body, Leg, rod_body


def num(x: float) -> str:
    """A float for XML: 15 significant digits (1e-15 relative), negative zero as 0."""
    x = float(x)
    return "0" if x == 0.0 else f"{x:.15g}"


def xml_comment(text: str, indent: str) -> list[str]:
    """An XML comment wrapped to 100 columns."""
    width = 100 - len(indent)
    wrapped = textwrap.wrap(text, width - 5, subsequent_indent="     ")
    if len(wrapped) == 1 and len(wrapped[0]) <= width - 9:
        return [f"{indent}<!-- {wrapped[0]} -->"]
    wrapped[-1] += " -->"
    return [f"{indent}<!-- {wrapped[0]}", *(f"{indent}{line}" for line in wrapped[1:])]


def nums(*xs: float) -> str:
    """Floats for XML, space separated."""
    return " ".join(num(x) for x in xs)


def urdf_inertial(body: Body, indent: str) -> list[str]:
    """The URDF ``<inertial>`` lines of a body."""
    ixx, iyy, izz = body.inertia
    return [
        f"{indent}<inertial>",
        f'{indent}  <origin xyz="{nums(*body.com)}" rpy="0 0 0"/>',
        f'{indent}  <mass value="{num(body.mass)}"/>',
        f'{indent}  <inertia ixx="{num(ixx)}" ixy="0" ixz="0" iyy="{num(iyy)}" iyz="0" '
        f'izz="{num(izz)}"/>',
        f"{indent}</inertial>",
    ]


def urdf_rod_link(name: str, length: float, mass: float, radius: float) -> list[str]:
    """The URDF lines of a rod link (inertial and visual)."""
    return [
        f'  <link name="{name}">',
        *urdf_inertial(rod_body(length, mass, radius), "    "),
        "    <visual>",
        f'      <origin xyz="{num(length / 2)} 0 0" rpy="0 {num(math.pi / 2)} 0"/>',
        f'      <geometry><cylinder radius="{num(radius)}" length="{num(length)}"/></geometry>',
        "    </visual>",
        "  </link>",
    ]


def urdf_revolute(
    name: str, parent: str, child: str, xyz: Sequence[float], effort: float
) -> list[str]:
    """The URDF lines of a revolute joint about z."""
    return [
        f'  <joint name="{name}" type="revolute">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{nums(*xyz)}" rpy="0 0 0"/>',
        '    <axis xyz="0 0 1"/>',
        f'    <limit lower="{num(-JOINT_RANGE)}" upper="{num(JOINT_RANGE)}" '
        f'effort="{num(effort)}" velocity="{num(JOINT_VELOCITY)}"/>',
        "  </joint>",
    ]


def urdf_fixed(name: str, parent: str, child: str, xyz: Sequence[float]) -> list[str]:
    """The URDF lines of a fixed joint."""
    return [
        f'  <joint name="{name}" type="fixed">',
        f'    <parent link="{parent}"/>',
        f'    <child link="{child}"/>',
        f'    <origin xyz="{nums(*xyz)}" rpy="0 0 0"/>',
        "  </joint>",
    ]


def urdf_leg(leg: Leg, radius: float) -> list[str]:
    """The URDF lines of one RR leg (joints and links)."""
    i = leg.index
    return [
        f"  <!-- leg {i}: pivot A{i} = ({leg.pivot[0]:.6g}, {leg.pivot[1]:.6g}) m, links "
        f"{leg.proximal:.6g} and {leg.distal:.6g} m, elbow {'+1' if leg.elbow > 0 else '-1'} -->",
        *urdf_revolute(f"theta{i}", "base", f"proximal{i}", (*leg.pivot, 0.0), leg.effort),
        *urdf_rod_link(f"proximal{i}", leg.proximal, leg.proximal_mass, radius),
        *urdf_revolute(f"phi{i}", f"proximal{i}", f"distal{i}", (leg.proximal, 0.0, 0.0), 0.0),
        *urdf_rod_link(f"distal{i}", leg.distal, leg.distal_mass, radius),
    ]


def comment_block(text: str | None, indent: str = "  ") -> list[str]:
    """A description text as an XML comment block (no lines when empty)."""
    if not text:
        return []
    body = [f"{indent}{line}".rstrip() for line in text.strip("\n").splitlines()]
    return ["<!--", *body, "-->"]


def spec_lines(
    loops: list[tuple[str, str, str]],
    legs: list[Leg],
    independent: Sequence[str],
    gravity: Sequence[float],
    home: list[tuple[str, float]],
    home_comment: str,
    reference: tuple[np.ndarray, np.ndarray],
    loop_comment: str,
) -> list[str]:
    """The ``pcontrol:closed_chain`` element of a planar mechanism."""
    lines = [
        "  <!-- pcontrol closed-chain description: loops, actuation, coordinates, home pose -->",
        "  <pcontrol:closed_chain>",
        *xml_comment(loop_comment, "    "),
    ]
    for name, frame1, frame2 in loops:
        lines.append(
            f'    <pcontrol:loop name="{name}" type="point" frame1="{frame1}" frame2="{frame2}" '
            'rows="x y"/>'
        )
    for leg in legs:
        lines.append(
            f'    <pcontrol:actuator joint="theta{leg.index}" effort="{num(leg.effort)}" '
            f'armature="{num(leg.armature)}"/>'
        )
    if independent:
        lines.append(f'    <pcontrol:independent joints="{" ".join(independent)}"/>')
    lines.append(f'    <pcontrol:gravity xyz="{nums(*gravity)}"/>')
    lines += xml_comment(home_comment, "    ")
    lines.append("    <pcontrol:home>")
    for name, value in home:
        lines.append(f'      <pcontrol:joint name="{name}" position="{num(value)}"/>')
    lines.append("    </pcontrol:home>")
    amplitude, frequency = reference
    lines.append(
        "    <!-- demonstration trajectory: sinusoids of the independent coordinates about home -->"
    )
    lines.append(
        f'    <pcontrol:reference amplitude="{nums(*amplitude)}" frequency="{nums(*frequency)}"/>'
    )
    lines.append("  </pcontrol:closed_chain>")
    return lines


def xml_head(comment: str | None) -> list[str]:
    """The XML declaration and the description comment."""
    return ['<?xml version="1.0"?>', *comment_block(comment)]


def mjcf_inertial(body: Body, indent: str) -> str:
    """The MJCF ``<inertial>`` element of a body."""
    return (
        f'{indent}<inertial pos="{nums(*body.com)}" mass="{num(body.mass)}" '
        f'diaginertia="{nums(*body.inertia)}"/>'
    )


def mjcf_leg_open(leg: Leg, radius: float, distal_body: Body, indent: str) -> list[str]:
    """The MJCF bodies of one RR leg, left open for what the distal link carries."""
    i = leg.index
    return [
        f'{indent}<body name="proximal{i}" pos="{nums(*leg.pivot, 0.0)}" '
        f'euler="0 0 {num(leg.theta)}">',
        f'{indent}  <joint name="theta{i}" type="hinge" axis="0 0 1" ref="{num(leg.theta)}" '
        f'armature="{num(leg.armature)}"/>',
        mjcf_inertial(rod_body(leg.proximal, leg.proximal_mass, radius), indent + "  "),
        f'{indent}  <geom type="capsule" fromto="0 0 0 {num(leg.proximal)} 0 0" '
        f'size="{num(radius)}" mass="0"/>',
        f'{indent}  <body name="distal{i}" pos="{num(leg.proximal)} 0 0" '
        f'euler="0 0 {num(leg.phi)}">',
        f'{indent}    <joint name="phi{i}" type="hinge" axis="0 0 1" ref="{num(leg.phi)}"/>',
        mjcf_inertial(distal_body, indent + "    "),
        f'{indent}    <geom type="capsule" fromto="0 0 0 {num(leg.distal)} 0 0" '
        f'size="{num(radius)}" mass="0"/>',
        f'{indent}    <site name="tip{i}" pos="{num(leg.distal)} 0 0"/>',
    ]


def mjcf_tail(
    connects: Sequence[tuple[str, str, str, Sequence[float]]],
    legs: list[Leg],
    qpos: list[float],
    independent: Sequence[str],
    reference: tuple[np.ndarray, np.ndarray],
) -> list[str]:
    """The MJCF equality, actuator, keyframe and custom elements of a mechanism."""
    lines = ["  <equality>"]
    for name, body1, body2, anchor in connects:
        lines.append(
            f'    <connect name="{name}" body1="{body1}" body2="{body2}" anchor="{nums(*anchor)}"/>'
        )
    lines += ["  </equality>", "  <actuator>"]
    for leg in legs:
        lines.append(
            f'    <motor name="motor{leg.index}" joint="theta{leg.index}" gear="1" '
            f'ctrlrange="{nums(-leg.effort, leg.effort)}"/>'
        )
    amplitude, frequency = reference
    lines += [
        "  </actuator>",
        "  <keyframe>",
        f'    <key name="home" qpos="{nums(*qpos)}"/>',
        "  </keyframe>",
        "  <custom>",
        *(
            [f'    <text name="pcontrol:independent" data="{" ".join(independent)}"/>']
            if independent
            else []
        ),
        "    <!-- demonstration trajectory: sinusoids of the independent coordinates -->",
        f'    <numeric name="pcontrol:reference_amplitude" data="{nums(*amplitude)}"/>',
        f'    <numeric name="pcontrol:reference_frequency" data="{nums(*frequency)}"/>',
        "  </custom>",
        "</mujoco>",
    ]
    return lines


MJCF_NOTE = (
    "MuJoCo places a connect's second anchor where the first one is at the reference pose\n"
    'qpos0, so the bodies below are written at the ASSEMBLED home pose, each joint\'s "ref"\n'
    "being its home angle: joint positions then mean exactly what they mean in the URDF."
)
