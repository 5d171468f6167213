"""The fallbacks' gaps that mutation testing found (docs/testing.md).

The damped least squares against its closed form and its optimality conditions, the
weighted and fixed-actuator least motion error against scipy's TRF, the bounded fallback
of overflowing problems, and the context of every error.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

from pcontrol.distribution import (
    Distribution,
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    MinimumNorm,
    least_motion_error,
)
from pcontrol.distribution.fallback import bounded_fallback, damped_distribution, finite_result
from pcontrol.errors import InvalidInputError

from distribution_cases import SEED, jacobian, null_basis, qp_by_enumeration


def damped_closed_form(J, u, mu, L=None):
    """argmin |L(J^T tau - u)|^2 + mu^2 |tau|^2 = (J L^T L J^T + mu^2 I)^-1 J L^T L u."""
    L = np.eye(J.shape[1]) if L is None else L
    Q = L.T @ L
    return np.linalg.solve(J @ Q @ J.T + mu**2 * np.eye(J.shape[0]), J @ Q @ u)


@pytest.mark.parametrize("weighted", [False, True])
def test_damped_distribution_is_the_damped_least_squares(weighted):
    """Without active limits: the push-through closed form; its fields; status DAMPED."""
    rng = np.random.default_rng(SEED + 40)
    for n_a, m in [(3, 2), (4, 2), (2, 2)]:
        J = jacobian(rng, n_a, m)
        u = 3.0 * rng.normal(size=m)
        L = rng.normal(size=(m, m)) + 2.0 * np.eye(m) if weighted else None
        for mu in (0.5, 1e-3):
            d = damped_distribution(J, u, [-1e3] * n_a, [np.inf] * n_a, mu, L)
            np.testing.assert_allclose(d.tau_a, damped_closed_form(J, u, mu, L), atol=1e-12)
            assert (d.status, d.method, d.solver) == (DistributionStatus.DAMPED, "damped", None)
            assert d.limit_violation == 0.0
            assert d.motion_residual == pytest.approx(np.abs(J.T @ d.tau_a - u).max(), rel=1e-12)
            # gamma: coordinates in an orthonormal basis of null(J^T), so |gamma| is the
            # norm of the torque's null-space part
            assert d.gamma.shape == (n_a - m,)
            N = null_basis(J)
            assert np.linalg.norm(d.gamma) == pytest.approx(np.linalg.norm(N.T @ d.tau_a))


def test_damped_distribution_at_the_limits_is_optimal():
    """Active limits: the bounded least squares' optimality conditions hold (KKT)."""
    rng = np.random.default_rng(SEED + 41)
    J = jacobian(rng, 4, 2)
    u = np.array([40.0, -25.0])
    mu = 0.1
    lower, upper = np.array([-2.0, -3.0, -np.inf, -1.0]), np.array([2.0, 3.0, 1.5, 1.0])
    d = damped_distribution(J, u, lower, upper, mu)
    tau = d.tau_a
    assert np.all(tau >= lower)
    assert np.all(tau <= upper)
    grad = J @ (J.T @ tau - u) + mu**2 * tau  # of 1/2 the objective
    at_lower, at_upper = np.isclose(tau, lower), np.isclose(tau, upper)
    free = ~(at_lower | at_upper)
    assert at_lower.any() or at_upper.any()
    np.testing.assert_allclose(grad[free], 0.0, atol=1e-9)
    assert np.all(grad[at_lower] >= -1e-9)
    assert np.all(grad[at_upper] <= 1e-9)
    # a fixed actuator (lower = upper) and a damping below 1 are accepted
    lower, upper = np.array([0.5, -3.0, -9.0, -1.0]), np.array([0.5, 3.0, 9.0, 1.0])
    fixed = damped_distribution(J, u, lower, upper, 0.5)
    assert fixed.tau_a[0] == 0.5
    tau = fixed.tau_a
    grad = J @ (J.T @ tau - u) + 0.25 * tau
    free = ~(np.isclose(tau, lower) | np.isclose(tau, upper))
    free[0] = False
    np.testing.assert_allclose(grad[free], 0.0, atol=1e-9)
    every = damped_distribution(J, u, upper, upper, 0.5)  # all fixed
    np.testing.assert_array_equal(every.tau_a, upper)


