"""The least-motion-error fallback of infeasible problems, against scipy's lsq_linear."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

from pcontrol import InvalidInputError
from pcontrol.distribution import (
    DistributionStatus,
    ExactBounded,
    QuadraticProgram,
    damped_distribution,
    least_motion_error,
)

from distribution_cases import (
    REFERENCE_TOL,
    SOLVERS,
    active_cases,
    check_fields,
    check_within,
    infeasible_cases,
    least_squares_reference,
    qp_by_enumeration,
)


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


def test_damped_distribution_with_an_actuator_held_at_its_limit():
    """lower == upper (scipy refuses it): that torque is fixed, the others solve the rest."""
    J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    u, mu = np.array([1.0, 1.0]), 0.1
    d = damped_distribution(J, u, [-5.0, 0.2, -5.0], [5.0, 0.2, 5.0], mu)
    assert d.status == DistributionStatus.DAMPED
    assert d.tau_a[1] == 0.2
    # the limits do not bind: the damped normal equations of the free torques (0 and 2)
    A = J.T[:, [0, 2]]
    rest = u - J.T[:, 1] * 0.2
    free = np.linalg.solve(A.T @ A + mu**2 * np.eye(2), A.T @ rest)
    np.testing.assert_allclose(d.tau_a[[0, 2]], free, atol=1e-13)


def test_damped_distribution_never_returns_non_finite_values(monkeypatch):
    J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])

    def refuses(*args, **kwargs):
        raise ValueError("non-finite")

    monkeypatch.setattr(scipy.optimize, "lsq_linear", refuses)
    d = damped_distribution(J, [1.0, 1.0], [0.5, -1.0, -1.0], [1.0, 1.0, 1.0], 0.1)
    assert d.status == DistributionStatus.SOLVER_FAILED
    assert d.tau_a.tolist() == [0.5, 0.0, 0.0]  # zero clipped into the limits
    monkeypatch.undo()
    with pytest.raises(InvalidInputError, match="overflows") as info:
        damped_distribution(1e308 * J, [1.0, 1.0], np.ones(3), np.ones(3), 0.1)
    assert info.value.name == "J_a"
