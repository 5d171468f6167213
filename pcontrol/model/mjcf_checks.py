"""Checks of an MJCF tree before Pinocchio's MJCF reader sees it.

Pinocchio's reader leaves numbers it cannot parse uninitialised (``pos="nan 0 0"`` or a
two-number ``pos`` gives a joint placement of 2e243 m), replaces negative masses and
inertias by zero, and ignores elements it does not know (``<include>``, ``<frame>``,
``<weld>``, actuators other than ``<motor>``). pcontrol checks the tree first, every error
with the file, the line, the element and the attribute:

* every numeric attribute Pinocchio or pcontrol reads (poses ``pos``/``quat``/``euler``/
  ``axisangle``/``xyaxes``/``zaxis``, ``mass``, ``diaginertia``, ``fullinertia``, joint
  ``axis``/``range``/``ref``/``armature``/``damping``/``stiffness``/``frictionloss``, geom
  ``size``/``fromto``/``mass``/``density``, ``anchor``, actuator ``gear``/``ctrlrange``/
  ``forcerange``, keyframe ``qpos``, ``option gravity``/``timestep``, custom ``numeric``
  data), in ``<default>`` classes too, is a list of finite numbers of the right count
  within its range, written back in canonical form; at most one orientation per element;
* elements that would change the model but that Pinocchio ignores are refused;
* every ``<inertial>`` is physical (:func:`pcontrol.model.inertia_checks.link_problems`).
  Negative masses and principal inertias are always refused (MuJoCo refuses them and
  Pinocchio would load them as zero); ``allow_nonphysical`` relaxes only the positive
  semi-definiteness and the triangle inequality, and massless bodies with inertia.

Imports: lxml, numpy, :mod:`pcontrol.model.xmltools`, :mod:`pcontrol.model.inertia_checks`.
"""

from __future__ import annotations

import numpy as np
from lxml import etree

from ..errors import RobotDescriptionError
from .inertia_checks import link_problems
from .xmltools import MAX_INERTIA, Source, numbers

__all__ = ["JOINT_TYPES", "UNSUPPORTED", "check_mjcf"]

JOINT_TYPES = ("hinge", "slide", "ball", "free")
"""MJCF joint types."""
_ANY = {"magnitude": None}
_NONNEGATIVE = {"minimum": 0.0}
_ORIENTATIONS = ("quat", "euler", "axisangle", "xyaxes", "zaxis")
_POSE = {
    "pos": {"count": 3},
    "quat": {"count": 4, "nonzero": True},
    "euler": {"count": 3},
    "axisangle": {"count": 4},
    "xyaxes": {"count": 6},
    "zaxis": {"count": 3, "nonzero": True},
}
_ACTUATOR: dict[str, dict] = {
    "gear": {"count": (1, 6)},
    "ctrlrange": {"count": 2, **_ANY},
    "forcerange": {"count": 2, **_ANY},
}
_RULES: dict[str, dict[str, dict]] = {
    "body": {**_POSE, "gravcomp": {"count": 1}},
    "inertial": {
        **_POSE,
        "mass": {"count": 1, "required": True, **_NONNEGATIVE},
        "diaginertia": {"count": 3, "magnitude": MAX_INERTIA, **_NONNEGATIVE},
        "fullinertia": {"count": 6, "magnitude": MAX_INERTIA},
    },
    "joint": {
        "pos": {"count": 3},
        "axis": {"count": 3, "nonzero": True},
        "range": {"count": 2, **_ANY},
        "ref": {"count": 1},
        "springref": {"count": 1},
        "armature": {"count": 1, "magnitude": MAX_INERTIA, **_NONNEGATIVE},
        "damping": {"count": 1, **_NONNEGATIVE},
        "stiffness": {"count": 1, **_NONNEGATIVE},
        "frictionloss": {"count": 1, **_NONNEGATIVE},
        "margin": {"count": 1},
    },
    "geom": {
        **_POSE,
        "size": {"count": (1, 3), **_NONNEGATIVE},
        "fromto": {"count": 6},
        "mass": {"count": 1, **_NONNEGATIVE},
        "density": {"count": 1, **_NONNEGATIVE},
        "friction": {"count": (1, 3)},
    },
    "site": {**_POSE, "size": {"count": (1, 3), **_NONNEGATIVE}, "fromto": {"count": 6}},
    "connect": {"anchor": {"count": 3}},
    "motor": _ACTUATOR,
    "key": {
        "qpos": {"count": (1, None)},
        "qvel": {"count": (1, None)},
        "ctrl": {"count": (1, None), **_ANY},
        "time": {"count": 1},
    },
    "option": {"gravity": {"count": 3}, "timestep": {"count": 1, "minimum": 1e-300}},
    "numeric": {"data": {"count": (1, None)}, "size": {"count": 1, "minimum": 0.0}},
    "compiler": {
        "boundmass": {"count": 1, **_NONNEGATIVE},
        "boundinertia": {"count": 1, **_NONNEGATIVE},
        "settotalmass": {"count": 1},
    },
}
_RANGES = {"joint": ("range",), "motor": ("ctrlrange", "forcerange")}