DAMPED_ARGS = {"J_a": np.eye(3)[:, :2], "u": [1.0, 2.0], "lower": [-1.0] * 3, "upper": [1.0] * 3}
DAMPED_BAD = {
    "J_a 1-D": ({"J_a": [1.0, 2.0, 3.0]}, "J_a"),
    "J_a 3-D": ({"J_a": np.ones((3, 2, 1))}, "J_a"),
    "u wrong size": ({"u": [1.0, 2.0, 3.0]}, "u"),
    "lower wrong size": ({"lower": [-1.0, -1.0]}, "lower"),
    "upper wrong size": ({"upper": [1.0]}, "upper"),
    "damping zero": ({"damping": 0.0}, "damping"),
    "damping negative": ({"damping": -1.0}, "damping"),
    "damping text": ({"damping": "a"}, "damping"),
    "motion_weight wrong shape": ({"motion_weight": np.eye(3)}, "motion_weight"),
}


@pytest.mark.parametrize("case", list(DAMPED_BAD), ids=list(DAMPED_BAD))
def test_damped_distribution_names_its_bad_argument(case):
    changes, name = DAMPED_BAD[case]
    kwargs = {**DAMPED_ARGS, "damping": 0.1, **changes}
    with pytest.raises(InvalidInputError) as info:
        damped_distribution(**kwargs)
    assert info.value.name == name
    assert name in str(info.value)
    # infinite limits are valid
    d = damped_distribution(
        **{**DAMPED_ARGS, "lower": [-np.inf] * 3, "upper": [np.inf] * 3}, damping=0.1
    )
    assert np.isfinite(d.tau_a).all()


def test_damped_distribution_lower_above_upper():
    with pytest.raises(InvalidInputError, match="lower > upper") as info:
        damped_distribution(np.eye(2), [1.0, 1.0], [0.0, 2.0], [1.0, 1.0], 0.1)
    err = info.value
    assert (err.name, err.expected) == ("lower", "lower <= upper")
    np.testing.assert_array_equal(err.received[0], [0.0, 2.0])
    np.testing.assert_array_equal(err.received[1], [1.0, 1.0])


def trf_weighted(J, u, lower, upper, L):
    """min |L(J^T tau - u)| over the box by scipy's TRF (not the module's BVLS)."""
    result = scipy.optimize.lsq_linear(
        L @ J.T, L @ u, bounds=(lower, upper), method="trf", tol=1e-14
    )
    return float(np.linalg.norm(L @ (J.T @ result.x - u)))


def test_least_motion_error_with_a_motion_weight():
    """The weighted motion error is the least (TRF), the weight a matrix or a function."""
    rng = np.random.default_rng(SEED + 42)
    J = jacobian(rng, 3, 2)
    u = np.array([3.0, 5.0])
    lower, upper = -np.ones(3), np.ones(3)
    L = np.diag([1.0, 30.0])
    weighted = DistributionProblem.build(J, u, lower, upper, motion_weight=L)
    by_function = DistributionProblem.build(J, u, lower, upper, motion_weight=lambda: L)
    plain = DistributionProblem.build(J, u, lower, upper)
    tau = least_motion_error(weighted)
    np.testing.assert_allclose(least_motion_error(by_function), tau, atol=1e-12)
    best = trf_weighted(J, u, lower, upper, L)
    assert np.linalg.norm(L @ (J.T @ tau - u)) <= best + 1e-9
    plain_tau = least_motion_error(plain)
    assert np.linalg.norm(L @ (J.T @ plain_tau - u)) > best + 1e-3  # the weight matters
    # the infeasible status goes with it, through the distributors
    d = ExactBounded()(weighted)
    assert d.status is DistributionStatus.INFEASIBLE
    np.testing.assert_allclose(d.tau_a, tau, atol=1e-12)


