"""Exact closed-chain inverse dynamics, redistributed: forward dynamics gives the motion
back, the multipliers are Pinocchio's, a force target moves only the internal force."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import (
    DistributionStatus,
    InvalidInputError,
    PinocchioConstraintSolver,
    forward_dynamics,
    inverse_dynamics,
)

from conftest import reachable_states


def _accelerations(robot, rng):
    """Random independent accelerations whose torques stay well within the limits."""
    return 0.5 * rng.normal(size=robot.m)


@pytest.fixture
def states(robot, rng):
    return reachable_states(robot, rng, count=3)


def test_forward_dynamics_gives_the_accelerations_back(robot, states, rng):
    """On every bundled robot (both formats, and the vertical variant), at random states
    with non-zero velocities: forward dynamics of the torques is theta_ddot (1e-10;
    measured <= 2e-14 with the closed forms, 4e-12 with the QP, its equality tolerance),
    the multipliers equal forward_dynamics' and Pinocchio's constraintDynamics' (measured
    <= 2e-15 and 2e-14 relative)."""
    solver = PinocchioConstraintSolver(robot)
    distributions = ["min_norm", "qp"] + (["exact_bounded"] if robot.r <= 1 else [])
    for s in states:
        theta_ddot = _accelerations(robot, rng)
        for name in distributions:
            result = inverse_dynamics(s, theta_ddot, distribution=name)
            assert result.status == DistributionStatus.OK, name
            assert np.all(result.tau_a <= robot.torque_upper)
            assert np.all(result.tau_a >= robot.torque_lower)
            fd = forward_dynamics(s, result.tau_a)
            scale = max(1.0, np.abs(theta_ddot).max())
            assert np.abs(fd.theta_ddot - theta_ddot).max() < 1e-10 * scale, name
            assert np.array_equal(result.theta_ddot, theta_ddot)
            force_scale = max(1.0, np.abs(fd.multipliers).max())
            assert np.abs(result.multipliers - fd.multipliers).max() < 1e-12 * force_scale
            pd = solver(s.q, s.v, s.generalized_torque(result.tau_a))
            assert np.abs(pd.multipliers - result.multipliers).max() < 1e-12 * force_scale
            assert np.abs(pd.q_ddot - fd.q_ddot).max() < 1e-10 * scale
        # u is the reduced dynamics, velocity products included, and they matter here
        expected = s.M_bar @ theta_ddot + s.C_bar @ s.theta_dot + s.N_bar
        assert np.abs(result.u - expected).max() < 1e-13 * max(1.0, np.abs(expected).max())
        coriolis = s.C_bar @ s.theta_dot
        assert np.abs(coriolis).max() > 1e-4 * np.abs(expected).max()


def test_the_velocity_product_term_is_not_optional(seed_robot):
    """Along the paper's trajectory, dropping J^T M Jdot theta_dot (what a loop task on the
    open tree's dynamics does) changes u by tens of percent: the term is exercised."""
    traj = pcontrol.paper_trajectory()
    worst = 0.0
    q = seed_robot.home
    for t in np.linspace(0.0, 1.0, 21):
        ref = traj(t)
        s = seed_robot.reduced_state(ref.position, ref.velocity, guess=q)
        q = s.q
        u = inverse_dynamics(s, ref.acceleration).u
        no_drift = s.J.T @ (s.M @ (s.J @ ref.acceleration) + s.nonlinear_effects)
        worst = max(worst, float(np.abs(u - no_drift).max() / np.abs(u).max()))
    assert worst > 0.1


def test_a_force_target_moves_the_forces_not_the_motion(robot, states, rng):
    """With redundancy, an internal-force target changes lambda and gamma; forward dynamics
    of the new torques still gives theta_ddot, and the commandable part of lambda moves
    toward the target."""
    if robot.r == 0:
        pytest.skip("no redundancy: no internal force to command")
    for s in states:
        theta_ddot = _accelerations(robot, rng)
        free = inverse_dynamics(s, theta_ddot)
        basis = s.commandable_forces
        target = free.multipliers + basis @ rng.normal(size=robot.r)
        pushed = inverse_dynamics(s, theta_ddot, force=target, force_weight=1e3)
        assert pushed.status == DistributionStatus.OK
        assert np.abs(pushed.multipliers - free.multipliers).max() > 1e-2
        assert np.abs(pushed.gamma - free.gamma).max() > 1e-3
        fd = forward_dynamics(s, pushed.tau_a)
        assert np.abs(fd.theta_ddot - theta_ddot).max() < 1e-10 * max(1, np.abs(theta_ddot).max())
        assert np.abs(fd.multipliers - pushed.multipliers).max() < 1e-9 * max(
            1, np.abs(fd.multipliers).max()
        )
        before = np.linalg.norm(basis.T @ (free.multipliers - target))
        after = np.linalg.norm(basis.T @ (pushed.multipliers - target))
        assert after < 0.5 * before