_ACTUATOR_ONLY = "pcontrol reads <motor> actuators only (a torque on a joint)"
UNSUPPORTED: dict[tuple[str | None, str], str] = {
    (None, "frame"): "Pinocchio's MJCF reader ignores <frame>: write the poses on the bodies",
    (None, "replicate"): "Pinocchio's MJCF reader ignores <replicate>: write the copies out",
    (None, "attach"): "Pinocchio's MJCF reader ignores <attach>",
    (None, "composite"): "Pinocchio's MJCF reader ignores <composite>",
    (None, "flexcomp"): "Pinocchio's MJCF reader ignores <flexcomp>",
    ("mujoco", "tendon"): "Pinocchio's MJCF reader ignores tendons (their stiffness, damping "
    "and limits would be lost)",
    ("equality", "weld"): "pcontrol reads point closures (<equality><connect>) from MJCF; "
    'write a weld as a pcontrol:loop type="weld" in a URDF',
    ("equality", "joint"): "Pinocchio's MJCF reader ignores joint couplings",
    ("equality", "tendon"): "Pinocchio's MJCF reader ignores tendon couplings",
    ("equality", "distance"): "Pinocchio's MJCF reader ignores distance constraints",
    ("equality", "flex"): "Pinocchio's MJCF reader ignores flex constraints",
    **{
        ("actuator", kind): _ACTUATOR_ONLY
        for kind in (
            "general",
            "position",
            "velocity",
            "intvelocity",
            "damper",
            "cylinder",
            "muscle",
            "adhesion",
            "plugin",
        )
    },
}
"""Elements refused, by (parent or ``None`` for anywhere, tag), and why: they would change
the model but Pinocchio's reader (or pcontrol) would ignore them."""
_NEGATIVE_NOTE = (
    " (MuJoCo refuses negative masses and inertias and Pinocchio's reader would load them "
    "as zero, so allow_nonphysical does not apply)"
)


def _unsupported(el: etree._Element) -> str | None:
    parent = el.getparent()
    if parent is None or parent.tag == "default":
        return None
    return UNSUPPORTED.get((None, el.tag)) or UNSUPPORTED.get((parent.tag, el.tag))


def check_mjcf(root: etree._Element, source: Source, *, allow_nonphysical: bool = False) -> None:
    """Check (and canonicalise) an MJCF tree: numbers, unsupported elements, inertials.

    ``<include>`` elements are left alone (:func:`pcontrol.model.includes.expand_mjcf_includes`
    checks the included files with this function).

    Raises:
        RobotDescriptionError: The first problem, with path, line, element and attribute.
    """
    for el in root.iter():
        if not isinstance(el.tag, str):
            continue
        reason = _unsupported(el)
        if reason:
            raise source.error(el, f"<{el.tag}> is not supported: {reason}", element=el.tag)
        rules = _RULES.get(el.tag, {})
        for attribute, rule in rules.items():
            rule = dict(rule)
            if rule.pop("required", False) or el.get(attribute) is not None:
                try:
                    numbers(el, attribute, source, **rule)
                except RobotDescriptionError as exc:
                    negative = el.tag in ("inertial", "geom") and "must be >=" in exc.message
                    raise exc.relocate(suffix=_NEGATIVE_NOTE if negative else None) from None
        if el.tag == "joint" and el.get("type", "hinge") not in JOINT_TYPES:
            raise source.error(
                el,
                f"<joint> type{source.show(el.get('type'))} is not one of {', '.join(JOINT_TYPES)}",
                element="joint",
                attribute="type",
                valid=JOINT_TYPES,
            )
        given = [a for a in _ORIENTATIONS if el.get(a) is not None and a in rules]
        if len(given) > 1:
            raise source.error(
                el,
                f"<{el.tag}> gives {len(given)} orientations ({', '.join(given)}); give one",
                element=el.tag,
                attribute=given[1],
            )
        for attribute in _RANGES.get(el.tag, ()):
            if el.get(attribute) is not None:
                lo, hi = (float(x) for x in el.get(attribute).split())
                if lo > hi:
                    raise source.error(
                        el,
                        f"<{el.tag} {attribute}{source.show(el.get(attribute))}> has its "
                        "lower bound above its upper one",
                        element=el.tag,
                        attribute=attribute,
                    )
    for inertial in root.iter("inertial"):
        _check_inertial(inertial, source, allow_nonphysical)


def _check_inertial(inertial: etree._Element, source: Source, allow_nonphysical: bool) -> None:
    body = inertial.getparent().get("name") if inertial.getparent() is not None else None
    full, diag = inertial.get("fullinertia"), inertial.get("diaginertia")
    if (full is None) == (diag is None):
        raise source.error(
            inertial,
            f"<inertial> of body{source.name(body)} needs exactly one of diaginertia and "
            "fullinertia",
            element="inertial",
        )
    mass = float(inertial.get("mass"))
    if diag is not None:
        tensor = np.diag([float(x) for x in diag.split()])
    else:
        xx, yy, zz, xy, xz, yz = (float(x) for x in full.split())  # MuJoCo's order
        tensor = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if allow_nonphysical:
        return
    problems = link_problems(mass, tensor)
    if problems:
        detail = "; ".join(problems) if source.quote else "not physically consistent"
        raise source.error(
            inertial,
            f"body{source.name(body)} has a non-physical inertial: {detail} (pass "
            "allow_nonphysical=True to load it anyway)",
            element="inertial",
            body=body if source.quote else None,
            problems=tuple(problems),
        )
