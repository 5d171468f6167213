r"""The measured state against the loops: the controllers' closure tolerance and policy.

A controller is given (q, v) in full coordinates. On a real robot, or through the
simulator's :class:`~pcontrol.Faults`, they are off the closure manifold by the sensors'
noise; a state far off it (a wrong joint order, a stale sample of another robot, a
velocity that is not tangent) gives torques that mean nothing. Each step measures

* the closure residual :math:`\max_i |H_i(q)|` [m or rad], and
* the velocity's closure error :math:`\max_i |(Av)_i|` relative to
  :math:`\max(1, \max_j |v_j|)` (rounding grows with the velocity),

and compares both with a :class:`ClosureTolerance` (default: warn above 1e-6, an error
above 1e-2) according to the controller's ``closure_policy`` (:data:`CLOSURE_POLICIES`).

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ClosureWarning, InvalidInputError
from ..trajectory import ReferenceSample
from ..validation import LARGEST, as_scalar

__all__ = ["CLOSURE_POLICIES", "ClosureTolerance", "overflow_error", "reference_sample"]

CLOSURE_POLICIES = ("warn", "raise", "ignore")
"""What a controller does with a measured state off the loops (``closure_policy=``):

* ``"warn"`` (default): a :class:`~pcontrol.ClosureWarning` above ``closure.warn`` (once
  per run: until :meth:`reset`), an :class:`~pcontrol.InvalidInputError` naming ``q`` (the
  residual) or ``v`` (the velocity) above ``closure.error``; the law uses the state as
  measured in between (sensor noise);
* ``"raise"``: the error already above ``closure.warn``;
* ``"ignore"``: no check (the caller vouches for the states).
"""


@dataclass(frozen=True)
class ClosureTolerance:
    """How far off the loops a measured state may be (a controller's ``closure=``).

    Both bounds apply to the closure residual max |H(q)| [m or rad] and to the velocity's
    closure error max |A v| / max(1, max |v|) [m or rad per unit of v].

    Attributes:
        warn: Above this, a :class:`~pcontrol.ClosureWarning` (policy ``"warn"``) or an
            error (policy ``"raise"``); default 1e-6 (sensor noise is above it).
        error: Above this, an :class:`~pcontrol.InvalidInputError` (policy ``"warn"``);
            default 1e-2; ``inf``: never an error.
    """

    warn: float = 1e-6
    error: float = 1e-2

    def __post_init__(self) -> None:
        warn = as_scalar(self.warn, "warn", minimum=0.0, strict=True, maximum=LARGEST)
        error = as_scalar(self.error, "error", minimum=warn, allow_inf=True)
        if math.isfinite(error) and error > LARGEST:
            raise InvalidInputError(
                f"error must be at most {LARGEST:g} or inf (never an error), got {error:g}",
                name="error",
                expected=f"<= {LARGEST:g} or inf",
                received=error,
            )
        object.__setattr__(self, "warn", warn)
        object.__setattr__(self, "error", error)

    def check(
        self,
        policy: str,
        residual: float,
        velocity: float,
        speed: float,
        where: str,
        t: float,
        warned: bool,
    ) -> bool:
        """Apply a policy to a state's closure errors.

        Args:
            policy: One of :data:`CLOSURE_POLICIES`.
            residual: max |H(q)| [m or rad].
            velocity: max |A v|.
            speed: max |v| (the velocity error is compared relative to max(1, speed)).
            where: Who checks (for the messages), e.g. ``"controller 'adaptive_hybrid'"``.
            t: The time [s] of the step.
            warned: Whether this run has warned already (a warning is issued once).

        Returns:
            Whether a warning has been issued in this run (``warned`` or now).

        Raises:
            InvalidInputError: A state off the loops beyond what the policy accepts; ``name``
                is ``"q"`` (the residual) or ``"v"`` (the velocity).
        """
        if policy == "ignore":
            return warned
        relative = velocity / max(1.0, speed)
        limit = self.warn if policy == "raise" else self.error
        if not residual <= limit or not relative <= limit:
            bad_q = not residual <= limit
            value = residual if bad_q else relative
            what = (
                f"the measured q is off the loops: closure residual max |H(q)| = {residual:.3g} "
                "[m or rad]"
                if bad_q
                else f"the measured v is not tangent to the loops: max |A v| = {velocity:.3g}, "
                f"{relative:.3g} relative to max(1, max |v|)"
            )
            raise InvalidInputError(
                f"{where} at t = {t:.6g} s: {what} > {limit:.3g} (closure_policy={policy!r}, "
                f"closure=ClosureTolerance(warn={self.warn:g}, error={self.error:g})); give a "
                "state on the closure manifold (Robot.assemble, Robot.reduced_state), or "
                "another closure tolerance or policy",
                name="q" if bad_q else "v",
                expected=f"<= {limit:g}",
                received=value,
                residual=residual,
                velocity_residual=velocity,
                t=t,
            )
        if not warned and (residual > self.warn or relative > self.warn):
            warnings.warn(
                f"{where} at t = {t:.6g} s: the measured state is off the loops (closure "
                f"residual {residual:.3g} [m or rad], |A v| {relative:.3g} relative to "
                f"max(1, |v|); warn above {self.warn:g}, an error above {self.error:g}): the "
                "law uses it as measured; reported once per run",
                ClosureWarning,
                stacklevel=4,
            )
            return True
        return warned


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