def test_parameters_of_another_model(seed_robot, rng):
    """inverse dynamics of a parameter vector = that of the robot carrying it (regressor
    against CRBA + RNEA)."""
    wrong = pcontrol.perturb_parameters(seed_robot.model, relative_error=0.2, seed=3)
    other = seed_robot.with_parameters(wrong)
    for s in reachable_states(seed_robot, rng, count=3):
        theta_ddot = rng.normal(size=2)
        mine = inverse_dynamics(s, theta_ddot, parameters=wrong)
        theirs = inverse_dynamics(other.state(s.q, s.v), theta_ddot)
        assert np.abs(mine.u - theirs.u).max() < 1e-12
        assert np.abs(mine.tau_a - theirs.tau_a).max() < 1e-12
        assert np.abs(mine.multipliers - theirs.multipliers).max() < 1e-10
        same = inverse_dynamics(s, theta_ddot, parameters=seed_robot.parameters)
        assert np.abs(same.tau_a - inverse_dynamics(s, theta_ddot).tau_a).max() < 1e-12


def test_limits_are_respected_and_reported(seed_robot, rng):
    """Limits below what the motion needs: never violated, the status says so, and the
    returned motion and forces are those the torques produce."""
    tight = seed_robot.with_torque_limits(0.05)
    s = tight.reduced_state([1.1, 1.9], [0.5, -0.3])
    theta_ddot = np.array([20.0, -30.0])
    for name, status in (
        ("min_norm", DistributionStatus.SATURATED),
        ("exact_bounded", DistributionStatus.INFEASIBLE),
        ("qp", DistributionStatus.INFEASIBLE),
    ):
        result = inverse_dynamics(s, theta_ddot, distribution=name)
        assert result.status == status
        assert np.all(np.abs(result.tau_a) <= 0.05)
        fd = forward_dynamics(s, result.tau_a)
        assert np.abs(fd.theta_ddot - result.theta_ddot).max() < 1e-10
        assert np.abs(fd.multipliers - result.multipliers).max() < 1e-10
        assert np.abs(result.theta_ddot - theta_ddot).max() > 1.0


def test_a_distributor_object_and_invalid_inputs(seed_robot):
    s = seed_robot.reduced_state([1.0, 2.0], [0.1, 0.2])
    by_object = inverse_dynamics(s, [1.0, 0.0], distribution=pcontrol.ExactBounded())
    by_name = inverse_dynamics(s, [1.0, 0.0], distribution="exact_bounded")
    assert np.array_equal(by_object.tau_a, by_name.tau_a)
    # a weighted torque norm: other torques, the same motion
    weighted = inverse_dynamics(s, [1.0, 0.0], torque_weight=[1.0, 10.0, 1.0])
    assert np.abs(weighted.tau_a - by_name.tau_a).max() > 1e-4
    assert np.abs(forward_dynamics(s, weighted.tau_a).theta_ddot - [1.0, 0.0]).max() < 1e-12
    with pytest.raises(InvalidInputError):
        inverse_dynamics(s, [1.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError):
        inverse_dynamics(s, [1.0, 0.0], distribution="least_squares")
    with pytest.raises(InvalidInputError):
        inverse_dynamics(s, [1.0, 0.0], force=np.zeros(4), force_weight=-1.0)
    with pytest.raises(InvalidInputError):
        inverse_dynamics(s, [1.0, 0.0], force=np.zeros(3))
    with pytest.raises(InvalidInputError):
        inverse_dynamics(
            s,
            [1.0, 0.0],
            distribution=pcontrol.ExactBounded(),
            distribution_options={"solver": "osqp"},
        )
