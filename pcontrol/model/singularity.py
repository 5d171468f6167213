"""Singularities: condition numbers and the thresholds that define them.

Two matrices must stay well conditioned along a motion of a closed chain
(``docs/formulation.md``, "Closure kinematics"):

* A_d, the closure Jacobian's columns of the dependent coordinates: when it is singular
  the independent coordinates no longer determine the others (a *parametrisation*
  singularity; J = [I; -A_d^-1 A_i] does not exist);
* J_a, the actuated rows of the embedding Jacobian: when it loses rank the actuators
  cannot produce every generalised force of the closed chain (an *actuation*
  singularity).

:class:`Conditioning` holds their 2-norm condition numbers; :class:`SingularityThresholds`
decides when a number is a warning and when an error.

Imports: numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import InvalidInputError, SingularConfigurationError, SingularityWarning
from ..validation import as_scalar, as_text

__all__ = ["Conditioning", "SingularityThresholds"]


class Conditioning(NamedTuple):
    """2-norm condition numbers that measure the distance to singularities.

    Attributes:
        parametrisation: cond(A_d): infinite when the independent coordinates do not
            determine the dependent ones (a parametrisation singularity).
        actuation: cond(J_a): infinite when the actuators cannot produce every generalised
            force of the closed chain (an actuation singularity).
    """

    parametrisation: float
    actuation: float


@dataclass(frozen=True)
class SingularityThresholds:
    """Thresholds on 2-norm condition numbers that define a singularity.

    Attributes:
        warn: Above this, a :class:`~pcontrol.errors.SingularityWarning` is issued.
        error: Above this (or for an exactly singular matrix), a
            :class:`~pcontrol.errors.SingularConfigurationError` is raised.

    Both are real numbers >= 1 (``inf``: never), ``warn <= error``.

    Raises:
        InvalidInputError: Otherwise.
    """

    warn: float = 1e3
    error: float = 1e8

    def __post_init__(self) -> None:
        for name in ("warn", "error"):
            value = as_scalar(getattr(self, name), name, minimum=1.0, allow_inf=True)
            object.__setattr__(self, name, value)
        if not (1.0 <= self.warn <= self.error):
            raise InvalidInputError(
                f"singularity thresholds need 1 <= warn <= error, got warn={self.warn}, "
                f"error={self.error}",
                name="thresholds",
                expected="1 <= warn <= error",
                received=(self.warn, self.error),
            )

    def check(self, kind: str, condition: float) -> None:
        """Warn or raise for a condition number of the given kind.

        Args:
            kind: ``"parametrisation"`` or ``"actuation"`` (or another name, e.g. ``"task"``).
            condition: The condition number (>= 1, or inf).

        Raises:
            SingularConfigurationError: A condition number above ``error`` (or inf).
            InvalidInputError: A kind that is not a non-empty string, a condition number
                that is not a number >= 1.
        """
        kind = as_text(kind, "kind")
        condition = as_scalar(condition, "condition", minimum=1.0, allow_inf=True)
        if not np.isfinite(condition) or condition > self.error:
            raise SingularConfigurationError(
                f"{kind} singularity: condition number {condition:.3g} exceeds {self.error:.3g}"
                + (
                    " (the dependent-coordinate Jacobian A_d is singular: choose other "
                    "independent coordinates or avoid this pose)"
                    if kind == "parametrisation"
                    else " (the actuators cannot produce every generalised force here)"
                ),
                kind=kind,
                condition=condition,
                threshold=self.error,
            )
        if condition > self.warn:
            warnings.warn(
                f"close to a {kind} singularity: condition number {condition:.3g} > "
                f"{self.warn:.3g}",
                SingularityWarning,
                stacklevel=3,
            )
