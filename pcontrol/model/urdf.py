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

Elements of ``pcontrol:closed_chain`` (an unknown element or attribute is an error that
lists the valid ones; ``independent``, ``gravity``, ``home`` and ``reference`` appear at
most once):

``loop`` (one or more)
    ``name`` (unique); ``type`` = ``point`` (3D point coincidence: a spherical joint, or a
    revolute one in a plane) or ``weld`` (6D rigid attachment); ``frame1``, ``frame2``:
    URDF link names (or any Pinocchio frame name) on two different bodies; ``rows``
    (optional): the residual rows kept, world axes among ``x y z`` (point) or
    ``x y z rx ry rz`` (weld). Without ``rows``, rows that are identically zero (e.g.
    ``z`` of a loop in the xy plane) are dropped automatically (:class:`pcontrol.LoopClosure`).
``actuator`` (at least m, one per joint)
    ``joint``; limits [N m or N]: ``effort`` (symmetric, >= 0) or ``lower`` and ``upper``
    (default: the URDF ``<limit effort>``); ``armature`` [kg m^2 or kg] rotor inertia
    (>= 0, default 0).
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

    ``file``: the URDF, relative to this file's folder, or, with ``package``, relative to
    that package's robot directory (``example-robot-data``: its
    ``share/example-robot-data/robots``, found by :func:`example_robot_data_directory`).
    The file must resolve inside that folder: absolute paths and ``..`` that leave it are
    refused unless the caller allows more folders (``load_robot(path,
    include_roots=[...])``); an error about an included file names it and its line, never
    its content (:mod:`pcontrol.model.includes`). ``prefix`` (required; empty is allowed
    for a single include): prepended to the name of every link, joint and material of the
    included file, so that several copies coexist; ``parent``: a link of this file or of
    an earlier include (prefixed name) to which the included file's root link is fixed, by
    a fixed joint ``<prefix>mount`` at ``xyz`` [m] and ``rpy`` [rad] (default 0). Only
    ``link``, ``joint`` and ``material`` elements are taken (transmissions and gazebo tags
    are dropped); relative mesh file names are made absolute. This file's own joints and
    loops may refer to included links by their prefixed names: such a file is a URDF only
    after composition, which :func:`composed_urdf_text` (or
    :func:`pcontrol.robots.composed_urdf`) returns as plain text for any URDF tool.

Before urdfdom and Pinocchio read the tree, pcontrol checks it
(:mod:`pcontrol.model.urdf_checks`: numbers, structure, physical inertials); what urdfdom
still prints is captured (:mod:`pcontrol.model.native`) and becomes the message of the
error.

A URDF without ``pcontrol:closed_chain`` is a plain open tree: :func:`read_urdf` with
``require_chain=False`` reads it without loops, for closures given in code
(``pcontrol.load_robot(path, closures=[...], actuated=[...])``).

Imports: pinocchio, lxml, numpy, :mod:`pcontrol.errors` and the model modules
:mod:`~pcontrol.model.closures`, :mod:`~pcontrol.model.xmltools`,
:mod:`~pcontrol.model.urdf_checks`, :mod:`~pcontrol.model.includes`,
:mod:`~pcontrol.model.native`, :mod:`~pcontrol.model.inertia_checks`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import PControlError
from .closures import LoopClosure
from .includes import Provenance, apply_includes
from .inertia_checks import model_problems
from .native import captured_stderr, native_messages
from .urdf_checks import check_inertials, check_numbers, check_structure
from .xmltools import (
    MAX_INERTIA,
    Source,
    check_attributes,
    numbers,
    optional_numbers,
    parse_xml,
    required,
    tag,
)

__all__ = ["SPEC_ATTRIBUTES", "SPEC_NAMESPACE", "composed_root", "composed_urdf_text", "read_urdf"]

SPEC_NAMESPACE = "https://pcontrol.readthedocs.io/closed-chain/1"
"""XML namespace of pcontrol's loop specification."""
_NS = f"{{{SPEC_NAMESPACE}}}"
SPEC_ATTRIBUTES: dict[str, tuple[str, ...]] = {
    "loop": ("name", "type", "frame1", "frame2", "rows"),
    "actuator": ("joint", "effort", "lower", "upper", "armature"),
    "independent": ("joints",),
    "gravity": ("xyz",),
    "home": (),
    "variant": ("name", "gravity", "effort"),
    "reference": ("amplitude", "frequency", "frame"),
    "include": ("package", "file", "prefix", "parent", "xyz", "rpy"),
}
"""The elements of ``pcontrol:closed_chain`` and their attributes."""
_HOME_JOINT = ("name", "position")
_SINGLE = ("independent", "gravity", "home", "reference")
_NAMED = re.compile(r"\b(Link|link|Joint|joint) \[([^\]]+)\]")


