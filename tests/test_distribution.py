"""Torque redistribution (:mod:`pcontrol.distribution`) against independent references.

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

import pcontrol.distribution as distribution
from pcontrol.distribution import (
    DISTRIBUTORS,
    Distribution,
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    MinimumNorm,
    QuadraticProgram,
    least_motion_error,
    make_distributor,
    paper_gamma,
)
from pcontrol.errors import (
    InvalidInputError,
    PControlError,
    SolverError,
    SolverNotInstalledError,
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

CLOSED_FORM_TOL = 1e-9  # J_a^T tau = u for the closed forms (they achieve ~1e-15)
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


# ---------------------------------------------------------------------- API
def test_public_names():
    assert DISTRIBUTORS == ("min_norm", "exact_bounded", "qp")
    assert [s.value for s in DistributionStatus] == [
        "ok",
        "saturated",
        "infeasible",
        "solver_failed",
        "damped",
    ]
    assert str(DistributionStatus.SATURATED) == "saturated"
    assert DistributionStatus("infeasible") is DistributionStatus.INFEASIBLE
    assert DistributionStatus.OK == "ok"  # a str enum
    assert Distribution._fields == (
        "tau_a", "gamma", "status", "motion_residual", "limit_violation", "method", "solver"
    )  # fmt: skip
    assert isinstance(make_distributor("min_norm"), MinimumNorm)
    assert isinstance(make_distributor("exact_bounded"), ExactBounded)
    qp = make_distributor("qp", solver=SOLVERS[0], warm_start=False, tolerance=1e-7)
    assert isinstance(qp, QuadraticProgram)
    assert (qp.solver, qp.warm_start, qp.tolerance) == (SOLVERS[0], False, 1e-7)
    assert [make_distributor(n).name for n in DISTRIBUTORS] == list(DISTRIBUTORS)
    assert set(distribution.__all__) >= {
        "DISTRIBUTORS", "Distribution", "DistributionProblem", "DistributionStatus",
        "ExactBounded", "MinimumNorm", "QuadraticProgram", "least_motion_error",
        "make_distributor", "paper_gamma",
    }  # fmt: skip


def test_problem_derived_quantities():
    """N_a orthonormal with J_a^T N_a = 0, tau_p = pinv(J_a^T) u, H, c; all read-only."""
    rng = np.random.default_rng(SEED + 2)
    for n_a, m in SIZES:
        J = jacobian(rng, n_a, m)
        u = rng.normal(size=m)
        W, G, g = weights(rng, n_a, "internal")
        J_in, u_in = J.copy(), u.copy()
        p = DistributionProblem.build(J, u, W=W, G=G, g=g)
        assert (p.n_a, p.m, p.r) == (n_a, m, n_a - m)
        N = p.null_space
        assert N.shape == (n_a, n_a - m)
        np.testing.assert_allclose(N.T @ N, np.eye(n_a - m), atol=1e-14)
        np.testing.assert_allclose(J.T @ N, 0.0, atol=1e-13)
        np.testing.assert_allclose(p.particular, np.linalg.pinv(J.T) @ u, atol=1e-13)
        np.testing.assert_allclose(p.hessian, W + G.T @ G, atol=1e-13)
        np.testing.assert_allclose(p.gradient, -G.T @ g, atol=1e-13)
        for arr in (p.J_a, p.u, p.lower, p.upper, p.W, p.particular, p.null_space, p.hessian):
            with pytest.raises(ValueError, match="read-only"):
                arr[...] = 0.0
        # the caller's arrays are copied, not frozen
        J[0, 0] += 1.0
        assert p.J_a[0, 0] == J_in[0, 0]
        np.testing.assert_array_equal(u, u_in)
    # scalar and diagonal weights, scalar limits
    p = DistributionProblem.build(np.eye(3)[:, :2], [1.0, 2.0], -5.0, 5.0, W=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(p.W, np.diag([1.0, 2.0, 3.0]))
    np.testing.assert_array_equal(p.lower, [-5.0] * 3)
    assert DistributionProblem.build(np.eye(3)[:, :2], [1.0, 2.0], W=2.0).W[1, 1] == 2.0


# ---------------------------------------------------------------------- closed forms
@pytest.mark.parametrize(("n_a", "m"), SIZES, ids=SIZE_IDS)
@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
def test_closed_forms_realise_u(n_a, m, kind):
    """J_a^T tau_a = u to 1e-9 (achieved ~1e-15), OK status, consistent fields."""
    rng = np.random.default_rng(SEED + 3 + n_a * 10 + m)
    for _ in range(3):
        case = unconstrained_case(rng, n_a, m, kind)
        d = MinimumNorm()(case.problem)
        assert np.abs(case.J.T @ d.tau_a - case.u).max() <= CLOSED_FORM_TOL
        assert (d.status, d.method, d.solver) == (DistributionStatus.OK, "min_norm", None)
        check_fields(d, case)
        assert d.limit_violation == 0.0
        if n_a - m <= 1:
            e = ExactBounded()(case.problem)
            assert np.abs(case.J.T @ e.tau_a - case.u).max() <= CLOSED_FORM_TOL
            assert (e.status, e.method) == (DistributionStatus.OK, "exact_bounded")
            np.testing.assert_allclose(e.tau_a, d.tau_a, atol=REFERENCE_TOL * case.scale)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(("n_a", "m"), SIZES, ids=SIZE_IDS)
def test_qp_realises_u(solver, n_a, m):
    """J_a^T tau_a = u to the solver's tolerance, limits or not."""
    rng = np.random.default_rng(SEED + 4 + n_a * 10 + m)
    qp = QuadraticProgram(solver)
    for limits in ("none", "wide"):
        case = unconstrained_case(rng, n_a, m, "weighted", limits)
        d = qp(case.problem)
        assert d.status is DistributionStatus.OK
        assert (d.method, d.solver) == ("qp", solver)
        assert np.abs(case.J.T @ d.tau_a - case.u).max() <= solver_tol(solver) * case.scale
        check_fields(d, case)
        check_within(d, case)


