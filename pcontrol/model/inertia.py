r"""Pseudo-inertia matrices: the one physical test of a body's dynamic parameters.

A rigid body with mass density :math:`\rho` in its joint frame has the 4 x 4
pseudo-inertia (Wensing, Kim and Slotine, RA-L 2017)

.. math::

    \mathcal J = \int \begin{bmatrix} x \\ 1 \end{bmatrix}
    \begin{bmatrix} x \\ 1 \end{bmatrix}^T \rho(x)\,dx
    = \begin{bmatrix} \Sigma & h \\ h^T & m \end{bmatrix}, \qquad
    \Sigma = \tfrac12\mathrm{tr}(I_O)\,I_3 - I_O, \quad h = m c,

linear in Pinocchio's ten dynamic parameters
:math:`\pi = [m, mc_x, mc_y, mc_z, I_{xx}, I_{xy}, I_{yy}, I_{xz}, I_{yz}, I_{zz}]`
(:math:`I_O` the inertia about the joint origin). A density exists exactly when
:math:`\mathcal J \succeq 0` (a body of zero mass only when :math:`\mathcal J = 0`), which
contains :math:`m \ge 0`, an inertia about the centre of mass positive semi-definite and
the triangle inequality of its principal moments: one linear matrix inequality instead of
three scalar tests. :math:`\mathcal J \succ 0` is a body with volume; a lamina, a rod or a
point mass is on the boundary (``docs/formulation.md``, section 4).

The functions here are vectorised over bodies (arrays ``(..., 10)`` and ``(..., 4, 4)``)
and agree with ``pin.PseudoInertia`` (``pin.Inertia.toPseudoInertia``), which the tests
use as their oracle. Armatures (one per velocity coordinate) are 1 x 1 pseudo-inertias:
physical when >= 0.

Imports: numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InvalidInputError

__all__ = [
    "PSEUDO_INERTIA_BASIS",
    "BodyCheck",
    "NaturalMetric",
    "check_bodies",
    "dynamic_parameters",
    "natural_metric",
    "pseudo_inertia",
]


def _basis() -> np.ndarray:
    """E (10, 4, 4) with J(pi) = sum_i pi_i E_i."""
    E = np.zeros((10, 4, 4))
    E[0, 3, 3] = 1.0  # m
    for i in range(3):  # m c: the last column and row
        E[1 + i, i, 3] = E[1 + i, 3, i] = 1.0
    # Sigma = 1/2 tr(I) I3 - I, with I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]
    entries = {4: (0, 0), 5: (0, 1), 6: (1, 1), 7: (0, 2), 8: (1, 2), 9: (2, 2)}
    for k, (i, j) in entries.items():
        inertia = np.zeros((3, 3))
        inertia[i, j] = inertia[j, i] = 1.0
        E[k, :3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    return E


PSEUDO_INERTIA_BASIS = _basis()
"""E (10, 4, 4): the pseudo-inertia is :math:`\\mathcal J(\\pi) = \\sum_i \\pi_i E_i`."""

_FLAT = PSEUDO_INERTIA_BASIS.reshape(10, 16)
_INVERSE = np.linalg.pinv(_FLAT)  # (16, 10): pi = vec(J) @ _INVERSE, exact on symmetric J


def pseudo_inertia(pi: np.ndarray) -> np.ndarray:
    """Pseudo-inertia matrices (..., 4, 4) of dynamic parameters (..., 10) [kg, kg m, kg m^2]."""
    pi = np.asarray(pi, dtype=float)
    return (pi @ _FLAT).reshape(*pi.shape[:-1], 4, 4)


def dynamic_parameters(J: np.ndarray) -> np.ndarray:
    """The dynamic parameters (..., 10) of pseudo-inertias (..., 4, 4) (their inverse map)."""
    J = np.asarray(J, dtype=float)
    sym = 0.5 * (J + np.swapaxes(J, -1, -2))
    return sym.reshape(*J.shape[:-2], 16) @ _INVERSE


class BodyCheck(NamedTuple):
    """The pseudo-inertia test of a set of bodies.

    Attributes:
        eigenvalues: Eigenvalues of each body's pseudo-inertia, ascending (n_b, 4).
        scale: Each body's scale, its largest eigenvalue (at least 1e-300) (n_b,).
        physical: Whether each body passes: smallest eigenvalue >= -tolerance * scale, and
            a body of zero mass has a zero pseudo-inertia (n_b,) bool.
        reasons: For each failing body, what the failure means physically ("" if it
            passes): negative mass, first moment without mass, inertia about the centre
            of mass not positive semi-definite, or the triangle inequality; empty when
            not asked for.
    """

    eigenvalues: np.ndarray
    scale: np.ndarray
    physical: np.ndarray
    reasons: tuple[str, ...]


def check_bodies(pi: np.ndarray, tolerance: float = 1e-12, explain: bool = True) -> BodyCheck:
    r"""The pseudo-inertia test :math:`\mathcal J(\pi_b) \succeq 0` of every body.

    Args:
        pi: Dynamic parameters of the bodies (n_b, 10).
        tolerance: Relative tolerance on the smallest eigenvalue (of the largest).
        explain: Write the failing bodies' reasons (about 40 us each); without, ``reasons``
            is empty (the verdicts of many estimates at once).

    Returns:
        Eigenvalues, scales, the verdicts and readable reasons.
    """
    pi = np.atleast_2d(np.asarray(pi, dtype=float))
    J = pseudo_inertia(pi)
    eig = np.linalg.eigvalsh(J)
    scale = np.maximum(np.abs(eig).max(axis=1), 1e-300)
    # zero mass: only the empty body (J = 0) is a density; J >= 0 with m = 0 is the limit of
    # a vanishing mass moved to infinity, not a body
    massless = pi[:, 0] <= tolerance * scale
    empty = np.abs(pi).max(axis=1) <= tolerance * np.maximum(1.0, scale)
    ok = (eig[:, 0] >= -tolerance * scale) & (~massless | empty)
    if not explain:
        return BodyCheck(eig, scale, ok, ())
    reasons = tuple("" if good else _reason(p) for good, p in zip(ok, pi, strict=True))
    return BodyCheck(eig, scale, ok, reasons)


def _reason(pi: np.ndarray) -> str:
    """Why a body fails the pseudo-inertia test, in physical terms."""
    J = pseudo_inertia(pi)
    mass = pi[0]
    eig = np.linalg.eigvalsh(J)
    text = (
        "pseudo-inertia not positive semi-definite (eigenvalues "
        f"{np.array2string(eig, precision=3)})"
    )
    if mass < 0:
        return f"mass {mass:.3g} kg < 0: {text}"
    if mass == 0 or abs(mass) <= 1e-300:
        return f"zero mass with a nonzero first moment or inertia: {text}"
    c = pi[1:4] / mass
    sigma_c = J[:3, :3] - mass * np.outer(c, c)  # second moment about the centre of mass
    moments = np.linalg.eigvalsh(np.trace(sigma_c) * np.eye(3) - sigma_c)
    if np.linalg.eigvalsh(sigma_c)[0] < 0 and moments[0] >= 0:
        return (
            f"principal moments {np.array2string(moments, precision=3)} kg m^2 violate the "
            f"triangle inequality: {text}"
        )
    return (
        f"inertia about the centre of mass not positive semi-definite (principal moments "
        f"{np.array2string(moments, precision=3)} kg m^2): {text}"
    )


_SINGULAR = 1e-9  # a pseudo-inertia with lambda_min <= this * lambda_max is singular
_REGULARISE = 1e-6  # the metric of a singular body: W + this * lambda_max * I


class NaturalMetric(NamedTuple):
    r"""The affine-invariant metric of the pseudo-inertia manifold at bodies W_b.

    :math:`\delta\pi^TG_b\,\delta\pi = \mathrm{tr}(W_b^{-1}\delta\mathcal J\,W_b^{-1}\delta
    \mathcal J) = \lVert W_b^{-1/2}\delta\mathcal JW_b^{-1/2}\rVert_F^2`: the Hessian at
    :math:`W_b` of the log-det divergence (Lee, Kwon and Park, IROS 2018), a change measured
    relative to the body itself in every direction.

    Attributes:
        W: The base pseudo-inertias (n_b, 4, 4), a singular one regularised by
            :math:`10^{-6}\lambda_{\max}I`.
        W_half: :math:`W_b^{1/2}` (n_b, 4, 4).
        W_inv_half: :math:`W_b^{-1/2}` (n_b, 4, 4).
        G: The metric in the dynamic parameters (n_b, 10, 10), SPD.
        singular: Which bodies were singular (a lamina, a rod, a point mass) (n_b,) bool.
    """

    W: np.ndarray
    W_half: np.ndarray
    W_inv_half: np.ndarray
    G: np.ndarray
    singular: np.ndarray


def natural_metric(pi: np.ndarray) -> NaturalMetric:
    """The natural metric at bodies with dynamic parameters pi (n_b, 10).

    Raises:
        InvalidInputError: A body that is not physical (the metric needs W_b >= 0).
    """
    check = check_bodies(pi)
    if not check.physical.all():
        bad = [i for i, ok in enumerate(check.physical) if not ok]
        raise InvalidInputError(
            f"the natural metric needs physical bodies; bodies {bad} are not: "
            + "; ".join(check.reasons[i] for i in bad),
            name="pi",
            expected="pseudo-inertias >= 0",
            received=bad,
        )
    W = pseudo_inertia(np.atleast_2d(pi))
    lam = np.linalg.eigvalsh(W)
    top = np.maximum(lam[:, -1], 1e-300)
    singular = lam[:, 0] <= _SINGULAR * top
    W = W + (_REGULARISE * top * singular)[:, None, None] * np.eye(4)
    lam, U = np.linalg.eigh(W)
    root = np.sqrt(lam)
    Ut = np.swapaxes(U, -1, -2)
    half = (U * root[..., None, :]) @ Ut
    inv_half = (U / root[..., None, :]) @ Ut
    K = inv_half[:, None] @ PSEUDO_INERTIA_BASIS[None] @ inv_half[:, None]
    G = np.einsum("bikl,bjkl->bij", K, K)
    return NaturalMetric(W, half, inv_half, G, singular)
