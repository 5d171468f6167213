"""The redistribution problem: public names, derived quantities, the reference, bad inputs."""

from __future__ import annotations

import numpy as np
import pytest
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
    make_distributor,
)
from pcontrol.errors import (
    InvalidInputError,
)

from distribution_cases import (
    SEED,
    SIZES,
    SOLVERS,
    active_cases,
    cost_terms,
    jacobian,
    weights,
)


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

        # H and c against the objective they stand for: 1/2 t^T H t + c^T t = f(t) - f(0)
        # with f(t) = 1/2 t^T W t + 1/2 |G t - g|^2, at (n_a + 1)(n_a + 2) random points
        # (more than the unknowns of a symmetric H and c), and H symmetric
        def f(t, W=W, G=G, g=g):
            return 0.5 * t @ W @ t + 0.5 * np.sum((G @ t - g) ** 2)

        for t in rng.normal(size=((n_a + 1) * (n_a + 2), n_a)):
            quadratic = 0.5 * t @ p.hessian @ t + p.gradient @ t
            assert quadratic == pytest.approx(f(t) - f(0 * t), rel=1e-12, abs=1e-12)
        np.testing.assert_array_equal(p.hessian, p.hessian.T)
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


def test_make_distributor_rejects_unknown_names_and_options():
    with pytest.raises(InvalidInputError, match="min_norm, exact_bounded, qp") as info:
        make_distributor("magic")
    assert info.value.name == "name"
    assert info.value.expected == DISTRIBUTORS
    with pytest.raises(InvalidInputError, match="no options"):
        make_distributor("min_norm", solver="osqp")
    with pytest.raises(InvalidInputError, match="tolerance"):
        QuadraticProgram("osqp", tolerance=0.0)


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


def test_the_objective_is_finite_or_refused():
    J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    p = DistributionProblem.build(J, [0.1, 0.2], W=[1.0, 2.0, 3.0], G=[[1.0, 0.0, 0.0]], g=[1.0])
    tau = np.array([0.5, -1.0, 2.0])
    # 1/2 tau^T W tau + 1/2 (G tau - g)^2, by hand
    assert p.objective(tau) == pytest.approx(0.5 * (0.25 + 2.0 + 12.0) + 0.5 * 0.25, rel=1e-15)
    with pytest.raises(InvalidInputError, match="overflows") as info:
        p.objective([1e200, 0.0, 0.0])  # (1e200)^2 = inf
    assert info.value.name == "tau"
