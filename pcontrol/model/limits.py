"""Actuator torque limits: the forms a user may give, resolved to (lower, upper) arrays.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..validation import as_vector

__all__ = ["resolve_torque_limits"]


def resolve_torque_limits(
    limits: Any, default_effort: np.ndarray, actuated: Sequence[str], where: str
) -> tuple[np.ndarray, np.ndarray]:
    """Read-only ``(lower, upper)`` (n_a,) each [N m or N] from the forms ``Robot`` accepts.

    Args:
        limits: ``None`` (the default effort), a scalar or (n_a,) effort meaning
            ``(-effort, effort)``, or a ``(lower, upper)`` pair of (n_a,) arrays; limits may
            be infinite.
        default_effort: The model's effort limits of the actuated joints (n_a,).
        actuated: Names of the actuated joints (for messages).
        where: The robot, for messages.

    Raises:
        InvalidInputError: NaN, wrong shapes, or a lower limit above its upper one.
    """
    n_a = len(actuated)
    if limits is None:
        effort = np.asarray(default_effort, dtype=float)
        lower, upper = -effort, effort.copy()
    elif isinstance(limits, tuple) and len(limits) == 2 and np.ndim(limits[0]) >= 1:
        lower = as_vector(limits[0], n_a, "torque lower limits", allow_inf=True)
        upper = as_vector(limits[1], n_a, "torque upper limits", allow_inf=True)
    else:
        effort = np.broadcast_to(np.asarray(limits, dtype=float), (n_a,)).copy()
        lower, upper = -effort, effort
    if np.any(np.isnan(lower)) or np.any(np.isnan(upper)):
        raise InvalidInputError(
            f"{where}: torque limits contain NaN", name="torque_limits", received=(lower, upper)
        )
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        names = [actuated[i] for i in bad]
        raise InvalidInputError(
            f"{where}: lower torque limit above the upper one for {names}: "
            f"lower={lower[bad]}, upper={upper[bad]}",
            name="torque_limits",
            expected="lower <= upper",
            received=(lower, upper),
            joints=tuple(names),
        )
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper
