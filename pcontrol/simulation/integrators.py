"""Fixed-step integration of the plant: the classical fourth-order Runge-Kutta method.

Imports: nothing of pcontrol.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["rk4"]


def rk4(
    deriv: Callable[[float, Any], Any],
    t: float,
    y: Any,
    h: float,
    *,
    k1: Any = None,
    add: Callable[[Any, Any], Any] | None = None,
) -> Any:
    """One step of the classical fourth-order Runge-Kutta method.

    Args:
        deriv: (t, y) -> dy/dt, a tangent vector.
        t: Time at the start of the step [s].
        y: State at the start.
        h: Step [s].
        k1: deriv(t, y) if already known.
        add: (y, dy) -> y moved by the tangent dy (default y + dy; a Lie-group update such
            as ``pin.integrate`` for configurations).
    """
    add = (lambda a, b: a + b) if add is None else add
    k1 = deriv(t, y) if k1 is None else k1
    k2 = deriv(t + h / 2, add(y, h / 2 * k1))
    k3 = deriv(t + h / 2, add(y, h / 2 * k2))
    k4 = deriv(t + h, add(y, h * k3))
    return add(y, h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