def test_least_motion_error_with_fixed_actuators():
    """lower = upper fixes an actuator; the others make the best of it (enumeration)."""
    rng = np.random.default_rng(SEED + 43)
    for n_a, m in [(3, 2), (4, 2), (5, 2)]:
        J = jacobian(rng, n_a, m)
        u = 2.0 * rng.normal(size=m)
        lower, upper = -5.0 * np.ones(n_a), 5.0 * np.ones(n_a)
        lower[0] = upper[0] = 0.7
        problem = DistributionProblem.build(J, u, lower, upper)
        tau = least_motion_error(problem)
        assert tau[0] == 0.7
        reference = qp_by_enumeration(J, u, lower, upper)
        np.testing.assert_allclose(tau, reference, atol=1e-10)
        # infeasible: u too large for the others; the least error is TRF's
        big = 40.0 * u
        tau = least_motion_error(DistributionProblem.build(J, big, lower, upper))
        assert tau[0] == 0.7
        trf = scipy.optimize.lsq_linear(
            J[1:].T, big - J[0] * 0.7, bounds=(lower[1:], upper[1:]), method="trf", tol=1e-14
        )
        best = np.linalg.norm(J.T @ np.r_[0.7, trf.x] - big)
        assert np.linalg.norm(J.T @ tau - big) <= best + 1e-9


def overflowing_problem(n_a=3, m=2, limits=10.0, seed=0):
    """A problem whose force term G ~ 1e155 overflows H = W + G^T G."""
    rng = np.random.default_rng(SEED + 44 + seed)
    J = jacobian(rng, n_a, m)
    u = rng.normal(size=m)
    G = np.full((1, n_a), 1e155)
    return J, u, DistributionProblem.build(J, u, -limits, limits, G=G)


@pytest.mark.parametrize("distributor", [MinimumNorm(), ExactBounded()], ids=["min_norm", "exact"])
def test_overflow_gives_the_plain_bounded_solution_quietly(distributor):
    """Not finite: the plain 2-norm solution within the limits, SOLVER_FAILED, no warning."""
    for seed in range(3):
        J, u, problem = overflowing_problem(seed=seed)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            d = distributor(problem)
        assert d.status is DistributionStatus.SOLVER_FAILED
        assert (d.method, d.solver) == (distributor.name, None)
        reference = qp_by_enumeration(J, u, -10.0 * np.ones(3), 10.0 * np.ones(3))
        np.testing.assert_allclose(d.tau_a, reference, atol=1e-12)
        np.testing.assert_allclose(bounded_fallback(problem), reference, atol=1e-12)
        assert d.motion_residual == pytest.approx(np.abs(J.T @ d.tau_a - u).max(), abs=1e-15)
        np.testing.assert_allclose(d.gamma, problem.null_space.T @ d.tau_a, atol=1e-14)


