r"""Reading a URDF with pcontrol's loop specification (the ``pcontrol:closed_chain`` element).

URDF cannot express loops. pcontrol keeps the loops and the actuation inside the URDF, in
one element of its own namespace, which URDF parsers (Pinocchio's, yourdfpy) ignore::

    <robot name="..." xmlns:pcontrol="https://pcontrol.readthedocs.io/closed-chain/1">
      ... links and joints of the OPEN tree ...
      <pcontrol:closed_chain>
        <pcontrol:loop name="loop12" type="point" frame1="tip1" frame2="tip2" rows="x y"/>
        <pcontrol:actuator joint="theta1" effort="1.0" armature="0.002"/>
        <pcontrol:independent joints="theta1 theta2"/>
        <pcontrol:gravity xyz="0 0 -9.81"/>
        <pcontrol:home>
          <pcontrol:joint name="theta1" position="1.0"/>
        </pcontrol:home>
        <pcontrol:variant name="vertical" gravity="0 -9.81 0" effort="5.0"/>
      </pcontrol:closed_chain>
    </robot>

Elements of ``pcontrol:closed_chain``:

``loop`` (one or more)
    ``name``; ``type`` = ``point`` (3D point coincidence: a spherical joint, or a revolute
    one in a plane) or ``weld`` (6D rigid attachment); ``frame1``, ``frame2``: URDF link
    names (or any Pinocchio frame name) on two different bodies; ``rows`` (optional):
    the residual rows kept, world axes among ``x y z`` (point) or ``x y z rx ry rz``
    (weld). Without ``rows``, rows that are identically zero (e.g. ``z`` of a loop in the
    xy plane) are dropped automatically (:class:`pcontrol.LoopClosure`).
``actuator`` (at least m)
    ``joint``; limits [N m or N]: ``effort`` (symmetric) or ``lower`` and ``upper``
    (default: the URDF ``<limit effort>``); ``armature`` [kg m^2 or kg] rotor inertia
    (default 0).
``independent`` (optional)
    ``joints``: the m independent coordinates, space separated (default: chosen among the
    actuated joints, see :class:`pcontrol.Robot`).
``gravity`` (optional)
    ``xyz`` [m/s^2]; default Pinocchio's (0, 0, -9.81).
``home`` (optional)
    ``joint`` children with ``name`` and ``position``: a guess of the home pose that fixes
    the assembly mode; joints not listed are 0. It is assembled at load time.
``variant`` (zero or more)
    ``name``; any of ``gravity`` (``xyz`` form) and ``effort`` (symmetric limits on every
    actuator): a named modification chosen with ``load_robot(..., variant=name)``.
``reference`` (optional)
    ``amplitude`` and ``frequency`` (m values each) [rad or m, rad/s]: sinusoids of the
    independent coordinates about the home pose, a demonstration trajectory inside the
    workspace (:meth:`pcontrol.Robot.reference_trajectory`). With ``frame`` (a frame
    name), six values each [m, m, m, rad, rad, rad; rad/s]: sinusoids of that frame's pose
    about its home pose (:mod:`pcontrol.model.reference`).
``include`` (zero or more)
    Another URDF's tree, added to this one before anything else is read (e.g. the two arms
    of a cooperative closed chain, ``urdf/dual_arm.urdf``)::

        <pcontrol:include package="example-robot-data"
                          file="ur_description/urdf/ur5_robot.urdf"
                          prefix="arm1_" parent="world" xyz="-0.4 0 0" rpy="0 0 0"/>

    ``file``: the URDF, relative to this file's directory (or absolute), or, with
    ``package``, relative to that package's robot directory (``example-robot-data``: its
    ``share/example-robot-data/robots``, found by :func:`example_robot_data_directory`);
    ``prefix`` (required; empty is allowed for a single include): prepended to the name of
    every link, joint and material of the included file, so that several copies coexist;
    ``parent``: a link of this file or of an earlier include (prefixed name) to which the
    included file's root link is fixed, by a fixed joint ``<prefix>mount`` at ``xyz`` [m]
    and ``rpy`` [rad] (default 0). Only ``link``, ``joint`` and ``material`` elements are
    taken (transmissions and gazebo tags are dropped); relative mesh file names are made
    absolute. This file's own joints and loops may refer to included links by their
    prefixed names: such a file is a URDF only after composition, which
    :func:`composed_urdf_text` (or :func:`pcontrol.robots.composed_urdf`) returns as plain
    text for any URDF tool.

Imports: pinocchio, lxml, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.model.closures`,
:mod:`pcontrol.model.xmltools`, :mod:`pcontrol.model.includes`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import PControlError, RobotDescriptionError, UnknownNameError
from .closures import LoopClosure
from .includes import apply_includes
from .xmltools import floats, parse_xml, required

__all__ = ["SPEC_NAMESPACE", "composed_root", "composed_urdf_text", "read_urdf"]

SPEC_NAMESPACE = "https://pcontrol.readthedocs.io/closed-chain/1"
"""XML namespace of pcontrol's loop specification."""
_NS = f"{{{SPEC_NAMESPACE}}}"
_SPEC_ELEMENTS = (
    "loop",
    "actuator",
    "independent",
    "gravity",
    "home",
    "variant",
    "reference",
    "include",
)