def _closed_chain_element(
    root: etree._Element, source: Source, require: bool
) -> etree._Element | None:
    """The ``pcontrol:closed_chain`` element of a URDF, its children checked (internal)."""
    chains = root.findall(f"{_NS}closed_chain")
    if len(chains) > 1 or (require and not chains):
        raise source.error(
            chains[1] if len(chains) > 1 else root,
            f"expected exactly one <pcontrol:closed_chain> element (namespace "
            f"{SPEC_NAMESPACE}) describing the loops and the actuation, found {len(chains)}; "
            "see pcontrol.model.urdf for the format, or give the loops in code: "
            "pcontrol.load_robot(path, closures=[pcontrol.LoopClosure(...)], "
            "actuated=[...])",
        )
    if not chains:
        return None
    chain = chains[0]
    check_attributes(chain, (), source)
    valid = tuple(SPEC_ATTRIBUTES)
    counts: dict[str, int] = {}
    for child in chain:
        qname = etree.QName(child)
        if qname.namespace != SPEC_NAMESPACE or qname.localname not in SPEC_ATTRIBUTES:
            raise source.error(
                child,
                f"unknown element <{qname.localname}> in <pcontrol:closed_chain>; valid "
                f"elements: {', '.join(valid)}",
                name=qname.localname,
                valid=valid,
            )
        check_attributes(child, SPEC_ATTRIBUTES[qname.localname], source)
        counts[qname.localname] = counts.get(qname.localname, 0) + 1
        if qname.localname in _SINGLE and counts[qname.localname] > 1:
            raise source.error(child, f"<pcontrol:{qname.localname}> given twice; give it once")
        if qname.localname == "home":
            for joint in child:
                jname = etree.QName(joint)
                if jname.namespace != SPEC_NAMESPACE or jname.localname != "joint":
                    raise source.error(
                        joint,
                        f"unknown element <{jname.localname}> in <pcontrol:home>; valid "
                        "elements: joint",
                        name=jname.localname,
                        valid=("joint",),
                    )
                check_attributes(joint, _HOME_JOINT, source)
    return chain


def composed_root(
    path: Path,
    *,
    include_roots: Sequence[Path] = (),
    allow_nonphysical: bool = False,
    require_chain: bool = True,
) -> tuple[etree._Element, etree._Element | None, Provenance]:
    """A URDF's root element, checked, with its includes resolved.

    Returns:
        The ``<robot>`` element, its ``pcontrol:closed_chain`` element (``None`` for a
        plain URDF when ``require_chain`` is false) and where each element comes from.

    Raises:
        RobotDescriptionError: Any problem of the file or of an included file.
    """
    source = Source(path)
    root = parse_xml(path, source).getroot()
    if root.tag != "robot":
        raise source.error(
            root, f"{path} is not a URDF file (root element <{tag(root)}>, expected <robot>)"
        )
    chain = _closed_chain_element(root, source, require_chain)
    check_numbers(root, source)
    if not allow_nonphysical:
        check_inertials(root, source)
    provenance = Provenance(source)
    if chain is not None:
        apply_includes(
            root,
            chain,
            provenance,
            _NS,
            roots=include_roots,
            allow_nonphysical=allow_nonphysical,
        )
    check_structure(root, provenance.source_of)
    return root, chain, provenance


