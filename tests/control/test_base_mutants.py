"""The controllers' shared machinery (HybridControllerBase): evaluate, its checks, the
overflow error and the repr.

Mutation testing (docs/testing.md). Oracles: ``evaluate`` against ``step`` (one Euler
step of the same law: x_next = x + T x_dot), texts and error attributes written out."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import AdaptiveHybridController, ComputedTorqueController, InvalidInputError
from pcontrol.trajectory import paper_trajectory


@pytest.fixture
def adaptive(seed_robot):
    robot = seed_robot.with_torque_limits(1e3)
    return AdaptiveHybridController(robot, paper_trajectory(), robot.parameters, jit=False)


def test_evaluate_is_the_step_without_its_euler_update(adaptive):
    ctrl = adaptive
    robot = ctrl.robot
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    force = np.array([1.0, -2.0, 0.5, 3.0])
    x0 = ctrl.internal_state
    x0[-robot.k :] = [0.01, -0.02, 0.03, 0.0]
    ctrl.internal_state = x0
    ev = ctrl.evaluate(0.02, s, force, x0.copy())
    assert np.array_equal(ctrl.internal_state, x0)  # no side effect
    out = ctrl.step(0.02, s.q, s.v, force)
    np.testing.assert_array_equal(ev.output.tau_a, out.tau_a)
    np.testing.assert_array_equal(ev.output.e_f, x0[-robot.k :])
    step = ctrl.internal_state - x0
    assert np.abs(step).max() > 1e-6  # the estimates and the filter moved
    np.testing.assert_allclose(ctrl.period * ev.x_dot, step, rtol=0, atol=1e-15)
    # at another internal state: its estimates are the ones used
    x1 = x0.copy()
    x1[: x1.size - robot.k] *= 1.5
    other = ctrl.evaluate(0.02, s, None, list(x1))
    np.testing.assert_array_equal(other.output.p_hat, x1[: x1.size - robot.k])
    assert np.abs(other.output.u - ev.output.u).max() > 1e-6
    # no force measured: the filter holds
    np.testing.assert_array_equal(other.x_dot[-robot.k :], np.zeros(robot.k))


def test_evaluate_refuses_what_is_not_its_input(adaptive, seed_robot):
    ctrl = adaptive
    robot = ctrl.robot
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    x = ctrl.internal_state
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(np.nan, s, None, x)
    assert info.value.name == "t"
    with pytest.raises(InvalidInputError, match="got tuple") as info:
        ctrl.evaluate(0.0, (s.q, s.v), None, x)
    assert (info.value.name, info.value.received) == ("state", "tuple")
    other = pcontrol.load_robot("five_bar")
    with pytest.raises(InvalidInputError, match="'redundant_2dof'") as info:
        ctrl.evaluate(0.0, other.state(other.home), None, x)
    assert info.value.name == "state"
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, np.zeros(3), x)
    assert info.value.name == "force"
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, [1e151, 0.0, 0.0, 0.0], x)
    assert info.value.name == "force"
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, None, x[:-1])
    assert info.value.name == "x"
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, None, np.full(x.size, 1e151))
    assert info.value.name == "x"
    # the same robot loaded twice is the same robot
    again = seed_robot.with_torque_limits(1e3)
    ctrl.evaluate(0.0, again.reduced_state([1.05, 1.95], [0.3, -0.2]), None, x)


def test_an_overflowing_derivative_is_refused_naming_the_measurement(adaptive):
    """A filter state of 1e150 gives e_f_dot = A_f e_f = -5e150 (a force measured at
    the desired value): beyond the bound, while u (Lambda2 = 0) and the adaptation stay
    finite: evaluate raises the overflow error."""
    ctrl = adaptive
    robot = ctrl.robot
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    x = ctrl.internal_state
    x[-robot.k :] = 1e150
    zero = np.zeros(robot.k)
    with pytest.raises(InvalidInputError, match="controller 'adaptive_hybrid': the control law"):
        ctrl.evaluate(0.0, s, zero, x)
    v_max = float(np.abs(s.v).max())
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, zero, x)
    assert (info.value.name, info.value.received) == ("v", v_max)
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, np.array([0.0, 0.0, -7e3, 0.0]), x)
    assert (info.value.name, info.value.received) == ("force", 7e3)


def test_the_repr_names_the_configuration(seed_robot):
    traj = paper_trajectory()
    adaptive = AdaptiveHybridController(
        seed_robot, traj, seed_robot.parameters, jit=False, period=0.002, adaptation=0.0
    )
    assert repr(adaptive) == (
        "AdaptiveHybridController(robot='redundant_2dof', name='adaptive_hybrid', "
        "period=0.002, distribution='min_norm', n_p=66, jit=False, geometry='box', "
        "adapting=False)"
    )
    physical = AdaptiveHybridController(
        seed_robot, traj, seed_robot.parameters, jit=False, parameter_geometry="physical"
    )
    assert repr(physical).endswith("geometry='physical', adapting=True)")
    ct = ComputedTorqueController(
        seed_robot, traj, seed_robot.parameters, jit=False, name="ct", distribution="qp"
    )
    assert repr(ct) == (
        "ComputedTorqueController(robot='redundant_2dof', name='ct', period=0.01, "
        "distribution='qp', n_p=66, jit=False)"
    )
