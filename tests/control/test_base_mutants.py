"""The controllers' shared machinery (HybridControllerBase): evaluate, its checks, the
overflow error and the repr.

Mutation testing (docs/testing.md). Oracles: ``evaluate`` against ``step`` (one Euler
step of the same law: x_next = x + T x_dot), texts and error attributes written out."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.optimize

import pcontrol
from pcontrol import (
    AdaptiveHybridController,
    ClosureWarning,
    ComputedTorqueController,
    InvalidInputError,
    SingularityThresholds,
    SingularityWarning,
)
from pcontrol.trajectory import paper_trajectory


@pytest.fixture
def adaptive(seed_robot):
    robot = seed_robot.with_torque_limits(1e3)
    return AdaptiveHybridController(robot, paper_trajectory(), robot.parameters, jit=False)


def _step_and_warnings(ctrl, s):
    """ctrl.step at the state s, and the messages of the SingularityWarnings it gave."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = ctrl.step(0.0, s.q, s.v)
    return out, [str(w.message) for w in caught if issubclass(w.category, SingularityWarning)]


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


def test_a_state_off_the_loops_warns_once_per_run_then_errors(seed_robot):
    """Between the closure tolerance's warning and error thresholds: one ClosureWarning
    per run (naming the controller and the time), the law applied; beyond the error
    threshold, in position or in velocity alone: an error, warned or not."""
    robot = seed_robot.with_torque_limits(1e3)
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), robot.parameters, jit=False)
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    off = s.q.copy()
    off[1] += 1e-4  # a passive joint: the closure residual ~1e-4 (warn 1e-6, error 1e-2)
    with pytest.warns(ClosureWarning, match=r"controller 'adaptive_hybrid' at t = 0\.5 s"):
        ctrl.step(0.5, off, s.v)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ctrl.step(0.51, off, s.v)  # warned already this run
        far = s.q.copy()
        far[1] += 0.1
        with pytest.raises(InvalidInputError) as info:
            ctrl.step(0.52, far, s.v)
        assert info.value.name == "q"
        fast = s.v + 0.5 * robot.state(s.q).A[0]  # |A v| ~ 0.5 m/s: beyond 1e-2
        with pytest.raises(InvalidInputError) as info:
            ctrl.step(0.53, s.q, fast)
        assert info.value.name == "v"
    ctrl.reset()  # a new run: warned again
    with pytest.warns(ClosureWarning):
        ctrl.step(0.5, off, s.v)


def test_a_law_that_overflows_names_the_measurement(seed_robot):
    """Estimates of 1e150 times the robot's (physical), K_d = 1 and adaptation off:
    u ~ 1e151 while p_dot = 0; the step and evaluate refuse it, naming v (or the force
    when larger)."""
    robot = seed_robot.with_torque_limits(1e3)
    heavy = robot.parameters * 1e150  # at most 5e149
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), heavy, K_d=1.0, adaptation=0.0, jit=False
    )
    s = robot.reduced_state([1.3, 2.2], [3.0, -2.0])
    with pytest.raises(InvalidInputError, match=r"max \|q\| = [0-9.]+, max \|v\|") as info:
        ctrl.step(0.0, s.q, s.v)
    assert (info.value.name, info.value.received) == ("v", float(np.abs(s.v).max()))
    assert np.array_equal(ctrl.internal_state, ctrl._x0)
    force = np.array([0.0, 0.0, -7e3, 0.0])
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, s, force, ctrl.internal_state)
    assert (info.value.name, info.value.received) == ("force", 7e3)


