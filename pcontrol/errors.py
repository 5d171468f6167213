"""The exception tree of pcontrol.

Every error pcontrol raises is a subclass of :class:`PControlError`. Each carries the
context a caller needs as attributes (the offending name and the valid alternatives, the
expected and received shapes, the final residual of a failed assembly...), so that
programs can react to them without parsing messages.

Tree::

    PControlError
    ├── RobotDescriptionError          malformed file, unknown names, bad loop specification
    │   ├── UnknownNameError           a frame, joint, robot or variant that does not exist
    │   └── LoopClosureError           a closure that cannot be a loop (same body, dependent rows)
    ├── InvalidInputError              wrong shape, NaN or inf in an array, value out of range
    ├── AssemblyError                  the loop-closure equations could not be solved
    ├── SingularConfigurationError     parametrisation or actuation singularity
    ├── SolverError                    a QP solver failed in a way pcontrol cannot hide
    │   └── SolverNotInstalledError    unknown or uninstalled QP solver (says how to install)
    └── SingularityWarning (a Warning) close to a singularity
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

__all__ = [
    "AssemblyError",
    "InvalidInputError",
    "LoopClosureError",
    "PControlError",
    "RobotDescriptionError",
    "SingularConfigurationError",
    "SingularityWarning",
    "SolverError",
    "SolverNotInstalledError",
    "UnknownNameError",
]


class PControlError(Exception):
    """Root of every error raised by pcontrol.

    Args:
        message: Human-readable description of what is wrong and how to fix it.
        **context: Attributes set on the exception (e.g. ``name``, ``valid``, ``residual``).
    """

    def __init__(self, message: str, **context: Any) -> None:
        super().__init__(message)
        self.message = message
        self.context = dict(context)
        for key, value in context.items():
            setattr(self, key, value)


class RobotDescriptionError(PControlError, ValueError):
    """A robot description (file or programmatic) is malformed or inconsistent."""


class UnknownNameError(RobotDescriptionError, KeyError):
    """A name (frame, joint, bundled robot, variant) does not exist.

    Attributes:
        kind: What was looked up (``"frame"``, ``"joint"``, ``"robot"``...).
        name: The name that was asked for.
        valid: The names that exist.
    """

    def __init__(self, kind: str, name: str, valid: Iterable[str], where: str = "") -> None:
        valid = tuple(valid)
        shown = ", ".join(repr(v) for v in valid[:40]) + (" ..." if len(valid) > 40 else "")
        location = f" in {where}" if where else ""
        super().__init__(
            f"unknown {kind} {name!r}{location}; valid {kind}s: {shown}",
            kind=kind,
            name=name,
            valid=valid,
        )

    def __str__(self) -> str:  # KeyError would quote the message
        return self.message


class LoopClosureError(RobotDescriptionError):
    """A loop closure cannot be a loop: same body on both sides, dependent rows, no assembly."""


class InvalidInputError(PControlError, ValueError):
    """An input array or value is malformed: wrong shape, NaN/inf, out of its valid range.

    Attributes:
        name: The argument's name.
        expected: What was expected (a shape, a range...).
        received: What was received.
    """


class AssemblyError(PControlError, RuntimeError):
    """The closure equations H(q) = 0 could not be solved for the dependent coordinates.

    Attributes:
        residual: Final max-norm of the selected closure residual [m or rad].
        iterations: Newton iterations performed.
        q: The last iterate (nq,).
    """


class SingularConfigurationError(PControlError, RuntimeError):
    """The robot is at (or numerically at) a singular configuration.

    Attributes:
        kind: ``"parametrisation"`` (the dependent-coordinate Jacobian A_d) or
            ``"actuation"`` (the actuated rows J_a of the embedding Jacobian).
        condition: The 2-norm condition number found.
        threshold: The threshold it exceeded.
    """


class SolverError(PControlError, RuntimeError):
    """A QP solver failed.

    Attributes:
        solver: The solver's qpsolvers name.
        status: What went wrong (solver-specific text).
    """


class SolverNotInstalledError(SolverError, ValueError):
    """The QP solver asked for is unknown to qpsolvers or not installed.

    Attributes:
        solver: The name asked for.
        installed: The solvers qpsolvers can use here.
        install: A pip command that installs the solver (empty when unknown).
    """


class SingularityWarning(UserWarning):
    """Issued when a condition number exceeds the warning threshold (but not the error one)."""