def test_paper_gamma_equals_the_general_closed_form():
    """(38) with a particular solution that is not the minimum-norm one, any null vector."""
    rng = np.random.default_rng(SEED + 5)
    for n_a, m in [(3, 2), (4, 3), (2, 1), (6, 5)]:
        for _ in range(5):
            J = jacobian(rng, n_a, m)
            u = 5.0 * rng.normal(size=m)
            p = DistributionProblem.build(J, u)
            n = p.null_space[:, 0]
            tau_1 = p.particular + 0.7 * n
            for tau_0 in (n, -2.5 * n, null_basis(J)[:, 0]):
                gamma = paper_gamma(tau_1, tau_0)
                d = MinimumNorm()(p)
                np.testing.assert_allclose(tau_1 + gamma * tau_0, d.tau_a, atol=1e-12 * p.scale)
            assert paper_gamma(tau_1, n) == pytest.approx(-0.7, abs=1e-12 * p.scale)
            # a particular solution from another route (least squares + a null offset)
            other = np.linalg.lstsq(J.T, u, rcond=None)[0] - 4.0 * n
            other_tau = other + paper_gamma(other, n) * n
            np.testing.assert_allclose(other_tau, d.tau_a, atol=1e-12 * p.scale)
    with pytest.raises(InvalidInputError, match="zero"):
        paper_gamma([1.0, 2.0], [0.0, 0.0])
    with pytest.raises(InvalidInputError, match="shape"):
        paper_gamma([1.0, 2.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
@pytest.mark.parametrize(("n_a", "m"), [(3, 3), (3, 2), (4, 2), (5, 2), (8, 5)])
def test_min_norm_is_the_kkt_solution(kind, n_a, m):
    """The closed form equals the dense KKT solve, for W = I, a weight W and W + G/g."""
    rng = np.random.default_rng(SEED + 6 + n_a * 10 + m)
    for _ in range(4):
        case = unconstrained_case(rng, n_a, m, kind)
        tau = MinimumNorm()(case.problem).tau_a
        ref = kkt_equality(case.J, case.u, case.W, case.G, case.g)
        np.testing.assert_allclose(tau, ref, atol=REFERENCE_TOL * case.scale)
        np.testing.assert_allclose(
            case.problem.optimal_gamma, case.problem.null_space.T @ ref, atol=1e-11 * case.scale
        )


@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
@pytest.mark.parametrize(("n_a", "m"), [(3, 2), (4, 2), (5, 2)])
def test_min_norm_is_the_minimum_along_the_null_space(kind, n_a, m):
    """No feasible perturbation tau + N_a delta (J_a^T unchanged) costs less."""
    rng = np.random.default_rng(SEED + 7 + n_a)
    case = unconstrained_case(rng, n_a, m, kind)
    d = MinimumNorm()(case.problem)
    best = case.objective(d.tau_a)
    N = null_basis(case.J)
    for size in (1e-4, 1e-2, 1.0, 100.0):
        for _ in range(50):
            tau = d.tau_a + N @ (size * rng.normal(size=n_a - m))
            assert np.abs(case.J.T @ tau - case.u).max() <= 1e-9 * max(1.0, size)
            assert case.objective(tau) >= best - 1e-13 * max(1.0, abs(best))
    if kind == "plain":  # the paper's 2-norm: |tau + N delta|^2 = |tau|^2 + |delta|^2
        delta = rng.normal(size=n_a - m)
        assert np.linalg.norm(d.tau_a + N @ delta) ** 2 == pytest.approx(
            np.linalg.norm(d.tau_a) ** 2 + delta @ delta, rel=1e-12
        )


# ---------------------------------------------------------------------- with limits
@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", ["none", "wide", "one-sided"])
def test_qp_equals_the_closed_form_when_no_limit_is_active(solver, limits):
    rng = np.random.default_rng(SEED + 8)
    qp = QuadraticProgram(solver)
    for n_a, m in [(2, 2), (3, 2), (4, 2), (5, 2), (6, 3)]:
        for kind in ("plain", "internal"):
            case = unconstrained_case(rng, n_a, m, kind, limits)
            d = qp(case.problem)
            closed = MinimumNorm()(case.problem)
            assert d.status is DistributionStatus.OK
            assert closed.status is DistributionStatus.OK
            np.testing.assert_allclose(d.tau_a, closed.tau_a, atol=solver_tol(solver) * case.scale)


def test_the_enumeration_reference_is_right():
    """The active-set enumeration against scipy's trust-constr and SLSQP; limits active."""
    cases = active_cases()
    active = [
        np.any(np.isclose(c.reference, c.lower) | np.isclose(c.reference, c.upper)) for c in cases
    ]
    assert all(c.reference is not None for c in cases)
    assert sum(active) >= 0.8 * len(cases)  # the cases do exercise the limits
    for case in cases[2:5]:  # r = 2
        H, c = cost_terms(case.W, case.G, case.g, case.J.shape[0])

        def f(x, H=H, c=c):
            return 0.5 * x @ H @ x + c @ x

        def grad(x, H=H, c=c):
            return H @ x + c

        J, u, ref = case.J, case.u, case.reference
        start = np.linalg.lstsq(J.T, u, rcond=None)[0]
        result = scipy.optimize.minimize(
            f,
            start,
            jac=grad,
            hess=lambda x, H=H: H,
            method="trust-constr",
            constraints=[scipy.optimize.LinearConstraint(J.T, u, u)],
            bounds=scipy.optimize.Bounds(case.lower, case.upper),
            options={"gtol": 1e-12, "xtol": 1e-14, "barrier_tol": 1e-12, "maxiter": 5000},
        )
        # an interior-point method: it stops inside the limits, ~1e-6 from the optimum,
        # and (being feasible) never below the optimal value
        np.testing.assert_allclose(result.x, ref, atol=1e-5 * case.scale)
        assert f(ref) <= f(result.x) + 1e-12 * case.scale**2
        # SLSQP (an active-set SQP) reaches the optimum itself
        result = scipy.optimize.minimize(
            f,
            start,
            jac=grad,
            method="SLSQP",
            constraints=[
                {"type": "eq", "fun": lambda x, J=J, u=u: J.T @ x - u, "jac": lambda x, J=J: J.T}
            ],
            bounds=scipy.optimize.Bounds(case.lower, case.upper),
            options={"ftol": 1e-15, "maxiter": 1000},
        )
        np.testing.assert_allclose(result.x, ref, atol=1e-9 * case.scale)


def test_exact_bounded_is_the_exact_solution_for_r1():
    """Against the enumeration (1e-11) and a brute-force grid over gamma."""
    cases = [c for c in active_cases() if c.problem.r == 1]
    assert len(cases) >= 8
    for case in cases:
        d = ExactBounded()(case.problem)
        assert d.status is DistributionStatus.OK
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual <= CLOSED_FORM_TOL
        np.testing.assert_allclose(d.tau_a, case.reference, atol=REFERENCE_TOL * case.scale)
        # brute force: a grid of step 1e-4 over gamma in [-50, 50], the feasible points
        n = null_basis(case.J)[:, 0]
        tp = np.linalg.lstsq(case.J.T, case.u, rcond=None)[0]
        step = 1e-4
        gammas = np.arange(-50.0, 50.0, step)
        taus = tp[None, :] + gammas[:, None] * n[None, :]
        feasible = np.all((taus >= case.lower) & (taus <= case.upper), axis=1)
        assert 10 < feasible.sum() < gammas.size  # a proper interval inside the grid
        H, c = cost_terms(case.W, case.G, case.g, case.J.shape[0])
        grid = taus[feasible]
        values = 0.5 * np.einsum("ij,jk,ik->i", grid, H, grid) + grid @ c
        best = int(np.argmin(values))
        assert 0.5 * d.tau_a @ H @ d.tau_a + c @ d.tau_a <= values[best] + 1e-12 * case.scale**2
        assert abs(n @ (d.tau_a - grid[best])) <= 1.01 * step  # the grid's best is next to it


@pytest.mark.parametrize("solver", SOLVERS)
def test_qp_with_active_limits(solver):
    """Within the limits, equal to the exact solution to the solver's tolerance."""
    qp = QuadraticProgram(solver)
    tol = solver_tol(solver)
    for case in active_cases():
        d = qp(case.problem)
        assert d.status is DistributionStatus.OK, case
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual <= tol * case.scale
        np.testing.assert_allclose(d.tau_a, case.reference, atol=tol * case.scale)
        if case.problem.r == 1:  # the spec's bound is 1e-6; the solvers do far better
            exact = ExactBounded()(case.problem).tau_a
            np.testing.assert_allclose(d.tau_a, exact, atol=min(1e-6, tol) * case.scale)


def test_degenerate_r1_limits():
    """A zero entry in the null vector, and an actuator with lower = upper."""
    # N = [0, 1, -1] / sqrt(2): actuator 0 does not move with gamma, tau_0 = u_0
    J = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    u = np.array([2.0, 1.0])
    ok = Case(J, u, [1.0, -5.0, 0.8], [3.0, 5.0, 5.0])
    bad = Case(J, u, [2.5, -5.0, -5.0], [3.0, 5.0, 5.0])
    for method in (ExactBounded(), QuadraticProgram("osqp")):
        d = method(ok.problem)
        assert d.status is DistributionStatus.OK
        np.testing.assert_allclose(d.tau_a, [2.0, 0.2, 0.8], atol=1e-12)
        d = method(bad.problem)
        assert d.status is DistributionStatus.INFEASIBLE
        check_within(d, bad)
        assert d.motion_residual == pytest.approx(0.5, abs=1e-9)
    # a fixed actuator
    rng = np.random.default_rng(SEED + 9)
    for n_a, m in [(3, 2), (4, 2)]:
        Jr = jacobian(rng, n_a, m)
        ur = rng.normal(size=m)
        tau = kkt_equality(Jr, ur) + null_basis(Jr) @ rng.normal(size=n_a - m)
        lower, upper = tau - 1.0, tau + 1.0
        lower[1] = upper[1] = tau[1]
        case = Case(Jr, ur, lower, upper)
        methods = [QuadraticProgram(s) for s in SOLVERS]
        methods += [ExactBounded()] if n_a - m == 1 else []
        for method in methods:
            d = method(case.problem)
            assert d.status is DistributionStatus.OK
            assert d.tau_a[1] == tau[1]
            np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-9 * case.scale)
        np.testing.assert_allclose(
            least_motion_error(case.problem), case.reference, atol=REFERENCE_TOL * case.scale
        )


# ---------------------------------------------------------------------- infeasible
def test_infeasible_cases_are_infeasible():
    for case in infeasible_cases():
        assert case.reference is None
        assert least_squares_reference(case.J, case.u, case.lower, case.upper) > 1e-2


@pytest.mark.parametrize("method", ["exact_bounded", *(f"qp-{s}" for s in SOLVERS)])
def test_infeasible_limits_give_the_least_motion_error(method):
    """INFEASIBLE, within the limits, the least motion error (TRF reference + 1e-9)."""
    distributor = ExactBounded() if method == "exact_bounded" else QuadraticProgram(method[3:])
    cases = [c for c in infeasible_cases() if method != "exact_bounded" or c.problem.r <= 1]
    for case in cases:
        d = distributor(case.problem)
        assert d.status is DistributionStatus.INFEASIBLE, case
        check_within(d, case)
        check_fields(d, case)
        best = least_squares_reference(case.J, case.u, case.lower, case.upper)
        assert np.linalg.norm(case.J.T @ d.tau_a - case.u) <= best + 1e-9 * case.scale


def test_least_motion_error_is_least_then_best():
    """Least |J_a^T tau - u|, then the best objective among the minimisers."""
    for case in infeasible_cases():
        tau = least_motion_error(case.problem)
        assert np.all(tau >= case.lower)
        assert np.all(tau <= case.upper)
        best = least_squares_reference(case.J, case.u, case.lower, case.upper)
        assert np.linalg.norm(case.J.T @ tau - case.u) <= best + 1e-9 * case.scale
        if case.problem.r == 0:
            continue
        # the minimisers are {tau: J^T tau = z*, limits}; the best of them by enumeration
        z = case.J.T @ tau
        ref = qp_by_enumeration(case.J, z, case.lower, case.upper, case.W, case.G, case.g)
        assert ref is not None
        np.testing.assert_allclose(tau, ref, atol=1e-9 * case.scale)
    # on a feasible problem it is the QP's solution: a valid fallback
    for case in active_cases():
        tau = least_motion_error(case.problem)
        np.testing.assert_allclose(tau, case.reference, atol=REFERENCE_TOL * case.scale)


def test_min_norm_reports_saturation():
    """Limit-unaware: clipped into the limits, SATURATED, the residual says by how much."""
    cases = []
    for case in active_cases() + infeasible_cases():
        unclipped = kkt_equality(case.J, case.u, case.W, case.G, case.g)
        violation = max((unclipped - case.upper).max(), (case.lower - unclipped).max())
        if violation > 0.1:
            cases.append((case, unclipped))
    assert len(cases) >= 30
    for case, unclipped in cases:
        d = MinimumNorm()(case.problem)
        assert d.status is DistributionStatus.SATURATED
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual > 1e-3
        np.testing.assert_allclose(
            d.tau_a, np.clip(unclipped, case.lower, case.upper), atol=1e-12 * case.scale
        )


# ---------------------------------------------------------------------- solver failure
def failing(kind: str):
    """A stand-in for qpsolvers.solve_problem that fails in a given way."""

    def solve_problem(problem, solver, initvals=None, **settings):
        solution = qpsolvers.Solution(problem)
        n = problem.q.size
        A = problem.A.toarray() if hasattr(problem.A, "toarray") else problem.A
        if kind == "raises":
            raise ValueError("the solver crashed")
        solution.found = kind != "not_found"
        solution.x = {
            "not_found": None,
            "nan": np.full(n, np.nan),
            "garbage": np.full(n, 1e30),
            "wrong_shape": np.zeros(n + 1),
            "off_by_1e-3": np.linalg.lstsq(A, problem.b, rcond=None)[0] + 1e-3,
        }[kind]
        return solution

    return solve_problem


FAILURES = ["not_found", "nan", "garbage", "wrong_shape", "off_by_1e-3", "raises"]


@pytest.mark.parametrize("kind", FAILURES)
def test_failing_solver_falls_back(kind, monkeypatch):
    """SOLVER_FAILED with the exact bounded solution (r = 1 and r >= 2), never NaN."""
    qp = QuadraticProgram("osqp")  # before the patch: construction solves a test problem
    monkeypatch.setattr(qpsolvers, "solve_problem", failing(kind))
    for case in active_cases()[:7]:  # r = 1, 1, 2, 2, 2, 3, 3
        d = qp(case.problem)
        assert d.status is DistributionStatus.SOLVER_FAILED, case
        assert (d.method, d.solver) == ("qp", "osqp")
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual <= 1e-12 * case.scale
        np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-10 * case.scale)
    for case in infeasible_cases()[:7]:
        d = qp(case.problem)
        assert d.status is DistributionStatus.INFEASIBLE
        check_within(d, case)
        best = least_squares_reference(case.J, case.u, case.lower, case.upper)
        assert np.linalg.norm(case.J.T @ d.tau_a - case.u) <= best + 1e-9 * case.scale
    # r = 0 feasible
    rng = np.random.default_rng(SEED + 10)
    case = unconstrained_case(rng, 3, 3, "plain", "wide")
    d = qp(case.problem)
    assert d.status is DistributionStatus.SOLVER_FAILED
    np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-12 * case.scale)


