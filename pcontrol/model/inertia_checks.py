r"""Physical consistency of the inertials of a description, link by link and body by body.

A rigid body's inertial is physical when its mass is positive and its rotational inertia
about the centre of mass is positive semi-definite with principal moments satisfying the
triangle inequality (equivalently, its pseudo-inertia matrix is positive semi-definite;
``docs/formulation.md``). A massless frame link (mass exactly 0) must carry no inertia.

:func:`link_problems` checks one inertial as written in a file (URDF ``<inertial>``, MJCF
``<inertial>``) through :func:`pcontrol.model.parameters.physical_consistency` on a
one-body model; :func:`model_problems` checks every body of a built Pinocchio model (fixed
links merged), and that every number Pinocchio holds is finite: the check after the
readers, for what the per-element checks cannot see (inertias computed from MJCF geoms).

Imports: pinocchio, numpy, :mod:`pcontrol.model.parameters`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .parameters import model_parameters, physical_consistency

__all__ = ["link_problems", "model_problems"]


def _one_body_model() -> pin.Model:
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "body")
    return model


_MODEL = _one_body_model()
_TINY_MASS = 1e-6


def link_problems(mass: float, inertia: np.ndarray) -> list[str]:
    """What makes one inertial non-physical (empty when it is consistent).

    Args:
        mass: Mass [kg].
        inertia: Rotational inertia about the centre of mass (3, 3) [kg m^2] (any axes:
            the check is invariant under rotation; the centre of mass does not enter it).

    Returns:
        Problems in words (e.g. ``"mass -0.3 < 0"``).
    """
    inertia = np.asarray(inertia, dtype=float)
    if mass < 0.0:
        return [f"mass {mass:.6g} < 0"]
    if mass == 0.0:
        if np.any(inertia != 0.0):
            return ["zero mass with a nonzero rotational inertia (a massless frame link has none)"]
        return []
    # the centre of mass at the joint origin, p = [m, m c, I_xx, I_xy, I_yy, I_xz, I_yz,
    # I_zz, armature]. The consistency of (m, I) is that of (1, I / m): tiny masses, which
    # physical_consistency's absolute tolerance would take for zero, are checked per unit mass
    scale = mass if mass < _TINY_MASS else 1.0
    m, i = mass / scale, inertia / scale
    p = np.array([m, 0.0, 0.0, 0.0, i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2], 0.0])
    problems = physical_consistency(_MODEL, p)
    if scale != 1.0:
        problems = [f"{p} (per unit mass)" for p in problems]
    return [p.split(": ", 1)[1] if p.startswith("body: ") else p for p in problems]


def model_problems(model: pin.Model, *, physical: bool = True) -> list[tuple[str, str]]:
    """Problems of a built model: non-finite numbers and (if ``physical``) non-physical bodies.

    Returns:
        ``(body or quantity, problem)`` pairs, empty when the model is sound.
    """
    problems: list[tuple[str, str]] = []
    names = _body_names(model)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        values = np.concatenate(
            [[inertia.mass], np.asarray(inertia.lever), np.ravel(inertia.inertia)]
        )
        placement = model.jointPlacements[j]
        if not np.all(np.isfinite(values)):
            problems.append((names[j - 1], "non-finite inertia"))
            continue
        if not (
            np.all(np.isfinite(placement.translation)) and np.all(np.isfinite(placement.rotation))
        ):
            problems.append((model.names[j], "non-finite joint placement"))
        if physical:
            problems += [(names[j - 1], p) for p in link_problems(inertia.mass, inertia.inertia)]
    for frame in model.frames:
        if not np.all(np.isfinite(frame.placement.homogeneous)):
            problems.append((frame.name, "non-finite frame placement"))
    armature = np.asarray(model.armature, dtype=float)
    if not np.all(np.isfinite(armature)) or (physical and np.any(armature < 0)):
        problems.append(("armature", f"armatures must be finite and >= 0, got {armature}"))
    for name in ("effortLimit", "velocityLimit", "lowerPositionLimit", "upperPositionLimit"):
        if np.any(np.isnan(np.asarray(getattr(model, name), dtype=float))):
            problems.append((name, "NaN"))
    if not np.all(np.isfinite(model_parameters(model))):
        problems.append(("parameters", "non-finite dynamic parameters"))
    return problems


def _body_names(model: pin.Model) -> list[str]:
    """The first BODY frame of each joint (its first link), else the joint's name."""
    names = []
    for j in range(1, model.njoints):
        body = next(
            (f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j),
            model.names[j],
        )
        names.append(body)
    return names
