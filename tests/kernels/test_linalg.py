"""Small dense linear algebra kernels against LAPACK and high-precision references."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from scipy.stats import ortho_group

from pcontrol.kernels import linalg

EPS = np.finfo(float).eps
SHAPES = [(3, 2), (4, 3), (4, 4), (6, 6), (8, 6), (12, 6), (16, 2), (21, 21)]


def prescribed(rng, p, c, cond):
    """A (p, c) matrix with singular values from 1 down to 1 / cond (geometric)."""
    U = ortho_group.rvs(p, random_state=int(rng.integers(1 << 31)))
    V = ortho_group.rvs(c, random_state=int(rng.integers(1 << 31)))
    return U[:, :c] @ np.diag(np.geomspace(1.0, 1.0 / cond, c)) @ V.T


def exact_singular_values(A):
    """The singular values of the stored float matrix, to 50 digits (mpmath)."""
    with mpmath.workdps(50):
        values = mpmath.svd_r(mpmath.matrix(A.tolist()), compute_uv=False)
        return np.array(sorted((float(s) for s in values), reverse=True))


@pytest.mark.parametrize(("p", "c"), SHAPES)
@pytest.mark.parametrize("cond", [1e1, 1e4, 1e8])
def test_condition_number_is_exact_to_rounding(rng, p, c, cond):
    """Relative error of cond <= eps x cond, as LAPACK's (measured 0.02-0.2 eps cond);
    the eigenvalues of A^T A lose it all at cond 1e8 (relative errors 1e-2 and worse)."""
    A = prescribed(rng, p, c, cond)
    exact = exact_singular_values(A)
    sv = np.empty(c)
    got = linalg.condition_number(A, np.empty((c, p)), sv)
    reference = exact[0] / exact[-1]
    assert abs(got / reference - 1) <= EPS * cond
    assert abs(np.linalg.cond(A) / reference - 1) <= 10 * EPS * cond  # LAPACK, for scale
    if c <= linalg.JACOBI_MAX:
        np.testing.assert_allclose(sv, exact, rtol=EPS * cond, atol=0)
    if cond == 1e8:
        gram = np.sqrt(np.abs(np.linalg.eigvalsh(A.T @ A)))
        with np.errstate(divide="ignore"):
            assert abs(gram.max() / gram.min() / reference - 1) > 1e3 * EPS * cond


def test_singular_values_of_special_matrices():
    sv = np.empty(2)
    assert linalg.condition_number(np.zeros((3, 2)), np.empty((2, 3)), sv) == np.inf
    rank_one = np.array([[1.0, 2.0], [2.0, 4.0], [0.0, 0.0]])
    assert linalg.condition_number(rank_one, np.empty((2, 3)), sv) > 1e15
    one = np.empty(1)
    linalg.singular_values(np.array([[3.0], [4.0]]), np.empty((1, 2)), one)
    assert one[0] == 5.0
    # orthogonal columns: no rotation, the norms exactly
    linalg.singular_values(np.array([[0.0, 2.0], [3.0, 0.0], [0.0, 0.0]]), np.empty((2, 3)), sv)
    assert sv.tolist() == [3.0, 2.0]


@pytest.mark.parametrize(("p", "c"), [(3, 2), (4, 3), (4, 2), (12, 6), (8, 6), (16, 2), (5, 5)])
def test_householder_qr_is_lapacks(rng, p, c):
    """Q and R equal numpy's (LAPACK dgeqrf / dorgqr) to rounding; the sign returned is
    det(Q) det(R), the orientation of [A, Q[:, c]] when p = c + 1."""
    A = rng.normal(size=(p, c))
    Q, R = np.empty((p, p)), np.empty((c, c))
    sign = linalg.householder_qr(A, np.empty((p, c)), np.empty(c), Q, R)
    Q_ref, R_ref = np.linalg.qr(A, mode="complete")
    np.testing.assert_allclose(Q, Q_ref, atol=20 * EPS)
    np.testing.assert_allclose(R, R_ref[:c], atol=20 * EPS * np.abs(A).max())
    assert sign == np.sign(np.linalg.det(Q) * np.prod(np.diag(R)))
    if p == c + 1:
        assert sign == np.sign(np.linalg.det(np.column_stack([A, Q[:, c]])))


def test_qr_of_a_matrix_with_a_zero_column_below_the_diagonal():
    """x = 0 below the pivot: no reflection (tau = 0), as dlarfg."""
    A = np.array([[2.0, 1.0], [0.0, 3.0], [0.0, 4.0]])
    Q, R = np.empty((3, 3)), np.empty((2, 2))
    linalg.householder_qr(A, np.empty((3, 2)), np.empty(2), Q, R)
    Q_ref, R_ref = np.linalg.qr(A, mode="complete")
    np.testing.assert_allclose(Q, Q_ref, atol=1e-15)
    np.testing.assert_allclose(R, R_ref[:2], atol=1e-15)


@pytest.mark.parametrize("n", [1, 3, 4, 21])
def test_lu_and_cholesky_solve(rng, n):
    A = rng.normal(size=(n, n)) + n * np.eye(n)
    b = rng.normal(size=n)
    B = rng.normal(size=(n, 3))
    lu, piv = A.copy(), np.empty(n, dtype=np.int64)
    assert linalg.lu_factor(lu, piv) == 0
    x = b.copy()
    linalg.lu_solve(lu, piv, x)
    X = B.copy()
    linalg.lu_solve_matrix(lu, piv, X)
    np.testing.assert_allclose(A @ x, b, atol=1e-13)
    np.testing.assert_allclose(A @ X, B, atol=1e-13)
    S = A @ A.T
    chol = S.copy()
    assert linalg.cholesky(chol)
    np.testing.assert_allclose(np.tril(chol), np.linalg.cholesky(S), atol=1e-13 * n)
    y = b.copy()
    linalg.cholesky_solve(chol, y)
    np.testing.assert_allclose(S @ y, b, atol=1e-12 * np.abs(S).max())
    Y = B.copy()
    linalg.cholesky_solve_matrix(chol, Y)
    np.testing.assert_allclose(S @ Y, B, atol=1e-12 * np.abs(S).max())
    np.testing.assert_allclose(Y[:, 0], np.linalg.solve(S, B[:, 0]), rtol=1e-10, atol=1e-12)


def test_lu_of_a_sparse_matrix_is_lapacks(rng):
    """Above SPARSE_LU the updates run along the pivot rows' nonzeros: a closure-like
    30 x 30 (a dense column, 2 x 2 blocks) factors as LAPACK's getrf (same pivots)."""
    import scipy.linalg

    n = 30
    A = np.zeros((n, n))
    A[:, 0] = rng.normal(size=n)
    for i in range(1, n - 1, 2):
        A[i : i + 2, i : i + 2] = rng.normal(size=(2, 2))
    A[0, n - 1] = A[n - 1, n - 1] = 1.0
    assert n > linalg.SPARSE_LU
    lu, piv = A.copy(), np.empty(n, dtype=np.int64)
    assert linalg.lu_factor(lu, piv) == 0
    reference, ref_piv = scipy.linalg.lu_factor(A)
    np.testing.assert_array_equal(piv, ref_piv)
    np.testing.assert_allclose(lu, reference, rtol=0, atol=1e-13 * np.abs(reference).max())


def test_singular_and_indefinite_matrices_are_reported():
    piv = np.empty(3, dtype=np.int64)
    assert linalg.lu_factor(np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]), piv)
    assert not linalg.cholesky(np.array([[1.0, 2.0], [2.0, 1.0]]))
