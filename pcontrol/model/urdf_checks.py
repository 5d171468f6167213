"""Checks of a URDF tree before urdfdom and Pinocchio read it.

urdfdom drops what it cannot parse without failing (an ``<inertial>`` with ``mass="nan"``
loads as a massless link), accepts what is not physical (negative masses, inertias that
are not positive semi-definite) and explains its failures only on stderr. pcontrol checks
the tree itself first, every error with the file, the line, the element and the attribute:

* :func:`check_numbers`: every numeric attribute urdfdom or Pinocchio reads (origins,
  masses, inertias, axes, limits, dynamics, mimic, safety controller, calibration,
  geometry sizes, colours) is a list of finite numbers of the right count within its range
  (:func:`pcontrol.model.xmltools.numbers`), written back in canonical form;
* :func:`check_structure`: a robot name, named and unique links and joints, known joint
  types, parents and children that exist, limits where urdfdom needs them, a tree (one
  root, one parent per link, no cycle), a geometry in every visual and collision;
* :func:`check_inertials`: every ``<inertial>`` physical
  (:func:`pcontrol.model.inertia_checks.link_problems`), unless ``allow_nonphysical``.

Imports: lxml, numpy, pinocchio, :mod:`pcontrol.model.xmltools`,
:mod:`pcontrol.model.inertia_checks`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pinocchio as pin
from lxml import etree

from .inertia_checks import link_problems
from .xmltools import MAX_INERTIA, Source, numbers, optional_numbers, required

__all__ = [
    "JOINT_TYPES",
    "check_inertials",
    "check_numbers",
    "check_structure",
    "robot_elements",
]

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
"""The joint types of URDF."""
_GEOMETRIES = ("box", "cylinder", "sphere", "mesh", "capsule")
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_GENERIC_PROBLEM = (
    "its mass must be > 0 (or 0 with no inertia) and its inertia about the centre of mass "
    "positive semi-definite with principal moments satisfying the triangle inequality"
)

# tag -> attribute -> keyword arguments of xmltools.numbers (required: whether the
# attribute must be present)
_ANY = {"magnitude": None}
_NONNEGATIVE = {"minimum": 0.0}
_RULES: dict[str, dict[str, dict]] = {
    "origin": {"xyz": {"count": 3}, "rpy": {"count": 3}},
    "mass": {"value": {"count": 1, "required": True}},
    "inertia": {
        name: {"count": 1, "required": True, "magnitude": MAX_INERTIA} for name in _INERTIA
    },
    "axis": {"xyz": {"count": 3, "nonzero": True}},
    "limit": {
        "lower": {"count": 1, **_ANY},
        "upper": {"count": 1, **_ANY},
        "effort": {"count": 1, **_ANY, **_NONNEGATIVE},
        "velocity": {"count": 1, **_ANY, **_NONNEGATIVE},
    },
    "dynamics": {"damping": {"count": 1, **_NONNEGATIVE}, "friction": {"count": 1, **_NONNEGATIVE}},
    "safety_controller": {
        "soft_lower_limit": {"count": 1, **_ANY},
        "soft_upper_limit": {"count": 1, **_ANY},
        "k_position": {"count": 1},
        "k_velocity": {"count": 1, "required": True},
    },
    "calibration": {"rising": {"count": 1}, "falling": {"count": 1}},
    "mimic": {"multiplier": {"count": 1}, "offset": {"count": 1}},
    "box": {"size": {"count": 3, "required": True, **_NONNEGATIVE}},
    "cylinder": {
        "radius": {"count": 1, "required": True, **_NONNEGATIVE},
        "length": {"count": 1, "required": True, **_NONNEGATIVE},
    },
    "capsule": {
        "radius": {"count": 1, "required": True, **_NONNEGATIVE},
        "length": {"count": 1, "required": True, **_NONNEGATIVE},
    },
    "sphere": {"radius": {"count": 1, "required": True, **_NONNEGATIVE}},
    "mesh": {"scale": {"count": 3}},
    "color": {"rgba": {"count": 4, "required": True, "minimum": 0.0, "maximum": 1.0}},
}


def robot_elements(root: etree._Element) -> Iterator[etree._Element]:
    """The ``link``, ``joint`` and ``material`` elements of a robot and everything inside.

    Other children (``transmission``, ``gazebo``, pcontrol's own elements) are not read by
    urdfdom's model parser (or are checked elsewhere).
    """
    for child in root:
        if isinstance(child.tag, str) and child.tag in ("link", "joint", "material"):
            yield from child.iter()


def check_numbers(root: etree._Element, source: Source) -> None:
    """Check (and canonicalise) every numeric attribute urdfdom and Pinocchio read.

    Raises:
        RobotDescriptionError: The first bad attribute, with path, line and attribute.
    """
    for el in robot_elements(root):
        rules = _RULES.get(el.tag) if isinstance(el.tag, str) else None
        if not rules:
            continue
        for attribute, rule in rules.items():
            rule = dict(rule)
            if rule.pop("required", False) or el.get(attribute) is not None:
                numbers(el, attribute, source, **rule)
        bounded = el.tag == "limit" and None not in (el.get("lower"), el.get("upper"))
        if bounded and float(el.get("lower")) > float(el.get("upper")):
            raise source.error(
                el,
                "<limit> has lower above upper"
                + (f" ({el.get('lower')} > {el.get('upper')})" if source.quote else ""),
                element="limit",
                attribute="lower",
            )


def _joint_name(el: etree._Element, source: Source) -> str:
    return source.name(el.get("name"))


def check_structure(root: etree._Element, source_of: Callable[[etree._Element], Source]) -> None:
    """Check the tree urdfdom will build: names, joint types, parents and children.

    Args:
        root: The ``<robot>`` element (composed: included elements already in it).
        source_of: The source of an element (its file), for messages.

    Raises:
        RobotDescriptionError: The first problem, with the file and line of the element.
    """
    main = source_of(root)
    name = root.get("name")
    if name is None or not name.strip():
        raise main.error(root, "<robot> needs a non-empty 'name' attribute", attribute="name")
    links: dict[str, etree._Element] = {}
    for el in root.findall("link"):
        src = source_of(el)
        link = required(el, "name", src)
        if link in links:
            raise src.error(
                el,
                f"link{src.name(link)} is defined twice (first at "
                f"{source_of(links[link]).at(links[link])}); link names must be unique",
                element="link",
            )
        links[link] = el
        for kind in ("visual", "collision"):
            for part in el.findall(kind):
                geometry = part.find("geometry")
                shapes = [] if geometry is None else [g for g in geometry if isinstance(g.tag, str)]
                if len(shapes) != 1 or shapes[0].tag not in _GEOMETRIES:
                    raise src.error(
                        part if geometry is None else geometry,
                        f"<{kind}> needs a <geometry> with one of {', '.join(_GEOMETRIES)}",
                        element=kind,
                    )
    joints: dict[str, etree._Element] = {}
    parent_of: dict[str, str] = {}
    for el in root.findall("joint"):
        src = source_of(el)
        joint = required(el, "name", src)
        shown = _joint_name(el, src)
        if joint in joints:
            raise src.error(
                el,
                f"joint{shown} is defined twice (first at "
                f"{source_of(joints[joint]).at(joints[joint])}); joint names must be unique",
                element="joint",
            )
        joints[joint] = el
        kind = required(el, "type", src)
        if kind not in JOINT_TYPES:
            raise src.error(
                el,
                f"joint{shown} has an unknown type{src.name(kind)}; valid types: "
                f"{', '.join(JOINT_TYPES)}",
                element="joint",
                attribute="type",
                valid=JOINT_TYPES,
            )
        if kind in ("revolute", "prismatic"):
            limit = el.find("limit")
            if limit is None or limit.get("effort") is None or limit.get("velocity") is None:
                raise src.error(
                    el if limit is None else limit,
                    f"{kind} joint{shown} needs <limit effort=... velocity=...> (urdfdom "
                    "requires them)",
                    element="limit",
                )
        ends = {}
        for end in ("parent", "child"):
            found = el.findall(end)
            if len(found) != 1:
                raise src.error(el, f"joint{shown} needs exactly one <{end} link=...>", element=end)
            target = required(found[0], "link", src)
            if target not in links:
                raise src.error(
                    found[0],
                    f"joint{shown}: its {end} link{src.name(target)} is not defined "
                    "(no <link> of that name)",
                    element=end,
                )
            ends[end] = target
        if ends["child"] in parent_of:
            raise src.error(
                el,
                f"joint{shown}: its child link{src.name(ends['child'])} already has a parent "
                "joint; in a URDF tree every link has at most one (close loops with "
                "pcontrol:loop instead)",
                element="child",
            )
        if ends["child"] == ends["parent"]:
            raise src.error(el, f"joint{shown} connects a link to itself", element="child")
        parent_of[ends["child"]] = ends["parent"]
    roots = [link for link in links if link not in parent_of]
    if len(roots) != 1:
        quotable = [link for link in roots if source_of(links[link]).quote]
        raise main.error(
            root,
            f"the links form {len(roots)} trees (root links: "
            f"{', '.join(quotable[:10]) or 'in included files'}); a URDF has exactly one root "
            "link",
            roots=tuple(quotable),
        )
    for link in links:  # a cycle would never reach the root
        seen = {link}
        current = link
        while current in parent_of:
            current = parent_of[current]
            if current in seen:
                el = links[link]
                src = source_of(el)
                raise src.error(el, f"link{src.name(link)} is on a cycle of joints")
            seen.add(current)


def check_inertials(root: etree._Element, source: Source) -> None:
    """Check that every ``<inertial>`` of the robot's links is physical.

    Raises:
        RobotDescriptionError: With the link's name (when the source may be quoted), its
            line and the problem; ``allow_nonphysical=True`` skips this check.
    """
    for link in root.findall("link"):
        for inertial in link.findall("inertial"):
            mass_el = inertial.find("mass")
            inertia_el = inertial.find("inertia")
            if mass_el is None or inertia_el is None:
                raise source.error(
                    inertial,
                    f"<inertial> of link{source.show(link.get('name'))} needs <mass> and <inertia>",
                    element="inertial",
                )
            mass = float(mass_el.get("value"))
            i = {k: float(inertia_el.get(k)) for k in _INERTIA}
            tensor = np.array(
                [
                    [i["ixx"], i["ixy"], i["ixz"]],
                    [i["ixy"], i["iyy"], i["iyz"]],
                    [i["ixz"], i["iyz"], i["izz"]],
                ]
            )
            origin = inertial.find("origin")
            if origin is not None:
                rpy = optional_numbers(origin, "rpy", source, 3, default=np.zeros(3))
                rotation = pin.rpy.rpyToMatrix(*rpy)
                tensor = rotation @ tensor @ rotation.T
            problems = link_problems(mass, tensor)
            if problems:
                detail = "; ".join(problems) if source.quote else _GENERIC_PROBLEM
                raise source.error(
                    mass_el if problems[0].startswith(("mass", "zero mass")) else inertia_el,
                    f"link{source.name(link.get('name'))} has a non-physical inertial: "
                    f"{detail} (pass allow_nonphysical=True to load it anyway)",
                    element="inertial",
                    link=link.get("name") if source.quote else None,
                    problems=tuple(problems),
                )
