"""Reading an MJCF (MuJoCo) description of a closed chain.

MJCF files load through ``pin.buildModelAndConstraintsFromMJCF``: ``<equality><connect>``
elements become point closures; actuation comes from ``<actuator><motor joint=...>``
(limits ``forcerange`` if given, else ``ctrlrange`` x ``gear``, each only when limited:
``forcelimited``/``ctrllimited``, or ``<compiler autolimits>``, default true), the home pose
from ``<keyframe><key name="home" qpos=...>``, the independent coordinates from
``<custom><text name="pcontrol:independent" data="..."/>``, the demonstration trajectory
from ``<custom><numeric name="pcontrol:reference_amplitude" data="..."/>`` (and
``pcontrol:reference_frequency``), gravity from ``<option gravity>``. MuJoCo defines a
connect's second anchor at the model's reference pose (qpos0, the joints' ``ref``
values); Pinocchio 4.1 honours ``ref`` the same way, so joint positions mean what they
mean in MuJoCo (checked by the tests against the URDF).

Before Pinocchio reads the file, pcontrol checks it (:mod:`pcontrol.model.mjcf_checks`:
numbers, unsupported elements, physical inertials) and resolves its ``<include>``
elements (:func:`pcontrol.model.includes.expand_mjcf_includes`, contained like
``pcontrol:include``); Pinocchio then reads the checked tree (a temporary copy), its
messages captured (:mod:`pcontrol.model.native`).

Imports: pinocchio, lxml, numpy, :mod:`pcontrol.errors` and the model modules
:mod:`~pcontrol.model.closures`, :mod:`~pcontrol.model.xmltools`,
:mod:`~pcontrol.model.mjcf_checks`, :mod:`~pcontrol.model.includes`,
:mod:`~pcontrol.model.native`, :mod:`~pcontrol.model.inertia_checks`.
"""

from __future__ import annotations

import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import RobotDescriptionError
from .closures import LoopClosure
from .includes import Provenance, expand_mjcf_includes
from .inertia_checks import model_problems
from .mjcf_checks import check_mjcf
from .native import captured_stderr, native_messages, pinocchio_message
from .xmltools import Source, numbers, parse_xml, required, tag

__all__ = ["CUSTOM_NAMES", "read_mjcf"]

CUSTOM_NAMES = (
    "pcontrol:independent",
    "pcontrol:reference_amplitude",
    "pcontrol:reference_frequency",
)
"""The ``<custom>`` entries pcontrol reads (any other ``pcontrol:`` name is an error)."""


