r"""Conventions that the compiled kernels and the plain-numpy reference share (numpy only).

The null-space coordinate gamma of the redistribution, :math:`\gamma = N_a^T\tau_a`, is
a coordinate in a basis :math:`N_a` of :math:`\mathrm{null}(J_a^T)`, which an SVD leaves
undetermined (signs, and any rotation when r >= 2). Both paths use the basis defined
here, so that they report the same gamma:

* :math:`N_a` = the last r columns of Q of the complete Householder QR of :math:`J_a`
  (LAPACK's ``dgeqrf`` / ``dorgqr`` conventions, :func:`numpy.linalg.qr`;
  :func:`pcontrol.kernels.linalg.householder_qr` is its compiled twin);
* for r = 1 with the sign that orients :math:`[J_a\ N_a]` positively
  (:math:`\det[J_a\ N_a] > 0`): a smooth function of :math:`J_a`, so gamma does not
  jump sign along a motion.

Imports: numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["null_space_basis"]


def null_space_basis(J_a: np.ndarray) -> np.ndarray:
    """The basis N_a (n_a, r) of null(J_a^T) of both paths (see the module docstring).

    Args:
        J_a: Actuated rows of the embedding Jacobian (n_a, m), n_a >= m, full column rank.
    """
    n_a, m = J_a.shape
    Q = np.linalg.qr(J_a, mode="complete")[0]
    N = np.ascontiguousarray(Q[:, m:])
    if n_a - m == 1 and np.linalg.det(np.column_stack([J_a, N])) < 0:
        N = -N
    return N
