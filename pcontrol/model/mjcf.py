"""Reading an MJCF (MuJoCo) description of a closed chain.

MJCF files load through ``pin.buildModelAndConstraintsFromMJCF``: ``<equality><connect>``
elements become point closures; actuation comes from ``<actuator><motor joint=...>``
(limits ``forcerange`` if given, else ``ctrlrange`` x ``gear``), the home pose from
``<keyframe><key name="home" qpos=...>``, the independent coordinates from
``<custom><text name="pcontrol:independent" data="..."/>``, the demonstration trajectory
from ``<custom><numeric name="pcontrol:reference_amplitude" data="..."/>`` (and
``pcontrol:reference_frequency``), gravity from ``<option gravity>``. MuJoCo defines a
connect's second anchor at the model's reference pose (qpos0, the joints' ``ref``
values); Pinocchio 4.1 honours ``ref`` the same way, so joint positions mean what they
mean in MuJoCo (checked by the tests against the URDF).

Imports: pinocchio, lxml, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.model.closures`,
:mod:`pcontrol.model.xmltools`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from lxml import etree

from ..errors import RobotDescriptionError, UnknownNameError
from .closures import LoopClosure
from .xmltools import floats, parse_xml, required

__all__ = ["read_mjcf"]


def read_mjcf(path: Path) -> dict[str, Any]:
    """The keyword arguments of :class:`pcontrol.Robot` described by an MJCF file.

    Raises:
        RobotDescriptionError: Malformed file, no loops or no actuators (with path and line).
        UnknownNameError: Unknown joints or bodies (lists the valid ones).
    """
    tree = parse_xml(path)
    root = tree.getroot()
    if root.tag != "mujoco":
        raise RobotDescriptionError(
            f"{path} is not an MJCF file (root element <{root.tag}>, expected <mujoco>)",
            path=str(path),
        )
    try:
        model, point_constraints, _frame_constraints = pin.buildModelAndConstraintsFromMJCF(
            str(path)
        )
    except (RuntimeError, ValueError) as exc:
        raise RobotDescriptionError(
            f"Pinocchio cannot build a model from {path}: {exc}", path=str(path)
        ) from None
    connects = root.findall("equality/connect")
    if not connects:
        raise RobotDescriptionError(
            f"{path}: no <equality><connect> element: pcontrol needs the loop closures",
            path=str(path),
        )
    closures = _mjcf_closures(model, connects, list(point_constraints), path)
    actuated, lower, upper = [], [], []
    for el in root.findall("actuator/motor"):
        joint = required(el, "joint", path)
        if not model.existJointName(joint):
            raise UnknownNameError(
                "joint", joint, list(model.names)[1:], where=f"{path}:{el.sourceline}"
            )
        actuated.append(joint)
        if el.get("forcerange") is not None:
            lo, hi = floats(el, "forcerange", path, 2)
        elif el.get("ctrlrange") is not None:
            gear = float(floats(el, "gear", path)[0]) if el.get("gear") else 1.0
            lo, hi = sorted(gear * floats(el, "ctrlrange", path, 2))
        else:
            lo, hi = -np.inf, np.inf
        lower.append(lo)
        upper.append(hi)
    if not actuated:
        raise RobotDescriptionError(
            f"{path}: no <actuator><motor joint=...> element: pcontrol needs the actuated joints",
            path=str(path),
        )
    spec: dict[str, Any] = {
        "model": model,
        "closures": closures,
        "actuated_joints": tuple(actuated),
        "torque_limits": (np.array(lower), np.array(upper)),
        "name": root.get("model"),
        "source": str(path),
        "variant_table": {},
    }
    option = root.find("option")
    spec["gravity"] = (
        floats(option, "gravity", path, 3)
        if option is not None and option.get("gravity") is not None
        else np.array([0.0, 0.0, -9.81])
    )
    for key in root.findall("keyframe/key"):
        if key.get("name") == "home" and key.get("qpos") is not None:
            spec["home"] = floats(key, "qpos", path, model.nq)
    for text in root.findall("custom/text"):
        if text.get("name") == "pcontrol:independent":
            spec["independent_joints"] = tuple(required(text, "data", path).split())
    for numeric in root.findall("custom/numeric"):
        if numeric.get("name") in ("pcontrol:reference_amplitude", "pcontrol:reference_frequency"):
            key = numeric.get("name").split("_", 1)[1]
            spec.setdefault("_reference", {})[key] = floats(numeric, "data", path)
    if "_reference" in spec:
        ref = spec.pop("_reference")
        spec["reference"] = (ref.get("amplitude"), ref.get("frequency"))
    return spec


def _mjcf_closures(
    model: pin.Model, connects: list[etree._Element], constraints: list, path: Path
) -> list[LoopClosure]:
    """Closures from Pinocchio's parsed connect constraints, named after the XML."""
    remaining = list(constraints)
    closures = []
    for index, el in enumerate(connects):
        body1 = required(el, "body1", path)
        body2 = el.get("body2")
        if body2 is None:
            raise RobotDescriptionError(
                f"{path}:{el.sourceline}: a connect to the world is not a loop closure of the "
                "tree; give body2",
                path=str(path),
                line=el.sourceline,
            )
        ids = []
        for body in (body1, body2):
            if not model.existFrame(body):
                raise UnknownNameError(
                    "body", body, [f.name for f in model.frames], where=str(path)
                )
            ids.append(model.frames[model.getFrameId(body)].parentJoint)
        anchor = floats(el, "anchor", path, 3) if el.get("anchor") else np.zeros(3)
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
            raise RobotDescriptionError(
                f"{path}:{el.sourceline}: Pinocchio did not return a constraint for this connect",
                path=str(path),
                line=el.sourceline,
            )
        remaining.remove(match)
        name = el.get("name") or f"connect{index}"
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