def _closed_chain_element(root: etree._Element, path: Path) -> etree._Element:
    """The one ``pcontrol:closed_chain`` element of a URDF, its children checked (internal)."""
    chains = root.findall(f"{_NS}closed_chain")
    if len(chains) != 1:
        raise RobotDescriptionError(
            f"{path}: expected exactly one <pcontrol:closed_chain> element (namespace "
            f"{SPEC_NAMESPACE}) describing the loops and the actuation, found {len(chains)}; "
            "see pcontrol.model.urdf for the format, or build the robot in code with "
            "pcontrol.Robot(model, closures, actuated_joints)",
            path=str(path),
        )
    chain = chains[0]
    for child in chain:
        qname = etree.QName(child)
        if qname.namespace != SPEC_NAMESPACE or qname.localname not in _SPEC_ELEMENTS:
            raise RobotDescriptionError(
                f"{path}:{child.sourceline}: unknown element <{qname.localname}> in "
                f"<pcontrol:closed_chain>; valid elements: {', '.join(_SPEC_ELEMENTS)}",
                path=str(path),
                line=child.sourceline,
                name=qname.localname,
                valid=_SPEC_ELEMENTS,
            )
    return chain


def composed_root(path: Path) -> tuple[etree._Element, etree._Element]:
    """A URDF's root element with its includes resolved, and its closed-chain element."""
    root = parse_xml(path).getroot()
    if root.tag != "robot":
        raise RobotDescriptionError(
            f"{path} is not a URDF file (root element <{root.tag}>, expected <robot>)",
            path=str(path),
        )
    chain = _closed_chain_element(root, path)
    apply_includes(root, chain, path, _NS)
    return root, chain


def read_urdf(path: Path) -> dict[str, Any]:
    """The keyword arguments of :class:`pcontrol.Robot` described by a URDF file.

    Also ``variant_table`` (name -> changes) for :func:`pcontrol.model.loading.read_robot`.

    Raises:
        RobotDescriptionError: Malformed file or specification (with path and line).
        UnknownNameError: Unknown joints (lists the valid ones).
    """
    root, chain = composed_root(path)
    try:
        model = pin.buildModelFromXML(etree.tostring(root, encoding="unicode"))
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"Pinocchio cannot build a model from {path}: {exc}", path=str(path)
        ) from None
    closures = []
    for el in chain.findall(f"{_NS}loop"):
        rows = el.get("rows")
        try:
            closures.append(
                LoopClosure(
                    name=required(el, "name", path),
                    frame1=required(el, "frame1", path),
                    frame2=required(el, "frame2", path),
                    kind=el.get("type", "point"),  # type: ignore[arg-type]
                    rows=None if rows is None else tuple(rows.split()),
                )
            )
        except PControlError as exc:
            exc.args = (f"{path}:{el.sourceline}: {exc.message}",)
            raise
    actuated, lower, upper, armature = [], [], [], []
    for el in chain.findall(f"{_NS}actuator"):
        joint = required(el, "joint", path)
        if not model.existJointName(joint):
            raise UnknownNameError(
                "joint", joint, list(model.names)[1:], where=f"{path}:{el.sourceline}"
            )
        actuated.append(joint)
        if el.get("effort") is not None:
            effort = float(floats(el, "effort", path, 1)[0])
            lo, hi = -effort, effort
        elif el.get("lower") is not None or el.get("upper") is not None:
            lo = float(floats(el, "lower", path, 1)[0])
            hi = float(floats(el, "upper", path, 1)[0])
        else:
            effort = float(model.effortLimit[model.idx_vs[model.getJointId(joint)]])
            lo, hi = -effort, effort
        lower.append(lo)
        upper.append(hi)
        armature.append(float(floats(el, "armature", path, 1)[0]) if el.get("armature") else 0.0)
    spec: dict[str, Any] = {
        "model": model,
        "closures": closures,
        "actuated_joints": tuple(actuated),
        "torque_limits": (np.array(lower), np.array(upper)),
        "armature": np.array(armature),
        "name": root.get("name"),
        "source": str(path),
    }
    independent = chain.findall(f"{_NS}independent")
    if independent:
        spec["independent_joints"] = tuple(required(independent[0], "joints", path).split())
    gravity = chain.findall(f"{_NS}gravity")
    if gravity:
        spec["gravity"] = floats(gravity[0], "xyz", path, 3)
    home = chain.findall(f"{_NS}home")
    if home:
        spec["home"] = {
            required(j, "name", path): float(floats(j, "position", path, 1)[0])
            for j in home[0].findall(f"{_NS}joint")
        }
    reference = chain.findall(f"{_NS}reference")
    if reference:
        spec["reference"] = (
            floats(reference[0], "amplitude", path),
            floats(reference[0], "frequency", path),
            reference[0].get("frame"),
        )
    variants: dict[str, dict[str, Any]] = {}
    for el in chain.findall(f"{_NS}variant"):
        changes: dict[str, Any] = {}
        if el.get("gravity") is not None:
            changes["gravity"] = floats(el, "gravity", path, 3)
        if el.get("effort") is not None:
            changes["effort"] = float(floats(el, "effort", path, 1)[0])
        variants[required(el, "name", path)] = changes
    spec["variant_table"] = variants
    spec["variants"] = tuple(variants)
    return spec


def composed_urdf_text(path: Path) -> str:
    """The URDF text of a file with its ``pcontrol:include`` elements resolved.

    A plain URDF of the whole tree (the included links and joints prefixed, the mount
    joints added), still holding its ``pcontrol:closed_chain`` element without the
    ``include`` children: any URDF tool can read it, and it loads to the same robot.

    Raises:
        RobotDescriptionError: A missing or malformed file or include.
    """
    root, _ = composed_root(path)
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="unicode")
