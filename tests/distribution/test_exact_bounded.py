"""Exact bounded redistribution (r <= 1) against the enumeration of active sets."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol.distribution import (
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    QuadraticProgram,
    least_motion_error,
)
from pcontrol.errors import (
    InvalidInputError,
)

from distribution_cases import (
    CLOSED_FORM_TOL,
    REFERENCE_TOL,
    SEED,
    SOLVERS,
    Case,
    active_cases,
    check_fields,
    check_within,
    cost_terms,
    jacobian,
    kkt_equality,
    null_basis,
)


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


def test_exact_bounded_rejects_r2():
    p = DistributionProblem.build(jacobian(np.random.default_rng(1), 4, 2), [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="use the QP") as info:
        ExactBounded()(p)
    assert (info.value.name, info.value.received) == ("r", 2)
