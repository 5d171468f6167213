"""State.damped (the "damped" singularity policy): J against the damped least-squares
problem it solves, Jdot against finite differences of that J along closed motions."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import pcontrol

from conftest import (
    along_manifold,
    approach_boundary,
    assert_fd_close,
    central_difference,
    reachable_states,
)

OFF = pcontrol.ClosureTolerance.ignore()  # the finite-difference path leaves the manifold


def damped_least_squares(state, mu):
    """J_d = argmin |A_d X + A_i|^2 + mu^2 |X|^2, by least squares on the stacked system
    [A_d; mu I] X = [-A_i; 0] (not the normal equations the State solves)."""
    robot = state.robot
    A_d, A_i = state.A[:, robot.idx_d], state.A[:, robot.idx_i]
    k = A_d.shape[1]
    stacked = np.vstack([A_d, mu * np.eye(k)])
    rhs = np.vstack([-A_i, np.zeros((k, robot.m))])
    return np.linalg.lstsq(stacked, rhs, rcond=None)[0]


def test_damped_J_solves_the_damped_least_squares_problem(robot, rng):
    """J_i = I, J_d the damped least-squares solution (1e-12 relative)."""
    for s in reachable_states(robot, rng, count=2):
        mu = 0.3 * float(s.A_d_singular_values[-1])
        d = s.damped(mu)
        J_d = damped_least_squares(s, mu)
        scale = max(1.0, float(np.abs(J_d).max()))
        assert np.abs(d.J[robot.idx_d] - J_d).max() < 1e-12 * scale
        assert np.array_equal(d.J[robot.idx_i], np.eye(robot.m))
        assert np.abs(d.J_a - d.J[robot.idx_a]).max() == 0.0


def test_damped_J_dot_is_the_time_derivative_of_the_damped_J(robot, rng):
    """Jdot of the damped copy = d/dt of its J along closed motions (4th-order central
    differences, FD_TOL 1e-9; measured 7e-12 on the seed robot).

    mu = 0.3 sigma_min(A_d) makes A J = O(1) in the lost direction: the term
    -G^-1 Adot_d^T (A J) that the undamped formula -G^-1 A_d^T Adot J leaves out is then
    of the size of Jdot itself (checked), so the undamped formula, or a Jdot scaled by
    1.01, fails by far more than the tolerance.
    """
    for s in reachable_states(robot, rng, count=2):
        mu = 0.3 * float(s.A_d_singular_values[-1])
        path = along_manifold(s)
        fd = central_difference(lambda t, path=path, mu=mu: path(t).damped(mu).J)
        d = s.damped(mu)
        assert_fd_close(fd, d.J_dot)
        undamped_formula = -np.linalg.solve(
            s.A[:, robot.idx_d].T @ s.A[:, robot.idx_d] + mu**2 * np.eye(robot.k),
            s.A[:, robot.idx_d].T @ (s.A_dot @ d.J),
        )
        missing = np.abs(d.J_dot[robot.idx_d] - undamped_formula).max()
        assert missing > 1e-3 * max(1.0, float(np.abs(d.J_dot).max()))


def test_damped_J_dot_next_to_a_singularity(seed_robot):
    """At cond(A_d) = 2e7 (next to the workspace boundary), with the policy's damping
    sigma_max / warn: the damped J stays bounded (|J| <= 1 where the exact one is 4e6)
    and Jdot is still its derivative. The seed robot's closures are points, whose Adot is
    exact off the manifold too, so the path is q + t v for a v off the tangent space
    (the closed path through the fold is not smooth). Central differences with
    h = 1e-4 (2e-10 of |Jdot| = 6e3 measured; FD_TOL 1e-9)."""
    robot = seed_robot
    q, _ = approach_boundary(robot, np.array([0.0, -1.0]), 2.0)
    v = np.random.default_rng(3).normal(size=robot.n)
    s = robot.state(q, v, closure_tolerance=OFF)
    assert s.conditioning.parametrisation > 1e4 * robot.singularity.warn
    mu = float(s.A_d_singular_values[0]) / robot.singularity.warn
    d = s.damped(mu)
    assert np.abs(d.J).max() < 2.0 < np.abs(s.J).max()

    def J_at(t):
        return (
            robot.state(pin.integrate(robot.model, q, t * v), v, closure_tolerance=OFF).damped(mu).J
        )

    assert_fd_close(central_difference(J_at, h=1e-4), d.J_dot)