@pytest.mark.parametrize("limit", [0.5, 1e3])
def test_damped_policy_solves_the_damped_least_squares(seed_robot, limit):
    """With warn = 1.001 (below cond(A_d), and cond(J_a) of the damped state, here) the
    damped policy damps the state and the torques: tau minimises
    |L(J_a^T tau - u)|^2 + mu^2 |tau|^2 within the limits, L = M_bar(p_hat)^-1 of the
    damped state, mu = sigma_max(J_a) / warn (scipy's bounded least squares on the
    stacked system). With a limit binding (0.5 N m) and with none (1e3 N m: there the
    torques depend on both dampings, of A_d and of J_a)."""
    robot = seed_robot.with_torque_limits(limit)
    thresholds = SingularityThresholds(warn=1.001, error=1e8)
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), robot.parameters, singularity=thresholds,
        singularity_policy="damped", jit=False,
    )  # fmt: skip
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    x = ctrl.internal_state
    x[: x.size - robot.k] *= 1.3  # estimates other than the robot's
    with pytest.warns(SingularityWarning, match="damped solution"):
        ev = ctrl.evaluate(0.0, s, None, x)
    out = ev.output
    assert out.status == "damped"
    damped = s.damped(float(s.A_d_singular_values[0]) / 1.001)
    J_a = damped.J_a
    mu = float(np.linalg.svd(J_a, compute_uv=False)[0]) / 1.001
    L = np.linalg.inv(damped.reduced_inertia(x[: x.size - robot.k]))
    A = np.vstack([L @ J_a.T, mu * np.eye(robot.n_a)])
    b = np.concatenate([L @ out.u, np.zeros(robot.n_a)])
    best = scipy.optimize.lsq_linear(A, b, bounds=(-limit, limit), method="bvls", tol=1e-14)
    np.testing.assert_allclose(out.tau_a, best.x, rtol=0, atol=1e-9)
    if limit == 0.5:
        assert np.abs(out.tau_a).max() == pytest.approx(0.5)  # a limit binds
    else:  # none binds: the unconstrained minimiser, by its normal equations
        closed = np.linalg.solve(A.T @ A, A.T @ b)
        np.testing.assert_allclose(out.tau_a, closed, rtol=0, atol=1e-9)
        assert np.abs(out.tau_a).max() < 0.1 * limit


@pytest.mark.parametrize("jit", [False, True])
def test_the_controllers_thresholds_decide(seed_robot, jit):
    """cond(A_d) = 4.8 at this state: above a warning threshold of 2 (a warning), above an
    error threshold of 3 (an error); the robot's own thresholds (1e3, 1e8) would say
    nothing."""
    robot = seed_robot.with_torque_limits(1e3)
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])

    def make(warn, error, policy="warn"):
        return AdaptiveHybridController(
            robot, paper_trajectory(), robot.parameters, jit=jit, singularity_policy=policy,
            singularity=SingularityThresholds(warn=warn, error=error),
        )  # fmt: skip

    with pytest.warns(SingularityWarning):
        make(2.0, 1e8).step(0.0, s.q, s.v)
    with pytest.raises(pcontrol.SingularConfigurationError) as info:
        make(2.0, 3.0).step(0.0, s.q, s.v)
    assert info.value.threshold == 3.0
    with pytest.raises(pcontrol.SingularConfigurationError) as info:
        make(2.0, 1e8, "raise").step(0.0, s.q, s.v)
    assert info.value.threshold == 2.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = make(5.0, 1e8).step(0.0, s.q, s.v)
    assert out.conditioning.parametrisation == pytest.approx(4.78, abs=0.01)


@pytest.mark.parametrize("jit", [False, True])
def test_policies_at_an_actuation_only_singularity(jit):
    """The five-bar with (phi1, theta2) independent, at a state where cond(A_d) = 1.04 and
    cond(J_a) = 2.59: with warn = 2 only the actuation is near a singularity."""
    robot = pcontrol.load_robot("five_bar").with_independent_joints(["phi1", "theta2"])
    robot = robot.with_torque_limits(1e3)
    s = robot.reduced_state([-1.93241782, 0.89479751], [0.0, 0.0])
    assert s.conditioning.parametrisation < 2.0 < s.conditioning.actuation
    traj = pcontrol.Sinusoid(s.theta, [0.01, 0.01], [1.0, 1.0])

    def make(policy):
        return AdaptiveHybridController(
            robot, traj, robot.parameters, jit=jit, singularity_policy=policy,
            singularity=SingularityThresholds(warn=2.0, error=1e8),
        )  # fmt: skip

    with pytest.warns(SingularityWarning, match="actuation"):
        make("warn").step(0.0, s.q, s.v)
    with pytest.raises(pcontrol.SingularConfigurationError) as info:
        make("raise").step(0.0, s.q, s.v)
    assert info.value.kind == "actuation"
    out, messages = _step_and_warnings(make("damped"), s)
    assert out.status == "damped"
    assert len(messages) == 1
    assert "near an actuation singularity" in messages[0]