# ---------------------------------------------------------------------- every solver
@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_with_infinite_limits(solver):
    """Each installed solver takes +-inf limits (all, one side, mixed) and is accurate."""
    rng = np.random.default_rng(SEED + 11)
    qp = QuadraticProgram(solver, warm_start=False)
    tol = solver_tol(solver)
    for n_a, m in [(3, 2), (4, 2), (5, 3)]:
        J = jacobian(rng, n_a, m)
        u = 5.0 * rng.normal(size=m)
        feasible = kkt_equality(J, u) + null_basis(J) @ (3.0 * rng.normal(size=n_a - m))
        upper = feasible + 0.3  # the minimum norm is (very likely) outside
        cases = [
            Case(J, u, np.full(n_a, -np.inf), np.full(n_a, np.inf)),
            Case(J, u, None, upper),
            Case(J, u, np.where(np.arange(n_a) % 2, -np.inf, feasible - 0.3), upper),
        ]
        for case in cases:
            assert case.reference is not None
            d = qp(case.problem)
            assert d.status is DistributionStatus.OK
            check_within(d, case)
            np.testing.assert_allclose(d.tau_a, case.reference, atol=tol * case.scale)
    assert qp.build(cases[0].problem).lb is None  # an all-infinite side is omitted


def test_solver_tolerance_table_covers_the_installed_solvers():
    assert set(SOLVERS) <= set(SOLVER_TOL), "measure the new solver and add it to SOLVER_TOL"


