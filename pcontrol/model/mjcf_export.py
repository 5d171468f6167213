r"""Writing any :class:`~pcontrol.Robot` as an MJCF (MuJoCo) model.

:func:`mjcf_string` writes the open tree, its loop closures and its actuation in MuJoCo's
format, following the conventions of the bundled MJCF files (``urdf/*.xml``) and of
:mod:`pcontrol.model.mjcf`:

* **bodies at the home pose**: a fixed root body (the tree's root link, e.g. ``base``)
  holding one body per joint of the tree, its frame the Pinocchio joint frame, placed
  relative to its parent at the assembled home configuration (``data.liMi`` at
  ``robot.home``), each joint's ``ref`` its home value. MuJoCo's reference configuration
  qpos0 is then the home pose, where the loops are closed, so that the second anchor of
  each ``<connect>`` and the relative pose of each ``<weld>`` (which MuJoCo computes at
  qpos0) are right, and a joint's qpos means exactly its pcontrol value;
* **inertias**: each body's ``<inertial>`` is Pinocchio's inertia of that joint's body
  (fixed links merged), centre of mass and ``fullinertia`` about it in the joint frame;
  the armature of each velocity coordinate becomes the joint's ``armature``; no damping
  or friction (pcontrol's dynamics have none);
* **joints**: revolute (``hinge``) and prismatic (``slide``) joints of any axis, and
  unbounded revolute joints (URDF ``continuous``, nq = 2 in Pinocchio, one qpos in MuJoCo);
  ranges from the model's position limits (``limited`` by ``autolimits``) unless
  ``joint_limits=False``;
* **closures**: a point closure is a ``<connect>`` with ``body1`` the body of frame 1 and
  ``anchor`` frame 1's position in it; a weld is a ``<weld>`` with ``anchor`` frame 2's
  position in body 2 and the relative pose of qpos0. Both are near-rigid: ``solimp``
  :data:`DEFAULT_SOLIMP` (impedance 0.9999 at any violation, the most MuJoCo allows) and
  ``solref`` = (2 x time step, 1), the stiffest critically damped reference MuJoCo
  accepts with its ``refsafe`` flag (MuJoCo's constraint acceleration has no
  :math:`\dot Jv` term: the stiff reference is what keeps the loops closed, to ~1e-9 at a
  1 ms step);
* **actuators**: a ``<motor>`` of gear 1 at each actuated joint, in the order of tau_a,
  ``ctrlrange`` the torque limits when they are finite;
* **options**: gravity, the time step, the integrator (RK4 by default), a Newton solver
  with a tight tolerance, contacts off (the model has no geoms); a ``home`` keyframe; the
  independent coordinates as ``<custom><text name="pcontrol:independent">``; a ``<site>``
  for every other frame of the tree (links merged by Pinocchio, closure frames), named
  after it.

The defaults are those that make MuJoCo follow pcontrol's rigid reduced plant to better
than 1e-5 rad over a second of the paper's trajectory (``tests/model/test_mjcf_export.py``,
``tests/simulation/test_mujoco_plant.py``). Writing needs no MuJoCo; simulating it does
(:class:`pcontrol.simulation.mujoco_plant.MujocoPlant`).

Imports: pinocchio, numpy, lxml, :mod:`pcontrol.errors` (and :class:`pcontrol.Robot` for
type hints only).
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import InvalidInputError, OutputError
from ..validation import (
    as_choice,
    as_flag,
    as_instance,
    as_scalar,
    as_vector,
    check_magnitude,
    check_options,
)
from .robot_description import RobotDescription

if TYPE_CHECKING:
    from .robot import Robot

__all__ = [
    "DEFAULT_SOLIMP",
    "DEFAULT_TIMESTEP",
    "MjcfJoint",
    "mjcf_joints",
    "mjcf_string",
    "write_mjcf",
]

DEFAULT_TIMESTEP = 1e-3
"""MuJoCo time step [s] of the exported model (pcontrol's plant step)."""
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
"""``solimp`` of the closures: the largest impedance MuJoCo allows, at any violation."""

_REVOLUTE = {"JointModelRX": (1, 0, 0), "JointModelRY": (0, 1, 0), "JointModelRZ": (0, 0, 1)}
_PRISMATIC = {"JointModelPX": (1, 0, 0), "JointModelPY": (0, 1, 0), "JointModelPZ": (0, 0, 1)}
_UNBOUNDED = {"JointModelRUBX": (1, 0, 0), "JointModelRUBY": (0, 1, 0), "JointModelRUBZ": (0, 0, 1)}
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")


class MjcfJoint(NamedTuple):
    """How one joint of the tree is written in MJCF.

    Attributes:
        name: The joint's name (the same in both).
        kind: ``"hinge"`` or ``"slide"``.
        axis: Its axis in its body's frame (3,).
        unbounded: True for a Pinocchio unbounded revolute (q = (cos, sin), qpos = angle).
        body: The MuJoCo body it moves.
    """

    name: str
    kind: str
    axis: tuple[float, ...]
    unbounded: bool
    body: str


def _num(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def _nums(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _joint_kind(joint: pin.JointModel, name: str) -> tuple[str, tuple[float, ...], bool]:
    short = joint.shortname()
    if short in _REVOLUTE:
        return "hinge", _REVOLUTE[short], False
    if short in _PRISMATIC:
        return "slide", _PRISMATIC[short], False
    if short in _UNBOUNDED:
        return "hinge", _UNBOUNDED[short], True
    if short == "JointModelRevoluteUnaligned":
        return "hinge", _unaligned_axis(joint, angular=True), False
    if short == "JointModelPrismaticUnaligned":
        return "slide", _unaligned_axis(joint, angular=False), False
    if short == "JointModelRevoluteUnboundedUnaligned":
        return "hinge", _unaligned_axis(joint, angular=True), True
    raise InvalidInputError(
        f"joint {name!r} is a {short}: the MJCF export writes revolute, prismatic and "
        "unbounded revolute joints (any axis) only",
        name="joint",
        expected="revolute, prismatic or unbounded revolute",
        received=short,
    )


def _unaligned_axis(joint: pin.JointModel, angular: bool) -> tuple[float, ...]:
    """An unaligned joint's axis (3,), from its motion subspace S (6,) at q = neutral.

    The model's joints are Pinocchio's generic ``JointModel``, which has no ``axis`` (nor
    has the unbounded unaligned revolute itself): S's angular (revolute) or linear
    (prismatic) half is the axis in the joint frame, constant in q.
    """
    data = joint.createData()
    q = np.zeros(joint.nq)
    q[0] = 1.0 if joint.nq == 2 else 0.0  # (cos, sin) of an unbounded revolute
    joint.calc(data, q)
    motion = np.asarray(data.S, dtype=float).reshape(6)
    return tuple(float(a) for a in (motion[3:] if angular else motion[:3]))


def _body_names(model: pin.Model) -> list[str]:
    """The MuJoCo body name of each joint (index 0: the fixed root body, e.g. the base)."""
    root = next(
        (f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == 0),
        "base",
    )
    root = "world_root" if root == "world" else root  # MuJoCo's world body is "world"
    names = [root]
    used = {root, "world"}
    for jid in range(1, model.njoints):
        joint_frame = model.getFrameId(model.names[jid], pin.FrameType.JOINT)
        name = next(
            (
                f.name
                for f in model.frames
                if f.type == pin.FrameType.BODY
                and f.parentJoint == jid
                and f.parentFrame == joint_frame
                and f.name not in used
            ),
            f"{model.names[jid]}_body",
        )
        names.append(name)
        used.add(name)
    return names


def mjcf_joints(robot: Robot) -> tuple[MjcfJoint, ...]:
    """How each joint of the robot's tree is written (joint order), for readers of the file.

    Raises:
        InvalidInputError: A joint type the export does not write.
    """
    model = robot.model
    bodies = _body_names(model)
    out = []
    for jid in range(1, model.njoints):
        name = model.names[jid]
        kind, axis, unbounded = _joint_kind(model.joints[jid], name)
        out.append(MjcfJoint(name, kind, tuple(float(a) for a in axis), unbounded, bodies[jid]))
    return tuple(out)


def mjcf_string(
    robot: Robot,
    *,
    timestep: float = DEFAULT_TIMESTEP,
    integrator: str = "RK4",
    solref: Sequence[float] | None = None,
    solimp: Sequence[float] = DEFAULT_SOLIMP,
    joint_limits: bool = True,
    solver_tolerance: float = 1e-12,
) -> str:
    """The robot as MJCF text (see the module docstring for what is written and how).

    Args:
        robot: Any robot (revolute and prismatic joints, point and weld closures).
        timestep: MuJoCo's time step [s].
        integrator: ``"RK4"``, ``"Euler"``, ``"implicit"`` or ``"implicitfast"``.
        solref: The closures' ``solref`` (time constant [s], damping ratio), or MuJoCo's
            direct form (-stiffness, -damping); default (2 x timestep, 1).
        solimp: The closures' ``solimp`` (dmin, dmax, width, midpoint, power): dmin, dmax
            and midpoint in (0, 1), width [m or rad] in (0, 1e6], power in [1, 1e6]
            (MuJoCo's ranges).
        joint_limits: Write the position limits as joint ranges.
        solver_tolerance: MuJoCo's solver ``tolerance``.

    Raises:
        InvalidInputError: Not a robot, an unsupported joint type, a time step that is not
            in (0, 1] s, an unknown integrator (listing the valid ones), a solref that is not
            two numbers, a solimp that is not five numbers in their ranges, a solver
            tolerance that is not > 0.
    """
    robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
    timestep = as_scalar(timestep, "timestep", minimum=0.0, strict=True, maximum=1.0)
    as_choice(integrator, "integrator", INTEGRATORS)
    solref = (
        (2.0 * timestep, 1.0)
        if solref is None
        else tuple(check_magnitude(as_vector(solref, 2, "solref"), "solref"))
    )
    solimp = _solimp(solimp)
    joint_limits = as_flag(joint_limits, "joint_limits")
    solver_tolerance = as_scalar(solver_tolerance, "solver_tolerance", minimum=0.0, strict=True)
    model = robot.model
    joints = mjcf_joints(robot)
    bodies = _body_names(model)
    data = model.createData()
    q_home = robot.home
    pin.forwardKinematics(model, data, q_home)

    root = etree.Element("mujoco", model=robot.name)
    root.append(
        etree.Comment(
            f" {robot.name}, written by pcontrol.model.mjcf_export from "
            f"{robot.source or 'a pcontrol.Robot'}: bodies at the assembled home pose, each "
            "joint's ref its home value (qpos means pcontrol's q) "
        )
    )
    etree.SubElement(root, "compiler", angle="radian", autolimits="true")
    option = etree.SubElement(
        root,
        "option",
        timestep=_num(timestep),
        integrator=integrator,
        gravity=_nums(robot.gravity),
        solver="Newton",
        tolerance=_num(solver_tolerance),
        iterations="100",
        jacobian="dense",
    )
    etree.SubElement(option, "flag", contact="disable")
    world = etree.SubElement(root, "worldbody")
    # one fixed root body holds the tree (Pinocchio's MJCF reader reads one root)
    elements = {0: etree.SubElement(world, "body", name=bodies[0])}
    used_sites: set[str] = set()
    for jid, joint in enumerate(joints, start=1):
        parent = elements[int(model.parents[jid])]
        placement = data.liMi[jid]
        quat = pin.Quaternion(placement.rotation).coeffs()  # x, y, z, w
        body = etree.SubElement(
            parent,
            "body",
            name=joint.body,
            pos=_nums(placement.translation),
            quat=_nums([quat[3], quat[0], quat[1], quat[2]]),
        )
        elements[jid] = body
        iq, iv = int(model.idx_qs[jid]), int(model.idx_vs[jid])
        ref = np.arctan2(q_home[iq + 1], q_home[iq]) if joint.unbounded else q_home[iq]
        attributes = {
            "name": joint.name,
            "type": joint.kind,
            "axis": _nums(joint.axis),
            "ref": _num(ref),
            "armature": _num(model.armature[iv]),
        }
        lower, upper = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        finite = np.isfinite([lower, upper]).all()
        if joint_limits and not joint.unbounded and finite and lower < upper:
            attributes["range"] = _nums([lower, upper])
        etree.SubElement(body, "joint", **attributes)
        inertia = model.inertias[jid]
        if inertia.mass > 0:
            about_com = inertia.inertia
            etree.SubElement(
                body,
                "inertial",
                pos=_nums(inertia.lever),
                mass=_num(inertia.mass),
                fullinertia=_nums(about_com[[0, 1, 2, 0, 0, 1], [0, 1, 2, 1, 2, 2]]),
            )
    for frame in model.frames:
        if frame.type not in (pin.FrameType.BODY, pin.FrameType.OP_FRAME):
            continue
        if frame.name in bodies or frame.name in used_sites:
            continue
        used_sites.add(frame.name)
        quat = pin.Quaternion(frame.placement.rotation).coeffs()
        etree.SubElement(
            elements[int(frame.parentJoint)],
            "site",
            name=frame.name,
            pos=_nums(frame.placement.translation),
            quat=_nums([quat[3], quat[0], quat[1], quat[2]]),
        )
    _closures(robot, root, bodies, solref, solimp)
    actuators = etree.SubElement(root, "actuator")
    for name, lo, hi in zip(
        robot.actuated_joints, robot.torque_lower, robot.torque_upper, strict=True
    ):
        attributes = {"name": f"{name}_motor", "joint": name, "gear": "1"}
        if np.isfinite([lo, hi]).all():
            attributes["ctrlrange"] = _nums([lo, hi])
        etree.SubElement(actuators, "motor", **attributes)
    qpos = [
        np.arctan2(q_home[model.idx_qs[j] + 1], q_home[model.idx_qs[j]])
        if joint.unbounded
        else q_home[model.idx_qs[j]]
        for j, joint in enumerate(joints, start=1)
    ]
    keyframe = etree.SubElement(root, "keyframe")
    etree.SubElement(keyframe, "key", name="home", qpos=_nums(qpos))
    custom = etree.SubElement(root, "custom")
    etree.SubElement(
        custom, "text", name="pcontrol:independent", data=" ".join(robot.independent_joints)
    )
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="unicode") + "\n"


def _closures(
    robot: Robot,
    root: etree._Element,
    bodies: list[str],
    solref: Sequence[float],
    solimp: Sequence[float],
) -> None:
    """The ``<equality>`` element: one connect or weld per closure (internal)."""
    model = robot.model
    equality = etree.SubElement(root, "equality")
    for closure in robot.closures:
        f1 = model.frames[model.getFrameId(closure.frame1)]
        f2 = model.frames[model.getFrameId(closure.frame2)]
        common = {
            "name": closure.name,
            "body1": bodies[f1.parentJoint],
            "body2": bodies[f2.parentJoint],
            "solref": _nums(solref),
            "solimp": _nums(solimp),
        }
        if closure.kind == "point":
            etree.SubElement(equality, "connect", **common, anchor=_nums(f1.placement.translation))
        else:
            etree.SubElement(equality, "weld", **common, anchor=_nums(f2.placement.translation))


_OPTIONS = ("timestep", "integrator", "solref", "solimp", "joint_limits", "solver_tolerance")


def _solimp(value: Any) -> tuple[float, ...]:
    """``solimp`` (5,) checked against MuJoCo's ranges (internal; see :func:`mjcf_string`)."""
    solimp = as_vector(value, 5, "solimp")
    # (name, low, high, the interval as written): open at 0 and 1, closed at the others
    ranges = (
        ("dmin", 0.0, 1.0, "(0, 1)"),
        ("dmax", 0.0, 1.0, "(0, 1)"),
        ("width", 0.0, 1e6, "(0, 1e6]"),
        ("midpoint", 0.0, 1.0, "(0, 1)"),
        ("power", 1.0, 1e6, "[1, 1e6]"),
    )
    for x, (what, low, high, interval) in zip(solimp, ranges, strict=True):
        above = x >= low if interval.startswith("[") else x > low
        below = x <= high if interval.endswith("]") else x < high
        if not (above and below):
            raise InvalidInputError(
                f"solimp: {what} = {x:g} is outside MuJoCo's range {interval}",
                name="solimp",
                expected=f"{what} in {interval}",
                received=float(x),
            )
    return tuple(float(x) for x in solimp)


def write_mjcf(robot: Robot, path: str | os.PathLike[str], **options: Any) -> Path:
    """Write :func:`mjcf_string` to a file; returns its path.

    Args:
        robot: The robot.
        path: The file to write (replaced if it exists).
        **options: :func:`mjcf_string`'s (``timestep``, ``integrator``, ``solref``,
            ``solimp``, ``joint_limits``, ``solver_tolerance``); any other is refused,
            listing these.

    Raises:
        InvalidInputError: A path that is not a string or a path, bad options.
        OutputError: The file cannot be written (the system's reason).
    """
    check_options(options, _OPTIONS, "write_mjcf")
    try:
        path = Path(os.fspath(path))
    except TypeError:
        raise InvalidInputError(
            f"path must be a string or a path, got {type(path).__name__}",
            name="path",
            expected="str or os.PathLike",
            received=type(path).__name__,
        ) from None
    text = mjcf_string(robot, **options)
    try:
        path.write_text(text)
    except OSError as exc:
        raise OutputError(
            f"cannot write {path}: {exc.strerror or exc}",
            path=str(path),
            reason=exc.strerror or str(exc),
        ) from None
    return path
