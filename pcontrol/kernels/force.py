r"""The force law in compiled kernels: the commandable closure forces and the force term.

The compiled twins of :attr:`pcontrol.State.commandable_forces` with the filter of
:class:`pcontrol.control.ForceLaw` (:math:`\dot e_f = A_fe_f + P_c(\lambda -
\lambda_d)`, :math:`P_c = BB^T`) and of the force law's term of the redistribution
objective (``docs/formulation.md``, "Force law"), on a :class:`~pcontrol.kernels.step.Step`.

Imports: numpy, :mod:`pcontrol.kernels` (_jit, linalg).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .linalg import cholesky, cholesky_solve, cholesky_solve_matrix

__all__ = ["commandable", "force_map", "force_term"]


@jit
def force_map(st) -> None:
    """Cholesky of A A^T (kept in AAT) and La = (A A^T)^-1 A S (k, n_a).

    A's rows are sparse (a closure row has the columns of its two frames' chains alone):
    A A^T sums over each row's nonzero columns (the same sums: the skipped terms are
    exact zeros), and the two triangular solves take all n_a right-hand sides at once,
    along contiguous rows.
    """
    A, AAT, La, idx_a, cols = st.kin.A, st.AAT, st.La, st.idx_a, st.row_cols
    k, n = A.shape
    n_a = idx_a.shape[0]
    for i in range(k):
        count = 0
        for c in range(n):
            if A[i, c] != 0.0:
                cols[count] = c
                count += 1
        for j in range(i + 1):
            s = 0.0
            for t in range(count):
                c = cols[t]
                s += A[i, c] * A[j, c]
            AAT[i, j] = s
            AAT[j, i] = s
    cholesky(AAT)
    for i in range(k):  # L L^T La = A S
        for a in range(n_a):
            La[i, a] = A[i, idx_a[a]]
    cholesky_solve_matrix(AAT, La)


@jit
def commandable(st, force: np.ndarray, lam_d: np.ndarray, e_f: np.ndarray) -> None:
    r"""e_f_dot = A_f e_f + B B^T (lambda - lambda_d), B orthonormal, span(B) = span(L_a N_a).

    The span, without L_a: :math:`\mu = L_aN_a\gamma` is the :math:`\mu` with
    :math:`A^T\mu = SN_a\gamma` (:math:`SN_a\gamma \in \mathrm{null}(J^T) =
    \mathrm{range}(A^T)`), so that span(L_a N_a) = null(A_p^T), A_p the passive columns
    of A (k, n - n_a), of full column rank (both have dimension r). :math:`BB^T = I -
    Q_pQ_p^T` from a Householder QR of A_p that follows its sparsity: each column's
    reflector acts on its nonzero rows not yet pivots (the columns in the order of
    ``idx_ps``, sparsest first), so that a closure row's few columns cost that few.
    """
    A, A_ps, idx_ps = st.kin.A, st.A_ps, st.idx_ps
    k = A.shape[0]
    n_ps = idx_ps.shape[0]
    e_f_dot, lam_err, A_f = st.e_f_dot, st.lam_err, st.A_f
    for i in range(k):
        s = 0.0
        for j in range(k):
            s += A_f[i, j] * e_f[j]
        e_f_dot[i] = s
        lam_err[i] = force[i] - lam_d[i]
    if st.N.shape[1] == 0:
        return
    taus, piv, used, sup, count, y = st.p_taus, st.p_piv, st.p_used, st.p_sup, st.p_count, st.proj
    for i in range(k):
        used[i] = 0
        for j in range(n_ps):
            A_ps[i, j] = A[i, idx_ps[j]]
    for j in range(n_ps):
        m = 0
        for i in range(k):
            if used[i] == 0 and A_ps[i, j] != 0.0:
                sup[j, m] = i
                m += 1
        count[j] = m
        taus[j] = 0.0
        piv[j] = -1
        if m == 0:
            continue
        p = sup[j, 0]
        piv[j] = p
        used[p] = 1
        alpha = A_ps[p, j]
        xnorm2 = 0.0
        for t in range(1, m):
            x = A_ps[sup[j, t], j]
            xnorm2 += x * x
        if xnorm2 == 0.0:
            continue
        beta = -math.copysign(math.sqrt(alpha * alpha + xnorm2), alpha)
        tau = (beta - alpha) / beta
        scale = 1.0 / (alpha - beta)
        for t in range(1, m):
            A_ps[sup[j, t], j] *= scale
        A_ps[p, j] = beta
        taus[j] = tau
        for c in range(j + 1, n_ps):
            s = A_ps[p, c]
            for t in range(1, m):
                i = sup[j, t]
                s += A_ps[i, j] * A_ps[i, c]
            if s == 0.0:
                continue
            s *= tau
            A_ps[p, c] -= s
            for t in range(1, m):
                i = sup[j, t]
                A_ps[i, c] -= s * A_ps[i, j]
    for i in range(k):
        y[i] = lam_err[i]
    for j in range(n_ps):  # y = Q_p^T y
        _reflect(A_ps, taus[j], j, sup, count[j], y)
    for j in range(n_ps):  # drop range(A_p)
        if piv[j] >= 0:
            y[piv[j]] = 0.0
    for j in range(n_ps - 1, -1, -1):  # y = Q_p y
        _reflect(A_ps, taus[j], j, sup, count[j], y)
    for i in range(k):
        e_f_dot[i] += y[i]


@jit(inline=True)
def _reflect(V: np.ndarray, tau: float, j: int, sup: np.ndarray, m: int, y: np.ndarray) -> None:
    """y = H_j y, H_j = I - tau v v^T, v = 1 at row sup[j, 0], V[sup[j, t], j] (internal)."""
    if tau == 0.0:
        return
    p = sup[j, 0]
    s = y[p]
    for t in range(1, m):
        i = sup[j, t]
        s += V[i, j] * y[i]
    s *= tau
    y[p] -= s
    for t in range(1, m):
        i = sup[j, t]
        y[i] -= s * V[i, j]


@jit
def force_term(st, Y3: np.ndarray, x: np.ndarray, lam_d: np.ndarray) -> None:
    """H += G^T G and c = -G^T g of the force law.

    G = sqrt(rho) L S, g = sqrt(rho) (L h_hat - lam_c), lam_c = lam_d - K_f e_f.
    """
    kin = st.kin
    A = kin.A
    k, n = A.shape
    n_body = st.n_body
    La, H, c, Ah = st.La, st.H, st.c, st.Ah
    n_a = La.shape[1]
    # h_hat = Y(q, v, qdd_ref) p_body + qdd_ref * armature; A h_hat; L h_hat by Cholesky
    for i in range(k):
        Ah[i] = 0.0
    for row in range(n):
        s = st.qdd_ref[row] * x[n_body + row]
        for col in range(n_body):
            s += Y3[row, col] * x[col]
        for i in range(k):
            Ah[i] += A[i, row] * s
    cholesky_solve(st.AAT, Ah)
    rho = st.rho
    n_p = x.shape[0] - k
    for i in range(k):
        lam_c = lam_d[i]
        for j in range(k):
            lam_c -= st.K_f[i, j] * x[n_p + j]
        Ah[i] = Ah[i] - lam_c  # g / sqrt(rho)
    for a in range(n_a):
        s = 0.0
        for i in range(k):
            s += La[i, a] * Ah[i]
        c[a] = -rho * s
        for b in range(n_a):
            t = 0.0
            for i in range(k):
                t += La[i, a] * La[i, b]
            H[a, b] += rho * t
    for a in range(n_a):  # symmetrise as the reference does
        for b in range(a):
            H[a, b] = H[b, a] = 0.5 * (H[a, b] + H[b, a])