# ---------------------------------------------------------------------- warm start
@pytest.mark.parametrize("solver", SOLVERS)
def test_warm_start_passes_the_previous_solution(solver, monkeypatch):
    calls = []
    real = qpsolvers.solve_problem

    def recording(problem, solver, initvals=None, **settings):
        calls.append(None if initvals is None else np.array(initvals))
        return real(problem, solver, initvals=initvals, **settings)

    case = active_cases()[3]
    moved = Case(case.J, case.u + 1e-3, case.lower, case.upper, case.W, case.G, case.g)
    qp = QuadraticProgram(solver)
    cold = QuadraticProgram(solver, warm_start=False)
    monkeypatch.setattr(qpsolvers, "solve_problem", recording)
    first = qp(case.problem)
    second = qp(moved.problem)
    assert calls[0] is None
    np.testing.assert_array_equal(calls[1], first.tau_a)
    assert second.status is DistributionStatus.OK
    np.testing.assert_allclose(second.tau_a, moved.reference, atol=solver_tol(solver) * moved.scale)
    # the same answer as a cold solve
    np.testing.assert_allclose(
        second.tau_a, cold(moved.problem).tau_a, atol=solver_tol(solver) * moved.scale
    )
    assert calls[2] is None  # warm_start=False
    qp.reset()
    qp(moved.problem)
    assert calls[3] is None  # reset forgets


