r"""Exact condition numbers of sparse square matrices of a block or arrow structure.

The dependent part :math:`A_d` of a parallel mechanism's closure Jacobian is sparse with a
structure fixed by the robot: a closure row only has the columns of its two frames'
chains. When the legs meet at a shared body, :math:`A_d` is, up to permutations of its
rows and columns, block diagonal with small blocks, possibly bordered by one dense
column (the coordinates every loop shares):

.. math::

    P A_d Q = \begin{bmatrix} B_1 & & & c_1\\ & \ddots & & \vdots\\ & & B_p & c_p
    \end{bmatrix},

each :math:`B_b` (p_b, c_b) with c_b <= 2 and p_b - c_b in {0, 1} (one row more in all:
the one the border column completes). :func:`arrow_structure` finds it from the
structural pattern (once per robot); :func:`structured_condition` computes
:math:`\sigma_{max}/\sigma_{min}` through orthogonal transformations only, as exact as
LAPACK's SVD:

1. each block's QR (Householder, applied to its part of the border column), then the SVD
   of its 2 x 2 triangle (LAPACK ``dlasv2``), its left rotation applied to the border
   column too: :math:`A_d` becomes, up to permutations, :math:`[\mathrm{diag}(\sigma);
   0 \mid z]` with one row :math:`[0 \mid \gamma]`;
2. without a border the singular values are the blocks'; with one, the matrix is the
   one LAPACK's divide and conquer SVD merges (``dlasd6``: diagonal blocks and one
   appended row, here the transpose): its deflation (``dlasd7``) and the largest and
   smallest roots of its secular equation (``dlasd4``, as ``dlasd8`` calls it) give the
   extreme singular values, O(k) each.

An unstructured matrix is left to the dense path
(:func:`pcontrol.kernels.linalg.condition_number`).

Imports: numpy, :mod:`pcontrol.kernels` (_jit, lapack).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .lapack import dlasd4, dlasd7, dlasv2

__all__ = [
    "MAX_BLOCK",
    "ArrowStructure",
    "arrow_buffers",
    "arrow_structure",
    "structured_condition",
]

MAX_BLOCK = 2
"""Largest block width of the structured path (its blocks' SVDs are ``dlasv2``'s)."""


class ArrowStructure:
    """The permutation of a square matrix into blocks and a border (see the module).

    Attributes:
        rows: (k,) int64: the rows, block by block.
        cols: (k,) int64: the block columns, block by block, then the border (if any).
        starts: (blocks + 1, 2) int64: each block's first position in ``rows`` and
            ``cols``.
        border: The border column, or -1 (block diagonal).
    """

    __slots__ = ("border", "cols", "rows", "starts")

    def __init__(self, rows, cols, starts, border: int) -> None:
        self.rows = np.asarray(rows, dtype=np.int64)
        self.cols = np.asarray(cols, dtype=np.int64)
        self.starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
        self.border = int(border)


def _components(pattern: np.ndarray, columns: list[int]) -> list[tuple[list[int], list[int]]]:
    """Connected components (rows, columns) of ``pattern``'s graph restricted to ``columns``.

    Rows with none of these columns are components of their own.
    """
    k = pattern.shape[0]
    parent = list(range(k))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for c in columns:
        hits = np.flatnonzero(pattern[:, c])
        for r in hits[1:]:
            a, b = find(int(hits[0])), find(int(r))
            if a != b:
                parent[b] = a
    groups: dict[int, tuple[list[int], list[int]]] = {}
    for r in range(k):
        groups.setdefault(find(r), ([], []))[0].append(r)
    for c in columns:
        hits = np.flatnonzero(pattern[:, c])
        if hits.size:
            groups[find(int(hits[0]))][1].append(c)
    return [groups[key] for key in sorted(groups)]


def arrow_structure(pattern: np.ndarray) -> ArrowStructure | None:
    """The block (or bordered block) structure of a square matrix's sparsity pattern.

    Args:
        pattern: (k, k) bool: the entries that can be nonzero (structurally).

    Returns:
        The structure for :func:`structured_condition`, or None when the matrix has
        none it can use (one block, a block wider than :data:`MAX_BLOCK`, a structurally
        singular pattern).
    """
    pattern = np.asarray(pattern, dtype=bool)
    k = pattern.shape[0]
    if pattern.shape != (k, k) or k < 3:
        return None
    counts = pattern.sum(axis=0)
    densest = int(np.argmax(counts))
    for border in (-1, densest):
        columns = [c for c in range(k) if c != border]
        blocks = _components(pattern, columns)
        extra = [len(r) - len(c) for r, c in blocks]
        if len(blocks) < 2 or any(len(c) > MAX_BLOCK for _, c in blocks):
            continue
        if any(e not in (0, 1) for e in extra) or sum(extra) != (0 if border < 0 else 1):
            continue
        rows, cols, starts = [], [], [(0, 0)]
        for r, c in blocks:
            rows += r
            cols += c
            starts.append((len(rows), len(cols)))
        if border >= 0:
            cols.append(border)
        return ArrowStructure(rows, cols, starts, border)
    return None


def arrow_buffers(k: int) -> tuple[np.ndarray, np.ndarray]:
    """The scratch of :func:`structured_condition` for k x k matrices: (doubles, ints)."""
    return np.zeros(16 * k + 32), np.zeros(8 * k + 16, dtype=np.intc)


@jit
def structured_condition(
    a: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    starts: np.ndarray,
    border: int,
    dw: np.ndarray,
    iw: np.ndarray,
) -> float:
    r"""2-norm condition number :math:`\sigma_{max}/\sigma_{min}` of a structured ``a``.

    Args:
        a: The matrix (read only): (k, k), or (k, n) of which ``cols`` select k columns
            of the structure of :func:`arrow_structure`.
        rows: The structure's rows (k,).
        cols: Its columns (k,) (as columns of ``a``), the border last.
        starts: Its blocks' starts (blocks + 1, 2).
        border: The border column of ``a``, or -1.
        dw: Scratch (float64, :func:`arrow_buffers`).
        iw: Scratch (int32, :func:`arrow_buffers`).

    Returns:
        The condition number; inf when a singular value is zero; -1.0 when LAPACK
        reports a failure (the caller then takes the dense path).
    """
    k = a.shape[0]
    # dw: sigma (k) | z (k) | block (3 x 3) | dlasv2's arguments (9) | the arrow's
    sig = dw[0:k]
    z = dw[k : 2 * k]
    g = dw[2 * k : 2 * k + 9]
    sv = dw[2 * k + 9 : 2 * k + 18]
    n_sig = 0
    gamma = 0.0
    for b in range(starts.shape[0] - 1):
        r0, r1 = starts[b, 0], starts[b + 1, 0]
        c0, c1 = starts[b, 1], starts[b + 1, 1]
        p, c = r1 - r0, c1 - c0
        # the block and its part of the border column: g (p, c + 1), row major
        for i in range(p):
            for j in range(c):
                g[3 * i + j] = a[rows[r0 + i], cols[c0 + j]]
            g[3 * i + 2] = a[rows[r0 + i], border] if border >= 0 else 0.0
        # Householder QR of the block's columns, applied to the border's part
        for j in range(c):
            alpha = g[3 * j + j]
            xnorm2 = 0.0
            for i in range(j + 1, p):
                xnorm2 += g[3 * i + j] * g[3 * i + j]
            if xnorm2 == 0.0:
                continue
            beta = -math.copysign(math.sqrt(alpha * alpha + xnorm2), alpha)
            tau = (beta - alpha) / beta
            scale = 1.0 / (alpha - beta)
            for i in range(j + 1, p):
                g[3 * i + j] *= scale
            g[3 * j + j] = beta
            for col in range(1, 3):
                if col <= j or (col == 1 and c < 2):
                    continue
                s = g[3 * j + col]
                for i in range(j + 1, p):
                    s += g[3 * i + j] * g[3 * i + col]
                s *= tau
                g[3 * j + col] -= s
                for i in range(j + 1, p):
                    g[3 * i + col] -= s * g[3 * i + j]
        if p > c:  # the row the border column completes
            gamma = g[3 * c + 2]
        if c == 1:
            sig[n_sig] = abs(g[0])
            z[n_sig] = g[2]
            n_sig += 1
        elif c == 2:
            sv[0], sv[1], sv[2] = g[0], g[1], g[4]
            # dlasv2(F, G, H, SSMIN, SSMAX, SNR, CSR, SNL, CSL): [[F, G], [0, H]]
            dlasv2(
                sv[0:].ctypes, sv[1:].ctypes, sv[2:].ctypes, sv[3:].ctypes, sv[4:].ctypes,
                sv[5:].ctypes, sv[6:].ctypes, sv[7:].ctypes, sv[8:].ctypes,
            )  # fmt: skip
            snl, csl = sv[7], sv[8]
            z0, z1 = g[2], g[5]
            sig[n_sig] = abs(sv[4])  # ssmax, with the first row of U^T = [csl, snl]
            z[n_sig] = csl * z0 + snl * z1
            sig[n_sig + 1] = abs(sv[3])
            z[n_sig + 1] = -snl * z0 + csl * z1
            n_sig += 2
    if border < 0:
        hi = 0.0
        lo = np.inf
        for i in range(n_sig):
            hi = max(hi, sig[i])
            lo = min(lo, sig[i])
        return hi / lo if lo > 0.0 else np.inf
    return _arrow_condition(sig[:n_sig], z[:n_sig], gamma, dw[2 * k + 18 :], iw)


@jit
def _arrow_condition(sig: np.ndarray, z: np.ndarray, gamma: float, dw, iw) -> float:
    r"""The condition number of the arrow :math:`[\mathrm{diag}(\sigma) \; z; 0 \; \gamma]`.

    n x n with n - 1 = len(sig) >= 2, by LAPACK's merge step (``dlasd6`` with
    ``icompq = 0`` up to its ``dlasd8``, which finds every root: here the first and the
    last).
    """
    m = sig.shape[0]
    n = m + 1
    # ascending sigma (insertion sort, z along): dlasd7 reads each block sorted
    for i in range(1, m):
        s, t = sig[i], z[i]
        j = i - 1
        while j >= 0 and sig[j] > s:
            sig[j + 1] = sig[j]
            z[j + 1] = z[j]
            j -= 1
        sig[j + 1] = s
        z[j + 1] = t
    # scale to the largest entry (dlasd6 scales to max(|alpha|, |beta|, |d|); here the
    # rows' entries are alpha = beta = 1 times vl, vf)
    top = abs(gamma)
    for i in range(m):
        top = max(top, sig[i], abs(z[i]))
    if top == 0.0:
        return np.inf
    inv = 1.0 / top
    # the dlasd6 problem: nl = n - 2 upper values, nr = 1 lower one, sqre = 0
    nl = n - 2
    d = dw[0:n]
    zz = dw[n : 2 * n]
    zw = dw[2 * n : 3 * n]
    vf = dw[3 * n : 4 * n]
    vfw = dw[4 * n : 5 * n]
    vl = dw[5 * n : 6 * n]
    vlw = dw[6 * n : 7 * n]
    dsigma = dw[7 * n : 8 * n]
    givnum = dw[8 * n : 10 * n]
    work = dw[10 * n : 12 * n]  # dlasd4's delta (n) and work (n)
    sc = dw[12 * n : 12 * n + 6]  # alpha, beta, c, s, rho, sigma
    for i in range(n):
        vf[i] = 0.0
        vl[i] = 0.0
    for i in range(nl):
        d[i] = sig[i] * inv
        vl[i] = z[i] * inv
    d[nl] = 0.0
    vl[nl] = gamma * inv
    d[nl + 1] = sig[m - 1] * inv
    vf[nl + 1] = z[m - 1] * inv
    sc[0] = 1.0
    sc[1] = 1.0
    # iw: icompq nl nr sqre k givptr ldgcol ldgnum info i n | idx idxp idxq perm (n each)
    # | givcol (2n)
    iw[0], iw[1], iw[2], iw[3], iw[6], iw[7] = 0, nl, 1, 0, n, n
    idx = iw[11 : 11 + n]
    idxp = iw[11 + n : 11 + 2 * n]
    idxq = iw[11 + 2 * n : 11 + 3 * n]
    perm = iw[11 + 3 * n : 11 + 4 * n]
    givcol = iw[11 + 4 * n : 11 + 6 * n]
    for i in range(nl):
        idxq[i] = i + 1
    idxq[nl + 1] = 1
    dlasd7(
        iw[0:].ctypes, iw[1:].ctypes, iw[2:].ctypes, iw[3:].ctypes, iw[4:].ctypes,
        d.ctypes, zz.ctypes, zw.ctypes, vf.ctypes, vfw.ctypes, vl.ctypes, vlw.ctypes,
        sc[0:].ctypes, sc[1:].ctypes, dsigma.ctypes, idx.ctypes, idxp.ctypes, idxq.ctypes,
        perm.ctypes, iw[5:].ctypes, givcol.ctypes, iw[6:].ctypes, givnum.ctypes,
        iw[7:].ctypes, sc[2:].ctypes, sc[3:].ctypes, iw[8:].ctypes,
    )  # fmt: skip
    if iw[8] != 0:
        return -1.0
    kk = iw[4]
    # the deflated singular values: d[kk:n]
    hi = 0.0
    lo = np.inf
    for i in range(kk, n):
        hi = max(hi, abs(d[i]))
        lo = min(lo, abs(d[i]))
    if kk == 1:
        root = abs(zz[0])
        hi = max(hi, root)
        lo = min(lo, root)
    else:
        rho = 0.0
        for i in range(kk):
            rho += zz[i] * zz[i]
        rho = math.sqrt(rho)
        for i in range(kk):
            zz[i] /= rho
        sc[4] = rho * rho
        iw[10] = kk
        for which in range(2):
            iw[9] = 1 if which == 0 else kk
            dlasd4(
                iw[10:].ctypes, iw[9:].ctypes, dsigma.ctypes, zz.ctypes, work.ctypes,
                sc[4:].ctypes, sc[5:].ctypes, work[n:].ctypes, iw[8:].ctypes,
            )  # fmt: skip
            if iw[8] != 0:
                return -1.0
            hi = max(hi, sc[5])
            lo = min(lo, sc[5])
    return hi / lo if lo > 0.0 else np.inf
