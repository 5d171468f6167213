"""The least-motion-error fallback of infeasible problems, against scipy's lsq_linear."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol.distribution import (
    DistributionStatus,
    ExactBounded,
    QuadraticProgram,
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
