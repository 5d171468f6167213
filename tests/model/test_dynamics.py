"""Reduced forward dynamics against Pinocchio's constraintDynamics and a direct KKT solve."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError, PinocchioConstraintSolver, forward_dynamics

from conftest import reachable_states


@pytest.fixture
def states(robot, rng):
    return reachable_states(robot, rng, count=5)


def kkt_solve(s, tau):
    """[M -A^T; A 0] [qdd; lambda] = [tau - C v - N; -Adot v], solved densely."""
    n, k = s.robot.n, s.robot.k
    K = np.block([[s.M, -s.A.T], [s.A, np.zeros((k, k))]])
    rhs = np.concatenate([tau - s.nonlinear_effects, -s.drift])
    sol = np.linalg.solve(K, rhs)
    return sol[:n], sol[n:]


def test_forward_dynamics_matches_pinocchio_and_kkt(robot, states, rng):
    """Accelerations and multipliers: pin.constraintDynamics (1e-8) and KKT (1e-10)."""
    solver = PinocchioConstraintSolver(robot)
    for s in states:
        limit = np.maximum(np.abs(robot.torque_upper), 1.0)
        tau_a = rng.uniform(-1, 1, robot.n_a) * limit
        fd = forward_dynamics(s, tau_a)
        tau = s.generalized_torque(tau_a)
        pd = solver(s.q, s.v, tau)
        assert np.abs(fd.q_ddot - pd.q_ddot).max() < 1e-8
        assert np.abs(fd.multipliers - pd.multipliers).max() < 1e-8
        assert np.abs(fd.constraint_force - pd.constraint_force).max() < 1e-8
        qdd, lam = kkt_solve(s, tau)
        assert np.abs(fd.q_ddot - qdd).max() < 1e-10
        assert np.abs(fd.multipliers - lam).max() < 1e-10
        # the acceleration keeps the loop closed: A qdd + Adot v = 0
        assert np.abs(s.A @ fd.q_ddot + s.drift).max() < 1e-10
        assert np.abs(fd.theta_ddot - fd.q_ddot[robot.idx_i]).max() < 1e-14


def test_multipliers_formula_11(robot, states, rng):
    """lambda by the paper's (11) equals the one recovered from the reduced solve."""
    for s in states:
        tau = rng.normal(size=robot.n)  # torques on every joint, passive ones included
        fd = forward_dynamics(s, tau=tau)
        assert np.abs(s.multipliers(tau) - fd.multipliers).max() < 1e-10
        assert np.abs(s.constraint_force(tau) - fd.constraint_force).max() < 1e-10


def test_projected_equations_15_16(robot, states, rng):
    """(15): P (M qdd + C v + N) = P tau; (16): (I-P)(...) = (I-P) tau + A^T lambda."""
    for s in states:
        tau_a = rng.normal(size=robot.n_a)
        tau = s.generalized_torque(tau_a)
        fd = forward_dynamics(s, tau_a)
        lhs = s.M @ fd.q_ddot + s.nonlinear_effects
        P, Q = s.P_omega, s.P_omega_complement
        assert np.abs(P @ lhs - P @ tau).max() < 1e-10
        assert np.abs(Q @ lhs - (Q @ tau + s.A.T @ fd.multipliers)).max() < 1e-10
        # the paper's remark: P tau = M J Mbar^-1 u with u = J_a^T tau_a
        u = s.reduced_torque(tau_a)
        assert np.abs(u - s.J.T @ tau).max() < 1e-14
        assert np.abs(P @ tau - s.M @ s.J @ np.linalg.solve(s.M_bar, u)).max() < 1e-10
        # reduced dynamics (Lemma 2): Mbar thdd + Cbar thd + Nbar = u
        reduced = s.M_bar @ fd.theta_ddot + s.C_bar @ s.theta_dot + s.N_bar
        assert np.abs(reduced - u).max() < 1e-10


def test_internal_torques_change_forces_not_motion(robot, states):
    """tau_a in null(J_a^T) moves no joint: same acceleration, only lambda changes."""
    if robot.r == 0:
        pytest.skip("no redundancy")
    for s in states:
        null = np.linalg.svd(s.J_a.T)[2][robot.m :].T  # (n_a, r)
        base = forward_dynamics(s, np.zeros(robot.n_a))
        squeeze = forward_dynamics(s, null @ np.ones(robot.r))
        assert np.abs(base.q_ddot - squeeze.q_ddot).max() < 1e-12
        assert np.abs(base.multipliers - squeeze.multipliers).max() > 1e-3
        # and the constraint force changed by exactly -S N_a gamma
        delta = squeeze.constraint_force - base.constraint_force
        assert np.abs(delta + robot.S @ null @ np.ones(robot.r)).max() < 1e-12


def test_forward_dynamics_needs_one_torque(seed_robot):
    s = seed_robot.state(seed_robot.home)
    with pytest.raises(InvalidInputError, match="exactly one"):
        forward_dynamics(s)
    with pytest.raises(InvalidInputError, match="tau_a must have shape"):
        forward_dynamics(s, np.zeros(2))