def read_mjcf(
    path: Path,
    *,
    include_roots: Sequence[Path] = (),
    allow_nonphysical: bool = False,
    require_closures: bool = True,
) -> dict[str, Any]:
    """The keyword arguments of :class:`pcontrol.Robot` described by an MJCF file.

    Raises:
        RobotDescriptionError: Malformed file, no loops or no actuators (with path and line).
        UnknownNameError: Unknown joints or bodies (lists the valid ones).
    """
    source = Source(path)
    root = parse_xml(path, source).getroot()
    if root.tag != "mujoco":
        raise source.error(
            root, f"{path} is not an MJCF file (root element <{tag(root)}>, expected <mujoco>)"
        )
    check_mjcf(root, source, allow_nonphysical=allow_nonphysical)
    provenance = Provenance(source)
    expand_mjcf_includes(
        root,
        provenance,
        lambda r, s: check_mjcf(r, s, allow_nonphysical=allow_nonphysical),
        roots=include_roots,
    )
    of = provenance.source_of
    _check_custom(root, of)
    connects = root.findall("equality/connect")
    bodies = [b.get("name") for b in root.iter("body") if b.get("name")]
    for el in connects:
        for attribute in ("body1", "body2"):
            body = el.get(attribute)
            if body is not None and body not in bodies:
                raise of(el).unknown(el, "body", body, bodies)
    model, _points = _build_model(root, provenance, allow_nonphysical)
    if not connects and require_closures:
        raise source.error(
            root,
            "no <equality><connect> element: pcontrol needs the loop closures (or give them "
            "in code: load_robot(path, closures=[...]))",
        )
    closures = _mjcf_closures(model, connects, list(_points), of)
    actuated, lower, upper = [], [], []
    autolimits = (root.find("compiler") is None) or (
        root.find("compiler").get("autolimits", "true") != "false"
    )
    for el in root.findall("actuator/motor"):
        src = of(el)
        joint = required(el, "joint", src)
        if not model.existJointName(joint):
            raise src.unknown(el, "joint", joint, list(model.names)[1:])
        if joint in actuated:
            raise src.error(el, f"joint {joint!r} has two motors", joint=joint)
        actuated.append(joint)
        if _limited(el, "force", autolimits):
            lo, hi = numbers(el, "forcerange", src, 2, magnitude=None)
        elif _limited(el, "ctrl", autolimits):
            gear = float(numbers(el, "gear", src)[0]) if el.get("gear") else 1.0
            lo, hi = sorted(gear * numbers(el, "ctrlrange", src, 2, magnitude=None))
        else:
            lo, hi = -np.inf, np.inf
        lower.append(lo)
        upper.append(hi)
    if not actuated and require_closures:
        raise source.error(
            root.find("actuator") if root.find("actuator") is not None else root,
            "no <actuator><motor joint=...> element: pcontrol needs the actuated joints",
        )
    spec: dict[str, Any] = {
        "model": model,
        "closures": closures,
        "actuated_joints": tuple(actuated),
        "name": root.get("model"),
        "source": str(path),
        "variant_table": {},
        "lines": {
            "loops": {c.name: el.sourceline for c, el in zip(closures, connects, strict=True)}
        },
    }
    if actuated:
        spec["torque_limits"] = (np.array(lower), np.array(upper))
    option = root.find("option")
    spec["gravity"] = (
        numbers(option, "gravity", of(option), 3)
        if option is not None and option.get("gravity") is not None
        else np.array([0.0, 0.0, -9.81])
    )
    for key in root.findall("keyframe/key"):
        if key.get("name") == "home" and key.get("qpos") is not None:
            spec["home"] = numbers(key, "qpos", of(key), model.nq)
            spec["lines"]["home"] = key.sourceline
    reference: dict[str, np.ndarray] = {}
    for el in root.findall("custom/*"):
        name = el.get("name")
        if name == "pcontrol:independent" and el.tag == "text":
            joints = required(el, "data", of(el)).split()
            for joint in joints:
                if not model.existJointName(joint):
                    raise of(el).unknown(el, "joint", joint, list(model.names)[1:])
            spec["independent_joints"] = tuple(joints)
            spec["lines"]["independent"] = el.sourceline
        elif name in CUSTOM_NAMES[1:] and el.tag == "numeric":
            reference[name.split("_", 1)[1]] = numbers(el, "data", of(el))
            spec["lines"]["reference"] = el.sourceline
    if reference:
        if set(reference) != {"amplitude", "frequency"} or (
            reference["amplitude"].size != reference["frequency"].size
        ):
            raise RobotDescriptionError(
                f"{path}:{spec['lines']['reference']}: pcontrol:reference_amplitude and "
                "pcontrol:reference_frequency go together, with as many values each",
                path=str(path),
                line=spec["lines"]["reference"],
            )
        spec["reference"] = (reference["amplitude"], reference["frequency"])
    return spec


def _limited(el: etree._Element, kind: str, autolimits: bool) -> bool:
    """Whether a motor's ``forcerange``/``ctrlrange`` applies (MuJoCo's rule, internal)."""
    if el.get(f"{kind}range") is None:
        return False
    flag = el.get(f"{kind}limited", "auto")
    return flag == "true" or (flag == "auto" and autolimits)


def _check_custom(root: etree._Element, of) -> None:
    """pcontrol's ``<custom>`` entries: known names, the right kind (internal)."""
    for el in root.findall("custom/*"):
        name = el.get("name") or ""
        if not name.startswith("pcontrol:"):
            continue
        src = of(el)
        expected = "text" if name == "pcontrol:independent" else "numeric"
        if name not in CUSTOM_NAMES:
            raise src.error(
                el,
                f"unknown pcontrol custom entry {name!r}; valid: {', '.join(CUSTOM_NAMES)}",
                name=name,
                valid=CUSTOM_NAMES,
            )
        if el.tag != expected:
            raise src.error(el, f"{name!r} must be a <{expected}> element, not <{el.tag}>")


