r"""The closed-form redistributions on preallocated buffers (min_norm, exact bounded r <= 1).

The compiled twins of :class:`pcontrol.distribution.MinimumNorm`,
:func:`pcontrol.distribution.exact_bounded.exact_bounded_solution` and of the arrays
:class:`pcontrol.distribution.InPlaceOSQP` updates OSQP with, for the problem

.. math::

    \min_\tau\ \tfrac12\tau^TH\tau + c^T\tau \quad\text{s.t.}\quad J_a^T\tau = u,\quad
    lower \le \tau \le upper,

given the complete QR of :math:`J_a = Q[R; 0]` (:func:`pcontrol.kernels.linalg.
householder_qr`): :math:`\tau_p = Q_1R^{-T}u` (the minimum-norm solution),
:math:`N_a = Q_2` (oriented, :mod:`pcontrol.kernels.canonical`), :math:`\gamma^* =
-(N_a^THN_a)^{-1}N_a^T(H\tau_p + c)`. Same tolerances and statuses as the reference
(``docs/formulation.md``, "Redistribution").

Imports: numpy, :mod:`pcontrol.kernels._jit`, :mod:`pcontrol.kernels.linalg`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .linalg import cholesky, cholesky_solve

__all__ = [
    "INFEASIBLE",
    "OK",
    "ROUNDING",
    "SATURATED",
    "ZERO_ENTRY",
    "clip_into",
    "exact_bounded",
    "minimum_norm",
    "motion_residual",
    "particular",
    "qp_arrays",
]

ROUNDING = 1e-12
ZERO_ENTRY = 1e-14
OK = 0
SATURATED = 1
INFEASIBLE = 2


@jit
def particular(Q: np.ndarray, R: np.ndarray, u: np.ndarray, y: np.ndarray, tau_p: np.ndarray):
    """tau_p = Q_1 R^{-T} u (n_a,), the minimum-norm solution of J_a^T tau = u.

    Returns:
        The scale max(1, |u|_inf, |tau_p|_inf) tolerances are relative to.
    """
    m = R.shape[0]
    for i in range(m):  # R^T y = u, forward substitution
        s = u[i]
        for c in range(i):
            s -= R[c, i] * y[c]
        y[i] = s / R[i, i]
    scale = 1.0
    for i in range(m):
        scale = max(scale, abs(u[i]))
    for a in range(Q.shape[0]):
        s = 0.0
        for i in range(m):
            s += Q[a, i] * y[i]
        tau_p[a] = s
        scale = max(scale, abs(s))
    return scale


@jit
def optimal_gamma(
    N: np.ndarray,
    H: np.ndarray,
    c: np.ndarray,
    tau_p: np.ndarray,
    Hr: np.ndarray,
    gamma: np.ndarray,
    work: np.ndarray,
) -> None:
    r"""gamma* = -(N^T H N)^{-1} N^T (H tau_p + c) (r,) (the caller skips the plain case)."""
    n_a, r = N.shape
    for a in range(n_a):
        s = c[a]
        for b in range(n_a):
            s += H[a, b] * tau_p[b]
        work[a] = s
    for i in range(r):
        s = 0.0
        for a in range(n_a):
            s += N[a, i] * work[a]
        gamma[i] = -s
    for i in range(r):  # Hr = N^T H N
        for j in range(r):
            s = 0.0
            for a in range(n_a):
                t = 0.0
                for b in range(n_a):
                    t += H[a, b] * N[b, j]
                s += N[a, i] * t
            Hr[i, j] = s
    if r == 1:
        gamma[0] /= Hr[0, 0]
    elif r > 1:
        for i in range(r):  # symmetrise: N^T H N is symmetric up to rounding
            for j in range(i):
                Hr[i, j] = Hr[j, i] = 0.5 * (Hr[i, j] + Hr[j, i])
        cholesky(Hr)
        cholesky_solve(Hr, gamma)


@jit
def clip_into(tau: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """Clip tau into [lower, upper] in place; return max(0, tau - upper, lower - tau) before."""
    violation = 0.0
    for a in range(tau.shape[0]):
        violation = max(violation, tau[a] - upper[a], lower[a] - tau[a])
    if violation > 0.0:
        for a in range(tau.shape[0]):
            tau[a] = min(max(tau[a], lower[a]), upper[a])
    return violation


@jit
def minimum_norm(
    tau_p: np.ndarray,
    N: np.ndarray,
    gamma_opt: np.ndarray,
    plain: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    scale: float,
    tau: np.ndarray,
) -> int:
    """:class:`~pcontrol.distribution.MinimumNorm`: tau_p + N gamma*, clipped (SATURATED)."""
    n_a, r = N.shape
    for a in range(n_a):
        s = tau_p[a]
        if r and not plain:
            for i in range(r):
                s += N[a, i] * gamma_opt[i]
        tau[a] = s
    violation = clip_into(tau, lower, upper)
    if violation > 0.0 and violation > ROUNDING * scale:
        return SATURATED
    return OK


@jit
def exact_bounded(
    tau_p: np.ndarray,
    N: np.ndarray,
    gamma_opt: np.ndarray,
    has_limits: bool,
    lower: np.ndarray,
    upper: np.ndarray,
    scale: float,
    tau: np.ndarray,
) -> int:
    """The exact bounded solution for r <= 1 (``exact_bounded_solution``), or INFEASIBLE."""
    n_a, r = N.shape
    tol = ROUNDING * scale
    if r == 0:
        for a in range(n_a):
            tau[a] = tau_p[a]
        violation = clip_into(tau, lower, upper)
        if violation > 0.0 and violation > tol:
            return INFEASIBLE
        return OK
    gamma = gamma_opt[0]
    if has_limits:
        # lower - tau_p <= n gamma <= upper - tau_p; rows with n = 0 must hold for tau_p
        lo, hi = -np.inf, np.inf
        for a in range(n_a):
            n = N[a, 0]
            if abs(n) <= ZERO_ENTRY:
                if tau_p[a] < lower[a] - tol or tau_p[a] > upper[a] + tol:
                    return INFEASIBLE
                continue
            ea = (lower[a] - tau_p[a]) / n
            eb = (upper[a] - tau_p[a]) / n
            lo = max(lo, min(ea, eb))
            hi = min(hi, max(ea, eb))
        if lo > hi:
            if lo - hi > tol:
                return INFEASIBLE
            lo = hi = 0.5 * (lo + hi)
        gamma = min(max(gamma, lo), hi)
    for a in range(n_a):
        tau[a] = tau_p[a] + gamma * N[a, 0]
    clip_into(tau, lower, upper)  # rounding at an active limit
    return OK


@jit
def motion_residual(
    J_a: np.ndarray, u: np.ndarray, N: np.ndarray, tau: np.ndarray, gamma: np.ndarray
) -> float:
    """gamma = N^T tau (r,) and max |J_a^T tau - u| (the ``Distribution`` fields)."""
    n_a, m = J_a.shape
    for i in range(N.shape[1]):
        s = 0.0
        for a in range(n_a):
            s += N[a, i] * tau[a]
        gamma[i] = s
    worst = 0.0
    for j in range(m):
        s = -u[j]
        for a in range(n_a):
            s += J_a[a, j] * tau[a]
        worst = max(worst, abs(s))
    return worst


@jit
def qp_arrays(
    H: np.ndarray,
    c: np.ndarray,
    J_a: np.ndarray,
    u: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    p_rows: np.ndarray,
    p_cols: np.ndarray,
    P_x: np.ndarray,
    A_x: np.ndarray,
    q: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
) -> None:
    """The numbers :class:`~pcontrol.distribution.InPlaceOSQP` gives OSQP, in place.

    P_x: the upper triangle of H in CSC order (``p_rows``, ``p_cols``); A_x: the columns
    of [J_a^T; I] (each actuator's row of J_a, then 1); q = c; bounds [u; lower] and
    [u; upper], clipped to +-OSQP_INFTY (1e30) as OSQP's update does.
    """
    for i in range(p_rows.shape[0]):
        P_x[i] = H[p_rows[i], p_cols[i]]
    n_a, m = J_a.shape
    for a in range(n_a):
        for j in range(m):
            A_x[a * (m + 1) + j] = J_a[a, j]
        A_x[a * (m + 1) + m] = 1.0
        q[a] = c[a]
        low[m + a] = max(lower[a], -1e30)
        high[m + a] = min(upper[a], 1e30)
    for j in range(m):
        low[j] = min(max(u[j], -1e30), 1e30)
        high[j] = low[j]


@jit
def check_solution(
    x: np.ndarray,
    J_a: np.ndarray,
    u: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    tolerance: float,
    tau: np.ndarray,
) -> bool:
    """A QP solver's x accepted (copied into tau, clipped) as ``QuadraticProgram._checked``."""
    n_a, m = J_a.shape
    for a in range(n_a):
        if not math.isfinite(x[a]):
            return False
        tau[a] = x[a]
    for j in range(m):
        s = -u[j]
        for a in range(n_a):
            s += J_a[a, j] * tau[a]
        if abs(s) > tolerance:
            return False
    return clip_into(tau, lower, upper) <= tolerance
