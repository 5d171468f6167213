"""inverse_dynamics case by case: its checks, its defaults, another model's parameters
beyond the limits, the overflow refusal.

Mutation testing (docs/testing.md). Oracles: forward dynamics of a robot carrying the
given parameters (the motion and forces the torques produce there), scipy's bounded
least squares for the saturated torques, the error attributes written out."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.optimize

import pcontrol
from pcontrol import (
    DistributionStatus,
    InvalidInputError,
    Robot,
    forward_dynamics,
    inverse_dynamics,
)


@pytest.fixture
def state(seed_robot):
    return seed_robot.reduced_state([1.05, 1.95], [0.3, -0.2])


def test_inputs_are_checked_by_name(state):
    acc = np.array([0.5, -0.25])
    with pytest.raises(InvalidInputError, match="got tuple") as info:
        inverse_dynamics((state.q, state.v), acc)
    assert (info.value.name, info.value.expected, info.value.received) == (
        "state",
        "State",
        "tuple",
    )
    n_p = state.robot.parameters.size
    cases = [
        (dict(theta_ddot=[1e151, 0.0]), "theta_ddot"),
        (dict(theta_ddot=[0.0]), "theta_ddot"),
        (dict(parameters=np.full(n_p, 1e151)), "parameters"),
        (dict(parameters=np.ones(3)), "parameters"),
        (dict(force=np.full(4, 1e151)), "force"),
        (dict(force=np.zeros(3)), "force"),
        (dict(force_weight=-1.0), "force_weight"),
        (dict(force_weight=1e151), "force_weight"),
        (dict(torque_weight=-np.ones(3)), "torque_weight"),
    ]
    for kwargs, name in cases:
        kwargs.setdefault("theta_ddot", acc)
        with pytest.raises(InvalidInputError) as info:
            inverse_dynamics(state, **kwargs)
        assert info.value.name == name, kwargs
    # a weight below 1 is a weight
    inverse_dynamics(state, acc, force=np.zeros(4), force_weight=0.5)


def test_an_under_actuated_robot_is_refused_by_name():
    five_bar = pcontrol.load_robot("five_bar")
    one = Robot(five_bar.model, five_bar.closures, ["theta1"], home=five_bar.home)
    with pytest.raises(InvalidInputError, match=r"^inverse_dynamics needs at least") as info:
        inverse_dynamics(one.state(one.home), [0.0, 0.0])
    assert info.value.name == "robot"


def test_the_default_force_weight_is_one(state):
    acc = np.array([0.5, -0.25])
    lam = np.array([3.0, -1.0, 2.0, 0.5])
    default = inverse_dynamics(state, acc, force=lam)
    one = inverse_dynamics(state, acc, force=lam, force_weight=1.0)
    two = inverse_dynamics(state, acc, force=lam, force_weight=2.0)
    np.testing.assert_array_equal(default.tau_a, one.tau_a)
    assert np.abs(two.tau_a - one.tau_a).max() > 1e-6


def test_another_models_parameters_beyond_the_limits(seed_robot, state):
    """Torques of a model with other parameters on a torque-limited robot: saturated. The
    realised motion and forces are those the torques produce on that model (forward
    dynamics of the robot carrying the parameters), the torques minimise the model's
    acceleration error within the limits (scipy's bounded least squares), and the
    motion residual is max |J_a^T tau_a - u|."""
    p = seed_robot.parameters.copy()
    p[:60] *= 1.7  # every body heavier (still physical)
    limited = seed_robot.with_torque_limits(0.1)
    s = limited.reduced_state(state.theta, state.theta_dot)
    acc = np.array([8.0, -5.0])
    for distribution in ("min_norm", "qp", "exact_bounded"):
        result = inverse_dynamics(s, acc, parameters=p, distribution=distribution)
        assert result.status != DistributionStatus.OK
        other = limited.with_parameters(p).reduced_state(s.theta, s.theta_dot)
        fd = forward_dynamics(other, result.tau_a)
        np.testing.assert_allclose(result.theta_ddot, fd.theta_ddot, rtol=0, atol=1e-9)
        np.testing.assert_allclose(result.multipliers, fd.multipliers, rtol=0, atol=1e-9)
        residual = float(np.abs(s.J_a.T @ result.tau_a - result.u).max())
        assert isinstance(result.motion_residual, float)
        assert abs(result.motion_residual - residual) < 1e-12
        if distribution != "min_norm":  # the limit-aware ones: least acceleration error
            M_inv = np.linalg.inv(other.M_bar)
            best = scipy.optimize.lsq_linear(
                M_inv @ s.J_a.T, M_inv @ result.u, bounds=(-0.1, 0.1), method="bvls", tol=1e-14
            )
            error = np.linalg.norm(M_inv @ (s.J_a.T @ result.tau_a - result.u))
            assert error <= np.linalg.norm(best.fun) * (1 + 1e-9) + 1e-12, distribution


def test_an_overflow_is_refused_naming_the_motion(seed_robot, state):
    """u beyond 1e150 with finite (clipped) torques: refused; the message gives the sizes
    of v and theta_ddot."""
    limited = seed_robot.with_torque_limits(1.0)
    heavy = limited.parameters * 1e3
    s = limited.reduced_state(state.theta, state.theta_dot)
    with pytest.raises(
        InvalidInputError, match=r"max \|v\| = 0\.[0-9]+, max \|theta_ddot\| = 1e\+150"
    ):
        inverse_dynamics(s, [1e150, 0.0], parameters=heavy)
    fast = limited.reduced_state(state.theta, [5e5, 0.0])  # near the largest velocity (1e6)
    with pytest.raises(InvalidInputError, match=r"max \|theta_ddot\| = 0\.5\): no finite") as info:
        inverse_dynamics(fast, [0.5, -0.25], parameters=limited.parameters * 1e142)
    assert info.value.name == "theta_ddot"
    assert info.value.expected == "a motion with finite torques"
    np.testing.assert_array_equal(info.value.received, [0.5, -0.25])


def test_a_generalised_force_of_exactly_1e150_is_still_accepted(seed_robot):
    """The bound on u is |u| <= 1e150, inclusive: at rest on the horizontal robot u is
    M_bar(p) theta_ddot, linear in theta_ddot; with p = 100 times the robot's, theta_ddot
    = (a, 0) for a = 1e150 / u_0(1, 0) (or the float below that is accepted) gives
    u_0 = 1e150 exactly: torques (saturated), no error; a slightly larger one is
    refused."""
    s = seed_robot.reduced_state([1.05, 1.95], [0.0, 0.0])
    p = 100.0 * seed_robot.parameters
    unit = inverse_dynamics(s, [1.0, 0.0], parameters=p).u[0]
    a = 1e150 / unit
    for _ in range(100):  # down from above 1e150 (refused) to the float that gives it
        try:
            res = inverse_dynamics(s, [a, 0.0], parameters=p)
        except InvalidInputError:
            a = np.nextafter(a, 0.0)
            continue
        break
    assert res.u[0] == 1e150  # accepted at the bound itself
    assert res.status == DistributionStatus.SATURATED
    assert np.all(np.isfinite(res.tau_a))
    with pytest.raises(InvalidInputError, match="overflows") as info:
        inverse_dynamics(s, [a * (1.0 + 1e-12), 0.0], parameters=p)
    assert info.value.name == "theta_ddot"
