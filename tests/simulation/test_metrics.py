"""SimulationResult.metrics() against numbers computed here from the result's arrays."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pcontrol
from pcontrol.control import AdaptiveHybridController
from pcontrol.model import perturb_parameters
from pcontrol.simulation import Simulator
from pcontrol.trajectory import paper_trajectory


@pytest.fixture(scope="module")
def run():
    """1.5 s of the paper's scenario, +30 % model error, limits at 0.6 N m: some steps
    saturate, so every metric has something to count."""
    robot = pcontrol.load_robot("redundant_2dof", torque_limits=0.6)
    wrong = perturb_parameters(robot.model, relative_error=0.3)
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), wrong)
    return robot, Simulator(robot, ctrl).run(1.5)


def test_metrics_against_their_definitions(run):
    """Each metric recomputed from the arrays with other numpy routes (norms, explicit
    index ranges, loops): RMS, RMS over the last second, max, peak torque, closure
    residual (recomputed from q), closure-force RMS, status counts, duration."""
    robot, res = run
    m = res.metrics()
    err = res.theta - res.theta_des
    n = res.t.size
    assert n == 151
    for j in range(robot.m):
        assert m["rms_error_rad"][j] == pytest.approx(
            np.linalg.norm(err[:, j]) / np.sqrt(n), rel=1e-12
        )
        # the last second: t in (0.5, 1.5], its 100 samples 51..150 (the sample at
        # t = 0.5 starts the second's first period: excluded)
        last = err[51:, j]
        assert m["rms_error_last_second_rad"][j] == pytest.approx(
            np.sqrt(sum(x * x for x in last) / 100), rel=1e-12
        )
        assert m["max_abs_error_rad"][j] == max(abs(x) for x in err[:, j])
    for a in range(robot.n_a):
        assert m["peak_abs_torque_Nm"][a] == max(abs(x) for x in res.tau_a[:, a])
    assert max(m["peak_abs_torque_Nm"]) == pytest.approx(0.6)  # the limits bind
    assert m["limit_violation_Nm"] == 0.0
    residuals = [np.abs(robot.residual(q)).max() for q in res.q]
    assert max(residuals) <= m["closure_residual_max"] < 1e-12  # every stage counted
    assert m["constraint_force_rms_N"] == pytest.approx(
        np.linalg.norm(res.multipliers.ravel()) / np.sqrt(res.multipliers.size), rel=1e-12
    )
    statuses = [str(x) for x in res.status]
    for key, name in (
        ("saturated_steps", "saturated"),
        ("infeasible_steps", "infeasible"),
        ("solver_failed_steps", "solver_failed"),
    ):
        assert m[key] == statuses.count(name)
    assert m["saturated_steps"] > 0
    assert m["duration_s"] == pytest.approx(1.5)
    assert (m["controller"], m["distribution"]) == ("adaptive_hybrid", "min_norm")


def test_rms_is_not_the_mean_square(run):
    """A tracking error of known RMS: the metric is its root mean square, not its square."""
    _, res = run
    theta = res.theta_des + np.where(np.sin(7.0 * res.t) > 0, 0.02, 0.0)[:, None]
    fake = dataclasses.replace(res, theta=theta)
    err = theta - res.theta_des  # 0 or 0.02 rad
    expected = np.sqrt(np.count_nonzero(err[:, 0]) * 0.02**2 / res.t.size)
    assert fake.metrics()["rms_error_rad"][0] == pytest.approx(expected, rel=1e-12)
    assert fake.metrics()["max_abs_error_rad"][0] == pytest.approx(0.02, rel=1e-12)


def test_limit_violation_of_torques_beyond_the_limits(run):
    """A result whose torques exceed the limits (not produced by pcontrol, which never
    does): the violation is the largest excess, above or below."""
    _, res = run
    tau = res.tau_a.copy()
    tau[10, 1] = res.torque_upper[1] + 0.25
    tau[20, 2] = res.torque_lower[2] - 0.4
    fake = dataclasses.replace(res, tau_a=tau)
    assert fake.metrics()["limit_violation_Nm"] == pytest.approx(0.4, rel=1e-12)
    assert fake.metrics()["peak_abs_torque_Nm"][2] == pytest.approx(
        abs(res.torque_lower[2]) + 0.4, rel=1e-12
    )
