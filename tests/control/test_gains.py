r"""Each force-related gain of the hybrid law, alone, with its sign and scale: the filter
A_f and its input P_c(lambda - lambda_d), the weight rho, K_f, and Lambda2's coupling
into the motion (docs/formulation.md, sections 5 and 6). The seed robot; the closed-loop
behaviour on every redundant robot is in test_force_law_tracking.py.

The oracles are independent of the controller's formulas: the commandable directions and
dlambda/dgamma from forward dynamics on scipy's null-space basis, the minimum-norm torques
by numpy's least squares, the reduced dynamics from Pinocchio's M, C, N.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import pcontrol
from pcontrol import forward_dynamics
from pcontrol.control import DEFAULT_FORCE_WEIGHT, AdaptiveHybridController, ForceLaw
from pcontrol.simulation import Simulator
from pcontrol.trajectory import ReferenceSample

from conftest import reachable_states

pytestmark = pytest.mark.usefixtures("step_path")  # the fused and the numpy paths

T = 0.01  # the controllers' default period [s]


class Fixed:
    """A constant reference sample (single-step checks)."""

    def __init__(self, position, velocity, acceleration):
        self.size = len(position)
        self.sample = ReferenceSample(
            *(np.asarray(x, dtype=float) for x in (position, velocity, acceleration))
        )

    def __call__(self, t):
        return self.sample


@pytest.fixture(scope="module")
def robot():
    return pcontrol.load_robot("redundant_2dof").with_torque_limits(100.0)


def force_oracle(state, acc):
    """At a state whose reference is itself (r = 0) with acceleration acc: the
    minimum-norm torques' forces lambda_0, dlambda/dgamma D (k, r), an orthonormal basis
    B of range(D) and Sigma = B^T D, from forward dynamics."""
    robot = state.robot
    u = state.M_bar @ acc + state.C_bar @ state.theta_dot + state.N_bar
    tau_p = np.linalg.lstsq(state.J_a.T, u, rcond=None)[0]
    fd = forward_dynamics(state, tau_p)
    assert np.abs(fd.theta_ddot - acc).max() < 1e-10  # tau_p realises acc
    null = scipy.linalg.null_space(state.J_a.T)
    D = np.column_stack(
        [
            forward_dynamics(state, tau_p + null[:, j]).multipliers - fd.multipliers
            for j in range(robot.r)
        ]
    )
    B = scipy.linalg.orth(D)
    return fd.multipliers, B, B.T @ D


def moving_state(robot, rng):
    s = reachable_states(robot, rng, count=1)[0]
    return s, rng.normal(size=robot.m)


def test_default_weight_and_units():
    """No desired force: the paper's minimum-norm torques (rho = 0); a desired force: the
    default weight DEFAULT_FORCE_WEIGHT = 1e4 m^2 tracks it; an explicit weight is kept."""
    assert ForceLaw().weight == 0.0
    assert ForceLaw(desired=np.ones(4)).weight == DEFAULT_FORCE_WEIGHT == 1e4
    assert ForceLaw(desired=lambda t: np.ones(4)).weight == DEFAULT_FORCE_WEIGHT
    assert ForceLaw(desired=np.ones(4), weight=0.0).weight == 0.0
    assert ForceLaw(weight=3.0).weight == 3.0


@pytest.mark.parametrize("rho_sigma2", [0.0, 0.1, 1.0, 10.0, 1e4])
def test_the_weight_misses_the_target_by_one_over_one_plus_rho_sigma_squared(
    robot, rng, rho_sigma2
):
    """One step at a moving state (reference = the state, so r = 0 and the model's
    prediction is exact): the commandable forces of the torques are
    E l_0 + (I - E) F, E = 1 / (1 + rho sigma^2) (r = 1), for rho sigma^2 from 0 to 1e4
    (1e-12 of the force scale; a weight entering as sqrt(rho) or 2 rho fails by 1e-2)."""
    s, acc = moving_state(robot, rng)
    lam_0, B, Sigma = force_oracle(s, acc)
    sigma2 = float(Sigma[0, 0] ** 2)
    rho = rho_sigma2 / sigma2
    desired = np.array([3.0, -1.0, 2.0, 1.0])
    law = ForceLaw(desired=desired, weight=rho)
    ctrl = AdaptiveHybridController(
        robot, Fixed(s.theta, s.theta_dot, acc), robot.parameters, force_law=law
    )
    out = ctrl.step(0.0, s.q, s.v, force=np.zeros(robot.k))
    lam = forward_dynamics(s, out.tau_a).multipliers
    eps = 1.0 / (1.0 + rho * sigma2)
    expected = eps * (B.T @ lam_0) + (1 - eps) * (B.T @ desired)
    scale = max(1.0, float(np.abs(lam_0).max()), float(np.abs(desired).max()))
    assert np.abs(B.T @ lam - expected).max() < 1e-12 * scale
    # the other directions are the motion's: unchanged
    P = np.eye(robot.k) - B @ B.T
    assert np.abs(P @ (lam - lam_0)).max() < 1e-12 * scale


def test_K_f_subtracts_the_filtered_error_from_the_target(robot, rng):
    """lambda_c = lambda_d - K_f e_f: with e_f set and a full K_f (k, k) matrix, the
    commandable forces are E l_0 + (I - E) B^T (lambda_d - K_f e_f) (1e-12)."""
    s, acc = moving_state(robot, rng)
    lam_0, B, Sigma = force_oracle(s, acc)
    rho = 2.0 / float(Sigma[0, 0] ** 2)  # eps = 1/3: K_f's term is 2/3 of its size
    desired = np.array([1.0, 0.5, -2.0, 1.0])
    K_f = np.array([[5.0, 1.0, 0, 0], [0, 4.0, 0, 2.0], [1.0, 0, 3.0, 0], [0, 0, 1.0, 6.0]])
    e_f = np.array([0.1, -0.2, 0.05, 0.3])
    law = ForceLaw(desired=desired, weight=rho, gain=K_f)
    ctrl = AdaptiveHybridController(
        robot, Fixed(s.theta, s.theta_dot, acc), robot.parameters, force_law=law
    )
    ctrl.internal_state = np.concatenate([robot.parameters, e_f])
    out = ctrl.step(0.0, s.q, s.v, force=np.zeros(robot.k))
    assert np.array_equal(out.e_f, e_f)
    lam = forward_dynamics(s, out.tau_a).multipliers
    eps = 1.0 / (1.0 + rho * float(Sigma[0, 0] ** 2))
    expected = eps * (B.T @ lam_0) + (1 - eps) * (B.T @ (desired - K_f @ e_f))
    assert np.abs(B.T @ lam - expected).max() < 1e-12 * 10
    # K_f's contribution is large enough for a sign error to show by far
    assert np.abs((1 - eps) * (B.T @ (K_f @ e_f))).max() > 0.1


def test_the_filter_integrates_the_commandable_force_error(robot, rng):
    """e_f after n steps at one state and one measurement lambda_m (explicit Euler at T):
    e_n = (I - (I + T A_f)^n) (-A_f)^-1 P_c (lambda_m - lambda_d), with a full Hurwitz
    A_f and P_c = B B^T the projector on the commandable forces (1e-12); a measurement
    the actuators cannot change is not integrated; no measurement: the filter holds."""
    s, acc = moving_state(robot, rng)
    _, B, _ = force_oracle(s, acc)
    P_c = B @ B.T
    A_f = np.array([[-4.0, 1.0, 0, 0], [-1.0, -6.0, 0, 0.5], [0, 0, -3.0, 0], [0.5, 0, 0, -8.0]])
    assert np.linalg.eigvals(A_f).real.max() < 0
    desired = np.array([1.0, -2.0, 0.5, 1.5])
    measured = np.array([0.3, 0.4, -1.0, 2.0])
    law = ForceLaw(desired=desired, A_f=A_f, weight=1.0)
    ref = Fixed(s.theta, s.theta_dot, acc)
    ctrl = AdaptiveHybridController(robot, ref, robot.parameters, adaptation=0.0, force_law=law)
    n = 25
    for _ in range(n):
        out = ctrl.step(0.0, s.q, s.v, force=measured)
    e_f = ctrl.internal_state[robot.parameters.size :]
    Phi = np.linalg.matrix_power(np.eye(robot.k) + T * A_f, n)
    expected = (np.eye(robot.k) - Phi) @ np.linalg.solve(-A_f, P_c @ (measured - desired))
    assert np.abs(e_f - expected).max() < 1e-12
    assert np.abs(out.e_f - expected).max() > 1e-3  # out.e_f is the state before the step
    # a measured error outside range(B) is not integrated
    blind = AdaptiveHybridController(robot, ref, robot.parameters, adaptation=0.0, force_law=law)
    outside = desired + (np.eye(robot.k) - P_c) @ rng.normal(size=robot.k)
    blind.step(0.0, s.q, s.v, force=outside)
    assert np.abs(blind.internal_state[robot.parameters.size :]).max() < 1e-15
    # without a measurement the filter holds
    before = ctrl.internal_state
    ctrl.step(0.0, s.q, s.v, force=None)
    assert np.array_equal(ctrl.internal_state, before)


def test_Lambda2_moves_the_motion_by_Lambda1_inverse_Lambda2_e_f(robot):
    """Lambda2 couples the force filter into v_r = theta_dot_d - Lambda1 e_m + Lambda2 e_f.
    At rest at home with an unreachable force target (rho = 0: the forces stay those of
    the minimum-norm torques, here 0) the filter settles at e_f = P_c(lambda - lambda_d)/a
    and, r -> 0 with theta_dot = 0, the motion at e_m = Lambda1^-1 Lambda2 e_f: measured
    (-0.0102, 0.0098) rad after 2 s, the relation to 3e-12 rad. A reversed Lambda2 in v_r
    moves the robot the other way."""
    theta0 = robot.home[robot.qidx_i]
    reference = pcontrol.Sinusoid(theta0, np.zeros(2), np.ones(2))
    B = robot.state(robot.home).commandable_forces
    Lambda2 = np.array([[1.0, 0.0, -1.0, 0.5], [0.0, 1.0, 0.5, -1.0]])  # [rad/(N s^2)]
    a = 10.0
    law = ForceLaw(desired=2.0 * B[:, 0], weight=0.0, A_f=-a)
    ctrl = AdaptiveHybridController(
        robot, reference, robot.parameters, adaptation=0.0, force_law=law, Lambda2=Lambda2
    )
    res = Simulator(robot, ctrl).run(2.0)
    e_m = res.error[-1]
    e_f = ctrl.internal_state[robot.parameters.size :]
    assert np.abs(res.theta_dot[-1]).max() < 1e-8  # settled
    predicted = np.linalg.solve(ctrl.Lambda1, Lambda2 @ e_f)
    assert np.abs(e_m - predicted).max() < 1e-9
    assert np.linalg.norm(e_m) > 5e-3  # a real displacement: a reversed sign fails by 2 cm
    # in terms of the force error: e_m = Lambda1^-1 Lambda2 P_c (lambda - lambda_d) / a
    s = robot.state(res.q[-1])
    P_c = s.commandable_forces @ s.commandable_forces.T
    force_error = res.multipliers[-1] - law.desired
    assert np.abs(e_m - np.linalg.solve(ctrl.Lambda1, Lambda2 @ P_c @ force_error) / a).max() < 1e-8


def test_Lambda2_in_the_motion_law(robot, rng):
    """One step, exact model: u = M_bar a_r + C_bar v_r + N_bar - K_d r with
    v_r = theta_dot_d - Lambda1 e_m + Lambda2 e_f and a_r = its derivative
    theta_ddot_d - Lambda1 e_m_dot + Lambda2 e_f_dot (Pinocchio's M, C, N through
    Lemma 2; 1e-12)."""
    s, acc = moving_state(robot, rng)
    ref = Fixed(s.theta + 0.01, s.theta_dot - 0.05, acc)
    Lambda2 = rng.normal(size=(2, 4))
    e_f = rng.normal(size=4)
    measured, desired = rng.normal(size=4), rng.normal(size=4)
    law = ForceLaw(desired=desired, A_f=-5.0, weight=0.0)
    ctrl = AdaptiveHybridController(
        robot, ref, robot.parameters, adaptation=0.0, force_law=law, Lambda2=Lambda2
    )
    ctrl.internal_state = np.concatenate([robot.parameters, e_f])
    out = ctrl.step(0.0, s.q, s.v, force=measured)
    _, B, _ = force_oracle(s, acc)
    e_f_dot = -5.0 * e_f + B @ (B.T @ (measured - desired))
    e_m = s.theta - ref.sample.position
    e_m_dot = s.theta_dot - ref.sample.velocity
    v_r = ref.sample.velocity - ctrl.Lambda1 @ e_m + Lambda2 @ e_f
    a_r = ref.sample.acceleration - ctrl.Lambda1 @ e_m_dot + Lambda2 @ e_f_dot
    r = s.theta_dot - v_r
    u = s.M_bar @ a_r + s.C_bar @ v_r + s.N_bar - ctrl.K_d @ r
    assert np.abs(out.r - r).max() < 1e-12
    assert np.abs(out.u - u).max() < 1e-12 * max(1.0, float(np.abs(u).max()))
    assert np.abs(Lambda2 @ e_f).max() > 0.1  # the coupling's part of v_r is not small
