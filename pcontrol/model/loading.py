"""Loading a robot description file (URDF or MJCF) into a :class:`pcontrol.Robot`.

:func:`read_robot` reads one file: the format from the suffix (or given), the variant and
the overrides applied, the robot built (its home pose assembled). Names of bundled robots
are resolved one layer up, by :func:`pcontrol.load_robot` (:mod:`pcontrol.robots`).

Imports: :mod:`pcontrol.errors`, :mod:`pcontrol.model.urdf`, :mod:`pcontrol.model.mjcf`,
:mod:`pcontrol.model.robot`.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import InvalidInputError, RobotDescriptionError, UnknownNameError
from .mjcf import read_mjcf
from .robot import Robot
from .urdf import read_urdf

__all__ = [
    "FORMATS",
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


def check_format(fmt: str | None) -> None:
    """Raise unless ``fmt`` is None or one of :data:`FORMATS`."""
    if fmt is not None and fmt not in FORMATS:
        raise InvalidInputError(
            f"unknown robot description format {fmt!r}; valid: 'urdf', 'mjcf'",
            name="format",
            expected=FORMATS,
            received=fmt,
        )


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
        f"cannot tell the format of {path} from its suffix; pass format='urdf' or format='mjcf'",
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
    **robot_options: Any,
) -> Robot:
    """Read a URDF or MJCF file into a robot (arguments as :func:`pcontrol.load_robot`).

    Raises:
        RobotDescriptionError: Missing file, malformed XML, malformed specification.
        UnknownNameError: Unknown variant, joint or frame (lists the valid).
        LoopClosureError: Loops that cannot be closed.
    """
    path = Path(path)
    fmt = description_format(path, format)
    if not path.is_file():
        raise RobotDescriptionError(f"robot description file not found: {path}", path=str(path))
    spec = read_urdf(path) if fmt == "urdf" else read_mjcf(path)
    variants = spec.pop("variant_table")
    if variant is not None:
        if variant not in variants:
            raise UnknownNameError("variant", variant, variants, where=str(path))
        changes = variants[variant]
        if "gravity" in changes:
            spec["gravity"] = changes["gravity"]
        if "effort" in changes:
            spec["torque_limits"] = changes["effort"]
    if gravity is not None:
        spec["gravity"] = gravity
    if torque_limits is not None:
        spec["torque_limits"] = torque_limits
    if independent is not None:
        spec["independent_joints"] = tuple(independent)
    spec.update(robot_options)
    model = spec.pop("model")
    closures = spec.pop("closures")
    actuated = spec.pop("actuated_joints")
    return Robot(model, closures, actuated, **spec)
