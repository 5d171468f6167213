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
    └── OutputError                    a result cannot be written (existing file, unwritable)

    SingularityWarning (a UserWarning)     close to a singularity
    ClosureWarning (a UserWarning)         a state given in full coordinates is off the loops
    AssemblyModeWarning (a UserWarning)    pcontrol chose an assembly mode (no home pose given)

Every error pickles with its message and attributes (``__reduce__``), so that a process
pool reports the real error, not a failure to rebuild it.
"""

from __future__ import annotations

import pickle
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

__all__ = [
    "AssemblyError",
    "AssemblyModeWarning",
    "ClosureWarning",
    "InvalidInputError",
    "LoopClosureError",
    "OutputError",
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

    if TYPE_CHECKING:  # the context attributes are given at construction, by name

        def __getattr__(self, name: str) -> Any: ...

    def relocate(
        self, prefix: str | None = None, suffix: str | None = None, **context: Any
    ) -> PControlError:
        """Prefix (e.g. with ``path:line``) or extend the message and add attributes, in place.

        Used by the readers to say where in a file an error raised deeper comes from.

        Args:
            prefix: Text put before the message (``"<prefix>: <message>"``).
            suffix: Text appended to the message.
            **context: Attributes to set (and add to ``context``).

        Returns:
            The error itself, to be re-raised.
        """
        if prefix:
            self.message = f"{prefix}: {self.message}"
        if suffix:
            self.message += suffix
        if prefix or suffix:
            self.args = (self.message, *self.args[1:])
        self.context.update(context)
        for key, value in context.items():
            setattr(self, key, value)
        return self

    def __reduce__(self):
        # Rebuilt without calling __init__ (subclasses have their own signatures, e.g.
        # UnknownNameError(kind, name, valid)): the class, its args and its attributes.
        # An attribute that cannot be pickled travels as its repr.
        state = {}
        for key, value in self.__dict__.items():
            try:
                pickle.dumps(value)
            except Exception:  # anything unpicklable travels as its text
                value = repr(value)
            state[key] = value
        return _rebuild, (type(self), self.args, state)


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


class OutputError(PControlError, OSError):
    """A result cannot be written where asked.

    An existing file that pcontrol did not write, a folder that cannot be created, a place
    without write permission.

    Attributes:
        path: The file or folder concerned.
        reason: What is wrong (the operating system's words when it refused).
    """


class SingularityWarning(UserWarning):
    """Issued when a condition number exceeds the warning threshold (but not the error one)."""


class ClosureWarning(UserWarning):
    """Issued when a state given in full coordinates (q, v) is off the loops.

    Its closure residual max |H(q)| or its velocity residual max |A v| exceeds the warning
    tolerance of the robot's :class:`pcontrol.ClosureTolerance` (but not the error one).
    A controller given such a measured state uses it as measured (sensor noise does this)
    and warns once per run.
    """


class AssemblyModeWarning(UserWarning):
    """pcontrol chose an assembly mode itself: a robot was built without a home pose.

    The message says which mode (the assembled home pose, the closure residual there and
    the signs of the dependent joints' angles); give ``home=`` to choose another.
    """


def _rebuild(cls: type[PControlError], args: tuple, state: dict) -> PControlError:
    """Unpickle a :class:`PControlError` (internal, see ``PControlError.__reduce__``)."""
    error = cls.__new__(cls)
    Exception.__init__(error, *args)
    error.__dict__.update(state)
    return error
