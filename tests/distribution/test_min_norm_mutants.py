"""The closed forms' gaps that mutation testing found (docs/testing.md).

Rounding-level violations relative to the problem's scale (min_norm, exact_bounded, r = 0
and r = 1, empty intervals at rounding), null vectors with zero entries, the distributors'
refusal of what is not a problem, paper_gamma's errors, and make_distributor's.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pcontrol.distribution import (
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    InPlaceOSQP,
    MinimumNorm,
    QuadraticProgram,
    least_motion_error,
    make_distributor,
    paper_gamma,
)
from pcontrol.errors import InvalidInputError

from distribution_cases import qp_by_enumeration

# J_a^T = [[1, 0, 0], [0, 1, 1]]: actuator 0 alone realises u_0, the null vector is
# (0, 1, -1) / sqrt(2): a zero entry, so actuator 0's torque is u_0 whatever gamma
J_ZERO = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])


@pytest.mark.parametrize(
    "distributor",
    [MinimumNorm(), ExactBounded(), QuadraticProgram("osqp"), InPlaceOSQP(), least_motion_error],
    ids=["min_norm", "exact_bounded", "qp", "in_place", "least_motion_error"],
)
def test_distributors_refuse_what_is_not_a_problem(distributor):
    with pytest.raises(InvalidInputError) as info:
        distributor(np.eye(3))
    err = info.value
    assert (err.name, err.expected) == ("problem", "a DistributionProblem")
    assert str(err).startswith("problem must be a DistributionProblem, got ndarray")


@pytest.mark.parametrize("side", ["lower", "upper"])
def test_a_zero_null_entry_at_a_limit_within_rounding(side):
    """tau_0 = u_0 is fixed; a limit 1e-10 past it at scale 1e3 is rounding (1e-9): OK."""
    u = np.array([1000.0, 3.0])
    for offset, feasible in [(1e-10, True), (1e-7, False)]:
        lower, upper = np.full(3, -2000.0), np.full(3, 2000.0)
        if side == "upper":
            upper[0] = u[0] - offset
        else:
            lower[0] = u[0] + offset
        p = DistributionProblem.build(J_ZERO, u, lower, upper)
        for distributor in (ExactBounded(), MinimumNorm()):
            d = distributor(p)
            assert np.all(d.tau_a >= lower)
            assert np.all(d.tau_a <= upper)
            if distributor.name == "min_norm":
                expected = DistributionStatus.OK if feasible else DistributionStatus.SATURATED
            else:
                expected = DistributionStatus.OK if feasible else DistributionStatus.INFEASIBLE
            assert d.status is expected, (distributor, offset)
            assert d.method == distributor.name
    # a limit just inside u_0 (by less than the tolerance) is feasible too, and exact
    lower, upper = np.full(3, -2000.0), np.full(3, 2000.0)
    lower[0], upper[0] = u[0] - 1e-10, u[0] + 1e-10
    d = ExactBounded()(DistributionProblem.build(J_ZERO, u, lower, upper))
    assert d.status is DistributionStatus.OK
    assert d.tau_a[0] == pytest.approx(u[0], abs=1e-12)


def test_a_zero_null_entry_does_not_limit_gamma():
    """The other actuators' limits alone bound gamma: the enumeration's solution."""
    u = np.array([0.5, 3.0])
    for lower, upper in [
        ([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]),
        ([-1.0, 1.8, -5.0], [1.0, 5.0, 5.0]),
        ([0.5, -5.0, 1.9], [0.5, 5.0, 5.0]),
    ]:
        lower, upper = np.array(lower), np.array(upper)
        p = DistributionProblem.build(J_ZERO, u, lower, upper)
        reference = qp_by_enumeration(J_ZERO, u, lower, upper)
        d = ExactBounded()(p)
        if reference is None:
            assert d.status is DistributionStatus.INFEASIBLE
        else:
            assert d.status is DistributionStatus.OK
            np.testing.assert_allclose(d.tau_a, reference, atol=1e-12)


def test_an_interval_empty_by_rounding_is_its_midpoint():
    """Limits that leave gamma an interval empty by 1e-10 at scale 1e3: one point, OK."""
    J = np.array([[1.0], [1.0]])  # r = 1, null vector (1, -1) / sqrt 2 (up to sign)
    u = np.array([1000.0])
    # tau = (500 + g, 500 - g) / ... : tau_0 + tau_1 = 1000; tau_0 <= 400, tau_1 <= 600 - 1e-10
    lower, upper = np.array([-1e4, -1e4]), np.array([400.0, 600.0 - 1e-10])
    p = DistributionProblem.build(J, u, lower, upper)
    d = ExactBounded()(p)
    assert d.status is DistributionStatus.OK
    np.testing.assert_allclose(d.tau_a, [400.0, 600.0], atol=2e-10)
    assert np.all(d.tau_a <= upper)
    # emptier than rounding: infeasible
    p = DistributionProblem.build(J, u, lower, np.array([400.0, 600.0 - 1e-6]))
    assert ExactBounded()(p).status is DistributionStatus.INFEASIBLE
    assert ExactBounded()(p).method == "exact_bounded"


def test_r0_violation_within_rounding_is_ok():
    """r = 0: the unique solution 1e-10 past a limit at scale 1e3 is OK (clipped)."""
    J = np.diag([1.0, 2.0])
    u = np.array([1000.0, 2.0])
    for violation, status in [(1e-10, DistributionStatus.OK), (1e-6, None)]:
        upper = np.array([1000.0 - violation, 10.0])
        p = DistributionProblem.build(J, u, -upper, upper)
        e = ExactBounded()(p)
        m = MinimumNorm()(p)
        if status is None:
            assert e.status is DistributionStatus.INFEASIBLE
            assert m.status is DistributionStatus.SATURATED
        else:
            assert e.status is m.status is status
        assert np.all(e.tau_a <= upper)
        assert np.all(m.tau_a <= upper)


def test_exact_bounded_refuses_r2_with_context():
    p = DistributionProblem.build(np.eye(4)[:, :2], [1.0, 2.0])
    with pytest.raises(InvalidInputError, match="r <= 1") as info:
        ExactBounded()(p)
    assert (info.value.name, info.value.expected, info.value.received) == ("r", "r <= 1", 2)


def test_paper_gamma_errors():
    with pytest.raises(InvalidInputError) as info:
        paper_gamma("abc", [1.0])
    assert info.value.name == "tau_1"
    with pytest.raises(InvalidInputError) as info:
        paper_gamma([1.0, 2.0], "ab")
    assert info.value.name == "tau_0"
    with pytest.raises(InvalidInputError, match="zero") as info:
        paper_gamma([1.0, 2.0], [0.0, 0.0])
    err = info.value
    assert (err.name, err.expected) == ("tau_0", "a nonzero null vector")
    np.testing.assert_array_equal(err.received, [0.0, 0.0])
    # a gamma that overflows: an error naming tau_1, and no warning on the way
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(InvalidInputError, match="overflows") as info:
            paper_gamma([1e308, 1e308, 1e308], [1.0, 1.0, 1.0])
    err = info.value
    assert str(err).startswith("paper_gamma: gamma overflows")
    assert (err.name, err.expected, err.received) == ("tau_1", "a finite gamma", -np.inf)


def test_make_distributor_context():
    long_name = "x" * 80
    with pytest.raises(InvalidInputError) as info:
        make_distributor(long_name)
    assert info.value.received == repr(long_name)[:60]
    with pytest.raises(InvalidInputError) as info:
        make_distributor(None)
    assert info.value.received == "None"
    with pytest.raises(InvalidInputError, match=r"make_distributor\('qp'\)") as info:
        make_distributor("qp", magic=1)
    with pytest.raises(InvalidInputError) as info:
        make_distributor("qp", in_place="yes")
    assert info.value.name == "in_place"
    for options in ({"solver": "quadprog"}, {"warm_start": False}):
        with pytest.raises(InvalidInputError, match="OSQP") as info:
            make_distributor("qp", in_place=True, **options)
        err = info.value
        assert (err.name, err.expected, err.received) == ("in_place", "solver='osqp'", options)
    assert isinstance(make_distributor("qp", in_place=True, solver="osqp"), InPlaceOSQP)
    with pytest.raises(InvalidInputError, match="no options") as info:
        make_distributor("exact_bounded", tolerance=1.0, solver="osqp")
    err = info.value
    assert (err.name, err.expected, err.received) == (
        "options",
        "no options",
        ["solver", "tolerance"],
    )


def test_paper_gamma_of_empty_vectors():
    """No entries: tau_0 has no nonzero entry, refused as a zero null vector."""
    with pytest.raises(InvalidInputError, match="zero") as info:
        paper_gamma([], [])
    assert (info.value.name, info.value.expected) == ("tau_0", "a nonzero null vector")
