r"""The measurement's checks shared by the controllers' two paths.

* :func:`reference_sample`: the reference at t, of the right shapes and finite;
* :func:`overflow_error`: the error of a step whose law overflows at a measurement far
  beyond any physical value (the step raises, its internal state unchanged).

How far a measured (q, v) may be off the loops is the robot's closure policy
(:class:`pcontrol.ClosureTolerance`, :mod:`pcontrol.model.closure_policy`), which the
controllers apply once per step (``closure=``).

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..trajectory import ReferenceSample
from ..validation import LARGEST

__all__ = ["overflow_error", "reference_sample"]


def reference_sample(trajectory: Any, t: float, m: int) -> ReferenceSample:
    """The reference at t, checked: three parts of shape (m,), finite, at most LARGEST.

    Raises:
        InvalidInputError: Another shape, or values that are not finite.
    """
    ref = trajectory(t)
    try:
        parts = [np.asarray(x, dtype=float) for x in ref]
    except (TypeError, ValueError):
        parts = []
    if len(parts) != 3 or any(p.shape != (m,) for p in parts):
        raise InvalidInputError(
            f"the reference must give position, velocity and acceleration of shape ({m},), "
            f"got {[p.shape for p in parts] if parts else type(ref).__name__}",
            name="reference",
            expected=(m,),
            received=[p.shape for p in parts],
        )
    if not np.all(np.abs(np.concatenate(parts)) <= LARGEST):
        names = ("position", "velocity", "acceleration")
        bad = [n for n, p in zip(names, parts, strict=True) if not np.all(np.abs(p) <= LARGEST)]
        raise InvalidInputError(
            f"the reference {', '.join(bad)} at t = {t} contains NaN, inf or values beyond "
            f"{LARGEST:g}",
            name=f"reference {bad[0]}",
            expected="finite values",
            received=parts,
            t=t,
        )
    return ReferenceSample(*parts)


def overflow_error(where: str, q: Any, v: Any, force: Any) -> InvalidInputError:
    """The error of a step whose law overflowed at a measurement (naming v or the force)."""
    sizes = {
        "q": float(np.abs(q).max(initial=0.0)),
        "v": float(np.abs(v).max(initial=0.0)),
        "force": 0.0 if force is None else float(np.abs(force).max(initial=0.0)),
    }
    culprit = max(("v", "force"), key=lambda n: sizes[n])
    return InvalidInputError(
        f"{where}: the control law overflows at this measurement (max |q| = {sizes['q']:.3g}, "
        f"max |v| = {sizes['v']:.3g}, max |force| = {sizes['force']:.3g}): no torques, the "
        "internal state is unchanged; a measurement this large is a sensor fault or a unit "
        "error",
        name=culprit,
        expected="a measurement at which the law is finite",
        received=sizes[culprit],
    )
