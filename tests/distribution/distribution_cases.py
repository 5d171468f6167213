"""Shared references and cases of the redistribution tests (tests/distribution/test_*.py).

The references share no code with the module:

* the dense KKT system of the equality-constrained problem (no limits);
* the exact QP solution by enumeration of active sets (every subset of the limits taken as
  equalities, the best feasible KKT point wins; n_a <= 6), itself checked against scipy's
  ``trust-constr`` and ``SLSQP`` and, for r = 1, against a brute-force grid over gamma;
* scipy's ``lsq_linear`` (TRF, not the module's BVLS) for the least motion error.

Randomness is seeded; every tolerance is stated where it is used. Sizes: r = 0..3, n_a up
to 8.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest
import qpsolvers
import scipy.linalg
import scipy.optimize

from pcontrol.distribution import (
    Distribution,
    DistributionProblem,
)

SOLVERS = tuple(qpsolvers.available_solvers)

# Accuracy of each QP solver (with the module's default settings) on this file's problems,
# relative to scale = max(1, |u|_inf, |tau_p|_inf): the worst |tau - tau_ref|_inf over
# the active-limit cases (r = 1..3, weighted, +-inf limits) and the unconstrained ones,
# and the worst equality residual |J_a^T tau - u|_inf (n_a up to 8). Measured, then the
# tolerance about 10 x above:
#   solver    |tau - ref|  residual  why
#   osqp      4.8e-14      1.9e-15   polishing solves the final active set's KKT system:
#   quadprog  4.7e-14      3.6e-15   exact like the two active-set solvers; the error
#   daqp      4.7e-14      1.8e-14   is the enumeration reference's own rounding
#   proxqp    1.5e-13      2.0e-13   augmented Lagrangian stopped at eps_abs = 1e-12
#   clarabel  1.9e-11      5.7e-14   interior point (gaps 1e-12): it approaches active
#                                    limits from inside, the error ~ the barrier
SOLVER_TOL = {
    "osqp": 5e-13,
    "quadprog": 5e-13,
    "daqp": 5e-13,
    "proxqp": 2e-12,
    "clarabel": 2e-10,
}
UNMEASURED_SOLVER_TOL = 1e-6  # a solver installed later: not measured here

CLOSED_FORM_TOL = 1e-12  # |J_a^T tau - u| of the closed forms (measured 4.3e-14 at most)
REFERENCE_TOL = 1e-11  # closed forms / exact methods against the KKT references [scale]
SEED = 20261214


def solver_tol(solver: str) -> float:
    return SOLVER_TOL.get(solver, UNMEASURED_SOLVER_TOL)


# ---------------------------------------------------------------------- references
def jacobian(rng: np.random.Generator, n_a: int, m: int, cond: float = 10.0) -> np.ndarray:
    """Random J_a (n_a, m): random singular vectors, singular values in [1, cond]."""
    U, _ = np.linalg.qr(rng.normal(size=(n_a, n_a)))
    V, _ = np.linalg.qr(rng.normal(size=(m, m)))
    s = rng.uniform(1.0, cond, m)
    s[0] = cond
    s[-1] = 1.0 if m > 1 else s[-1]
    return U[:, :m] @ np.diag(s) @ V.T


def cost_terms(W, G, g, n_a):
    """H, c of 1/2 tau^T W tau + 1/2 |G tau - g|^2 = 1/2 tau^T H tau + c^T tau + const."""
    W = np.eye(n_a) if W is None else np.asarray(W, dtype=float)
    if G is None:
        return W, np.zeros(n_a)
    G = np.atleast_2d(G)
    return W + G.T @ G, -G.T @ g


def objective(tau, W=None, G=None, g=None) -> float:
    tau = np.asarray(tau)
    W = np.eye(tau.size) if W is None else np.asarray(W)
    value = 0.5 * tau @ W @ tau
    if G is not None:
        e = np.atleast_2d(G) @ tau - g
        value += 0.5 * e @ e
    return float(value)


def kkt_equality(J, u, W=None, G=None, g=None) -> np.ndarray:
    """The equality-constrained optimum from the dense KKT system [[H, J], [J^T, 0]]."""
    n_a, m = J.shape
    H, c = cost_terms(W, G, g, n_a)
    K = np.block([[H, J], [J.T, np.zeros((m, m))]])
    return np.linalg.solve(K, np.concatenate([-c, u]))[:n_a]


def qp_by_enumeration(J, u, lower, upper, W=None, G=None, g=None) -> np.ndarray | None:
    """The exact QP solution: every active set's KKT point, the best feasible one.

    The optimum solves the equality-constrained problem of its own active set, so it is
    among the candidates, and any other feasible candidate costs more. None: infeasible.
    """
    n_a, m = J.shape
    H, c = cost_terms(W, G, g, n_a)
    scale = max(1.0, np.abs(u).max())
    choices = [
        [0] + ([-1] if np.isfinite(lower[i]) else []) + ([1] if np.isfinite(upper[i]) else [])
        for i in range(n_a)
    ]
    best, best_value = None, np.inf
    for active in itertools.product(*choices):
        idx = [i for i, a in enumerate(active) if a]
        if m + len(idx) > n_a:
            continue
        E = np.eye(n_a)[idx]
        C = np.vstack([J.T, E])
        d = np.concatenate([u, [lower[i] if active[i] < 0 else upper[i] for i in idx]])
        k = C.shape[0]
        K = np.block([[H, C.T], [C, np.zeros((k, k))]])
        if np.linalg.matrix_rank(C) < k:
            continue
        x = np.linalg.solve(K, np.concatenate([-c, d]))[:n_a]
        tol = 1e-12 * max(scale, np.abs(x).max())
        if np.all(x >= lower - tol) and np.all(x <= upper + tol):
            value = 0.5 * x @ H @ x + c @ x
            if value < best_value:
                best, best_value = x, value
    return best


def least_squares_reference(J, u, lower, upper) -> float:
    """min |J^T tau - u|_2 over the box, by scipy's TRF (not the module's BVLS)."""
    result = scipy.optimize.lsq_linear(J.T, u, bounds=(lower, upper), method="trf", tol=1e-13)
    return float(np.linalg.norm(J.T @ result.x - u))


# ---------------------------------------------------------------------- cases
class Case:
    """One problem with its inputs kept for the references."""

    def __init__(self, J, u, lower=None, upper=None, W=None, G=None, g=None):
        self.J, self.u, self.W, self.G, self.g = J, u, W, G, g
        n_a = J.shape[0]
        self.lower = np.full(n_a, -np.inf) if lower is None else np.asarray(lower, float)
        self.upper = np.full(n_a, np.inf) if upper is None else np.asarray(upper, float)
        self.problem = DistributionProblem.build(J, u, lower, upper, W, G, g)

    @functools.cached_property
    def reference(self) -> np.ndarray | None:
        return qp_by_enumeration(self.J, self.u, self.lower, self.upper, self.W, self.G, self.g)

    @property
    def scale(self) -> float:
        return self.problem.scale

    def objective(self, tau) -> float:
        return objective(tau, self.W, self.G, self.g)

    def __repr__(self) -> str:
        p = self.problem
        return f"Case(n_a={p.n_a}, m={p.m}, weighted={self.W is not None})"


def weights(rng, n_a, kind):
    """(W, G, g) for a cost kind: plain 2-norm, weighted, weighted + internal-force term."""
    if kind == "plain":
        return None, None, None
    L = rng.normal(size=(n_a, n_a))
    W = L @ L.T + 0.5 * np.eye(n_a)
    if kind == "weighted":
        return W, None, None
    p = 2
    return W, rng.normal(size=(p, n_a)), 3.0 * rng.normal(size=p)


def null_basis(J):
    return scipy.linalg.null_space(J.T)


@functools.lru_cache(maxsize=1)
def active_cases() -> tuple[Case, ...]:
    """Feasible limits, tight around a random feasible torque far from the minimum norm."""
    rng = np.random.default_rng(SEED)
    cases = []
    sizes = [(3, 2), (4, 3), (3, 1), (4, 2), (5, 3), (5, 2), (6, 3)]  # r = 1, 1, 2, 2, 2, 3, 3
    for k, (n_a, m) in enumerate(sizes * 4):
        J = jacobian(rng, n_a, m)
        u = 5.0 * rng.normal(size=m)
        tp = np.linalg.lstsq(J.T, u, rcond=None)[0]
        tau0 = tp + null_basis(J) @ (3.0 * rng.normal(size=n_a - m))
        lower = tau0 - rng.uniform(0.05, 1.5, n_a)
        upper = tau0 + rng.uniform(0.05, 1.5, n_a)
        if k % 3 == 1:  # some infinite limits
            lower[rng.random(n_a) < 0.4] = -np.inf
            upper[rng.random(n_a) < 0.4] = np.inf
        W, G, g = weights(rng, n_a, ("plain", "weighted", "internal")[k % 3])
        cases.append(Case(J, u, lower, upper, W, G, g))
    return tuple(cases)


@functools.lru_cache(maxsize=1)
def infeasible_cases() -> tuple[Case, ...]:
    """Limits too tight to realise u (|u| large against a small box)."""
    rng = np.random.default_rng(SEED + 1)
    cases = []
    for k, (n_a, m) in enumerate([(2, 2), (3, 3), (3, 2), (4, 3), (4, 2), (5, 3), (6, 3)] * 2):
        J = jacobian(rng, n_a, m)
        u = 20.0 * rng.normal(size=m)
        lower = -rng.uniform(0.2, 1.0, n_a)
        upper = rng.uniform(0.2, 1.0, n_a)
        if k % 2:
            upper[0] = np.inf  # infinite on one side only
        W, G, g = weights(rng, n_a, ("plain", "weighted", "internal")[k % 3])
        cases.append(Case(J, u, lower, upper, W, G, g))
    return tuple(cases)


def unconstrained_case(rng, n_a, m, kind="plain", limits="none") -> Case:
    """A problem whose limits (if any) are inactive at the equality-constrained optimum."""
    J = jacobian(rng, n_a, m)
    u = 5.0 * rng.normal(size=m)
    W, G, g = weights(rng, n_a, kind)
    tau = kkt_equality(J, u, W, G, g)
    if limits == "none":
        return Case(J, u, None, None, W, G, g)
    lower = tau - rng.uniform(1.0, 10.0, n_a)
    upper = tau + rng.uniform(1.0, 10.0, n_a)
    if limits == "one-sided":
        lower[:] = -np.inf
    return Case(J, u, lower, upper, W, G, g)


SIZES = [(2, 2), (3, 3), (3, 2), (4, 3), (3, 1), (4, 2), (5, 3), (5, 2), (6, 3), (8, 5), (8, 6)]
SIZE_IDS = [f"na{n}-m{m}" for n, m in SIZES]


def check_within(d: Distribution, case: Case) -> None:
    assert np.all(np.isfinite(d.tau_a))
    assert np.all(d.tau_a >= case.lower)
    assert np.all(d.tau_a <= case.upper)
    assert d.limit_violation == 0.0


def check_fields(d: Distribution, case: Case) -> None:
    """The reported residual and gamma are what they say."""
    J, u = case.J, case.u
    assert d.motion_residual == pytest.approx(np.abs(J.T @ d.tau_a - u).max(), rel=1e-12, abs=1e-14)
    N = case.problem.null_space
    assert d.gamma.shape == (case.problem.r,)
    np.testing.assert_allclose(d.gamma, N.T @ d.tau_a, atol=1e-14 * case.scale)
