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
from .linalg import cholesky, cholesky_solve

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
    # L L^T La = A S: forward, then backward substitution, row by row
    for i in range(k):
        for a in range(n_a):
            La[i, a] = A[i, idx_a[a]]
        for c in range(i):
            f = AAT[i, c]
            if f != 0.0:
                for a in range(n_a):
                    La[i, a] -= f * La[c, a]
        inv = 1.0 / AAT[i, i]
        for a in range(n_a):
            La[i, a] *= inv
    for i in range(k - 1, -1, -1):
        for c in range(i + 1, k):
            f = AAT[c, i]
            if f != 0.0:
                for a in range(n_a):
                    La[i, a] -= f * La[c, a]
        inv = 1.0 / AAT[i, i]
        for a in range(n_a):
            La[i, a] *= inv


@jit
def commandable(st, force: np.ndarray, lam_d: np.ndarray, e_f: np.ndarray) -> None:
    """e_f_dot = A_f e_f + B B^T (lambda - lambda_d), B orthonormal, span(B) = span(L_a N_a).

    ``D`` (k, r) is left holding the QR of L_a N_a (R and the reflectors).
    """
    La, D, N = st.La, st.D, st.N
    k = La.shape[0]
    n_a, r = N.shape
    e_f_dot, lam_err, A_f = st.e_f_dot, st.lam_err, st.A_f
    for i in range(k):
        s = 0.0
        for j in range(k):
            s += A_f[i, j] * e_f[j]
        e_f_dot[i] = s
        lam_err[i] = force[i] - lam_d[i]
    if r == 0:
        return
    # D = (A A^T)^-1 A S N_a (k, r), then its Householder QR in place (as np.linalg.qr,
    # the reference: dgeqr2's reflectors), each reflector applied to the trailing
    # columns along contiguous rows; B B^T x = Q_1 Q_1^T x by the reflectors
    proj = st.proj
    taus, w, y = proj[:r], proj[r : 2 * r], proj[2 * r :]
    for i in range(k):
        for j in range(r):
            D[i, j] = 0.0
        for a in range(n_a):
            f = La[i, a]
            if f != 0.0:
                for j in range(r):
                    D[i, j] += f * N[a, j]
    for j in range(r):
        alpha = D[j, j]
        xnorm2 = 0.0
        for i in range(j + 1, k):
            xnorm2 += D[i, j] * D[i, j]
        if xnorm2 == 0.0:
            taus[j] = 0.0
            continue
        beta = -math.copysign(math.sqrt(alpha * alpha + xnorm2), alpha)
        tau = (beta - alpha) / beta
        scale = 1.0 / (alpha - beta)
        for i in range(j + 1, k):
            D[i, j] *= scale
        D[j, j] = beta
        taus[j] = tau
        for c in range(j + 1, r):
            w[c] = D[j, c]
        for i in range(j + 1, k):
            f = D[i, j]
            for c in range(j + 1, r):
                w[c] += f * D[i, c]
        for c in range(j + 1, r):
            w[c] *= tau
            D[j, c] -= w[c]
        for i in range(j + 1, k):
            f = D[i, j]
            for c in range(j + 1, r):
                D[i, c] -= f * w[c]
    for i in range(k):
        y[i] = lam_err[i]
    for j in range(r):  # y = Q^T (lambda - lambda_d) = H_r ... H_1 y
        _reflect(D, taus[j], j, y)
    for i in range(r, k):
        y[i] = 0.0
    for j in range(r - 1, -1, -1):  # y = Q [y_1; 0] = H_1 ... H_r y
        _reflect(D, taus[j], j, y)
    for i in range(k):
        e_f_dot[i] += y[i]


@jit(inline=True)
def _reflect(D: np.ndarray, tau: float, j: int, y: np.ndarray) -> None:
    """y = H_j y, H_j = I - tau v v^T, v = [0, 1, D[j+1:, j]] (internal)."""
    if tau == 0.0:
        return
    k = y.shape[0]
    s = y[j]
    for i in range(j + 1, k):
        s += D[i, j] * y[i]
    s *= tau
    y[j] -= s
    for i in range(j + 1, k):
        y[i] -= s * D[i, j]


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