# ---------------------------------------------------------------------- errors
def test_unknown_and_missing_solvers():
    with pytest.raises(SolverNotInstalledError, match="installed solvers") as info:
        QuadraticProgram("no_such_solver")
    err = info.value
    assert isinstance(err, PControlError)
    assert err.solver == "no_such_solver"
    assert err.installed == SOLVERS
    assert err.install == ""
    for name in SOLVERS:
        assert name in str(err)
    missing = [s for s in ("piqp", "highs", "cvxopt", "ecos", "scs", "qpalm") if s not in SOLVERS]
    if missing:
        with pytest.raises(SolverNotInstalledError, match="pip install") as info:
            make_distributor("qp", solver=missing[0])
        assert info.value.solver == missing[0]
        assert info.value.install.startswith("pip install ")
        assert info.value.install in str(info.value)


@pytest.mark.parametrize(
    ("solver", "install"),
    [
        ("proxqp", "pip install proxsuite"),
        ("daqp", "pip install daqp"),
        ("quadprog", "pip install quadprog"),
        ("clarabel", "pip install clarabel"),
        ("osqp", "pip install osqp"),
        ("highs", "pip install highspy"),
        ("piqp", "pip install piqp"),
        ("cvxopt", "pip install cvxopt"),
    ],
)
def test_install_hints(solver, install, monkeypatch):
    """As if the solver were not installed: the hint names the pip package."""
    monkeypatch.setattr(qpsolvers, "available_solvers", [s for s in SOLVERS if s != solver])
    with pytest.raises(SolverNotInstalledError) as info:
        QuadraticProgram(solver)
    assert info.value.install == install
    assert f"`{install}`" in str(info.value)
    assert solver not in info.value.installed


