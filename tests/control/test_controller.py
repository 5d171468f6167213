"""The hybrid controllers: inverse-dynamics round trip, force law, adaptation, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError, SolverNotInstalledError, forward_dynamics
from pcontrol.control import (
    AdaptiveHybridController,
    ComputedTorqueController,
    ForceLaw,
    default_parameter_bounds,
)
from pcontrol.model import PinocchioConstraintSolver, perturb_parameters
from pcontrol.trajectory import ReferenceSample, Sinusoid, paper_trajectory

from conftest import reachable_states
from control_oracles import reduced_regressor


class Fixed:
    """A constant reference sample (for single-step checks)."""

    def __init__(self, position, velocity, acceleration):
        self.size = len(position)
        self.sample = ReferenceSample(
            np.asarray(position), np.asarray(velocity), np.asarray(acceleration)
        )

    def __call__(self, t):
        return self.sample


def big_limits(robot):
    return robot.with_torque_limits(1e3)


def test_inverse_dynamics_round_trip(robot, rng):
    """Exact-model computed torque at e = 0 realises the desired acceleration (1e-9).

    Checked on the reduced plant and on pin.constraintDynamics; dropping the closures'
    velocity-product (drift) term would be wrong by far more than the tolerance.
    """
    robot = big_limits(robot)
    solver = PinocchioConstraintSolver(robot)
    for s in reachable_states(robot, rng, count=4):
        acc = rng.normal(size=robot.m)
        ctrl = ComputedTorqueController(robot, Fixed(s.theta, s.theta_dot, acc), robot.parameters)
        out = ctrl.step(0.0, s.q, s.v)
        assert out.status.value == "ok"
        fd = forward_dynamics(s, out.tau_a)
        assert np.abs(fd.theta_ddot - acc).max() < 1e-9
        pd = solver(s.q, s.v, s.generalized_torque(out.tau_a))
        assert np.abs(pd.q_ddot - (s.J @ acc + s.J_dot @ s.theta_dot)).max() < 1e-9
        # without Jdot theta_dot (the drift), the same torques would be computed wrongly
        no_drift = s.J.T @ (s.M @ (s.J @ acc) + s.nonlinear_effects)
        assert np.abs(no_drift - out.u).max() > 1e-6  # 1000 x the round trip's tolerance


def test_force_command_changes_lambda_not_motion(seed_robot, rng):
    """With weight > 0 the desired force moves gamma and lambda only (exact model, 1e-9)."""
    robot = big_limits(seed_robot)
    s = reachable_states(robot, rng, count=1)[0]
    acc = rng.normal(size=2)
    ref = Fixed(s.theta + 0.01, s.theta_dot, acc)
    outs = []
    for desired in (np.zeros(4), np.array([5.0, -2.0, 1.0, 3.0])):
        law = ForceLaw(desired=desired, weight=1.0)
        ctrl = AdaptiveHybridController(robot, ref, robot.parameters, force_law=law)
        outs.append(ctrl.step(0.0, s.q, s.v, force=np.zeros(4)))
    a, b = outs
    assert np.abs(a.u - b.u).max() < 1e-12
    assert np.abs(a.gamma - b.gamma).max() > 1e-2
    fa, fb = forward_dynamics(s, a.tau_a), forward_dynamics(s, b.tau_a)
    assert np.abs(fa.q_ddot - fb.q_ddot).max() < 1e-9
    assert np.abs(fa.multipliers - fb.multipliers).max() > 1e-2


def test_preload_is_tracked_in_least_squares(seed_robot, rng):
    """A large force weight realises the closest lambda to lambda_d the actuators can."""
    robot = big_limits(seed_robot)
    s = reachable_states(robot, rng, count=1)[0]
    acc = rng.normal(size=2)
    ref = Fixed(s.theta, s.theta_dot, acc)  # exact start: r = 0, lambda prediction exact
    desired = np.array([4.0, -1.0, 2.0, 2.0])
    law = ForceLaw(desired=desired, weight=1e8)
    ctrl = AdaptiveHybridController(robot, ref, robot.parameters, force_law=law)
    out = ctrl.step(0.0, s.q, s.v, force=np.zeros(4))
    lam = forward_dynamics(s, out.tau_a).multipliers
    # the realisable directions of lambda: -L S N_a with L = (A A^T)^-1 A
    null = np.linalg.svd(s.J_a.T)[2][robot.m :].T
    direction = np.linalg.solve(s.A @ s.A.T, s.A @ robot.S @ null)
    residual = lam - desired
    assert abs(direction[:, 0] @ residual) < 1e-6 * np.linalg.norm(direction) * np.linalg.norm(
        residual
    )
    # with weight 0 (the paper's minimum-norm torques) it is not tracked
    free = AdaptiveHybridController(robot, ref, robot.parameters).step(0.0, s.q, s.v)
    lam0 = forward_dynamics(s, free.tau_a).multipliers
    assert np.linalg.norm(lam0 - desired) > np.linalg.norm(residual) + 1e-3


def test_adaptation_law_and_bounds(seed_robot, rng):
    """One step: p_hat advances by -period * Gamma^-1 Y^T r, with Y_bar from Pinocchio's M,
    C, N column by column (not State.regressor); bounds keep masses >= 0."""
    robot = seed_robot
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.02, s.theta_dot - 0.1, np.zeros(2))
    p0 = perturb_parameters(robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(
        robot, ref, p0, adaptation=0.5, parameter_bounds=None, period=0.01
    )
    out = ctrl.step(0.0, s.q, s.v)
    v_r = ref.sample.velocity - ctrl.Lambda1 @ out.e_m
    a_r = ref.sample.acceleration - ctrl.Lambda1 @ (s.theta_dot - ref.sample.velocity)
    Y = reduced_regressor(s, v_r, a_r)
    assert np.abs(out.r - (s.theta_dot - v_r)).max() < 1e-15
    assert np.abs(out.u - (Y @ p0 - ctrl.K_d @ out.r)).max() < 1e-13
    assert np.abs(ctrl.parameters - (p0 - 0.01 * 0.5 * Y.T @ out.r)).max() < 1e-15
    # a huge gain drives some masses negative without bounds; the default bounds stop it
    lo, _ = default_parameter_bounds(robot)
    wild = AdaptiveHybridController(robot, ref, p0, adaptation=1e6, parameter_bounds=None)
    wild.step(0.0, s.q, s.v)
    bounded = AdaptiveHybridController(robot, ref, p0, adaptation=1e6)
    bounded.step(0.0, s.q, s.v)
    assert np.any(wild.parameters < lo)
    assert np.all(bounded.parameters >= lo)
    bounded.reset()
    assert np.array_equal(bounded.parameters, p0)


def test_lyapunov_terms(seed_robot, rng):
    """V (29) against independent numbers: 1/2 r^T M_bar r as Pinocchio's kinetic energy of
    v = J r, 1/2 p~^T Gamma p~ with the documented default Gamma^-1 = 20 diag(s^2),
    P1 = I / (2 * 20) and P2 = I / (2 * 5), the closed forms of (30), (31) for the
    default Lambda1 = 20 I and A_f = -5 I."""
    import pinocchio as pin

    from pcontrol.model import parameter_scales

    robot = seed_robot
    s = reachable_states(robot, rng, count=1)[0]
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(robot, Fixed(s.theta + 0.01, s.theta_dot, np.zeros(2)), wrong)
    e_f = np.array([0.3, -0.1, 0.2, 0.05])
    ctrl.internal_state = np.concatenate([wrong, e_f])
    out = ctrl.step(0.0, s.q, s.v)
    V = ctrl.lyapunov(out, s.M_bar, robot.parameters)
    kinetic = pin.computeKineticEnergy(robot.model, robot.model.createData(), s.q, s.J @ out.r)
    assert V.kinetic == pytest.approx(kinetic, rel=1e-12)
    p_err = wrong - robot.parameters
    gamma_inv = 20.0 * parameter_scales(robot.model, wrong) ** 2
    assert V.parameter == pytest.approx(0.5 * p_err @ np.linalg.solve(np.diag(gamma_inv), p_err))
    assert V.position == pytest.approx(0.5 * (out.e_m @ out.e_m) / 40.0, rel=1e-12)
    assert V.force == pytest.approx(0.5 * (e_f @ e_f) / 10.0, rel=1e-12)
    assert V.motion == pytest.approx(V.kinetic + V.parameter, rel=1e-14)
    assert V.total == pytest.approx(V.kinetic + V.parameter + V.position + V.force)
    exact = AdaptiveHybridController(
        robot, Fixed(s.theta, s.theta_dot, np.zeros(2)), robot.parameters
    )
    assert exact.lyapunov(exact.step(0.0, s.q, s.v), s.M_bar, robot.parameters).parameter == 0.0


def test_controller_outputs_respect_limits(seed_robot, rng):
    """Far from the reference the law asks for large torques: they are clipped and flagged."""
    robot = seed_robot
    s = reachable_states(robot, rng, count=1)[0]
    ctrl = AdaptiveHybridController(
        robot, Fixed(s.theta + 0.5, s.theta_dot, np.zeros(2)), robot.parameters
    )
    out = ctrl.step(0.0, s.q, s.v)
    assert np.all(out.tau_a <= robot.torque_upper)
    assert np.all(out.tau_a >= robot.torque_lower)
    assert out.status.value == "saturated"
    assert out.motion_residual > 1e-3
    qp = AdaptiveHybridController(
        robot, Fixed(s.theta + 0.5, s.theta_dot, np.zeros(2)), robot.parameters, distribution="qp"
    )
    out = qp.step(0.0, s.q, s.v)
    assert np.all(np.isfinite(out.tau_a))
    assert np.all(out.tau_a <= robot.torque_upper + 1e-12)
    assert np.all(out.tau_a >= robot.torque_lower - 1e-12)
    assert out.status.value == "infeasible"


def test_bad_configuration_is_rejected(seed_robot):
    robot, traj, p = seed_robot, paper_trajectory(), seed_robot.parameters
    with pytest.raises(InvalidInputError, match="K_d must be positive definite"):
        AdaptiveHybridController(robot, traj, p, K_d=[1.0, -1.0])
    with pytest.raises(InvalidInputError, match="Lambda1 must be symmetric"):
        AdaptiveHybridController(robot, traj, p, Lambda1=[[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(InvalidInputError, match="Hurwitz") as info:
        AdaptiveHybridController(robot, traj, p, force_law=ForceLaw(A_f=0.5))
    assert info.value.name == "A_f"
    with pytest.raises(InvalidInputError, match="period"):
        AdaptiveHybridController(robot, traj, p, period=0.0)
    with pytest.raises(InvalidInputError, match="period"):
        ComputedTorqueController(robot, traj, p, period=-0.01)
    with pytest.raises(InvalidInputError, match="K_p"):
        ComputedTorqueController(robot, traj, p, K_p=0.0)
    with pytest.raises(InvalidInputError, match="adaptation must be a real number >= 0"):
        AdaptiveHybridController(robot, traj, p, adaptation=-1.0)
    with pytest.raises(InvalidInputError, match="positive semi-definite"):
        AdaptiveHybridController(robot, traj, p, adaptation=-np.eye(p.size))
    with pytest.raises(InvalidInputError, match="independent coordinates"):
        AdaptiveHybridController(robot, Sinusoid([0, 0, 0], [1, 1, 1], [1, 1, 1]), p)
    with pytest.raises(InvalidInputError, match="parameters must have shape"):
        AdaptiveHybridController(robot, traj, p[:-1])
    with pytest.raises(InvalidInputError, match="weight"):
        AdaptiveHybridController(robot, traj, p, force_law=ForceLaw(weight=-1.0))
    with pytest.raises(SolverNotInstalledError, match="pip install") as info:
        AdaptiveHybridController(
            robot, traj, p, distribution="qp", distribution_options={"solver": "gurobi"}
        )
    assert info.value.solver == "gurobi"
    with pytest.raises(InvalidInputError, match="min_norm"):
        AdaptiveHybridController(robot, traj, p, distribution="magic")


def test_nan_inputs_are_rejected(seed_robot):
    ctrl = AdaptiveHybridController(seed_robot, paper_trajectory(), seed_robot.parameters)
    q, v = seed_robot.home, np.zeros(6)
    with pytest.raises(InvalidInputError, match="NaN"):
        ctrl.step(0.0, np.where(np.arange(6) == 1, np.nan, q), v)
    with pytest.raises(InvalidInputError, match="NaN"):
        ctrl.step(0.0, q, v, force=np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match="finite"):
        ctrl.step(np.nan, q, v)

    class Broken:
        size = 2

        def __call__(self, t):
            return ReferenceSample(np.array([1.0, np.nan]), np.zeros(2), np.zeros(2))

    broken = AdaptiveHybridController(seed_robot, Broken(), seed_robot.parameters)
    with pytest.raises(InvalidInputError, match="reference position"):
        broken.step(0.0, q, v)
