"""What a control step returns: ControlOutput, and ControlEvaluation.

A controller of one's own (:class:`pcontrol.Controller`) may fill only ``tau_a``: every
other field has a default that the simulator logs as "not given" (NaN, or no column).

Imports: numpy, :mod:`pcontrol.distribution`, :mod:`pcontrol.model`,
:mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..distribution import DistributionStatus
from ..model import Conditioning
from ..trajectory import ReferenceSample

__all__ = ["ControlEvaluation", "ControlOutput"]


def _brief(x: Any) -> str:
    """A vector as its shape and its largest magnitude (not its values)."""
    if x is None:
        return "None"
    arr = np.asarray(x)
    if arr.size == 0:
        return f"{arr.shape}"
    return f"{arr.shape} max|.| {float(np.abs(arr).max()):.3g}"


class ControlOutput(NamedTuple):
    """What one control step returns: the torques and how they were obtained.

    Only ``tau_a`` is required (a controller of one's own may give just that); the
    others default to "not given".

    Attributes:
        tau_a: Actuator torques (n_a,) [N m or N], within the limits.
        u: Reduced generalised force asked of the actuators (m,); None: not given.
        gamma: Null-space coordinate of tau_a (r,) (internal force); None: not given.
        status: Redistribution status (``ok``, ``saturated``, ``infeasible``,
            ``solver_failed``, ``damped``); default ``ok``.
        motion_residual: max |J_a^T tau_a - u|; default 0.
        reference: The reference sample used; None: no reference.
        e_m: Position error theta~ - theta~_d (m,); None: not given.
        r: Sliding variable (m,) (zero-length for computed torque); None: not given.
        e_f: Filtered force error (k,) [N s]; None: not given.
        p_hat: Parameter estimate used for this step (n_p,); None: none.
        conditioning: cond(A_d), cond(J_a) (None with the ``ignore`` policy, or not given).
    """

    tau_a: np.ndarray
    u: np.ndarray | None = None
    gamma: np.ndarray | None = None
    status: DistributionStatus = DistributionStatus.OK
    motion_residual: float = 0.0
    reference: ReferenceSample | None = None
    e_m: np.ndarray | None = None
    r: np.ndarray | None = None
    e_f: np.ndarray | None = None
    p_hat: np.ndarray | None = None
    conditioning: Conditioning | None = None

    def __repr__(self) -> str:
        status = getattr(self.status, "value", self.status)
        tau = np.asarray(self.tau_a, dtype=float)
        shown = "[" + ", ".join(f"{x:.4g}" for x in tau) + "]" if tau.size <= 6 else _brief(tau)
        parts = [f"tau_a={shown}", f"status={status!r}"]
        if self.u is not None:
            parts.append(f"u={_brief(self.u)}")
        parts.append(f"motion_residual={float(self.motion_residual):.2g}")
        if self.e_m is not None:
            parts.append(f"e_m={_brief(self.e_m)}")
        if self.p_hat is not None:
            parts.append(f"p_hat=({np.size(self.p_hat)},)")
        if self.conditioning is not None:
            c = self.conditioning
            parts.append(
                f"cond(A_d)={float(c.parametrisation):.3g}, cond(J_a)={float(c.actuation):.3g}"
            )
        return f"ControlOutput({', '.join(parts)})"


class ControlEvaluation(NamedTuple):
    """A pure evaluation of the control law: output and internal-state derivative.

    Attributes:
        output: The step's output.
        x_dot: Time derivative of the internal state (for the adaptive law: p_hat, e_f).
    """

    output: ControlOutput
    x_dot: np.ndarray

    def __repr__(self) -> str:
        return f"ControlEvaluation({self.output!r}, x_dot={_brief(self.x_dot)})"