@pytest.mark.parametrize("solver", SOLVERS)
def test_refused_settings_fail_at_construction(solver):
    with pytest.raises(SolverError, match="refused") as info:
        QuadraticProgram(solver, settings={"no_such_setting": 1.0})
    assert info.value.solver == solver
    assert info.value.settings["no_such_setting"] == 1.0


def test_make_distributor_rejects_unknown_names_and_options():
    with pytest.raises(InvalidInputError, match="min_norm, exact_bounded, qp") as info:
        make_distributor("magic")
    assert info.value.name == "name"
    assert info.value.expected == DISTRIBUTORS
    with pytest.raises(InvalidInputError, match="no options"):
        make_distributor("min_norm", solver="osqp")
    with pytest.raises(InvalidInputError, match="tolerance"):
        QuadraticProgram("osqp", tolerance=0.0)


def test_exact_bounded_rejects_r2():
    p = DistributionProblem.build(jacobian(np.random.default_rng(1), 4, 2), [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="use the QP") as info:
        ExactBounded()(p)
    assert (info.value.name, info.value.received) == ("r", 2)


J3 = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
BAD_INPUTS = {
    "lower > upper": (dict(lower=[0.0, 1.0, 0.0], upper=[1.0, 0.0, 1.0]), "lower", "lower > upper"),
    "u wrong shape": (dict(u=[1.0, 2.0, 3.0]), "u", "shape"),
    "J_a 1-D": (dict(J_a=[1.0, 2.0, 3.0]), "J_a", "n_a >= m"),
    "n_a < m": (dict(J_a=J3.T, u=[1.0, 2.0, 3.0]), "J_a", "n_a >= m"),
    "lower wrong shape": (dict(lower=[0.0, 0.0]), "lower", "shape"),
    "NaN in u": (dict(u=[np.nan, 1.0]), "u", "NaN"),
    "inf in J_a": (dict(J_a=np.where(J3 == 1.0, np.inf, J3)), "J_a", "NaN or inf"),
    "NaN in upper": (dict(upper=[1.0, np.nan, 1.0]), "upper", "NaN"),
    "lower = +inf": (dict(lower=[np.inf, 0.0, 0.0]), "lower", "admits no torque"),
    "W indefinite": (dict(W=np.diag([1.0, -1.0, 1.0]) + 0.1), "W", "positive definite"),
    "W negative diagonal": (dict(W=[1.0, 0.0, 1.0]), "W", "positive definite"),
    "W asymmetric": (dict(W=np.eye(3) + np.triu(np.ones((3, 3)), 1)), "W", "symmetric"),
    "W wrong shape": (dict(W=np.eye(2)), "W", "shape"),
    "J_a rank deficient": (dict(J_a=[[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]]), "J_a", "full column"),
    "G wrong shape": (dict(G=np.ones((2, 2))), "G", "shape"),
    "g wrong shape": (dict(G=np.ones((2, 3)), g=[1.0]), "g", "shape"),
    "g without G": (dict(g=[1.0]), "g", "without G"),
}


@pytest.mark.parametrize("case", list(BAD_INPUTS), ids=list(BAD_INPUTS))
def test_invalid_problems_are_rejected(case):
    changes, name, message = BAD_INPUTS[case]
    kwargs = {"J_a": J3, "u": [1.0, 2.0], **changes}
    with pytest.raises(InvalidInputError, match=message) as info:
        DistributionProblem.build(**kwargs)
    err = info.value
    assert err.name == name
    assert hasattr(err, "expected")
    assert hasattr(err, "received")


# ---------------------------------------------------------------------- OSQP in place
def test_in_place_osqp_matches_the_exact_solution():
    """OSQP set up once and updated in place: same answers as the references, warm."""
    from pcontrol.distribution import InPlaceOSQP

    qp = make_distributor("qp", in_place=True)
    assert isinstance(qp, InPlaceOSQP)
    tol = solver_tol("osqp")
    for case in active_cases():  # sizes change between cases: re-setup when they do
        d = qp(case.problem)
        assert d.status is DistributionStatus.OK
        check_within(d, case)
        np.testing.assert_allclose(d.tau_a, case.reference, atol=tol * case.scale)
    for case in infeasible_cases():
        d = qp(case.problem)
        assert d.status is DistributionStatus.INFEASIBLE
        check_within(d, case)
    # a sequence of slowly changing problems of one size: updated in place, not set up
    rng = np.random.default_rng(SEED + 7)
    J = jacobian(rng, 3, 2)
    qp.reset()
    setups = []
    original = InPlaceOSQP._setup

    def counting(self, problem):
        setups.append(1)
        original(self, problem)

    for k in range(20):
        u = np.array([np.sin(0.1 * k), np.cos(0.1 * k)])
        problem = DistributionProblem.build(J + 1e-3 * k, u, -0.6 * np.ones(3), 0.6 * np.ones(3))
        InPlaceOSQP._setup = counting
        try:
            d = qp(problem)
        finally:
            InPlaceOSQP._setup = original
        reference = ExactBounded()(problem)
        assert d.status is reference.status
        np.testing.assert_allclose(d.tau_a, reference.tau_a, atol=tol * problem.scale)
    assert len(setups) == 1
    with pytest.raises(InvalidInputError, match="in_place"):
        make_distributor("qp", in_place=True, solver="quadprog")
