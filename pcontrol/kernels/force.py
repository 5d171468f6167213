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
    """Cholesky of A A^T (kept in AAT) and La = (A A^T)^-1 A S (k, n_a)."""
    A, AAT, La, idx_a = st.kin.A, st.AAT, st.La, st.idx_a
    k, n = A.shape
    for i in range(k):
        for j in range(i + 1):
            s = 0.0
            for c in range(n):
                s += A[i, c] * A[j, c]
            AAT[i, j] = s
            AAT[j, i] = s
    cholesky(AAT)
    col = np.empty(k)
    for a in range(idx_a.shape[0]):
        for i in range(k):
            col[i] = A[i, idx_a[a]]
        cholesky_solve(AAT, col)
        for i in range(k):
            La[i, a] = col[i]


@jit
def commandable(st, force: np.ndarray, lam_d: np.ndarray, e_f: np.ndarray) -> None:
    """e_f_dot = A_f e_f + B B^T (lambda - lambda_d), B orthonormal, span(B) = span(L_a N_a)."""
    La, D, N = st.La, st.D, st.N
    k = La.shape[0]
    n_a, r = N.shape
    e_f_dot, lam_err = st.e_f_dot, st.lam_err
    for i in range(k):
        s = 0.0
        for j in range(k):
            s += st.A_f[i, j] * e_f[j]
        e_f_dot[i] = s
        lam_err[i] = force[i] - lam_d[i]
    if r == 0:
        return
    # D = (A A^T)^-1 A S N_a, orthonormalised (Gram-Schmidt, twice)
    for j in range(r):
        for i in range(k):
            s = 0.0
            for a in range(n_a):
                s += La[i, a] * N[a, j]
            D[i, j] = s
    for j in range(r):
        for _ in range(2):
            for c in range(j):
                s = 0.0
                for i in range(k):
                    s += D[i, c] * D[i, j]
                for i in range(k):
                    D[i, j] -= s * D[i, c]
        s = 0.0
        for i in range(k):
            s += D[i, j] * D[i, j]
        s = 1.0 / math.sqrt(s)
        for i in range(k):
            D[i, j] *= s
    for j in range(r):
        s = 0.0
        for i in range(k):
            s += D[i, j] * lam_err[i]
        for i in range(k):
            e_f_dot[i] += s * D[i, j]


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
