"""Robustness: singularity policies, faults in the loop, saturation with large model
errors, long runs. A controller never returns NaN and never violates limits silently."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pcontrol
from pcontrol import (
    AdaptiveHybridController,
    Faults,
    InvalidInputError,
    Simulator,
    SingularConfigurationError,
    SingularityThresholds,
    SingularityWarning,
    paper_trajectory,
    perturb_parameters,
)
from pcontrol.model import parameter_scales

from conftest import approach_boundary


def near_boundary(robot, direction=(0.0, -1.0), reach=2.0):
    """A state next to the workspace boundary (a leg stretched): A_d near singular."""
    q, _ = approach_boundary(robot, np.array(direction), reach)
    return robot.state(q, np.zeros(robot.n))


class Hold:
    """A constant reference at a given position."""

    size = 2

    def __init__(self, position):
        self.position = np.asarray(position, dtype=float)

    def __call__(self, t):
        return pcontrol.ReferenceSample(self.position, np.zeros(2), np.zeros(2))


def controller(robot, state, policy, **kw):
    return AdaptiveHybridController(
        robot, Hold(state.theta + 1e-3), robot.parameters, singularity_policy=policy, **kw
    )


def test_singularity_policies(seed):
    near = near_boundary(seed)  # cond(A_d) ~ 1e6, cond(J_a) ~ 1e6
    cond = near.conditioning
    assert cond.parametrisation > 1e5
    q, v = near.q, near.v
    # warn (default): warnings above 1e3, an error above 1e8
    with pytest.warns(SingularityWarning):
        out = controller(seed, near, "warn").step(0.0, q, v)
    assert np.all(np.isfinite(out.tau_a))
    strict = SingularityThresholds(warn=10.0, error=1e4)
    with pytest.raises(SingularConfigurationError) as info:
        controller(seed, near, "warn", singularity=strict).step(0.0, q, v)
    assert info.value.kind == "parametrisation"
    # raise: the error already above the warning threshold
    with pytest.raises(SingularConfigurationError) as info:
        controller(seed, near, "raise").step(0.0, q, v)
    assert info.value.threshold == 1e3
    # damped: warned, finite, within limits, flagged, never an error
    with pytest.warns(SingularityWarning, match="damped"):
        out = controller(seed, near, "damped", singularity=strict).step(0.0, q, v)
    assert np.all(np.isfinite(out.tau_a))
    assert np.all(out.tau_a <= seed.torque_upper)
    assert np.all(out.tau_a >= seed.torque_lower)
    # J from the damped inverse of A_d is regular: the torques come from the usual
    # redistribution (the actuation case is tested on the five-bar below)
    assert out.status.value in ("ok", "saturated")
    # ignore: no check at all
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        out = controller(seed, near, "ignore").step(0.0, q, v)
    assert out.conditioning is None
    with pytest.raises(InvalidInputError, match="singularity_policy"):
        controller(seed, near, "pray")


def test_actuation_singularity(recwarn):
    """The five-bar at its 'parallel' singularity (distal links in line).

    With the actuated angles as coordinates it is a parametrisation singularity; with the
    passive elbows as coordinates A_d stays regular and J_a loses rank: the actuators
    cannot resist a motion there. Each policy does what it says.
    """
    robot = pcontrol.load_robot("five_bar")
    near = near_boundary(robot, direction=(0.0, -1.0), reach=3.0)
    assert near.conditioning.parametrisation > 1e5
    elbows = robot.with_independent_joints(["phi1", "phi2"])
    s = elbows.state(near.q)
    cond = s.conditioning
    assert cond.parametrisation < 100
    assert cond.actuation > 1e5
    hold = Hold(s.theta)
    with pytest.raises(SingularConfigurationError) as info:
        AdaptiveHybridController(elbows, hold, elbows.parameters, singularity_policy="raise").step(
            0.0, s.q, s.v
        )
    assert info.value.kind == "actuation"
    ctrl = AdaptiveHybridController(elbows, hold, elbows.parameters, singularity_policy="damped")
    with pytest.warns(SingularityWarning, match="actuation"):
        out = ctrl.step(0.0, s.q, s.v)
    assert out.status.value == "damped"
    assert np.all(np.isfinite(out.tau_a))
    assert np.all(np.abs(out.tau_a) <= elbows.torque_upper)


def test_damped_state_is_bounded(seed):
    near = near_boundary(seed)
    damped = near.damped(1e-2)
    assert np.abs(damped.J).max() < np.abs(near.J).max()
    assert np.abs(damped.J).max() < 1e3
    assert np.array_equal(damped.J[seed.idx_i], np.eye(2))
    far = seed.state(seed.home)  # away from singularities a tiny damping changes little
    assert np.abs(far.damped(1e-9).J - far.J).max() < 1e-12


@pytest.mark.parametrize(
    "faults",
    [
        Faults(position_noise=1e-4, velocity_noise=1e-3, force_noise=0.05, seed=1),
        Faults(drop_probability=0.3, seed=2),
        Faults(delay_steps=1),
    ],
    ids=["noise", "dropped", "delayed"],
)
def test_faults_keep_torques_bounded(seed, faults, record_property):
    wrong = perturb_parameters(seed.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(seed, paper_trajectory(), wrong)
    res = Simulator(seed, ctrl, faults=faults).run(2.0)
    assert np.all(np.isfinite(res.tau_a))
    assert res.metrics()["limit_violation_Nm"] == 0.0
    assert np.abs(res.error).max() < 0.05
    assert res.closure_residual_max < 1e-9
    record_property("max_error_rad", float(np.abs(res.error).max()))
    if faults.drop_probability:
        assert res.settings["faults"]["dropped_samples"] > 0


def test_faults_are_validated():
    with pytest.raises(InvalidInputError, match="drop_probability"):
        Faults(drop_probability=1.0)
    with pytest.raises(InvalidInputError, match="position_noise"):
        Faults(position_noise=-1.0)
    with pytest.raises(InvalidInputError, match="delay_steps"):
        Faults(delay_steps=1.5)


def test_failing_qp_solver_in_the_loop(seed, monkeypatch):
    """A QP solver that fails or returns nonsense every other call: flagged, never NaN."""
    import qpsolvers

    real = qpsolvers.solve_problem
    calls = {"n": 0}

    def flaky(problem, solver, **kw):
        calls["n"] += 1
        solution = real(problem, solver, **kw)
        if calls["n"] % 3 == 1:
            solution.found = False
        elif calls["n"] % 3 == 2:
            solution.x = np.full_like(solution.x, np.nan)
        return solution

    robot = seed.with_torque_limits(0.5)
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), wrong, distribution="qp")
    monkeypatch.setattr(qpsolvers, "solve_problem", flaky)
    res = Simulator(robot, ctrl).run(1.0)
    status = set(np.asarray(res.status).astype(str))
    assert "solver_failed" in status
    assert np.all(np.isfinite(res.tau_a))
    assert res.metrics()["limit_violation_Nm"] == 0.0


def test_saturation_with_fifty_percent_error(seed):
    """+-50 % per-body errors and tight limits: no blow-up, limits kept, estimates bounded,
    and adaptation helps: the max error 0.075 rad against 0.095 with adaptation off (same
    gains, same box), the last second's RMS 4.7 mrad against 10.6 (measured)."""
    robot = seed.with_torque_limits(0.5)
    wrong = perturb_parameters(robot.model, relative_error=0.5, seed=11)
    scales = parameter_scales(robot.model, wrong)
    lo, hi = pcontrol.default_parameter_bounds(robot)
    box = (np.maximum(lo, wrong - 2 * scales), np.minimum(hi, wrong + 2 * scales))
    runs = {}
    for label, gain in (("adaptive", None), ("fixed", 0.0)):
        ctrl = AdaptiveHybridController(
            robot, paper_trajectory(), wrong, parameter_bounds=box, adaptation=gain
        )
        runs[label] = Simulator(robot, ctrl).run(4.0)
    res = runs["adaptive"]
    last = res.t >= 3.0
    rms_last = {k: float(np.sqrt(np.mean(r.error[last] ** 2))) for k, r in runs.items()}
    assert rms_last["adaptive"] < 0.6 * rms_last["fixed"]
    assert np.abs(res.error).max() < 0.085 < np.abs(runs["fixed"].error).max()
    m = res.metrics()
    assert np.all(np.isfinite(res.tau_a))
    assert m["limit_violation_Nm"] == 0.0
    assert m["saturated_steps"] + m["infeasible_steps"] > 0  # the limits were reached
    assert np.all(res.p_hat >= box[0])
    assert np.all(res.p_hat <= box[1])


