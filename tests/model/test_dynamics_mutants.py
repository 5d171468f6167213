"""The dynamics' gaps that mutation testing found (docs/testing.md).

Forward dynamics' and Pinocchio's solver's refusals with their context, overflowing
torques, the solver's settings at their bounds, and the Baumgarte gains' effect: the
change of the constraint acceleration A (a_K - a_0) is -(Kp H + Kd A v) off the loops.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcontrol import forward_dynamics
from pcontrol.errors import InvalidInputError
from pcontrol.model.dynamics import PinocchioConstraintSolver, constraint_dynamics


@pytest.fixture(scope="module")
def state(seed):
    return seed.reduced_state([1.05, 1.95], [0.3, -0.2])


def test_forward_dynamics_needs_exactly_one_torque(state):
    for kwargs, received in (
        ({}, (False, False)),
        ({"tau_a": [0.0] * 3, "tau": [0.0] * 6}, (True, True)),
    ):
        with pytest.raises(InvalidInputError, match="exactly one of tau_a") as info:
            forward_dynamics(state, **kwargs)
        err = info.value
        assert (err.name, err.expected, err.received) == ("tau", "tau_a or tau", received)
    with pytest.raises(InvalidInputError) as info:
        forward_dynamics(state, tau=[0.0] * 5)
    assert info.value.name == "tau"
    with pytest.raises(InvalidInputError) as info:
        forward_dynamics("state", tau_a=[0.0] * 3)
    assert (info.value.name, info.value.expected) == ("state", "a pcontrol.State")


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_overflowing_torques_are_named(state, seed):
    with pytest.raises(InvalidInputError) as info:
        forward_dynamics(state, tau_a=[1e308, -1e308, 1e308])
    err = info.value
    assert err.name == "tau_a"
    assert err.expected == "inputs whose dynamics are finite"
    assert str(err).startswith("redundant_2dof: forward dynamics: ")
    assert "not finite: tau_a, tau too large for this model" in str(err)
    bad = [
        name
        for name in ("theta_ddot", "q_ddot", "multipliers", "constraint_force")
        if name in err.received
    ]
    assert bad
    assert str(err).startswith(f"redundant_2dof: forward dynamics: {', '.join(bad)} not finite")
    solver = PinocchioConstraintSolver(seed)
    with pytest.raises(InvalidInputError) as info:
        solver(state.q, state.v, np.full(seed.n, 1e308))
    err = info.value
    assert err.name == "tau"
    assert str(err).startswith("redundant_2dof: pin.constraintDynamics: ")
    assert set(err.received) <= {"q_ddot", "multipliers", "constraint_force", "raw_multipliers"}
    # each bad output shown by its (non-finite) values
    assert all(any(w in v for w in ("inf", "nan", "finite")) for v in err.received.values())


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"mu": 0.0}, "mu"),
        ({"mu": 1.5}, "mu"),
        ({"mu": "a"}, "mu"),
        ({"accuracy": 0.0}, "accuracy"),
        ({"accuracy": -1.0}, "accuracy"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": -3}, "max_iterations"),
        ({"max_iterations": 10_001}, "max_iterations"),
        ({"baumgarte": (1.0,)}, "baumgarte"),
        ({"baumgarte": (1e7, 1.0)}, "baumgarte"),
    ],
)
def test_solver_settings_out_of_range(seed, kwargs, name):
    with pytest.raises(InvalidInputError) as info:
        PinocchioConstraintSolver(seed, **kwargs)
    assert info.value.name == name
    if "baumgarte" in kwargs and kwargs["baumgarte"][0] > 1e6:
        assert "[1/s^2, 1/s]" in str(info.value)


def test_solver_settings_at_their_bounds_and_negative_gains(seed):
    for kwargs in (
        {"mu": 1.0},
        {"max_iterations": 1},
        {"max_iterations": 10_000},
        {"baumgarte": (0.0, 0.0)},
        {"baumgarte": (0.5, 0.25)},
    ):
        PinocchioConstraintSolver(seed, **kwargs)
    with pytest.raises(InvalidInputError) as info:
        PinocchioConstraintSolver("robot")
    assert (info.value.name, info.value.expected) == ("robot", "a pcontrol.Robot")
    with pytest.raises(InvalidInputError) as info:
        PinocchioConstraintSolver(seed, baumgarte=(10.0, -1.0))
    err = info.value
    assert (err.name, err.expected) == ("baumgarte", ">= 0")
    np.testing.assert_array_equal(err.received, [10.0, -1.0])
    assert str(err) == "baumgarte gains (Kp, Kd) must be >= 0, got [10. -1.]"


def test_baumgarte_gains_act_on_the_closure_errors(seed, state):
    rng = np.random.default_rng(0)
    q = state.q + 1e-3 * rng.normal(size=seed.nq)  # off the loops
    v = state.v + 1e-2 * rng.normal(size=seed.n)
    tau = rng.normal(size=seed.n)
    data = seed.model.createData()
    pin.computeJointJacobians(seed.model, data, q)
    pin.updateFramePlacements(seed.model, data)
    A, H = seed.kinematics.jacobian(data), seed.kinematics.residual(data)
    a0 = PinocchioConstraintSolver(seed)(q, v, tau).q_ddot
    for kp, kd in ((100.0, 0.0), (0.0, 20.0), (100.0, 20.0)):
        a = PinocchioConstraintSolver(seed, baumgarte=(kp, kd))(q, v, tau).q_ddot
        np.testing.assert_allclose(A @ (a - a0), -(kp * H + kd * A @ v), atol=1e-9)


def test_solver_inputs_and_the_one_call_function(seed, state):
    solver = PinocchioConstraintSolver(seed)
    for args, name, unit in (
        ((np.full(seed.nq, 1e7), state.v, np.zeros(seed.n)), "q", "[rad or m]"),
        ((state.q, np.full(seed.n, 1e7), np.zeros(seed.n)), "v", "[rad/s or m/s]"),
        ((state.q, np.zeros(3), np.zeros(seed.n)), "v", None),
        ((state.q, state.v, np.zeros(3)), "tau", None),
    ):
        with pytest.raises(InvalidInputError) as info:
            solver(*args)
        assert info.value.name == name
        if unit:
            assert unit in str(info.value)
    tau = np.linspace(-1.0, 1.0, seed.n)
    direct = solver(state.q, state.v, tau)
    once = constraint_dynamics(seed, state.q, state.v, tau, mu=1e-9)
    np.testing.assert_array_equal(once.q_ddot, direct.q_ddot)
    np.testing.assert_array_equal(once.multipliers, direct.multipliers)
    with pytest.raises(InvalidInputError, match="constraint_dynamics"):
        constraint_dynamics(seed, state.q, state.v, tau, gain=1.0)
