"""The Controller protocol: what the simulator needs, exported types only, nothing private."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

import pcontrol
from pcontrol import (
    ContinuousController,
    ControlEvaluation,
    Controller,
    ControlOutput,
    InvalidInputError,
    Simulator,
)


class PD:
    """A PD with gravity compensation of its own (no attribute of pcontrol's controllers)."""

    __slots__ = ("K_d", "K_p", "_period", "_robot", "target")

    def __init__(self, robot, target, K_p=30.0, K_d=1.5):
        self._robot, self._period = robot, 0.01
        self.target, self.K_p, self.K_d = np.asarray(target, dtype=float), K_p, K_d

    @property
    def robot(self):
        return self._robot

    @property
    def period(self):
        return self._period

    def reset(self):
        pass

    def _torques(self, state):
        u = state.N_bar - self.K_p * (state.theta - self.target) - self.K_d * state.theta_dot
        robot = self._robot
        problem = pcontrol.DistributionProblem.build(
            state.J_a, u, robot.torque_lower, robot.torque_upper
        )
        return ControlOutput(pcontrol.MinimumNorm()(problem).tau_a, u=u)

    def step(self, t, q, v, force=None):
        return self._torques(self._robot.state(q, v))


class ContinuousPD(PD):
    """The same law, continuous, with an internal state: the integral of the error."""

    __slots__ = ("_x",)

    def __init__(self, robot, target):
        super().__init__(robot, target)
        self._x = np.zeros(robot.m)

    @property
    def internal_state(self):
        return self._x.copy()

    @internal_state.setter
    def internal_state(self, x):
        self._x = np.asarray(x, dtype=float).copy()

    def evaluate(self, t, state, force, x):
        out = self._torques(state)
        return ControlEvaluation(out, state.theta - self.target)

    def project(self, x):
        return x


def test_pcontrols_controllers_implement_both_protocols(seed_robot):
    traj, p = pcontrol.paper_trajectory(), seed_robot.parameters
    for ctrl in (
        pcontrol.AdaptiveHybridController(seed_robot, traj, p),
        pcontrol.ComputedTorqueController(seed_robot, traj, p),
        pcontrol.OpenLoop(seed_robot),
    ):
        assert isinstance(ctrl, Controller)
        assert isinstance(ctrl, ContinuousController)
    assert isinstance(PD(seed_robot, [1.0, 2.0]), Controller)
    assert not isinstance(PD(seed_robot, [1.0, 2.0]), ContinuousController)


def test_a_controller_of_ones_own_runs_without_a_trajectory(seed_robot):
    """No reference: the start is theta0 (required), the desired columns are NaN; the
    result is named after the class; the simulator reads nothing else of it."""
    robot = pcontrol.load_robot("redundant_2dof", variant="vertical")
    target = robot.home[robot.qidx_i]
    with pytest.raises(InvalidInputError, match="theta0") as info:
        Simulator(robot, PD(robot, target)).run(0.1)
    assert info.value.name == "theta0"
    res = Simulator(robot, PD(robot, target)).run(1.0, theta0=target + 0.05)
    assert res.controller == "PD"
    assert res.termination.completed
    assert np.all(np.isnan(res.theta_des))
    assert res.metrics()["rms_error_rad"] is None
    assert np.abs(res.theta[-1] - target).max() < 1e-4
    assert res.p_hat.shape == (res.t.size, 0)
    np.testing.assert_allclose(res.u[0], robot.state(res.q[0]).J_a.T @ res.tau_a[0], atol=1e-12)


@pytest.mark.parametrize("jit", [True, False])
def test_a_continuous_controller_of_ones_own(seed_robot, jit):
    """Continuous mode integrates its internal state (here the error's integral) with the
    plant: after the run it is the integral of the logged error (trapezoid, h^2)."""
    robot = pcontrol.load_robot("redundant_2dof", variant="vertical")
    target = robot.home[robot.qidx_i]
    ctrl = ContinuousPD(robot, target)
    res = Simulator(robot, ctrl, plant_step=1e-3, continuous=True, jit=jit).run(
        0.5, theta0=target + 0.05
    )
    assert res.termination.completed
    integral = scipy.integrate.trapezoid(res.theta - target, res.t, axis=0)
    np.testing.assert_allclose(ctrl.internal_state, integral, atol=1e-6)
    with pytest.raises(InvalidInputError, match="ContinuousController"):
        Simulator(robot, PD(robot, target), continuous=True)


def test_what_is_not_a_controller_is_refused(seed_robot):
    class NoStep:
        robot, period = seed_robot, 0.01

        def reset(self):
            pass

    with pytest.raises(InvalidInputError, match=r"step\(t, q, v, force\)") as info:
        Simulator(seed_robot, NoStep())
    assert info.value.name == "controller"
    other = pcontrol.load_robot("five_bar")
    with pytest.raises(InvalidInputError, match="same kinematics"):
        Simulator(seed_robot, PD(other, [0.0, 0.0]))
