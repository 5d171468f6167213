"""Condition numbers of block and arrow structured matrices against mpmath and LAPACK."""

from __future__ import annotations

import mpmath
import numpy as np
import pytest
from scipy.stats import ortho_group

from pcontrol.kernels import structured

EPS = np.finfo(float).eps


def exact_singular_values(A):
    """The singular values of the stored float matrix, to 50 digits (mpmath)."""
    with mpmath.workdps(50):
        values = mpmath.svd_r(mpmath.matrix(A.tolist()), compute_uv=False)
        return np.array(sorted((float(s) for s in values), reverse=True))


def arrow(rng, legs: int, cond: float = 1.0, tall_block: bool = True) -> np.ndarray:
    """A planar-family-like (k, k), k = 2 (legs - 1): a dense border column, one 2 x 1
    block (or none) and 2 x 2 blocks, one of them of condition ``cond``, rows and
    columns shuffled."""
    k = 2 * (legs - 1)
    A = np.zeros((k, k))
    A[:, 0] = rng.normal(size=k)
    start = 0
    if tall_block:
        A[0:2, 1] = rng.normal(size=2)
        start = 1
    for b, i in enumerate(range(2 * start, k - 1, 2)):
        col = i if tall_block else i + 1
        if col + 2 > k:
            break
        U = ortho_group.rvs(2, random_state=int(rng.integers(1 << 31)))
        V = ortho_group.rvs(2, random_state=int(rng.integers(1 << 31)))
        scale = rng.uniform(0.5, 2.0)
        A[i : i + 2, col : col + 2] = scale * U @ np.diag([1.0, 1.0 / cond if b == 1 else 0.7]) @ V
    return A[rng.permutation(k)][:, rng.permutation(k)]


def condition(A):
    found = structured.arrow_structure(A != 0.0)
    assert found is not None
    dw, iw = structured.arrow_buffers(A.shape[0])
    return structured.structured_condition(
        A, found.rows, found.cols, found.starts, found.border, dw, iw
    ), found


@pytest.mark.parametrize("legs", [3, 4, 8, 16])
@pytest.mark.parametrize("cond", [1e1, 1e4, 1e8])
def test_arrow_condition_number_is_exact_to_rounding(rng, legs, cond):
    """Relative error <= eps x cond, as LAPACK's; k up to 30 (the 16-leg mechanism)."""
    A = arrow(rng, legs, cond)
    exact = exact_singular_values(A)
    reference = exact[0] / exact[-1]
    got, found = condition(A)
    assert found.border >= 0
    assert abs(got / reference - 1) <= 2 * EPS * max(reference, 10.0)
    assert abs(np.linalg.cond(A) / reference - 1) <= 10 * EPS * max(reference, 10.0)


def test_block_diagonal_and_deflated_cases(rng):
    """No border: the union of the blocks' singular values; repeated singular values and
    a border orthogonal to a block (LAPACK's deflation) stay exact."""
    A = np.zeros((6, 6))
    for i in range(3):
        A[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = rng.normal(size=(2, 2))
    got, found = condition(A)
    assert found.border == -1
    exact = exact_singular_values(A)
    assert abs(got / (exact[0] / exact[-1]) - 1) <= 10 * EPS
    B = np.zeros((7, 7))  # border, a 2 x 1 block, two equal 2 x 2 blocks, a 1 x 1 one
    B[:, 0] = rng.normal(size=7)
    B[0:2, 1] = [2.0, 1.0]
    B[2:4, 2:4] = B[4:6, 4:6] = [[1.0, 2.0], [0.5, -1.0]]
    B[6, 6] = 0.3
    B[4:6, 0] = 0.0  # the border orthogonal to a block: its values deflate
    got, _ = condition(B)
    exact = exact_singular_values(B)
    assert abs(got / (exact[0] / exact[-1]) - 1) <= 10 * EPS * exact[0] / exact[-1]


def test_singular_structured_matrix_is_infinite(rng):
    A = arrow(rng, 5)
    found = structured.arrow_structure(A != 0.0)
    A[:, found.cols[found.starts[2, 1]]] = 0.0  # a block's column, structurally kept
    dw, iw = structured.arrow_buffers(A.shape[0])
    got = structured.structured_condition(
        A, found.rows, found.cols, found.starts, found.border, dw, iw
    )
    assert got == np.inf or got > 1e15


def test_structures_it_refuses():
    """One dense block, blocks wider than 2, structurally singular patterns: None."""
    assert structured.arrow_structure(np.ones((5, 5), bool)) is None
    wide = np.zeros((6, 6), bool)
    wide[:3, :3] = wide[3:, 3:] = True
    assert structured.arrow_structure(wide) is None
    assert structured.arrow_structure(np.eye(4, dtype=bool)) is not None  # diagonal
    two_spare = np.zeros((4, 4), bool)
    two_spare[:, 0] = True
    two_spare[2, 2] = two_spare[3, 3] = two_spare[2, 3] = True  # rows 0, 1: border only
    assert structured.arrow_structure(two_spare) is None


def test_the_same_lapack_calls_without_numba():
    """PCONTROL_NO_JIT=1: the kernels are plain Python and call LAPACK through ctypes."""
    import os
    import subprocess
    import sys

    script = (
        "import numpy as np\n"
        "from pcontrol.kernels import JIT_ENABLED, structured\n"
        "assert not JIT_ENABLED\n"
        "rng = np.random.default_rng(1)\n"
        "A = np.zeros((6, 6)); A[:, 0] = rng.normal(size=6); A[0:2, 1] = rng.normal(size=2)\n"
        "A[2:4, 2:4] = rng.normal(size=(2, 2)); A[4:6, 4:6] = rng.normal(size=(2, 2))\n"
        "f = structured.arrow_structure(A != 0)\n"
        "dw, iw = structured.arrow_buffers(6)\n"
        "c = structured.structured_condition(A, f.rows, f.cols, f.starts, f.border, dw, iw)\n"
        "print(abs(c / np.linalg.cond(A) - 1))\n"
    )
    env = {**os.environ, "PCONTROL_NO_JIT": "1"}
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    assert float(out.stdout) <= 1e-14
