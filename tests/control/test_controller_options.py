"""Every option of the controllers on its main path and its error paths: a full-matrix
Gamma^-1 (its update against an independent regressor, its Lyapunov function in
continuous time), parameter bounds, a user distributor object, a torque weight, a desired
force given as a function of time. Options are passed by keyword."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, forward_dynamics
from pcontrol.control import AdaptiveHybridController, ComputedTorqueController, ForceLaw
from pcontrol.distribution import Distribution, DistributionStatus
from pcontrol.model import parameter_scales, perturb_parameters
from pcontrol.simulation import Simulator
from pcontrol.trajectory import paper_trajectory

from conftest import reachable_states
from control_oracles import Fixed, reduced_regressor

T = 0.01


@pytest.fixture(scope="module")
def robot():
    return pcontrol.load_robot("redundant_2dof")


def full_gamma_inv(robot, p, seed=4):
    """A full symmetric positive definite Gamma^-1 at the default's scale (seeded):
    S (G G^T / n_p + I / 10) S * 20, S = diag(parameter_scales)."""
    n_p = p.size
    G = np.random.default_rng(seed).normal(size=(n_p, n_p))
    S = np.diag(parameter_scales(robot.model, p))
    return 20.0 * S @ (G @ G.T / n_p + 0.1 * np.eye(n_p)) @ S


def test_full_matrix_adaptation_law(robot, rng):
    """One step with a full Gamma^-1: p_hat advances by -T Gamma^-1 Y_bar^T r, Y_bar from
    Pinocchio's M, C, N column by column (control_oracles.reduced_regressor), r from (21)
    (1e-12 relative to the update; a reversed sign fails by twice the update)."""
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.02, s.theta_dot - 0.1, rng.normal(size=2))
    p0 = perturb_parameters(robot.model, relative_error=0.1)
    gamma_inv = full_gamma_inv(robot, p0)
    ctrl = AdaptiveHybridController(
        robot, ref, p0, adaptation=gamma_inv, parameter_bounds=None, period=T
    )
    out = ctrl.step(0.0, s.q, s.v)
    e_m = s.theta - ref.sample.position
    v_r = ref.sample.velocity - 20.0 * e_m
    a_r = ref.sample.acceleration - 20.0 * (s.theta_dot - ref.sample.velocity)
    r = s.theta_dot - v_r
    assert np.abs(out.r - r).max() < 1e-14
    Y = reduced_regressor(s, v_r, a_r)
    step = -T * gamma_inv @ (Y.T @ r)
    assert np.abs(step).max() > 1e-6
    assert np.abs(ctrl.parameters - (p0 + step)).max() < 1e-12 * np.abs(step).max()
    # the reference path computes the same update
    numpy_path = AdaptiveHybridController(
        robot, ref, p0, adaptation=gamma_inv, parameter_bounds=None, period=T, jit=False
    )
    numpy_path.step(0.0, s.q, s.v)
    assert np.abs(numpy_path.parameters - (p0 + step)).max() < 1e-12 * np.abs(step).max()


def test_full_matrix_lyapunov_function_decreases_in_continuous_time(robot):
    """V_motion = 1/2 r^T M_bar r + 1/2 p~^T Gamma p~ with a full Gamma^-1, no bounds,
    10 % model error, continuous-time control: dV/dt = -r^T K_d r <= 0 (Lemma 2's skew
    property), so V never increases (RK4 errors of 1e-13 relative); a reversed adaptation
    law makes dV/dt = -r^T K_d r - 2 r^T Y_bar p~ and V grows. The parameter term is
    checked against p~^T solve(Gamma^-1, p~) at the last instant."""
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    gamma_inv = full_gamma_inv(robot, wrong)
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), wrong, adaptation=gamma_inv, parameter_bounds=None, period=1e-3
    )
    res = Simulator(robot, ctrl, plant_step=1e-3, continuous=True).run(0.3)
    V = res.lyapunov_motion
    assert np.diff(V).max() < 1e-12 * V[0]
    assert V[-1] < 0.999 * V[0]
    p_err = res.p_hat[-1] - robot.parameters
    parameter = 0.5 * p_err @ np.linalg.solve(gamma_inv, p_err)
    state = robot.state(res.q[-1])
    r = res.theta_dot[-1] - (
        ctrl.cfg.trajectory(res.t[-1]).velocity - 20.0 * (res.theta[-1] - res.theta_des[-1])
    )
    kinetic = 0.5 * r @ state.M_bar @ r
    assert V[-1] == pytest.approx(kinetic + parameter, rel=1e-9)


def test_parameter_bounds(robot, rng):
    """A custom box clips every update (the estimate is the clipped unbounded one); the
    errors name the argument: an unknown string, lower above upper, an initial estimate
    outside, bounds with the physical geometry."""
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.05, s.theta_dot, np.zeros(2))
    p0 = robot.parameters
    lo, hi = p0 - 1e-3, p0 + 1e-3
    free = AdaptiveHybridController(robot, ref, p0, adaptation=1e3, parameter_bounds=None)
    boxed = AdaptiveHybridController(robot, ref, p0, adaptation=1e3, parameter_bounds=(lo, hi))
    free.step(0.0, s.q, s.v)
    boxed.step(0.0, s.q, s.v)
    assert np.any(free.parameters > hi)
    assert np.any(free.parameters < lo)
    assert np.array_equal(boxed.parameters, np.clip(free.parameters, lo, hi))
    traj = paper_trajectory()
    with pytest.raises(InvalidInputError, match="'physical', None or") as info:
        AdaptiveHybridController(robot, traj, p0, parameter_bounds="box")
    assert info.value.name == "parameter_bounds"
    with pytest.raises(InvalidInputError, match="lower bounds above the upper") as info:
        AdaptiveHybridController(robot, traj, p0, parameter_bounds=(hi, lo))
    assert info.value.name == "parameter_bounds"
    with pytest.raises(InvalidInputError, match="outside the parameter bounds") as info:
        AdaptiveHybridController(robot, traj, p0, parameter_bounds=(lo + 2e-3, hi + 2e-3))
    assert info.value.name == "parameters"
    with pytest.raises(InvalidInputError, match="shape"):
        AdaptiveHybridController(robot, traj, p0, parameter_bounds=(lo[:-1], hi))
    with pytest.raises(InvalidInputError, match="box geometry") as info:
        AdaptiveHybridController(
            robot, traj, p0, parameter_geometry="physical", parameter_bounds=None
        )
    assert info.value.name == "parameter_bounds"


class KKTDistributor:
    """A user distributor: min 1/2 tau^T H tau + c^T tau s.t. J_a^T tau = u by a dense KKT
    solve (no limits), counting its calls."""

    name = "kkt"

    def __init__(self):
        self.calls = 0

    def __call__(self, problem):
        self.calls += 1
        n_a, m = problem.J_a.shape
        K = np.block([[problem.hessian, problem.J_a], [problem.J_a.T, np.zeros((m, m))]])
        tau = np.linalg.solve(K, np.concatenate([-problem.gradient, problem.u]))[:n_a]
        residual = float(np.abs(problem.J_a.T @ tau - problem.u).max())
        gamma = problem.null_space.T @ tau
        return Distribution(tau, gamma, DistributionStatus.OK, residual, 0.0, self.name, None)


def test_a_user_distributor_object(robot, rng):
    """A distributor object is called once per step, named in the controller and the
    run's result, and (here a KKT solve) gives the closed form's torques (1e-12); with
    distribution_options, without a name or not callable it is refused."""
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.01, s.theta_dot, rng.normal(size=2))
    law = ForceLaw(desired=np.array([1.0, 0.0, -1.0, 0.5]))
    big = robot.with_torque_limits(100.0)
    user = KKTDistributor()
    mine = AdaptiveHybridController(big, ref, big.parameters, distribution=user, force_law=law)
    assert mine.distribution == "kkt"
    closed = AdaptiveHybridController(big, ref, big.parameters, force_law=law)
    a = mine.step(0.0, s.q, s.v, force=np.zeros(4))
    b = closed.step(0.0, s.q, s.v, force=np.zeros(4))
    assert user.calls == 1
    assert np.abs(a.tau_a - b.tau_a).max() < 1e-12 * max(1.0, float(np.abs(b.tau_a).max()))
    res = Simulator(big, AdaptiveHybridController(
        big, paper_trajectory(), big.parameters, distribution=KKTDistributor()
    )).run(0.05)  # fmt: skip
    assert res.distribution == "kkt"
    traj = paper_trajectory()
    with pytest.raises(InvalidInputError, match="distribution_options go with a distribution name"):
        AdaptiveHybridController(
            robot, traj, robot.parameters, distribution=user, distribution_options={"a": 1}
        )

    class Nameless:
        def __call__(self, problem):  # pragma: no cover - never called
            raise AssertionError

    for bad in (Nameless(), object()):
        with pytest.raises(InvalidInputError, match="a str attribute 'name'") as info:
            AdaptiveHybridController(robot, traj, robot.parameters, distribution=bad)
        assert info.value.name == "distribution"


def test_torque_weight(robot, rng):
    """torque_weight W: the torques minimise 1/2 tau^T W tau subject to J_a^T tau = u,
    tau = W^-1 J_a (J_a^T W^-1 J_a)^-1 u (1e-12); both laws, both paths; W not SPD is
    refused."""
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.01, s.theta_dot, rng.normal(size=2))
    big = robot.with_torque_limits(100.0)
    W = np.array([[2.0, 0.3, 0.0], [0.3, 1.0, -0.2], [0.0, -0.2, 4.0]])
    for make in (AdaptiveHybridController, ComputedTorqueController):
        for jit in (True, False):
            ctrl = make(big, ref, big.parameters, torque_weight=W, jit=jit)
            out = ctrl.step(0.0, s.q, s.v)
            Wi_J = np.linalg.solve(W, s.J_a)
            expected = Wi_J @ np.linalg.solve(s.J_a.T @ Wi_J, out.u)
            assert np.abs(out.tau_a - expected).max() < 1e-12 * max(1.0, np.abs(expected).max())
            plain = make(big, ref, big.parameters, jit=jit).step(0.0, s.q, s.v)
            assert np.abs(plain.tau_a - out.tau_a).max() > 1e-3  # W matters
    with pytest.raises(InvalidInputError, match="torque_weight"):
        AdaptiveHybridController(robot, ref, robot.parameters, torque_weight=-np.eye(3))
    with pytest.raises(InvalidInputError, match="torque_weight"):
        AdaptiveHybridController(robot, ref, robot.parameters, torque_weight=np.ones((2, 2)))


def test_a_desired_force_as_a_function_of_time(robot, rng):
    """ForceLaw(desired=f): f is evaluated at the step's time (the default weight tracks
    f(t) in the commandable directions: the torques equal those of desired=f(t) given as
    an array); a function returning a wrong shape or NaN is refused at the step."""
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta, s.theta_dot, rng.normal(size=2))
    big = robot.with_torque_limits(100.0)

    def f(t):
        return np.array([np.sin(t), 1.0, -t, 0.5])

    calls = []

    def logged(t):
        calls.append(t)
        return f(t)

    ctrl = AdaptiveHybridController(big, ref, big.parameters, force_law=ForceLaw(desired=logged))
    for t in (0.0, 0.37, 1.2):
        out = ctrl.step(t, s.q, s.v, force=np.zeros(4))
        same = AdaptiveHybridController(
            big, ref, big.parameters, force_law=ForceLaw(desired=f(t))
        ).step(t, s.q, s.v, force=np.zeros(4))
        assert np.abs(out.tau_a - same.tau_a).max() < 1e-9 * np.abs(same.tau_a).max()
        lam = forward_dynamics(s, out.tau_a).multipliers
        B = s.commandable_forces
        assert np.abs(B.T @ (lam - f(t))).max() < 1e-3  # tracked (eps = 1.2e-5)
    assert calls[-3:] == [0.0, 0.37, 1.2] or calls == [0.0, 0.37, 1.2]
    for bad in (lambda t: np.ones(3), lambda t: np.array([0.0, np.nan, 0.0, 0.0])):
        wrong = AdaptiveHybridController(
            robot, ref, robot.parameters, force_law=ForceLaw(desired=bad)
        )
        with pytest.raises(InvalidInputError, match="desired"):
            wrong.step(0.0, s.q, s.v, force=np.zeros(4))