def test_long_run_keeps_the_loops_closed(seed):
    """60 s: closure error < 1e-9 throughout, estimates bounded and physical.

    The plant step is 5 ms (RK4) to keep the test short; the closure error comes from the
    assembly at every stage, not from the step.
    """
    wrong = perturb_parameters(seed.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(seed, paper_trajectory(), wrong)
    res = Simulator(seed, ctrl, plant_step=0.005).run(60.0)
    assert res.closure_residual_max < 1e-9
    drift = np.abs(res.p_hat[-1] - wrong) / parameter_scales(seed.model, wrong)
    assert drift.max() < 5.0
    # the bounds keep masses, diagonal inertias and armatures >= 0 (the full triangle
    # inequality is not a box: a thin rod's Izz adapted down below its unidentifiable Iyy
    # breaks it, which the dynamics in the plane cannot see)
    lo, _ = pcontrol.default_parameter_bounds(seed)
    assert np.all(res.p_hat >= lo)
    last = res.t > 59.0
    assert np.sqrt(np.mean(res.error[last] ** 2)) < 1e-3


def test_non_physical_estimates_are_rejected(seed):
    p = seed.parameters.copy()
    p[0] = -0.1
    with pytest.raises(InvalidInputError, match="not physical") as info:
        AdaptiveHybridController(seed, paper_trajectory(), p)
    assert any("mass" in msg for msg in info.value.received)
    p = seed.parameters.copy()
    p[4] = -1.0  # Ixx of a body about its joint: not positive
    with pytest.raises(InvalidInputError, match="not physical"):
        pcontrol.ComputedTorqueController(seed, paper_trajectory(), p)