def _build_model(root: etree._Element, provenance: Provenance, allow_nonphysical: bool):
    """The Pinocchio model of a checked tree, urdfdom's messages captured (internal)."""
    source = provenance.main
    text = _plain_text(root, provenance)
    with captured_stderr() as err:
        try:
            model = pin.buildModelFromXML(text)
            failure = None
        except (RuntimeError, ValueError) as exc:
            model, failure = None, str(exc)
    raw = native_messages(err.text)
    messages = [provenance.redact(m, root) for m in raw]
    if failure is not None or messages:
        detail = "; ".join(messages) or failure
        el = _named_element(root, "\n".join(raw))
        src = provenance.source_of(el) if el is not None else source
        raise src.error(
            el, f"urdfdom/Pinocchio cannot read this URDF: {detail}", native=tuple(messages)
        )
    problems = model_problems(model, physical=not allow_nonphysical)
    if problems:
        body, problem = problems[0]
        el = next((x for x in root.findall("link") if x.get("name") == body), None)
        src = provenance.source_of(el) if el is not None else source
        raise src.error(
            el,
            f"body{src.show(body)} of the built model is not sound: "
            f"{problem if src.quote else 'not physically consistent or not finite'}",
            problems=tuple(problems) if src.quote else (),
        )
    return model


def _named_element(root: etree._Element, text: str) -> etree._Element | None:
    """The link or joint urdfdom's messages name (``Link [x]``, ``joint [y]``) (internal)."""
    for kind, name in _NAMED.findall(text):
        for el in root.findall(kind.lower()):
            if el.get("name") == name:
                return el
    return None


def _plain_text(root: etree._Element, provenance: Provenance) -> str:
    """The tree as text without pcontrol's private marks (internal)."""
    plain = etree.fromstring(etree.tostring(root))
    provenance.strip(plain)
    return etree.tostring(plain, encoding="unicode")


def read_urdf(
    path: Path,
    *,
    include_roots: Sequence[Path] = (),
    allow_nonphysical: bool = False,
    require_chain: bool = True,
) -> dict[str, Any]:
    """The keyword arguments of :class:`pcontrol.Robot` described by a URDF file.

    Also ``variant_table`` (name -> changes) and ``lines`` (spec element -> line) for
    :func:`pcontrol.model.loading.read_robot`. A plain URDF (no ``pcontrol:closed_chain``,
    ``require_chain=False``) gives no closures and no actuated joints.

    Raises:
        RobotDescriptionError: Malformed file or specification (with path and line).
        UnknownNameError: Unknown joints, frames or links (lists the valid ones).
    """
    root, chain, provenance = composed_root(
        path,
        include_roots=include_roots,
        allow_nonphysical=allow_nonphysical,
        require_chain=require_chain,
    )
    source = provenance.main
    model = _build_model(root, provenance, allow_nonphysical)
    spec: dict[str, Any] = {
        "model": model,
        "closures": [],
        "actuated_joints": (),
        "name": root.get("name"),
        "source": str(path),
        "variant_table": {},
        "lines": {"loops": {}},
    }
    if chain is None:
        return spec
    _read_spec(chain, model, source, spec)
    return spec


def _joint(el: etree._Element, attribute: str, model: pin.Model, source: Source) -> str:
    joint = required(el, attribute, source)
    if not model.existJointName(joint):
        raise source.unknown(el, "joint", joint, list(model.names)[1:])
    return joint


