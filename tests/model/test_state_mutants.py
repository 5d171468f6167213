"""State's gaps that mutation testing found (docs/testing.md).

The damped copy against the damped pseudo-inverse written with A_d's SVD (and its limit,
the exact J), the state's refusals with their names and units, the singularity
thresholds' refusals and messages, and the description's lookups naming the robot.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import ClosureTolerance, State
from pcontrol.errors import (
    InvalidInputError,
    SingularConfigurationError,
    SingularityWarning,
    UnknownNameError,
)
from pcontrol.model.singularity import SingularityThresholds


@pytest.fixture(scope="module")
def state(seed):
    return seed.reduced_state([1.05, 1.95], [0.3, -0.2])


def damped_inverse(A_d, mu):
    """V diag(s / (s^2 + mu^2)) U^T: the damped pseudo-inverse from the SVD."""
    U, s, Vt = np.linalg.svd(A_d)
    return Vt.T @ np.diag(s / (s**2 + mu**2)) @ U.T


@pytest.mark.parametrize("mu", [1e-9, 0.05, 0.7])
def test_the_damped_state(seed, state, mu):
    damped = state.damped(mu)
    A_d, A_i = state.A[:, seed.idx_d], state.A[:, seed.idx_i]
    inv = damped_inverse(A_d, mu)
    J = np.zeros((seed.n, seed.m))
    J[seed.idx_i] = np.eye(seed.m)
    J[seed.idx_d] = -inv @ A_i
    np.testing.assert_allclose(damped.J, J, atol=1e-12)
    # d/dt of -(A_d^T A_d + mu^2 I)^-1 A_d^T A_i along v (tests/model/test_damped.py checks
    # it against finite differences); the second term is zero without damping
    G = A_d.T @ A_d + mu**2 * np.eye(A_d.shape[1])
    J_dot = np.zeros_like(J)
    J_dot[seed.idx_d] = -inv @ (state.A_dot @ J) - np.linalg.solve(
        G, state.A_dot[:, seed.idx_d].T @ (state.A @ J)
    )
    np.testing.assert_allclose(damped.J_dot, J_dot, atol=1e-12)
    if mu < 1e-6:
        np.testing.assert_allclose(damped.J, state.J, atol=1e-9)
    # what depends on J follows the damped J; the rest is the state's
    np.testing.assert_allclose(damped.M_bar, J.T @ state.M @ J, atol=1e-12)
    np.testing.assert_array_equal(damped.q, state.q)
    np.testing.assert_array_equal(damped.M, state.M)
    assert isinstance(damped, State)
    assert damped is not state
    np.testing.assert_allclose(
        state.J[seed.idx_d], -np.linalg.solve(A_d, A_i), atol=1e-12
    )  # untouched


def test_damping_bounds(state):
    for bad in (0.0, -1.0, 2e6, "a"):
        with pytest.raises(InvalidInputError) as info:
            state.damped(bad)
        assert info.value.name == "damping"
    state.damped(0.5)
    state.damped(1e6)


def test_state_refusals(seed, state):
    with pytest.raises(InvalidInputError) as info:
        State("robot", state.q)
    assert (info.value.name, info.value.expected) == ("robot", "a pcontrol.Robot")
    for args, kwargs, name, unit in (
        ((np.full(seed.nq, 1e7),), {}, "q", "[rad or m]"),
        ((state.q, np.full(seed.n, 1e7)), {}, "v", "[rad/s or m/s]"),
        ((state.q,), {"data": "data"}, "data", None),
        ((state.q,), {"closure_tolerance": 3}, "closure_tolerance", None),
    ):
        with pytest.raises(InvalidInputError) as info:
            State(seed, *args, **kwargs)
        assert info.value.name == name
        if unit:
            assert unit in str(info.value)
    data = seed.model.createData()
    own = State(seed, state.q, state.v, data=data, closure_tolerance=ClosureTolerance.ignore())
    M = np.array(own.M)
    np.testing.assert_array_equal(np.triu(data.M), np.triu(M))
    with pytest.raises(InvalidInputError) as info:
        state.check_closure(3)
    assert (info.value.name, info.value.expected) == ("tolerance", "a ClosureTolerance")
    far = state.q + 0.2
    with pytest.raises(InvalidInputError, match=r"^redundant_2dof: the configuration"):
        State(seed, far)
    checked = State(seed, far, closure_tolerance=ClosureTolerance.ignore())
    assert checked.check_closure(ClosureTolerance.ignore()).residual > 1e-2


def test_argument_names_and_units(seed, state):
    for call, name, unit in (
        (lambda: state.J_dot_times([1.0]), "w", None),
        (lambda: state.regressor([1e7, 0.0], [0.0, 0.0]), "v_r", "[rad/s or m/s]"),
        (
            lambda: state.regressor_full(np.full(seed.n, 1e7), np.zeros(seed.n)),
            "w",
            "[rad/s or m/s]",
        ),
        (lambda: state.regressor_full(np.zeros(3), np.zeros(seed.n)), "w", None),
        (lambda: state.regressor_full(np.zeros(seed.n), np.zeros(3)), "a", None),
        (lambda: state.reduced_inertia(np.zeros(3)), "p", None),
    ):
        with pytest.raises(InvalidInputError) as info:
            call()
        assert info.value.name == name
        if unit:
            assert unit in str(info.value)


def test_singularity_thresholds():
    for kwargs, name in (
        ({"warn": 0.5}, "warn"),
        ({"error": "a"}, "error"),
        ({"warn": np.nan}, "warn"),
    ):
        with pytest.raises(InvalidInputError) as info:
            SingularityThresholds(**kwargs)
        assert info.value.name == name
    SingularityThresholds(warn=1.0, error=1.0)
    SingularityThresholds(warn=np.inf, error=np.inf)
    with pytest.raises(InvalidInputError) as info:
        SingularityThresholds(warn=10.0, error=5.0)
    err = info.value
    assert (err.name, err.expected, err.received) == (
        "thresholds",
        "1 <= warn <= error",
        (10.0, 5.0),
    )
    t = SingularityThresholds(warn=10.0, error=100.0)
    t.check("actuation", 10.0)  # at warn: quiet
    with pytest.warns(
        SingularityWarning, match="close to a task singularity: condition number 50 > 10"
    ):
        t.check("task", 50.0)
    with pytest.warns(SingularityWarning):
        t.check("task", 100.0)  # at error: a warning only
    for kind, words in (
        ("parametrisation", "A_d is singular"),
        ("actuation", "cannot produce every generalised force"),
    ):
        for condition in (150.0, np.inf):
            with pytest.raises(SingularConfigurationError, match=words) as info:
                t.check(kind, condition)
            err = info.value
            assert (err.kind, err.condition, err.threshold) == (kind, condition, 100.0)
            assert str(err).startswith(
                f"{kind} singularity: condition number {condition:.3g} exceeds 100"
            )
    for args, name in ((("task", "x"), "condition"), ((3, 10.0), "kind")):
        with pytest.raises(InvalidInputError) as info:
            t.check(*args)
        assert info.value.name == name


def test_lookups_name_the_robot(seed):
    for lookup in (seed.q_index, seed.v_index, seed.frame_id):
        with pytest.raises(UnknownNameError, match="in redundant_2dof"):
            lookup("nothing")


def test_a_singular_parametrisation_is_refused(seed, state, monkeypatch):
    """A_d exactly singular (a zero column): the state says which robot and why."""
    q = state.q.copy()

    def singular(*_args, **_kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(np.linalg, "inv", singular)
    monkeypatch.setattr(np.linalg, "solve", singular)
    monkeypatch.setattr(
        pin, "computeJointJacobiansTimeVariation", pin.computeJointJacobiansTimeVariation
    )
    with pytest.raises(SingularConfigurationError) as info:
        State(seed, q)
    err = info.value
    assert (err.kind, err.condition, err.threshold) == (
        "parametrisation",
        np.inf,
        seed.singularity.error,
    )
    assert str(err).startswith("redundant_2dof: A_d is exactly singular at this configuration")


def test_overflowing_results_name_the_state_and_the_quantity(seed):
    fast = seed.reduced_state([1.05, 1.95], [1e5, -1e5])
    n_p = 10 * (seed.model.nbodies - 1) + seed.n
    for call, what in (
        (lambda s: s.J_dot_times(np.full(seed.m, 1e308)), "Jdot w (w too large)"),
        (lambda s: s.reduced_torque(np.full(seed.n_a, 1e308)), "u = J_a^T tau_a (tau_a too large)"),
        (lambda s: s.multipliers(np.full(seed.n, 1e308)), "lambda (tau too large)"),
        (lambda s: s.reduced_inertia(np.full(n_p, 1e308)), "M_bar(p)"),
    ):
        with np.errstate(all="ignore"), pytest.raises(InvalidInputError) as info:
            call(fast)
        err = info.value
        assert (err.name, err.expected) == ("state", f"a finite {what}")
        assert "inf" in err.received or "nan" in err.received
        assert str(err).startswith(f"redundant_2dof: {what} is not finite at this state")


def test_the_repr_shows_the_state(state):
    text = repr(state)
    assert text.startswith("State('redundant_2dof', theta=[1.05, 1.95], theta_dot=[0.3, -0.2], ")
    residual = float(text.split("residual=")[1].rstrip(")"))
    assert residual == pytest.approx(np.abs(state.residual).max(), rel=0.05)
    assert residual < 1e-9


def test_an_overflowing_constraint_force_names_the_state():
    """lambda finite, A^T lambda not: the constraint force's own check names it.

    The constraint force is the oblique projector A^T (A M^-1 A^T)^-1 A M^-1 applied to
    tau; along the signs of its row of largest absolute sum it amplifies tau by that sum
    (8.3 for the Stewart platform, more than lambda's 3.9), and masses scaled by 100 keep
    the intermediate M^-1 A^T tau small: tau at 1.2 x (float max / that sum) overflows
    A^T lambda only."""
    base = pcontrol.load_robot("stewart")
    robot = base.with_parameters(100.0 * base.parameters)
    state = State(robot, robot.home)
    B = np.linalg.solve(state.M, state.A.T)
    projector = state.A.T @ np.linalg.solve(state.A @ B, B.T)
    row = projector[np.argmax(np.abs(projector).sum(axis=1))]
    tau = np.sign(row) * (np.finfo(float).max / np.abs(row).sum() * 1.2)
    what = "A^T lambda (tau too large)"
    with np.errstate(all="ignore"):
        assert np.isfinite(state.multipliers(tau)).all()
        with pytest.raises(InvalidInputError) as info:
            state.constraint_force(tau)
    err = info.value
    assert (err.name, err.expected) == ("state", f"a finite {what}")
    assert "not finite" in err.received
    assert str(err).startswith(f"stewart: {what} is not finite at this state (|q| <= 0.8")


def test_an_overflowing_regressor_names_the_state(seed, state):
    """The accelerations a and a_r are not bounded (only w and v_r are): near the largest
    double, the regressors overflow and say which one, at which state."""
    huge = 1.7e308
    for call, what in (
        (
            lambda: state.regressor_full(np.zeros(seed.n), np.full(seed.n, huge)),
            "the regressor Y(w, a) (a too large)",
        ),
        (
            lambda: state.regressor(np.zeros(seed.m), np.full(seed.m, huge)),
            "the regressor Y_bar(v_r, a_r) (a_r too large)",
        ),
    ):
        with np.errstate(all="ignore"), pytest.raises(InvalidInputError) as info:
            call()
        err = info.value
        assert (err.name, err.expected) == ("state", f"a finite {what}")
        assert "not finite" in err.received
        assert str(err).startswith(f"redundant_2dof: {what} is not finite at this state")