@pytest.mark.parametrize("distributor", [MinimumNorm(), ExactBounded()], ids=["min_norm", "exact"])
def test_overflow_that_cannot_be_realised_is_infeasible(distributor):
    """u beyond J_a's reach within the limits: INFEASIBLE, the plain least motion error."""
    J, u, problem = overflowing_problem(limits=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = distributor(problem)
    assert d.status is DistributionStatus.INFEASIBLE
    assert (d.method, d.solver) == (distributor.name, None)
    assert np.all(np.abs(d.tau_a) <= 1e-3)
    plain = DistributionProblem.build(J, u, -1e-3, 1e-3)
    np.testing.assert_allclose(d.tau_a, least_motion_error(plain), atol=1e-15)


def test_overflow_keeps_the_limits_and_the_motion_weight():
    """The bounded fallback solves the plain problem with the same limits and weight."""
    rng = np.random.default_rng(SEED + 49)
    J = jacobian(rng, 3, 2)
    u = np.array([1.0, 1.0])
    lower, upper = np.array([-1.0, 0.5, -1.0]), np.ones(3)
    L = np.diag([1.0, 30.0])
    G = np.full((1, 3), 1e155)
    unweighted = least_motion_error(DistributionProblem.build(J, u, lower, upper))
    for weight in (None, L):
        problem = DistributionProblem.build(J, u, lower, upper, G=G, motion_weight=weight)
        plain = DistributionProblem.build(J, u, lower, upper, motion_weight=weight)
        expected = least_motion_error(plain)
        # the lower limit and the weight both matter here
        no_lower = DistributionProblem.build(J, u, None, upper, motion_weight=weight)
        assert np.abs(least_motion_error(no_lower).clip(lower, upper) - expected).max() > 0.1
        assert weight is None or np.abs(unweighted - expected).max() > 0.1
        np.testing.assert_allclose(bounded_fallback(problem), expected, atol=1e-12)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            d = ExactBounded()(problem)
        np.testing.assert_allclose(d.tau_a, expected, atol=1e-12)


def test_unrepresentable_particular_solution_falls_back_to_zero():
    """tau_p itself overflows (J_a ~ 1e-160, u ~ 1e160): zero clipped into the limits."""
    rng = np.random.default_rng(SEED + 45)
    J = 1e-160 * jacobian(rng, 3, 2)
    u = np.array([1e160, -2e160])
    for lower, upper, expected in [(-1.0, 1.0, 0.0), (0.5, 1.0, 0.5), (-1.0, -0.25, -0.25)]:
        problem = DistributionProblem.build(J, u, lower, upper)
        fresh = DistributionProblem.build(J, u, lower, upper)  # nothing cached yet
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            e = ExactBounded()(fresh)
            tau = bounded_fallback(problem)
            d = MinimumNorm()(problem)
        np.testing.assert_array_equal(e.tau_a, np.full(3, expected))
        np.testing.assert_array_equal(tau, np.full(3, expected))
        np.testing.assert_array_equal(d.tau_a, np.full(3, expected))
        assert d.status is DistributionStatus.INFEASIBLE


def test_finite_result_checks_every_field():
    """A result with finite torques but a non-finite gamma or residual is not kept."""
    rng = np.random.default_rng(SEED + 46)
    J = jacobian(rng, 3, 2)
    u = np.array([1.0, -1.0])
    problem = DistributionProblem.build(J, u, -10.0, 10.0)
    good = MinimumNorm()(problem)
    assert finite_result(problem, good) is good
    reference = qp_by_enumeration(J, u, -10.0 * np.ones(3), 10.0 * np.ones(3))
    for bad in (
        good._replace(gamma=np.array([np.nan])),
        good._replace(motion_residual=np.inf),
        good._replace(tau_a=np.array([np.nan, 0.0, 0.0]), method="qp", solver="osqp"),
    ):
        d = finite_result(problem, bad)
        assert isinstance(d, Distribution)
        assert d.status is DistributionStatus.SOLVER_FAILED
        assert (d.method, d.solver) == (bad.method, bad.solver)
        np.testing.assert_allclose(d.tau_a, reference, atol=1e-12)


def test_finite_result_scale_of_the_fallback_residual():
    """Large torques realising u to rounding stay SOLVER_FAILED (tolerance relative)."""
    rng = np.random.default_rng(SEED + 47)
    J = jacobian(rng, 3, 2)
    u = 1e6 * np.array([1.0, -1.0])
    problem = DistributionProblem.build(J, u, -1e7, 1e7)
    bad = MinimumNorm()(problem)._replace(gamma=np.array([np.nan]))
    d = finite_result(problem, bad)
    assert d.status is DistributionStatus.SOLVER_FAILED
    assert 0.0 < d.motion_residual <= 1e-6
    # the same torques judged against a unit scale would fail: the tolerance is relative
    assert d.motion_residual > 1e3 * 1e-12


def test_damped_distribution_near_the_largest_float_is_quiet():
    """u near the largest float: the solver's overflowing arithmetic raises no warning, the
    torques stay finite; a held actuator at 1e308 fails quietly to zero clipped; a residual
    that overflows names J_a or u with its value."""
    J = np.array([[1.0, 0.2], [0.3, 1.0], [0.5, 0.5]])
    inf = np.inf
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = damped_distribution(J, [1e308, -1e308], [-inf] * 3, [inf] * 3, 0.1)
        assert d.status is DistributionStatus.DAMPED
        assert np.isfinite(d.tau_a).all()
        held = damped_distribution(J, [1.0, 1.0], [1e308, -inf, -inf], [1e308, inf, inf], 0.1)
        assert held.status is DistributionStatus.SOLVER_FAILED
        assert held.tau_a.tolist() == [1e308, 0.0, 0.0]
        for J_a, u, lower, upper, name in (
            # J_a^T tau itself overflows
            (1e300 * J, [1.0, 1.0], [1e10, -inf, -inf], [1e10, inf, inf], "J_a"),
            # J_a^T tau finite, u of the opposite sign
            (np.diag([1e308, 1e308, 0.0])[:, :2], [-1e308, 0.0], [1.0] * 3, [1.0] * 3, "u"),
        ):
            with pytest.raises(InvalidInputError, match=f"overflows \\({name} too large") as info:
                damped_distribution(J_a, u, lower, upper, 0.1)
            err = info.value
            assert (err.name, err.expected, err.received) == (
                name,
                "a finite motion residual",
                inf,
            )


def damped_by_enumeration(J, u, lower, upper, mu):
    """argmin |J^T tau - u|^2 + mu^2 |tau|^2 over the box: every active set's least
    squares (numpy's lstsq on the free columns), the best one within the limits."""
    n_a = J.shape[0]
    A = np.vstack([J.T, mu * np.eye(n_a)])
    b = np.concatenate([u, np.zeros(n_a)])
    best, best_value = None, np.inf
    for active in itertools.product((-1, 0, 1), repeat=n_a):
        tau = np.where(np.array(active) < 0, lower, upper).astype(float)
        free = np.array(active) == 0
        if free.any():
            rest = b - A[:, ~free] @ tau[~free]
            tau[free] = np.linalg.lstsq(A[:, free], rest, rcond=None)[0]
        slack = 1e-12 * max(1.0, np.abs(tau).max())
        if np.all(tau >= lower - slack) and np.all(tau <= upper + slack):
            value = float(np.sum((A @ tau - b) ** 2))
            if value < best_value:
                best, best_value = tau, value
    return best


@pytest.mark.parametrize("scale", [1.0, 1e-10])
def test_damped_distribution_with_active_limits_is_exact(scale):
    """BVLS to 1e-14 ends on the exact active set: the minimiser to rounding, also for
    problems scaled to 1e-10 (the solvers' tolerances are absolute). Measured: 4.4e-16
    relative at both scales; scipy's TRF is off by 2.4 at 1e-10, BVLS stopped at tol 1 by
    3.0 at both scales."""
    rng = np.random.default_rng(SEED + 41)
    worst = 0.0
    for k in range(7):
        n_a, m = [(4, 2), (5, 2), (3, 1)][k % 3]
        J = jacobian(rng, n_a, m)
        u = 30.0 * scale * rng.normal(size=m)
        lower, upper = -scale * rng.uniform(0.5, 3, n_a), scale * rng.uniform(0.5, 3, n_a)
        mu = [0.1, 1e-3, 0.5][k % 3]
        d = damped_distribution(J, u, lower, upper, mu)
        reference = damped_by_enumeration(J, u, lower, upper, mu)
        worst = max(worst, float(np.abs(d.tau_a - reference).max()) / scale)
    assert worst <= 4e-14


def test_damped_distribution_nan_residual_is_quiet():
    """J_a^T tau sums +inf and -inf (NaN): no numpy warning, J_a is named, with the NaN."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidInputError, match="overflows \\(J_a too large") as info:
            damped_distribution(np.array([[1e300], [-1e300]]), [1.0], [1e10] * 2, [1e10] * 2, 0.1)
    err = info.value
    assert (err.name, err.expected) == ("J_a", "a finite motion residual")
    assert np.isnan(err.received)
