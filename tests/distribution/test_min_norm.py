"""Closed-form minimum-norm redistribution against the KKT system and the paper's (38)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol.distribution import (
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    MinimumNorm,
    paper_gamma,
)
from pcontrol.errors import (
    InvalidInputError,
)

from distribution_cases import (
    CLOSED_FORM_TOL,
    REFERENCE_TOL,
    SEED,
    SIZE_IDS,
    SIZES,
    active_cases,
    check_fields,
    check_within,
    infeasible_cases,
    jacobian,
    kkt_equality,
    null_basis,
    unconstrained_case,
)


@pytest.mark.parametrize(("n_a", "m"), SIZES, ids=SIZE_IDS)
@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
def test_closed_forms_realise_u(n_a, m, kind):
    """J_a^T tau_a = u to 1e-12 (4.3e-14 measured), OK status, consistent fields."""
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
    with pytest.raises(InvalidInputError, match="the size of tau_1"):
        paper_gamma([1.0, 2.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize("scale", [1e200, 1e-200, 1e-300])
def test_paper_gamma_of_a_null_vector_of_any_magnitude(scale):
    """gamma scales as 1 / |tau_0| (|tau_0|^2 would overflow or underflow)."""
    tau_1, tau_0 = np.array([0.3, -1.2, 0.5]), np.array([1.0, 2.0, -2.0])
    exact = -(0.3 - 2.4 - 1.0) / 9.0  # -<tau_0, tau_1> / <tau_0, tau_0>
    assert paper_gamma(tau_1, tau_0) == pytest.approx(exact, rel=1e-15)
    assert paper_gamma(tau_1, scale * tau_0) * scale == pytest.approx(exact, rel=1e-12)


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