def _read_spec(
    chain: etree._Element, model: pin.Model, source: Source, spec: dict[str, Any]
) -> None:
    """Fill ``spec`` from the ``pcontrol:closed_chain`` element (internal)."""
    lines: dict[str, Any] = spec["lines"]
    lines["chain"] = chain.sourceline
    frames = [f.name for f in model.frames]
    closures = []
    for el in chain.findall(f"{_NS}loop"):
        rows = el.get("rows")
        name = required(el, "name", source)
        if name in lines["loops"]:
            raise source.error(el, f"loop {name!r} given twice; loop names must be unique")
        lines["loops"][name] = el.sourceline
        frame_names = (required(el, "frame1", source), required(el, "frame2", source))
        for frame in frame_names:
            if not model.existFrame(frame):
                raise source.unknown(el, "frame", frame, frames)
        try:
            closures.append(
                LoopClosure(
                    name=name,
                    frame1=frame_names[0],
                    frame2=frame_names[1],
                    kind=el.get("type", "point"),
                    rows=None if rows is None else tuple(rows.split()),
                )
            )
        except PControlError as exc:
            raise exc.relocate(source.at(el), path=str(source.path), line=el.sourceline) from None
    actuated, lower, upper, armature = [], [], [], []
    for el in chain.findall(f"{_NS}actuator"):
        joint = _joint(el, "joint", model, source)
        if joint in actuated:
            raise source.error(el, f"joint {joint!r} is actuated twice", joint=joint)
        lines.setdefault("actuators", el.sourceline)
        actuated.append(joint)
        if el.get("effort") is not None:
            if el.get("lower") is not None or el.get("upper") is not None:
                raise source.error(
                    el, "<actuator> gives both effort and lower/upper; give one of them"
                )
            effort = float(numbers(el, "effort", source, 1, minimum=0.0, magnitude=None)[0])
            lo, hi = -effort, effort
        elif el.get("lower") is not None or el.get("upper") is not None:
            lo = float(numbers(el, "lower", source, 1, magnitude=None)[0])
            hi = float(numbers(el, "upper", source, 1, magnitude=None)[0])
            if lo > hi:
                raise source.error(
                    el, f"<actuator> lower limit {lo:g} above its upper limit {hi:g}"
                )
        else:
            effort = float(model.effortLimit[model.idx_vs[model.getJointId(joint)]])
            lo, hi = -effort, effort
        lower.append(lo)
        upper.append(hi)
        arm = optional_numbers(
            el, "armature", source, 1, minimum=0.0, magnitude=MAX_INERTIA, default=[0.0]
        )
        armature.append(float(arm[0]))
    spec.update(
        closures=closures,
        actuated_joints=tuple(actuated),
        torque_limits=(np.array(lower), np.array(upper)),
        armature=np.array(armature),
    )
    independent = chain.find(f"{_NS}independent")
    if independent is not None:
        lines["independent"] = independent.sourceline
        joints = required(independent, "joints", source).split()
        for joint in joints:
            if not model.existJointName(joint):
                raise source.unknown(independent, "joint", joint, list(model.names)[1:])
        spec["independent_joints"] = tuple(joints)
    gravity = chain.find(f"{_NS}gravity")
    if gravity is not None:
        lines["gravity"] = gravity.sourceline
        spec["gravity"] = numbers(gravity, "xyz", source, 3)
    home = chain.find(f"{_NS}home")
    if home is not None:
        lines["home"] = home.sourceline
        positions: dict[str, float] = {}
        for j in home.findall(f"{_NS}joint"):
            name = _joint(j, "name", model, source)
            if name in positions:
                raise source.error(j, f"home position of joint {name!r} given twice")
            positions[name] = float(numbers(j, "position", source, 1)[0])
        spec["home"] = positions
    reference = chain.find(f"{_NS}reference")
    if reference is not None:
        lines["reference"] = reference.sourceline
        amplitude = numbers(reference, "amplitude", source)
        frequency = numbers(reference, "frequency", source, amplitude.size)
        if "independent_joints" in spec and amplitude.size != len(spec["independent_joints"]):
            raise source.error(
                reference,
                f"<reference> gives {amplitude.size} amplitudes for "
                f"{len(spec['independent_joints'])} independent coordinates",
                attribute="amplitude",
            )
        spec["reference"] = (amplitude, frequency, reference.get("frame"))
    variants: dict[str, dict[str, Any]] = {}
    for el in chain.findall(f"{_NS}variant"):
        name = required(el, "name", source)
        if name in variants:
            raise source.error(el, f"variant {name!r} given twice")
        changes: dict[str, Any] = {}
        if el.get("gravity") is not None:
            changes["gravity"] = numbers(el, "gravity", source, 3)
        if el.get("effort") is not None:
            changes["effort"] = float(
                numbers(el, "effort", source, 1, minimum=0.0, magnitude=None)[0]
            )
        variants[name] = changes
    spec["variant_table"] = variants
    spec["variants"] = tuple(variants)


def composed_urdf_text(
    path: Path, *, include_roots: Sequence[Path] = (), allow_nonphysical: bool = False
) -> str:
    """The URDF text of a file with its ``pcontrol:include`` elements resolved.

    A plain URDF of the whole tree (the included links and joints prefixed, the mount
    joints added), still holding its ``pcontrol:closed_chain`` element without the
    ``include`` children: any URDF tool can read it, and it loads to the same robot.

    Raises:
        RobotDescriptionError: A missing or malformed file or include.
    """
    root, _, provenance = composed_root(
        path, include_roots=include_roots, allow_nonphysical=allow_nonphysical
    )
    provenance.strip(root)
    etree.indent(root, space="  ")
    return etree.tostring(root, encoding="unicode")