@pytest.mark.parametrize("jit", [False, True])
def test_policies_away_from_singularities_and_one_warning_when_damped(seed_robot, jit):
    robot = seed_robot.with_torque_limits(1e3)
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    for policy in ("raise", "damped"):
        ctrl = AdaptiveHybridController(
            robot, paper_trajectory(), robot.parameters, jit=jit, singularity_policy=policy
        )
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            assert ctrl.step(0.0, s.q, s.v).status == "ok"
    # both near their singularities: one warning (the parametrisation's), damped torques
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), robot.parameters, jit=jit, singularity_policy="damped",
        singularity=SingularityThresholds(warn=1.001, error=1e8),
    )  # fmt: skip
    out, messages = _step_and_warnings(ctrl, s)
    assert out.status == "damped"
    assert len(messages) == 1
    assert "near a parametrisation singularity" in messages[0]


def test_evaluate_compiled_is_the_fused_evaluation_or_none(seed_robot):
    robot = seed_robot.with_torque_limits(1e3)
    traj = paper_trajectory()
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    numpy_path = AdaptiveHybridController(robot, traj, robot.parameters, jit=False)
    assert numpy_path.evaluate_compiled(0.0, s.q, s.v, None, numpy_path.internal_state) is None

    class OwnLaw(AdaptiveHybridController):
        def _motion(self, state, ref, p_hat, e_f, e_f_dot):
            return super()._motion(state, ref, p_hat, e_f, e_f_dot)

    if not pcontrol.kernels.JIT_ENABLED:
        return
    own = OwnLaw(robot, traj, robot.parameters)
    assert own.evaluate_compiled(0.0, s.q, s.v, None, own.internal_state) is None
    fused = AdaptiveHybridController(robot, traj, robot.parameters)
    x = np.round(fused.internal_state * 1e3).astype(np.int64)  # integers: read as floats
    out, x_dot = fused.evaluate_compiled(0.0, s.q, s.v, None, x)
    expected = numpy_path.evaluate(0.0, s, None, x.astype(float))
    np.testing.assert_allclose(out.tau_a, expected.output.tau_a, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(x_dot, expected.x_dot, rtol=1e-12, atol=1e-12)
    with pytest.raises(InvalidInputError) as info:
        fused.evaluate_compiled(0.0, s.q, s.v, None, fused.internal_state[:-1])
    assert info.value.name == "x"


def test_evaluate_bounds_t_both_ways_and_names_what_a_state_is(adaptive):
    """The documented input contract, written out: t in [-1e150, 1e150] (both bounds in
    the error, either side refused) and a state that is not a State reported as such."""
    ctrl = adaptive
    s = ctrl.robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    x = ctrl.internal_state
    for t in (1e151, -1e151):
        with pytest.raises(InvalidInputError, match=r"t must be a real number >= -1e\+150") as info:
            ctrl.evaluate(t, s, None, x)
        assert (info.value.name, info.value.received) == ("t", t)
        assert info.value.expected == "a real number >= -1e+150 and <= 1e+150"
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate(0.0, (s.q, s.v), None, x)
    assert (info.value.name, info.value.expected, info.value.received) == (
        "state",
        "State",
        "tuple",
    )


def test_a_derivative_of_exactly_1e150_is_still_accepted(adaptive):
    """The bound is |x_dot| <= 1e150, inclusive: a filter state e with 5 e == 1e150 in
    floating point (A_f = -5 I, the force measured at the desired value 0, Lambda2 = 0)
    gives e_f_dot = -1e150 exactly, which evaluate returns; the next float up of e is
    refused."""
    ctrl = adaptive
    robot = ctrl.robot
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    x = ctrl.internal_state
    e = 1e150 / 5.0
    assert 5.0 * e == 1e150
    x[-robot.k] = e
    zero = np.zeros(robot.k)
    ev = ctrl.evaluate(0.0, s, zero, x)
    assert ev.x_dot[-robot.k] == -1e150
    x[-robot.k] = np.nextafter(np.nextafter(e, np.inf), np.inf)
    assert 5.0 * x[-robot.k] > 1e150
    with pytest.raises(InvalidInputError, match="the control law"):
        ctrl.evaluate(0.0, s, zero, x)


@pytest.mark.parametrize("jit", [False, True])
def test_the_steps_measurement_checks_written_out(seed_robot, jit):
    """The step's documented checks, each error in full, on both paths and with the
    closure check off (so that only the measurement's own bounds can refuse): t a real
    number in [-1e150, 1e150], q, v and the force at most 1e150 in magnitude."""
    robot = seed_robot.with_torque_limits(1e3)
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), robot.parameters, jit=jit,
        closure=pcontrol.ClosureTolerance.ignore(),
    )  # fmt: skip
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    bounds = "a real number >= -1e+150 and <= 1e+150"
    for t in (np.nan, "x", -1e151, 1e151):
        with pytest.raises(InvalidInputError) as info:
            ctrl.step(t, s.q, s.v)
        assert (info.value.name, info.value.expected) == ("t", bounds)
    cases = (
        ((np.full(robot.nq, 1e151), s.v, None), "q"),
        ((s.q, np.full(robot.n, 1e151), None), "v"),
        ((s.q, s.v, np.full(robot.k, 1e151)), "force"),
    )
    for (q, v, force), name in cases:
        with pytest.raises(InvalidInputError) as info:
            ctrl.step(0.0, q, v, force)
        assert str(info.value).startswith(f"{name} must have entries of magnitude <= 1e+150")
        assert (info.value.name, info.value.expected) == (name, f"|{name}| <= 1e+150")
    assert np.array_equal(ctrl.internal_state, ctrl._x0)


