r"""Small dense linear algebra on preallocated buffers: LU, Cholesky, Householder QR, SVD.

Written for the matrices of one control step or plant stage (sizes up to a few tens),
where a LAPACK call through numpy costs 5-7 us of overhead; every routine works in place
on buffers its caller owns and allocates nothing.

* :func:`lu_factor` / :func:`lu_solve`: Gaussian elimination with partial pivoting;
* :func:`cholesky` / :func:`cholesky_solve` / :func:`cholesky_solve_matrix`: for symmetric
  positive definite systems;
* :func:`householder_qr`: the complete QR of a tall matrix with LAPACK's conventions
  (``dgeqr2``'s reflectors :math:`\beta = -\mathrm{sign}(\alpha)\|x\|`, ``dorg2r``'s Q), so
  that Q equals ``np.linalg.qr(a, mode="complete")`` to rounding;
* :func:`singular_values`: one-sided Jacobi (Hestenes) on the columns: every singular
  value to high relative accuracy, smallest included (the eigenvalues of :math:`A^TA` are
  not: at cond 1e8 their smallest is lost); :func:`condition_number` uses it up to
  :data:`JACOBI_MAX` columns and LAPACK's ``gesdd`` (values only) beyond.

Imports: numpy, :mod:`pcontrol.kernels._jit`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit

__all__ = [
    "JACOBI_MAX",
    "SPARSE_LU",
    "cholesky",
    "cholesky_solve",
    "cholesky_solve_matrix",
    "condition_number",
    "householder_qr",
    "lu_factor",
    "lu_solve",
    "lu_solve_matrix",
    "singular_values",
]

EPS = 2.220446049250313e-16
JACOBI_MAX = 8
"""Largest column count for which :func:`condition_number` uses Jacobi (measured: below
it Jacobi is faster than a LAPACK call, above it LAPACK's O(n^3) bidiagonalisation wins)."""
SPARSE_LU = 8
"""Above this size :func:`lu_factor` updates along each pivot row's nonzeros alone."""


@jit
def lu_factor(a: np.ndarray, piv: np.ndarray) -> int:
    """Factor a square ``a`` (n, n) in place as P A = L U (unit L below, U on and above).

    Above :data:`SPARSE_LU` the updates run along each pivot row's nonzeros alone (a
    closure Jacobian's rows have few; the skipped updates would subtract exact zeros).

    Args:
        a: The matrix, overwritten by L and U.
        piv: (n,) int: row i was swapped with row ``piv[i]`` at step i.

    Returns:
        0, or 1 + the first step whose pivot is exactly zero (``a`` singular).
    """
    if a.shape[0] > SPARSE_LU:
        return _lu_factor(a, piv, np.empty(a.shape[0], dtype=np.int64))
    return _lu_factor(a, piv, piv[:0])


@jit(inline=True)
def _lu_factor(a: np.ndarray, piv: np.ndarray, cols: np.ndarray) -> int:
    """:func:`lu_factor`, sparse pivot rows when ``cols`` (n,) is given (internal)."""
    n = a.shape[0]
    sparse = cols.shape[0] > 0
    for i in range(n):
        p = i
        big = abs(a[i, i])
        for r in range(i + 1, n):
            if abs(a[r, i]) > big:
                big = abs(a[r, i])
                p = r
        piv[i] = p
        if big == 0.0:
            return i + 1
        if p != i:
            for c in range(n):
                tmp = a[i, c]
                a[i, c] = a[p, c]
                a[p, c] = tmp
        inv = 1.0 / a[i, i]
        if not sparse:
            for r in range(i + 1, n):
                f = a[r, i] * inv
                a[r, i] = f
                if f != 0.0:
                    for c in range(i + 1, n):
                        a[r, c] -= f * a[i, c]
            continue
        count = 0
        for c in range(i + 1, n):
            if a[i, c] != 0.0:
                cols[count] = c
                count += 1
        for r in range(i + 1, n):
            f = a[r, i] * inv
            a[r, i] = f
            if f != 0.0:
                for t in range(count):
                    c = cols[t]
                    a[r, c] -= f * a[i, c]
    return 0


@jit
def lu_solve(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve A x = b in place (b (n,) becomes x) with the factors of :func:`lu_factor`."""
    n = lu.shape[0]
    for i in range(n):
        p = piv[i]
        if p != i:
            tmp = b[i]
            b[i] = b[p]
            b[p] = tmp
    for i in range(n):
        s = b[i]
        for c in range(i):
            s -= lu[i, c] * b[c]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for c in range(i + 1, n):
            s -= lu[i, c] * b[c]
        b[i] = s / lu[i, i]


@jit
def lu_solve_matrix(lu: np.ndarray, piv: np.ndarray, b: np.ndarray) -> None:
    """Solve A X = B in place (B (n, p) becomes X) with the factors of :func:`lu_factor`."""
    n, p = b.shape
    for i in range(n):
        r = piv[i]
        if r != i:
            for j in range(p):
                tmp = b[i, j]
                b[i, j] = b[r, j]
                b[r, j] = tmp
    for i in range(n):
        for c in range(i):
            f = lu[i, c]
            if f != 0.0:
                for j in range(p):
                    b[i, j] -= f * b[c, j]
    for i in range(n - 1, -1, -1):
        for c in range(i + 1, n):
            f = lu[i, c]
            if f != 0.0:
                for j in range(p):
                    b[i, j] -= f * b[c, j]
        inv = 1.0 / lu[i, i]
        for j in range(p):
            b[i, j] *= inv


@jit
def cholesky(a: np.ndarray) -> bool:
    """Factor a symmetric positive definite ``a`` (n, n) in place: A = L L^T.

    Its lower triangle becomes L (the strict upper triangle is left as it was). Right
    looking: column j of L, then the trailing lower triangle updated by it along rows
    (each entry sees the same subtractions in the same order as in the inner-product
    form, without its chain of dependent additions).

    Returns:
        False when a pivot is not positive (not positive definite to rounding).
    """
    n = a.shape[0]
    for j in range(n):
        s = a[j, j]
        if not s > 0.0:
            return False
        d = math.sqrt(s)
        a[j, j] = d
        for i in range(j + 1, n):
            a[i, j] = a[i, j] / d
        for i in range(j + 1, n):
            f = a[i, j]
            if f != 0.0:
                for c in range(j + 1, i + 1):
                    a[i, c] -= f * a[c, j]
    return True


@jit
def cholesky_solve_matrix(chol: np.ndarray, b: np.ndarray) -> None:
    """Solve A X = B in place (B (n, p) becomes X) with L from :func:`cholesky`.

    Both triangular solves take the p right-hand sides at once, along contiguous rows,
    skipping the exact zeros of L (the same result: those terms are zero).
    """
    n, p = b.shape
    for i in range(n):  # L Y = B
        for c in range(i):
            f = chol[i, c]
            if f != 0.0:
                for j in range(p):
                    b[i, j] -= f * b[c, j]
        inv = 1.0 / chol[i, i]
        for j in range(p):
            b[i, j] *= inv
    for i in range(n - 1, -1, -1):  # L^T X = Y
        for c in range(i + 1, n):
            f = chol[c, i]
            if f != 0.0:
                for j in range(p):
                    b[i, j] -= f * b[c, j]
        inv = 1.0 / chol[i, i]
        for j in range(p):
            b[i, j] *= inv


@jit
def cholesky_solve(chol: np.ndarray, b: np.ndarray) -> None:
    """Solve A x = b in place (b (n,) becomes x) with L from :func:`cholesky`."""
    n = chol.shape[0]
    for i in range(n):
        s = b[i]
        for c in range(i):
            s -= chol[i, c] * b[c]
        b[i] = s / chol[i, i]
    for i in range(n - 1, -1, -1):
        s = b[i]
        for c in range(i + 1, n):
            s -= chol[c, i] * b[c]
        b[i] = s / chol[i, i]


@jit
def householder_qr(
    a: np.ndarray, work: np.ndarray, taus: np.ndarray, q: np.ndarray, r: np.ndarray
) -> float:
    r"""Complete QR of a tall ``a`` (p, c), p >= c: a = Q [R; 0], LAPACK's conventions.

    Reflector i is :math:`H_i = I - \tau_i v_iv_i^T` with :math:`v_i = [0, 1, x/(\alpha -
    \beta)]`, :math:`\beta = -\mathrm{sign}(\alpha)\sqrt{\alpha^2 + |x|^2}` and
    :math:`\tau_i = (\beta - \alpha)/\beta` (``dlarfg``; :math:`\tau_i = 0`, no
    reflection, when x = 0); Q = H_1 ... H_c applied to the identity (``dorg2r``). So Q and
    R equal ``np.linalg.qr(a, mode="complete")`` to rounding.

    Args:
        a: The matrix (p, c) (read only).
        work: Scratch (p, c).
        taus: Scratch (c,).
        q: Output Q (p, p), orthogonal.
        r: Output R (c, c), upper triangular.

    Returns:
        The sign of det(Q) det(R) (+1 or -1; 0 when R is singular): for p = c + 1 the
        sign of det([a, Q[:, c]]), the orientation of the null vector.
    """
    p, c = a.shape
    for i in range(p):
        for j in range(c):
            work[i, j] = a[i, j]
    sign = 1.0
    for i in range(c):
        alpha = work[i, i]
        xnorm2 = 0.0
        for k in range(i + 1, p):
            xnorm2 += work[k, i] * work[k, i]
        if xnorm2 == 0.0:
            taus[i] = 0.0
            continue
        beta = -math.copysign(math.sqrt(alpha * alpha + xnorm2), alpha)
        tau = (beta - alpha) / beta
        scale = 1.0 / (alpha - beta)
        for k in range(i + 1, p):
            work[k, i] *= scale
        work[i, i] = beta
        taus[i] = tau
        sign = -sign
        # apply H_i to the trailing columns: C -= tau v (v^T C)
        for j in range(i + 1, c):
            s = work[i, j]
            for k in range(i + 1, p):
                s += work[k, i] * work[k, j]
            s *= tau
            work[i, j] -= s
            for k in range(i + 1, p):
                work[k, j] -= s * work[k, i]
    for i in range(c):
        for j in range(c):
            r[i, j] = work[i, j] if j >= i else 0.0
        sign *= 1.0 if r[i, i] > 0.0 else (-1.0 if r[i, i] < 0.0 else 0.0)
    # Q = H_1 ... H_c I: apply the reflectors in reverse order to the identity
    for i in range(p):
        for j in range(p):
            q[i, j] = 1.0 if i == j else 0.0
    for i in range(c - 1, -1, -1):
        tau = taus[i]
        if tau == 0.0:
            continue
        for j in range(i, p):
            s = q[i, j]
            for k in range(i + 1, p):
                s += work[k, i] * q[k, j]
            s *= tau
            q[i, j] -= s
            for k in range(i + 1, p):
                q[k, j] -= s * work[k, i]
    return sign


@jit
def singular_values(a: np.ndarray, work: np.ndarray, out: np.ndarray) -> None:
    r"""All singular values of ``a`` (p, c), p >= c, largest first, by one-sided Jacobi.

    Hestenes' method: plane rotations of column pairs until every pair is orthogonal to
    rounding (:math:`|a_i^Ta_j| \le \epsilon\|a_i\|\|a_j\|`); the singular values are
    then the column norms, each to high relative accuracy. Two columns need one rotation
    (the closed form); more, a few sweeps. The squared norms that decide the rotations are
    updated with each rotation (:math:`\alpha' = \alpha - t\gamma`,
    :math:`\beta' = \beta + t\gamma`) and recomputed at every sweep.

    Args:
        a: The matrix (read only).
        work: Scratch (c, p) (the columns as contiguous rows).
        out: Output (c,).
    """
    p, c = a.shape
    for i in range(c):
        for k in range(p):
            work[i, k] = a[k, i]
    tol = EPS * math.sqrt(p)
    for _ in range(60):
        # the squared column norms, exact at the start of every sweep, then updated
        for i in range(c):
            s = 0.0
            for k in range(p):
                s += work[i, k] * work[i, k]
            out[i] = s
        rotated = False
        for i in range(c - 1):
            for j in range(i + 1, c):
                gamma = 0.0
                for k in range(p):
                    gamma += work[i, k] * work[j, k]
                alpha, beta = out[i], out[j]
                if gamma == 0.0 or abs(gamma) <= tol * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                if abs(zeta) > 1e150:
                    t = 0.5 / zeta
                else:
                    t = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cs = 1.0 / math.sqrt(1.0 + t * t)
                sn = cs * t
                for k in range(p):
                    x = work[i, k]
                    y = work[j, k]
                    work[i, k] = cs * x - sn * y
                    work[j, k] = sn * x + cs * y
                out[i] = alpha - t * gamma
                out[j] = beta + t * gamma
        if not rotated:
            break
    for i in range(c):
        s = 0.0
        for k in range(p):
            s += work[i, k] * work[i, k]
        out[i] = math.sqrt(s)
    # insertion sort, largest first
    for i in range(1, c):
        v = out[i]
        j = i - 1
        while j >= 0 and out[j] < v:
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = v


@jit
def condition_number(a: np.ndarray, work: np.ndarray, sv: np.ndarray) -> float:
    """2-norm condition number of ``a`` (p, c), p >= c: sigma_max / sigma_min (inf if 0).

    Jacobi (:func:`singular_values`, ``sv`` (c,) filled) up to :data:`JACOBI_MAX`
    columns; LAPACK ``gesdd`` (values only, through numba) for larger matrices, where
    ``sv`` is left unset.
    """
    c = a.shape[1]
    if c <= JACOBI_MAX:
        singular_values(a, work, sv)
        lo = sv[c - 1]
        return sv[0] / lo if lo > 0.0 else np.inf
    return np.linalg.cond(a)
