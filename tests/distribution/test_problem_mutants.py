"""The redistribution problem's gaps that mutation testing found (docs/testing.md).

The trusted construction against the validated one, the plain 2-norm shortcut exactly, the
force term given as a vector, a given SVD, the objective against the tests' own formula,
the reprs, and the context (name, expected, received) of every error.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pcontrol.distribution.problem as problem_module
from pcontrol.distribution import (
    DistributionProblem,
    ExactBounded,
    MinimumNorm,
    QuadraticProgram,
)
from pcontrol.errors import InvalidInputError
from pcontrol.validation import brief

from distribution_cases import SEED, jacobian, kkt_equality, objective, weights

J3 = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
RANK_1 = [[1.0, 2.0], [2.0, 4.0], [3.0, 6.0]]

# (changes, name, expected, received, words of the message)
CONTEXT = {
    "J_a 1-D": ({"J_a": [1.0, 2.0, 3.0]}, "J_a", "(n_a, m) with n_a >= m >= 1", (3,), "n_a >= m"),
    "J_a scalar": ({"J_a": 2.0}, "J_a", "(n_a, m) with n_a >= m >= 1", (), "n_a >= m"),
    "lower > upper": (
        {"lower": [0.0, 1.0, 0.0], "upper": [0.0, 0.0, 1.0]},
        "lower",
        "lower <= upper",
        None,
        "actuators [1] ",
    ),
    "g without G": ({"g": [1.0]}, "g", "None when G is None", (1,), "without G"),
    "G wrong shape": ({"G": np.ones((2, 2))}, "G", ("p", 3), (2, 2), "(p, 3)"),
    "G text": ({"G": "abc"}, "G", None, None, "G"),
    "G short row": ({"G": [1.0, 2.0]}, "G", ("p", 3), (2,), "(p, 3)"),
    "rank deficient": ({"J_a": RANK_1}, "J_a", "rank 2", 1, "full column rank"),
    "lower = +inf": (
        {"lower": [0.0, np.inf, 0.0]},
        "lower",
        "finite values or -inf",
        None,
        "actuators [1] ",
    ),
    "upper = -inf": ({"upper": -np.inf}, "upper", "finite values or inf", None, "[0, 1, 2]"),
    "scalar lower text": ({"lower": "a"}, "lower", None, None, "lower"),
    "trusted not a flag": ({"trusted": "yes"}, "trusted", None, None, "trusted"),
    "motion_weight shape": ({"motion_weight": np.eye(3)}, "motion_weight", None, None, "shape"),
    "svd not a tuple": ({"svd": [1, 2, 3]}, "svd", ((3, 3), (2,), (2, 2)), "list", "(U, S, V^T)"),
    "svd of 2": ({"svd": (np.eye(3), np.ones(2))}, "svd", ((3, 3), (2,), (2, 2)), "tuple", "svd"),
    "svd shapes": (
        {"svd": (np.eye(2), np.ones(2), np.eye(2))},
        "svd",
        ((3, 3), (2,), (2, 2)),
        ((2, 2), (2,), (2, 2)),
        "shapes",
    ),
    "svd ragged": ({"svd": (np.eye(3), np.ones((2, 1)), np.eye(2))}, "svd", None, None, "svd"),
}


@pytest.mark.parametrize("case", list(CONTEXT), ids=list(CONTEXT))
def test_errors_carry_their_context(case):
    changes, name, expected, received, words = CONTEXT[case]
    kwargs = {"J_a": J3, "u": [1.0, 2.0], **changes}
    with pytest.raises(InvalidInputError) as info:
        DistributionProblem.build(**kwargs)
    err = info.value
    assert err.name == name
    assert words in str(err)
    assert str(err).startswith(("redistribution", name))
    if expected is not None:
        assert err.expected == expected
    if received is not None:
        assert err.received == received
    assert err.received is not None


def test_limit_errors_receive_the_limits():
    lower, upper = [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
    with pytest.raises(InvalidInputError) as info:
        DistributionProblem.build(J3, [1.0, 2.0], lower, upper)
    np.testing.assert_array_equal(info.value.received[0], lower)
    np.testing.assert_array_equal(info.value.received[1], upper)
    with pytest.raises(InvalidInputError) as info:
        DistributionProblem.build(J3, [1.0, 2.0], [0.0, np.inf, 0.0])
    np.testing.assert_array_equal(info.value.received, [0.0, np.inf, 0.0])


def test_scalar_and_infinite_limits():
    """A scalar limit may be infinite; infinite limits are no limits."""
    p = DistributionProblem.build(J3, [1.0, 2.0], -np.inf, 5.0)
    np.testing.assert_array_equal(p.lower, [-np.inf] * 3)
    assert p.has_limits
    for lower, upper in [([-np.inf] * 3, None), (None, [np.inf] * 3), (-np.inf, np.inf)]:
        p = DistributionProblem.build(J3, [1.0, 2.0], lower, upper)
        assert not p.has_limits
        assert "no limits" in repr(p)
    p = DistributionProblem.build(J3, [1.0, 2.0], None, [np.inf, 3.0, np.inf])
    assert p.has_limits


@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
@pytest.mark.parametrize(("n_a", "m"), [(3, 2), (4, 2), (3, 3)])
def test_trusted_is_the_validated_problem(kind, n_a, m):
    """build(trusted=True) with float arrays = the validated build, derived values too."""
    rng = np.random.default_rng(SEED + 50 + n_a)
    J = jacobian(rng, n_a, m)
    u = 3.0 * rng.normal(size=m)
    W, G, g = weights(rng, n_a, kind)
    tau = kkt_equality(J, u, W, G, g)
    L = np.diag(rng.uniform(1.0, 2.0, m))
    for lower, upper in [(None, None), (tau - 0.1, None), (None, tau + 0.1), (tau - 1, tau + 1)]:
        args = (J, u, lower, upper, W, G, g)
        checked = DistributionProblem.build(*args, motion_weight=L)
        trusted = DistributionProblem.build(*args, trusted=True, motion_weight=L)
        for field in ("J_a", "u", "lower", "upper", "W", "G", "g", "motion_weight"):
            np.testing.assert_array_equal(getattr(trusted, field), getattr(checked, field))
        for field in ("particular", "null_space", "hessian", "gradient", "optimal_gamma"):
            np.testing.assert_allclose(
                getattr(trusted, field), getattr(checked, field), atol=1e-13, err_msg=field
            )
        assert trusted.has_limits == checked.has_limits
        assert trusted._plain == checked._plain == (kind == "plain")
        assert trusted.scale == checked.scale
        for method in (MinimumNorm(), ExactBounded(), QuadraticProgram("osqp")):
            if method.name == "exact_bounded" and n_a - m > 1:
                continue
            a, b = method(trusted), method(checked)
            assert a.status is b.status
            np.testing.assert_allclose(a.tau_a, b.tau_a, atol=1e-12 * checked.scale)
    # the given SVD is used, its rank checked
    svd = np.linalg.svd(J, full_matrices=True)
    trusted = DistributionProblem.build(J, u, trusted=True, svd=svd)
    np.testing.assert_allclose(trusted.particular, np.linalg.pinv(J.T) @ u, atol=1e-13)
    with pytest.raises(InvalidInputError, match="full column rank") as info:
        DistributionProblem.build(J, u, trusted=True, svd=(svd[0], np.r_[svd[1][:-1], 0.0], svd[2]))
    assert info.value.received == m - 1
    with pytest.raises(InvalidInputError, match="full column rank"):
        DistributionProblem.build(np.array(RANK_1), np.ones(2), trusted=True)


def test_trusted_shares_one_read_only_empty_term(monkeypatch):
    """Without G the trusted problems share one empty, read-only term per size."""
    monkeypatch.setattr(problem_module, "_NO_TERM", {})  # as in a new process
    a = DistributionProblem.build(J3, np.ones(2), trusted=True)
    b = DistributionProblem.build(2.0 * J3, np.ones(2), trusted=True)
    assert a.G is b.G
    assert a.g is b.g
    assert a.G.shape == (0, 3)
    assert a.g.shape == (0,)
    for arr in (a.G, a.g):
        with pytest.raises(ValueError, match="read-only"):
            arr[...] = 1.0
    np.testing.assert_array_equal(a.lower, [-np.inf] * 3)
    np.testing.assert_array_equal(a.upper, [np.inf] * 3)
    np.testing.assert_array_equal(a.W, np.eye(3))


def test_the_plain_norm_is_exactly_the_shortcut():
    """W = I (given or not) without G: gamma* and the reduced Hessian exactly 0 and I."""
    rng = np.random.default_rng(SEED + 51)
    J = jacobian(rng, 5, 2)
    u = rng.normal(size=2)
    for W in (None, np.eye(5), 1.0, np.ones(5)):
        for trusted in (False, True):
            if trusted and W is not None:  # trusted: plain when W and G are not given
                continue
            p = DistributionProblem.build(J, u, W=W, trusted=trusted)
            assert p._plain
            np.testing.assert_array_equal(p.optimal_gamma, np.zeros(3))
            np.testing.assert_array_equal(p.reduced_hessian, np.eye(3))
    # W = I with a force term, or a weight W without: not plain, and right
    W, G, g = weights(rng, 5, "internal")
    for W_, G_, g_ in [(None, G, g), (np.eye(5), G, None), (W, None, None)]:
        for trusted in (False, True):
            g_arg = np.zeros(G_.shape[0]) if (trusted and G_ is not None and g_ is None) else g_
            p = DistributionProblem.build(J, u, W=W_, G=G_, g=g_arg, trusted=trusted)
            assert not p._plain
            tau = MinimumNorm()(p).tau_a
            target = None if G_ is None else (np.zeros(G_.shape[0]) if g_ is None else g_)
            reference = kkt_equality(J, u, W_, G_, target)
            np.testing.assert_allclose(tau, reference, atol=1e-11)


def test_a_force_term_row_and_its_default_target():
    """G given as one row (n_a,) is (1, n_a); g defaults to zero."""
    rng = np.random.default_rng(SEED + 52)
    J = jacobian(rng, 3, 2)
    u = rng.normal(size=2)
    row = np.array([1.0, -2.0, 0.5])
    p = DistributionProblem.build(J, u, G=row)
    assert p.G.shape == (1, 3)
    np.testing.assert_array_equal(p.g, [0.0])
    np.testing.assert_allclose(p.hessian, np.eye(3) + np.outer(row, row), atol=1e-15)
    np.testing.assert_array_equal(p.gradient, np.zeros(3))
    q = DistributionProblem.build(J, u, G=row, g=[2.0])
    np.testing.assert_allclose(q.gradient, -2.0 * row, atol=1e-15)
    np.testing.assert_allclose(
        MinimumNorm()(q).tau_a, kkt_equality(J, u, None, row[None, :], np.array([2.0])), atol=1e-12
    )
    # two rows as a matrix are two rows
    assert DistributionProblem.build(J, u, G=np.vstack([row, row])).G.shape == (2, 3)


def test_a_given_svd_is_used_not_recomputed():
    """build(svd=...) takes the given factors (checked for shapes only)."""
    J = np.array([[2.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    u = np.array([2.0, 1.0])
    svd = np.linalg.svd(J, full_matrices=True)
    p = DistributionProblem.build(J, u, svd=svd)
    np.testing.assert_allclose(p.particular, [1.0, 1.0, 0.0], atol=1e-15)
    doubled = (svd[0], 2.0 * svd[1], svd[2])  # not J's: the result shows it was used
    q = DistributionProblem.build(J, u, svd=doubled)
    np.testing.assert_allclose(q.particular, [0.5, 0.5, 0.0], atol=1e-15)
    listed = DistributionProblem.build(J, u, svd=tuple(a.tolist() for a in svd))
    np.testing.assert_allclose(listed.particular, [1.0, 1.0, 0.0], atol=1e-15)


def test_motion_weight_is_kept():
    L = np.array([[2.0, 0.0], [1.0, 3.0]])
    p = DistributionProblem.build(J3, [1.0, 2.0], motion_weight=L.tolist())
    assert isinstance(p.motion_weight, np.ndarray)
    np.testing.assert_array_equal(p.motion_weight, L)

    def weight():
        return L

    assert DistributionProblem.build(J3, [1.0, 2.0], motion_weight=weight).motion_weight is weight
    assert DistributionProblem.build(J3, [1.0, 2.0]).motion_weight is None


@pytest.mark.parametrize("kind", ["plain", "weighted", "internal"])
def test_objective_is_the_tests_formula(kind):
    rng = np.random.default_rng(SEED + 53)
    J = jacobian(rng, 4, 2)
    W, G, g = weights(rng, 4, kind)
    p = DistributionProblem.build(J, rng.normal(size=2), W=W, G=G, g=g)
    for _ in range(3):
        tau = rng.normal(size=4)
        assert p.objective(tau) == pytest.approx(objective(tau, W, G, g), rel=1e-14)
        assert p.objective(list(tau)) == pytest.approx(objective(tau, W, G, g), rel=1e-14)
    with pytest.raises(InvalidInputError) as info:
        p.objective(np.ones(3))
    assert info.value.name == "tau"


def test_reprs():
    p = DistributionProblem.build(J3, [1.0, 2.0])
    assert repr(p) == "DistributionProblem(n_a=3, m=2, r=1, u=[1, 2], no limits, W=I)"
    q = DistributionProblem.build(
        J3, [1.0, 2.0], [-1.0, -2.0, -3.0], [4.0, 5.0, 6.0], W=[1.0, 2.0, 3.0], G=np.ones((1, 3))
    )
    text = repr(q)
    assert "lower=[-1, -2, -3], upper=[4, 5, 6]" in text
    assert f"W={brief(q.W)}" in text
    assert "W=I" not in text
    assert text.endswith(", G (1, 3))")
    assert "G (" not in repr(p)
    d = MinimumNorm()(p)
    text = repr(d)
    assert text.startswith("Distribution(status='ok', method='min_norm', tau_a=[")
    assert "solver" not in text
    assert f"gamma=[{d.gamma[0]:.4g}]" in text
    e = QuadraticProgram("osqp")(p)
    assert "method='qp', solver='osqp', tau_a=" in repr(e)


def test_an_overflowing_objective_is_refused_quietly():
    """Squares that overflow (in W's term, or G tau = inf - inf in the force term) give an
    error naming tau with its value, and no warning on the way."""
    J = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    for W, G, tau in (
        ([1.0, 2.0, 3.0], [[1.0, 0.0, 0.0]], [1e200, 0.0, 0.0]),
        ([1e-300] * 3, [[1e200, 1e200, 0.0]], [1e200, -1e200, 0.0]),
    ):
        p = DistributionProblem.build(J, [0.1, 0.2], W=W, G=G, g=[1.0])
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            with pytest.raises(InvalidInputError) as info:
                p.objective(tau)
        err = info.value
        assert str(err) == (
            f"the objective overflows at tau = {brief(tau)} (its squares are not finite)"
        )
        assert (err.name, err.expected, err.received) == (
            "tau",
            "torques whose objective is finite",
            brief(tau),
        )