@pytest.mark.skipif(not pcontrol.kernels.JIT_ENABLED, reason="the compiled path is off")
def test_evaluate_compiled_names_the_size_of_a_wrong_x(seed_robot):
    robot = seed_robot.with_torque_limits(1e3)
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), robot.parameters)
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    n_x = ctrl.internal_state.size
    with pytest.raises(InvalidInputError) as info:
        ctrl.evaluate_compiled(0.0, s.q, s.v, None, ctrl.internal_state[:-1])
    assert str(info.value) == f"x must have shape ({n_x},), got shape ({n_x - 1},)"
    assert (info.value.name, info.value.expected, info.value.received) == (
        "x",
        (n_x,),
        (n_x - 1,),
    )


def test_the_actuation_condition_is_the_extreme_singular_values_ratio():
    """cond(J_a) = sigma_max / sigma_min, not sigma_0 / sigma_1 (the same for m = 2): the
    4RRR (m = 3, n_a = 4) with (theta1, phi1, psi1) independent has, at home, cond(A_d)
    = 2.02 and sigma(J_a) = (2.58, 0.98, 0.61) (numpy's SVD): with warn = 3 the actuation
    alone is near its singularity (2.63 < 3 < 4.23): one warning, damped torques."""
    robot = pcontrol.load_robot("4rrr").with_independent_joints(["theta1", "phi1", "psi1"])
    robot = robot.with_torque_limits(1e3)
    s = robot.state(robot.home)
    sigma = np.linalg.svd(s.J_a, compute_uv=False)
    assert sigma[0] / sigma[1] < 3.0 < sigma[0] / sigma[2]
    assert s.conditioning.parametrisation < 3.0
    ctrl = AdaptiveHybridController(
        robot, pcontrol.Sinusoid(s.theta, [0.01] * 3, [1.0] * 3), robot.parameters,
        jit=False, singularity_policy="damped",
        singularity=SingularityThresholds(warn=3.0, error=1e8),
    )  # fmt: skip
    out, messages = _step_and_warnings(ctrl, s)
    assert out.status == "damped"
    assert messages == [
        f"damped solution near an actuation singularity (cond(J_a) = {sigma[0] / sigma[2]:.3g})"
    ]
