"""What a control step returns: :class:`ControlOutput`, and :class:`ControlEvaluation`.

Imports: numpy, :mod:`pcontrol.distribution`, :mod:`pcontrol.model`,
:mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..distribution import DistributionStatus
from ..model import Conditioning
from ..trajectory import ReferenceSample

__all__ = ["ControlEvaluation", "ControlOutput"]


class ControlOutput(NamedTuple):
    """What one control step returns: the torques and how they were obtained.

    Attributes:
        tau_a: Actuator torques (n_a,) [N m or N], within the limits.
        u: Reduced generalised force asked of the actuators (m,).
        gamma: Null-space coordinate of tau_a (r,) (internal force).
        status: Redistribution status (``ok``, ``saturated``, ``infeasible``,
            ``solver_failed``).
        motion_residual: max |J_a^T tau_a - u|.
        reference: The reference sample used.
        e_m: Position error theta~ - theta~_d (m,).
        r: Sliding variable (m,) (zero-length for computed torque).
        e_f: Filtered force error (k,) [N s].
        p_hat: Parameter estimate used for this step (n_p,).
        conditioning: cond(A_d), cond(J_a) (None with the ``ignore`` policy).
    """

    tau_a: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    status: DistributionStatus
    motion_residual: float
    reference: ReferenceSample
    e_m: np.ndarray
    r: np.ndarray
    e_f: np.ndarray
    p_hat: np.ndarray
    conditioning: Conditioning


class ControlEvaluation(NamedTuple):
    """A pure evaluation of the control law: output and internal-state derivative.

    Attributes:
        output: The step's output.
        x_dot: Time derivative of the internal state (p_hat, e_f).
    """

    output: ControlOutput
    x_dot: np.ndarray
