r"""The classical fourth-order Runge-Kutta step on (q, v), one stage per call.

The compiled twin of :func:`pcontrol.simulation.integrators.rk4` for the
``pin.constraintDynamics`` plant, whose state is y = (q, v) with q and v additive
(``nq == nv``): :func:`constraint_stage` stores the stage's derivative (v, a), and sets
(q, v) in place to the next stage's input, :math:`y_0 + \tfrac h2k_1`, :math:`y_0 +
\tfrac h2k_2`, :math:`y_0 + hk_3`, and after the fourth stage to
:math:`y_0 + \tfrac h6(k_1 + 2k_2 + 2k_3 + k_4)`.

:func:`parametrisation` gives the closure residual and det(A_d) at the plant's q: a
plant whose loops are not solved leaves the workspace of its parametrisation when det(A_d)
changes sign (it crossed a parametrisation singularity, the reduced plant's assembly
would fail there).

Imports: numpy, :mod:`pcontrol.kernels` (_jit, kinematics).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit, structure
from .kinematics import closure_jacobian, closure_residual, factor_dependent, frame_jacobians

__all__ = [
    "INTEGRATOR_FIELDS",
    "Integrator",
    "constraint_stage",
    "new_integrator",
    "parametrisation",
    "residual_max",
]

INTEGRATOR_FIELDS = ("k", "y0", "h", "stage")
"""The stage derivatives (4, 2n), the state at the step's start (2n,), the step [s],
the next stage (0..3)."""

Integrator = structure("Integrator", INTEGRATOR_FIELDS, __name__)


@jit
def new_integrator(values):
    """An :class:`Integrator` record from the tuple of its fields (compiled once, cached)."""
    return Integrator(*values)


@jit
def constraint_stage(rec, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> None:
    """Store the stage derivative (v, a) at (q, v) and move (q, v) to the next input."""
    n = v.shape[0]
    s = rec.stage
    k, y0, h = rec.k, rec.y0, rec.h
    if s == 0:
        for i in range(n):
            y0[i] = q[i]
            y0[n + i] = v[i]
    for i in range(n):
        k[s, i] = v[i]
        k[s, n + i] = a[i]
    if s == 3:
        for i in range(n):
            q[i] = y0[i] + h / 6.0 * (k[0, i] + 2.0 * k[1, i] + 2.0 * k[2, i] + k[3, i])
            v[i] = y0[n + i] + h / 6.0 * (
                k[0, n + i] + 2.0 * k[1, n + i] + 2.0 * k[2, n + i] + k[3, n + i]
            )
        rec.stage = 0
        return
    c = h if s == 2 else 0.5 * h
    for i in range(n):
        q[i] = y0[i] + c * k[s, i]
        v[i] = y0[n + i] + c * k[s, n + i]
    rec.stage = s + 1


@jit
def residual_max(kin) -> float:
    """max |H(q)| from the placements (after ``pin.forwardKinematics``)."""
    return closure_residual(kin)


@jit
def parametrisation(kin, out: np.ndarray) -> None:
    """out = [max |H(q)|, det(A_d)] after ``pin.computeJointJacobians`` at q.

    det(A_d) from the LU of A_d (0 when exactly singular).
    """
    frame_jacobians(kin)
    closure_jacobian(kin)
    residual = kin.residual
    err = 0.0
    for i in range(residual.shape[0]):
        err = max(err, abs(residual[i]))
    out[0] = err
    if factor_dependent(kin):
        out[1] = 0.0
        return
    det = 1.0
    lu, piv = kin.lu, kin.piv
    for i in range(lu.shape[0]):
        det *= lu[i, i]
        if piv[i] != i:
            det = -det
    out[1] = det
