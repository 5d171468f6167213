"""How a run ended: completed, or stopped with the samples up to that point.

A run is never lost: when the plant cannot be assembled any more, a state goes non-finite
or the controller raises, :meth:`pcontrol.Simulator.run` stops and returns the samples
logged so far, with a :class:`Termination` saying why and when
(:data:`TERMINATIONS`), in the result, in ``metrics()`` and in saved runs.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import AssemblyError, SingularConfigurationError
from ..validation import MAX_MAGNITUDE

__all__ = ["TERMINATIONS", "RunStopped", "Termination", "plant_failure"]

TERMINATIONS = (
    "completed",
    "left_workspace",
    "controller_error",
    "non_finite",
    "plant_error",
)
"""Why a run ended:

* ``"completed"``: the whole duration was simulated;
* ``"left_workspace"``: the plant could not be assembled any more (an
  :class:`~pcontrol.AssemblyError` or an exactly singular A_d in the reduced plant); the
  constraint-dynamics and MuJoCo plants, whose loops are not solved, stop when they cross
  a parametrisation singularity (det(A_d) changed sign since the start: where the reduced
  plant's assembly fails) or when the closure residual exceeds 1e-3 [m or rad];
* ``"controller_error"``: ``controller.step`` raised (any exception but a warning turned
  into an error), or returned torques that are not finite, of the wrong shape or outside
  the limits;
* ``"non_finite"``: the plant's state became NaN, infinite or beyond 1e6 (no arithmetic
  on it means anything, :data:`pcontrol.validation.MAX_MAGNITUDE`);
* ``"plant_error"``: the plant failed otherwise (a :class:`~pcontrol.PControlError` or a
  linear-algebra error of its dynamics).
"""


@dataclass(frozen=True)
class Termination:
    """How a run ended.

    Attributes:
        reason: One of :data:`TERMINATIONS`.
        message: What happened (the error's message; empty for ``completed``).
        time: The first instant [s] that could not be logged (the controller failed
            there, or the plant could not be integrated up to it); the samples are those
            before it. For ``completed``: the last instant.
        error: The exception's class name, if one stopped the run.
    """

    reason: str = "completed"
    message: str = ""
    time: float | None = None
    error: str | None = None

    @property
    def completed(self) -> bool:
        """Whether the whole duration was simulated."""
        return self.reason == "completed"

    def as_dict(self) -> dict[str, Any]:
        """The JSON form: ``reason``, ``message``, ``time_s``, ``error``."""
        time = None if self.time is None or not math.isfinite(self.time) else float(self.time)
        return {"reason": self.reason, "message": self.message, "time_s": time, "error": self.error}

    @classmethod
    def from_dict(cls, value: Any) -> Termination:
        """Back from :meth:`as_dict` (or a Termination, returned as it is)."""
        if isinstance(value, Termination):
            return value
        if not isinstance(value, dict):
            return cls()
        time = value.get("time_s", value.get("time"))
        return cls(
            str(value.get("reason", "completed")),
            str(value.get("message", "")),
            None if time is None else float(time),
            value.get("error"),
        )

    def __str__(self) -> str:
        if self.completed:
            return "completed"
        at = "" if self.time is None else f" at t = {self.time:.4g} s"
        return f"{self.reason}{at}: {self.message}"


class RunStopped(Exception):  # noqa: N818 - a signal that stops a loop, never raised out
    """Raised inside a run's loop to stop it with a :class:`Termination` (internal)."""

    def __init__(self, termination: Termination) -> None:
        super().__init__(str(termination))
        self.termination = termination


def plant_failure(exc: BaseException, state: Any, t: float) -> Termination:
    """How a plant's failure while integrating to t ends the run.

    Args:
        exc: What the plant raised.
        state: The arrays of the plant's state at the failure (q, v or a stage's).
        t: The end of the period being integrated [s].

    Returns:
        ``non_finite`` when a state entry is NaN, infinite or beyond
        :data:`~pcontrol.validation.MAX_MAGNITUDE` (whatever was raised about it),
        ``left_workspace`` for an assembly failure or an exactly singular A_d, otherwise
        ``plant_error``; the message names the exception.
    """
    error = type(exc).__name__
    values = [np.asarray(x, dtype=float) for x in state]
    if not all(np.all(np.abs(x) <= MAX_MAGNITUDE) for x in values):  # NaN fails too
        return Termination(
            "non_finite",
            f"the plant's state is not finite (or beyond {MAX_MAGNITUDE:g}) while "
            f"integrating to t = {t:.6g} s ({error}: {exc})",
            t,
            error,
        )
    workspace = isinstance(exc, (AssemblyError, SingularConfigurationError))
    return Termination(
        "left_workspace" if workspace else "plant_error",
        f"integrating to t = {t:.6g} s: {error}: {exc}",
        t,
        error,
    )
