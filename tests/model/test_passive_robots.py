"""Passive and under-actuated mechanisms (n_a < m, n_a = 0) are valid robots."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import PinocchioConstraintSolver, Robot, forward_dynamics


@pytest.fixture(scope="module")
def five_bar():
    return pcontrol.load_robot("five_bar")


def free(five_bar, actuated=(), **kw):
    """The five-bar with fewer actuators, gravity in its plane."""
    return Robot(
        five_bar.model,
        five_bar.closures,
        list(actuated),
        home=five_bar.home,
        gravity=[0.0, 9.81, 0.0],
        name="free_five_bar",
        **kw,
    )


@pytest.mark.parametrize("actuated", [(), ("theta1",)], ids=["passive", "one actuator"])
def test_fewer_actuators_than_dof_make_a_robot(five_bar, actuated, rng):
    robot = free(five_bar, actuated)
    assert (robot.n_a, robot.m, robot.r) == (len(actuated), 2, len(actuated) - 2)
    assert robot.S.shape == (4, len(actuated))
    assert robot.torque_lower.shape == (len(actuated),)
    assert len(robot.independent_joints) == 2  # chosen among all joints
    # kinematics: the same closed chain as the actuated robot's, at its coordinates
    same = free(five_bar, actuated, independent_joints=five_bar.independent_joints)
    theta = five_bar.home[five_bar.qidx_i] + rng.uniform(-0.1, 0.1, 2)
    a = same.reduced_state(theta, [0.3, -0.2])
    b = five_bar.reduced_state(theta, [0.3, -0.2])
    np.testing.assert_allclose(a.q, b.q, atol=1e-14)
    np.testing.assert_allclose(a.J, b.J, atol=1e-13)
    np.testing.assert_allclose(a.J_dot, b.J_dot, atol=1e-12)
    # what needs actuators says there are too few
    assert a.J_a.shape == (len(actuated), 2)
    assert a.actuation_null_space.shape == (len(actuated), 0)
    assert a.commandable_forces.shape == (2, 0)
    assert a.conditioning.actuation == np.inf
    assert np.isfinite(a.conditioning.parametrisation)


@pytest.mark.parametrize("actuated", [(), ("theta1",)], ids=["passive", "one actuator"])
def test_forward_dynamics_of_a_passive_robot_is_pinocchios(five_bar, actuated, rng):
    """Reduced-coordinate forward dynamics against pin.constraintDynamics (the oracle)."""
    robot = free(five_bar, actuated)
    solver = PinocchioConstraintSolver(robot)
    for _ in range(3):
        theta = robot.home[robot.qidx_i] + rng.uniform(-0.1, 0.1, 2)
        state = robot.reduced_state(theta, rng.normal(size=2))
        tau_a = rng.normal(size=robot.n_a)
        fd = forward_dynamics(state, tau_a)
        oracle = solver(state.q, state.v, robot.S @ tau_a)
        np.testing.assert_allclose(fd.q_ddot, oracle.q_ddot, atol=1e-9)
        np.testing.assert_allclose(fd.multipliers, oracle.multipliers, atol=1e-9)
        assert np.all(np.isfinite(fd.theta_ddot))
