"""Actuation: torque limits in the forms a user may give, armatures, the selection matrix.

Imports: numpy, pinocchio (type hints), :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidInputError
from ..validation import as_scalar, as_vector

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = ["add_armature", "resolve_torque_limits", "selection_matrix"]


def _ndim(value: Any) -> int:
    """np.ndim, -1 for what numpy cannot read (ragged sequences)."""
    try:
        return int(np.ndim(value))
    except (TypeError, ValueError):
        return -1


def resolve_torque_limits(
    limits: Any,
    default_effort: np.ndarray,
    actuated: Sequence[str],
    where: str,
    name: str = "torque_limits",
) -> tuple[np.ndarray, np.ndarray]:
    """Read-only ``(lower, upper)`` (n_a,) each [N m or N] from the forms ``Robot`` accepts.

    Args:
        limits: ``None`` (the default effort), a scalar or (n_a,) effort >= 0 meaning
            ``(-effort, effort)``, or a tuple ``(lower, upper)`` of two (n_a,) arrays; limits
            may be infinite (an effort of ``inf``: unlimited), never NaN.
        default_effort: The model's effort limits of the actuated joints (n_a,).
        actuated: Names of the actuated joints (for messages).
        where: The robot, for messages.
        name: The argument's name, for the errors.

    Raises:
        InvalidInputError: Not real numbers (text, booleans, a mapping, complex), NaN,
            wrong shapes (a matrix, too few or too many values), a negative effort, or a
            lower limit above its upper one; the error names ``name``.
    """
    n_a = len(actuated)
    if limits is None:
        effort = np.asarray(default_effort, dtype=float)
        lower, upper = -effort, effort.copy()
    elif isinstance(limits, tuple) and len(limits) == 2 and min(map(_ndim, limits)) >= 1:
        bounds = []
        for side, value in zip(("lower", "upper"), limits, strict=True):
            try:
                bounds.append(as_vector(value, n_a, name, allow_inf=True))
            except InvalidInputError as exc:
                raise exc.relocate(f"{where}: the {side} limits") from None
        lower, upper = bounds
    else:
        if _ndim(limits) == 0:
            effort = np.full(n_a, as_scalar(limits, name, allow_inf=True))
        else:
            effort = as_vector(limits, n_a, name, allow_inf=True)
        if (effort < 0).any():
            raise InvalidInputError(
                f"{where}: {name} given as an effort must be >= 0 (the limits are "
                f"(-effort, effort)), got {effort}; give (lower, upper) for asymmetric limits",
                name=name,
                expected="effort >= 0",
                received=effort,
            )
        lower, upper = -effort, effort
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        names = [actuated[i] for i in bad.tolist()]
        raise InvalidInputError(
            f"{where}: lower torque limit above the upper one for {names}: "
            f"lower={lower[bad]}, upper={upper[bad]}",
            name=name,
            expected="lower <= upper",
            received=(lower, upper),
            joints=tuple(names),
        )
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper


def add_armature(model: pin.Model, idx_a: np.ndarray, armature: Any, where: str) -> None:
    """Add the actuators' rotor inertias (n_a,) >= 0 [kg m^2 or kg] to ``model.armature``.

    ``None`` adds nothing.

    Raises:
        InvalidInputError: Not n_a finite numbers >= 0.
    """
    if armature is None:
        return
    arm = as_vector(armature, len(idx_a), "armature")
    if np.any(arm < 0):
        raise InvalidInputError(
            f"{where}: armature must be >= 0, got {arm}",
            name="armature",
            expected=">= 0",
            received=arm,
        )
    model.armature[idx_a] += arm


def selection_matrix(n: int, idx_a: np.ndarray) -> np.ndarray:
    """The actuation selection matrix S (n, n_a), read-only: ``tau = S tau_a``."""
    S = np.zeros((n, len(idx_a)))
    S[idx_a, np.arange(len(idx_a))] = 1.0
    S.setflags(write=False)
    return S
