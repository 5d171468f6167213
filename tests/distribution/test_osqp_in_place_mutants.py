"""The in-place OSQP distributor's gaps that mutation testing found (docs/testing.md).

What reaches OSQP and what is kept of its answer: an overflowing objective is never
given to it, it is asked without warnings, its answer is kept when it fails, an
unconverged iterate is refused even when it would pass the acceptance checks, and a
repeated problem is warm-started.
"""

from __future__ import annotations

import warnings

import numpy as np

from pcontrol.distribution import DistributionProblem, DistributionStatus, InPlaceOSQP

from distribution_cases import qp_by_enumeration, solver_tol

# OSQP's documented status values (osqp.org, "Status values")
OSQP_PRIMAL_INFEASIBLE = 3
OSQP_MAX_ITER_REACHED = 7


def _problem() -> tuple[np.ndarray, np.ndarray, DistributionProblem]:
    """A feasible r = 2 problem with limits (the one the iteration counts were measured on)."""
    J = np.random.default_rng(3).standard_normal((4, 2))
    u = np.array([0.7, -0.4])
    return J, u, DistributionProblem.build(J, u, -0.5, 0.5)


def test_an_overflowing_gradient_is_not_given_to_osqp():
    """H finite but c = -G^T g overflows to -inf: the fallback, with no solve at all."""
    problem = DistributionProblem.build(
        np.ones((3, 1)), np.array([1.0]), -2.0, 2.0, G=[[10.0, 10.0, 10.0]], g=[1e308]
    )
    assert np.isfinite(problem.hessian).all()
    assert not np.isfinite(problem.gradient).all()
    qp = InPlaceOSQP()
    d = qp(problem)
    assert d.status is DistributionStatus.SOLVER_FAILED
    assert qp.last_solution is None  # OSQP never ran (it would iterate 20000 times on it)


def test_osqp_is_asked_without_warnings():
    """raise_error is passed to solve: OSQP 1.x warns when it is left unset."""
    _, _, problem = _problem()
    qp = InPlaceOSQP()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        qp(problem)  # set up, then solve
        qp(problem)  # updated in place, then solve
    assert [str(w.message) for w in caught] == []


def test_a_failed_solve_keeps_osqps_answer():
    """An infeasible problem: OSQP reports it (raise_error=False), and its answer is kept."""
    J = np.array([[1.0], [1.0]])
    problem = DistributionProblem.build(J, np.array([3.0]), -1.0, 1.0)  # |tau_1 + tau_2| <= 2
    qp = InPlaceOSQP()
    d = qp(problem)
    assert d.status is DistributionStatus.INFEASIBLE
    np.testing.assert_allclose(d.tau_a, [1.0, 1.0], atol=1e-12)  # least motion error
    assert qp.last_solution is not None
    assert qp.last_solution.info.status_val == OSQP_PRIMAL_INFEASIBLE


def test_an_unconverged_iterate_is_refused():
    """OSQP stopped at max_iter: its iterate is not used, even when the acceptance checks
    (here loosened to 1e-2) would pass it; the bounded fallback (the exact QP solution on
    a feasible problem) is returned with SOLVER_FAILED."""
    J, u, problem = _problem()
    qp = InPlaceOSQP(settings={"max_iter": 25}, tolerance=1e-2)
    d = qp(problem)
    res = qp.last_solution
    assert res.info.status_val == OSQP_MAX_ITER_REACHED
    # the iterate would pass the loosened checks (measured residual 1.5e-4)
    assert np.abs(J.T @ res.x - u).max() < 1e-2 * problem.scale
    assert np.all(np.abs(res.x) <= 0.5 + 1e-2 * problem.scale)
    assert d.status is DistributionStatus.SOLVER_FAILED
    reference = qp_by_enumeration(J, u, np.full(4, -0.5), np.full(4, 0.5))
    np.testing.assert_allclose(d.tau_a, reference, atol=solver_tol("osqp") * problem.scale)


def test_a_repeated_problem_is_warm_started():
    """The second solve of the same problem starts at the first's solution: it stops at
    the first termination check (measured: 75 iterations cold, 25 warm)."""
    _, _, problem = _problem()
    qp = InPlaceOSQP()
    qp(problem)
    cold = qp.last_solution.info.iter
    d = qp(problem)
    warm = qp.last_solution.info.iter
    assert d.status is DistributionStatus.OK
    assert warm < cold
