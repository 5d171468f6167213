"""Loading a robot description file (URDF or MJCF) into a :class:`pcontrol.Robot`.

:func:`read_robot` reads one file: the format from the suffix (or given), the file checked
before anything else reads it (numbers, structure, physical inertials, contained
includes: :mod:`pcontrol.model.urdf`, :mod:`pcontrol.model.mjcf`), the variant and the
overrides applied, the robot built (its home pose assembled) and its reduced mass matrix
checked. A plain description without loops (a URDF without ``pcontrol:closed_chain``,
an MJCF without ``<connect>``) takes its closures and actuated joints from the caller.
Without a home pose, pcontrol looks for an assembly itself
(:mod:`pcontrol.model.default_home`) and says which one it chose (an
:class:`~pcontrol.errors.AssemblyModeWarning`). Names of bundled robots are resolved one
layer up, by :func:`pcontrol.load_robot` (:mod:`pcontrol.robots`).

Imports: numpy, :mod:`pcontrol.errors` and the model modules :mod:`~pcontrol.model.urdf`,
:mod:`~pcontrol.model.mjcf`, :mod:`~pcontrol.model.robot`, :mod:`~pcontrol.model.closures`,
:mod:`~pcontrol.model.includes`, :mod:`~pcontrol.model.xmltools`,
:mod:`~pcontrol.model.default_home`.
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import (
    AssemblyModeWarning,
    InvalidInputError,
    PControlError,
    RobotDescriptionError,
    UnknownNameError,
)
from ..validation import (
    as_choice,
    as_flag,
    as_names,
    as_text,
    as_vector,
    check_magnitude,
    check_options,
)
from .closures import LoopClosure, as_closures
from .default_home import assembly_mode_text, default_home
from .includes import include_roots as resolve_roots
from .mjcf import read_mjcf
from .robot import ROBOT_OPTIONS, Robot
from .urdf import read_urdf
from .xmltools import check_file

__all__ = [
    "FORMATS",
    "LOAD_OPTIONS",
    "MJCF_SUFFIXES",
    "URDF_SUFFIXES",
    "check_format",
    "description_format",
    "read_robot",
]

FORMATS = ("urdf", "mjcf")
"""Description formats pcontrol reads."""
URDF_SUFFIXES = (".urdf",)
MJCF_SUFFIXES = (".xml", ".mjcf")
LOAD_OPTIONS = (
    "format",
    "variant",
    "gravity",
    "torque_limits",
    "independent",
    "closures",
    "actuated",
    "include_roots",
    "allow_nonphysical",
    *(o for o in ROBOT_OPTIONS if o not in ("gravity", "torque_limits")),
)
"""Every keyword option of :func:`pcontrol.load_robot` (its own and :class:`Robot`'s)."""


def check_format(fmt: str | None) -> None:
    """Raise unless ``fmt`` is None or one of :data:`FORMATS`."""
    if fmt is not None:
        as_choice(fmt, "format", FORMATS)


def description_format(path: Path, fmt: str | None = None) -> str:
    """The format of a description file: ``fmt`` if given, else from its suffix.

    Raises:
        InvalidInputError: An unknown ``fmt``.
        RobotDescriptionError: A suffix that says nothing.
    """
    check_format(fmt)
    if fmt is not None:
        return fmt
    if path.suffix.lower() in URDF_SUFFIXES:
        return "urdf"
    if path.suffix.lower() in MJCF_SUFFIXES:
        return "mjcf"
    raise RobotDescriptionError(
        f"path {path}: cannot tell its format from its suffix "
        f"({path.suffix or 'none'}); pass format='urdf' or format='mjcf'",
        path=str(path),
    )


def read_robot(
    path: str | os.PathLike[str],
    *,
    format: str | None = None,
    variant: str | None = None,
    gravity: Sequence[float] | None = None,
    torque_limits: Any = None,
    independent: Sequence[str] | None = None,
    closures: Iterable[LoopClosure] | None = None,
    actuated: Sequence[str] | None = None,
    include_roots: Iterable[str | os.PathLike[str]] | None = None,
    allow_nonphysical: bool = False,
    **robot_options: Any,
) -> Robot:
    """Read a URDF or MJCF file into a robot (arguments as :func:`pcontrol.load_robot`).

    Raises:
        RobotDescriptionError: Missing file, malformed XML, malformed specification,
            non-physical inertials (with path and line).
        UnknownNameError: Unknown variant, joint or frame (lists the valid).
        LoopClosureError: Loops that cannot be closed.
        InvalidInputError: Malformed arguments, an unknown option (listing
            :data:`LOAD_OPTIONS`).
    """
    check_options(robot_options, LOAD_OPTIONS, "load_robot")
    variant = None if variant is None else as_text(variant, "variant")
    gravity_vector = (
        None
        if gravity is None
        else check_magnitude(as_vector(gravity, 3, "gravity"), "gravity", unit="m/s^2")
    )
    if independent is not None:
        independent = as_names(independent, "independent", split=True)
    allow_nonphysical = as_flag(allow_nonphysical, "allow_nonphysical")
    try:
        path = Path(path)
    except TypeError:
        raise InvalidInputError(
            f"a robot description path must be a string or a path, got {type(path).__name__}",
            name="path",
            expected="str or os.PathLike",
            received=type(path).__name__,
        ) from None
    fmt = description_format(path, format)
    check_file(path)
    roots = resolve_roots(include_roots)
    in_code = closures is not None or actuated is not None
    if fmt == "urdf":
        spec = read_urdf(
            path,
            include_roots=roots,
            allow_nonphysical=allow_nonphysical,
            require_chain=not in_code,
        )
    else:
        spec = read_mjcf(
            path,
            include_roots=roots,
            allow_nonphysical=allow_nonphysical,
            require_closures=not in_code,
        )
    lines = spec.pop("lines")
    if in_code:
        if spec["closures"] or spec["actuated_joints"]:
            raise RobotDescriptionError(
                f"{path} describes its own loops and actuators; closures= and actuated= are "
                "for a plain description (a URDF without pcontrol:closed_chain, an MJCF "
                "without <connect> and <motor>)",
                path=str(path),
            )
        if closures is None or actuated is None:
            raise InvalidInputError(
                "a plain description needs both closures= and actuated=",
                name="closures" if closures is None else "actuated",
                expected="both closures and actuated",
                received=None,
            )
        spec["closures"] = as_closures(closures)
        spec["actuated_joints"] = as_names(actuated, "actuated", split=True)
        spec.pop("torque_limits", None)  # the model's efforts unless given
    variants = spec.pop("variant_table")
    from_file: set[str] = {
        key for key in ("gravity", "torque_limits", "home", "reference") if key in spec
    }
    if variant is not None:
        if variant not in variants:
            raise UnknownNameError("variant", variant, variants, where=str(path))
        changes = variants[variant]
        if "gravity" in changes:
            spec["gravity"] = changes["gravity"]
        if "effort" in changes:
            spec["torque_limits"] = changes["effort"]
    if gravity_vector is not None:
        spec["gravity"] = gravity_vector
        from_file.discard("gravity")
    if torque_limits is not None:
        spec["torque_limits"] = torque_limits
        from_file.discard("torque_limits")
    if independent is not None:
        spec["independent_joints"] = independent
    for key in robot_options:
        from_file.discard(key)
    spec.update(robot_options)
    model = spec.pop("model")
    loops = spec.pop("closures")
    actuated_joints = spec.pop("actuated_joints")
    chosen = None
    if spec.get("home") is None:
        spec.pop("home", None)
        chosen = default_home(model, loops, spec.get("independent_joints"), str(path))
        spec["home"] = chosen.q
    try:
        robot = Robot(model, loops, actuated_joints, **spec)
    except PControlError as exc:
        raise _located(exc, path, lines, from_file) from None
    if not allow_nonphysical:
        _check_inertia(robot, path)
    if chosen is not None:
        warnings.warn(
            AssemblyModeWarning(assembly_mode_text(robot, chosen, str(path))), stacklevel=3
        )
    return robot


def _located(
    exc: PControlError, path: Path, lines: dict[str, Any], from_file: set[str]
) -> PControlError:
    """An error of :class:`Robot` about the file's specification, with its line (internal)."""
    context = exc.context
    line = None
    if "closure" in context:
        line = lines["loops"].get(context["closure"])
    elif "residual" in context:  # the loops cannot close near the home guess
        line = lines.get("home") if "home" in from_file else None
    elif "n_a" in context or "rank" in context:
        line = lines.get("actuators") or lines.get("chain")
    elif "independent" in context or str(context.get("name", "")).startswith("independent"):
        line = lines.get("independent")
    elif str(context.get("name", "")).startswith("reference") and "reference" in from_file:
        line = lines.get("reference")
    elif context.get("name") == "gravity" and "gravity" in from_file:
        line = lines.get("gravity")
    if str(path) in exc.message and line is None:
        return exc
    where = f"{path}:{line}" if line else str(path)
    return exc.relocate(where, path=str(path), line=line)


def _check_inertia(robot: Robot, path: Path) -> None:
    """Refuse a robot whose reduced mass matrix is not positive definite at home (internal).

    M_bar = J^T M J: with every moving body massless and no armature (all-zero masses),
    some motion of the closed chain has no inertia and its forward dynamics is undefined.
    """
    state = robot.state(robot.home)
    m_bar = np.asarray(state.M_bar)
    eig = np.linalg.eigvalsh(0.5 * (m_bar + m_bar.T))
    scale = max(1e-300, float(np.abs(eig).max(initial=0.0)))
    if not np.all(np.isfinite(eig)) or eig.min() <= 1e-12 * scale:
        raise RobotDescriptionError(
            f"{path}: the reduced mass matrix M_bar of {robot.name!r} at its home pose is not "
            f"positive definite (eigenvalues {np.array2string(eig, precision=3)}): some motion "
            "of the closed chain has no inertia; give its links masses (or the joints "
            "armature), or pass allow_nonphysical=True",
            path=str(path),
            eigenvalues=eig,
        )
