"""OSQP set up once and updated in place: the QP of control loops."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol.distribution import (
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    InPlaceOSQP,
    make_distributor,
)
from pcontrol.errors import (
    InvalidInputError,
)

from distribution_cases import (
    SEED,
    active_cases,
    check_within,
    infeasible_cases,
    jacobian,
    solver_tol,
)


def test_in_place_osqp_matches_the_exact_solution():
    """OSQP set up once and updated in place: same answers as the references, warm."""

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