def _build_model(root: etree._Element, provenance: Provenance, allow_nonphysical: bool):
    """Pinocchio's model and point constraints of the checked tree (internal)."""
    source = provenance.main
    plain = etree.fromstring(etree.tostring(root))
    provenance.strip(plain)
    with tempfile.TemporaryDirectory(prefix="pcontrol-mjcf-") as folder:
        copy = Path(folder) / source.path.name
        copy.write_bytes(etree.tostring(plain, xml_declaration=True, encoding="utf-8"))
        with captured_stderr() as err:
            try:
                model, points, _frames = pin.buildModelAndConstraintsFromMJCF(str(copy))
                failure = None
            except (RuntimeError, ValueError) as exc:
                failure = pinocchio_message(exc)
        messages = native_messages(err.text)
        if failure is not None or messages:
            detail = "; ".join([*messages, *([failure] if failure else [])])
            detail = provenance.redact(detail.replace(str(copy), str(source.path)), root)
            key = root.find("keyframe/key[@qpos]") if "eyframe" in detail else None
            src = source if key is None else provenance.source_of(key)
            raise src.error(
                key,
                f"Pinocchio cannot read this MJCF file: {detail}"
                + (
                    " (<key qpos> needs one number per position coordinate)"
                    if key is not None
                    else ""
                ),
                native=tuple(messages),
            )
    problems = model_problems(model, physical=not allow_nonphysical)
    if problems:
        body, problem = problems[0]
        el = next((x for x in root.iter("body") if x.get("name") == body), None)
        src = provenance.source_of(el) if el is not None else source
        raise src.error(
            el,
            f"body{src.show(body)} of the built model is not sound: "
            f"{problem if src.quote else 'not physically consistent or not finite'}",
        )
    return model, points


def _mjcf_closures(
    model: pin.Model, connects: list[etree._Element], constraints: list, of
) -> list[LoopClosure]:
    """Closures from Pinocchio's parsed connect constraints, named after the XML."""
    remaining = list(constraints)
    closures = []
    names: set[str] = set()
    for index, el in enumerate(connects):
        src = of(el)
        body1 = required(el, "body1", src)
        body2 = el.get("body2")
        if body2 is None:
            raise src.error(
                el, "a connect to the world is not a loop closure of the tree; give body2"
            )
        ids = []
        for body in (body1, body2):
            if not model.existFrame(body):
                raise src.unknown(el, "body", body, [f.name for f in model.frames])
            ids.append(model.frames[model.getFrameId(body)].parentJoint)
        anchor = numbers(el, "anchor", src, 3) if el.get("anchor") else np.zeros(3)
        match = next(
            (
                c
                for c in remaining
                if (c.joint1_id, c.joint2_id) == tuple(ids)
                and np.allclose(c.joint1_placement.translation, _body_point(model, body1, anchor))
            ),
            None,
        )
        if match is None:
            raise src.error(el, "Pinocchio did not return a constraint for this connect")
        remaining.remove(match)
        name = el.get("name") or f"connect{index}"
        if name in names:
            raise src.error(el, f"connect name {name!r} given twice; names must be unique")
        names.add(name)
        frame1, frame2 = f"{name}_anchor1", f"{name}_anchor2"
        for fname, jid, placement in (
            (frame1, match.joint1_id, match.joint1_placement),
            (frame2, match.joint2_id, match.joint2_placement),
        ):
            parent_frame = model.getFrameId(model.names[jid], pin.FrameType.JOINT)
            model.addFrame(
                pin.Frame(fname, jid, parent_frame, pin.SE3(placement), pin.FrameType.OP_FRAME)
            )
        closures.append(LoopClosure(name, frame1, frame2, "point"))
    return closures


def _body_point(model: pin.Model, body: str, point: np.ndarray) -> np.ndarray:
    """A point given in a body frame, expressed in its parent joint frame."""
    frame = model.frames[model.getFrameId(body)]
    return frame.placement.act(point)
