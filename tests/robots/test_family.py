"""Every bundled robot: assembly, a regular home pose, and closed-loop tracking with a
wrong model. A robot added to urdf/ is checked here without a line of new test code."""

from __future__ import annotations

import numpy as np

from pcontrol import AdaptiveHybridController, Simulator, perturb_parameters

from conftest import reachable_states
from robot_settings import settings_for


def test_home_is_assembled_and_regular(robot):
    state = robot.state(robot.home)
    assert np.abs(state.residual).max() < 1e-12
    cond = state.check_singularity()  # no warning (pytest turns SingularityWarning into errors)
    assert cond.parametrisation < robot.singularity.warn
    assert robot.n_a >= robot.m >= 1
    assert robot.k == robot.n - robot.m


def test_assembly_at_random_reachable_poses(robot, rng):
    for s in reachable_states(robot, rng, count=5):
        assert np.abs(s.residual).max() < 1e-12
        assert np.abs(s.A @ s.v).max() < 1e-12 * max(1.0, np.abs(s.v).max())


def test_reference_stays_in_the_workspace(robot):
    from pcontrol import check_reference

    check_reference(robot, robot.reference_trajectory(), 2.0 * np.pi, 0.01)


def test_adaptive_tracking_with_ten_percent_error(robot, record_property):
    """The adaptive hybrid law tracks the robot's reference with every mass and inertia
    10 % off; the error falls over time (last second below the first)."""
    duration = settings_for(robot.name)["tracking_duration"]
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(robot, traj, wrong)
    res = Simulator(robot, ctrl).run(duration)
    err = np.linalg.norm(res.error, axis=1)
    first = float(np.sqrt(np.mean(err[res.t < 1.0] ** 2)))
    last = float(np.sqrt(np.mean(err[res.t > duration - 1.0] ** 2)))
    record_property("rms_error_first_last_second", [first, last])
    # the reference's amplitude in the independent coordinates: half its largest
    # peak-to-peak excursion (the Stewart platforms' and the dual arm's references are
    # poses of a frame, turned into the independent coordinates by inverse kinematics)
    amplitude = float(0.5 * np.ptp(res.theta_des, axis=0).max())
    # measured on the bundled robots: max error 0.5-1.2 % of the amplitude, last second
    # 0.32-0.80 x the first
    assert err.max() < 0.025 * amplitude
    assert last < 0.9 * first
    assert res.closure_residual_max < 1e-9
    assert res.metrics()["limit_violation_Nm"] == 0.0
