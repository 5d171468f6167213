"""No run is lost: a run that cannot go on stops and returns its samples with the reason."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pcontrol
from pcontrol import (
    AdaptiveHybridController,
    ControlOutput,
    OpenLoop,
    SimulationResult,
    Simulator,
    SingularityWarning,
    Termination,
)
from pcontrol.kernels import JIT_ENABLED
from pcontrol.simulation.termination import TERMINATIONS

PLANT_STEP = 5e-3  # two RK4 steps per 10 ms period: the reference path stays quick


def _leaving(case):
    """Two runs that leave the workspace (the paper's 10 % error).

    The non-adaptive baseline at 0.28 N m, not 0.3 N m: at 0.3 N m the reduced plant's
    reference path is on the edge (it left at 3.37 s with one numpy build and completed
    with another); at 0.28 N m every path leaves at 2.23 s."""
    if case == "seed at 0.28 N m":  # the non-adaptive baseline, with limit-aware torques
        robot = pcontrol.load_robot("redundant_2dof", torque_limits=0.28)
        adaptation = 0.0
    else:  # gravity in the plane, the adaptive law
        robot = pcontrol.load_robot("redundant_2dof", variant="vertical", torque_limits=1.0)
        adaptation = None
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    return robot, wrong, adaptation


@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
@pytest.mark.parametrize(
    ("case", "distribution"),
    [("seed at 0.28 N m", "exact_bounded"), ("vertical at 1 N m", "qp")],
)
def test_a_run_that_leaves_the_workspace_returns_its_samples(
    case, distribution, plant_model, tmp_path
):
    """Both plants, the compiled and the reference paths: the run stops where the plant
    leaves the workspace (the reduced plant cannot assemble it; the constraint plant
    crosses det(A_d) = 0), with the same samples up to there on both paths."""
    robot, wrong, adaptation = _leaving(case)
    runs = []
    for jit in (True, False) if JIT_ENABLED else (False,):
        ctrl = AdaptiveHybridController(
            robot,
            robot.reference_trajectory(),
            wrong,
            adaptation=adaptation,
            distribution=distribution,
            jit=jit,
        )
        sim = Simulator(robot, ctrl, plant_step=PLANT_STEP, plant_model=plant_model, jit=jit)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SingularityWarning)  # on the way out
            runs.append(sim.run(5.0))
    for res in runs:
        stop = res.termination
        assert stop.reason == "left_workspace", stop
        assert 2.0 < stop.time < 4.0
        assert res.t.size == round(stop.time / 0.01)  # every instant before the stop
        assert res.t[-1] < stop.time
        assert np.all(np.isfinite(res.theta))
        assert np.all(np.isfinite(res.tau_a))
        assert res.closure_residual_max < 1e-6
        if plant_model == "reduced":
            assert stop.error == "AssemblyError"
        else:
            assert "parametrisation singularity" in stop.message
        metrics = res.metrics()
        assert metrics["termination"]["reason"] == "left_workspace"
        assert metrics["samples"] == res.t.size
    if len(runs) == 2:  # the compiled and the reference paths agree up to the stop
        fast, reference = runs
        assert abs(fast.termination.time - reference.termination.time) <= 0.1
        # with the limits active, the switches between saturated and free steps amplify
        # rounding (measured, vertical case: 5e-14 at 0.5 s, 3e-10 at 1 s, 1e-5 at
        # 1.5 s): the two paths agree to rounding over the first half second
        n = int(np.sum(fast.t < 0.5))
        assert np.abs(fast.theta[:n] - reference.theta[:n]).max() < 1e-12
    back = SimulationResult.load(runs[0].save(tmp_path / "stopped.npz"))
    assert back.termination == runs[0].termination
    assert back.t.size == runs[0].t.size


class Failing:
    """A controller of one's own that fails at t = 0.05 s, in one of several ways."""

    def __init__(self, robot, how):
        self.robot, self.period, self.how = robot, 0.01, how
        self.name = f"failing ({how})"
        self.trajectory = robot.reference_trajectory()

    def reset(self):
        pass

    def step(self, t, q, v, force=None):
        if t < 0.05 - 1e-9:
            return ControlOutput(np.zeros(self.robot.n_a))
        if self.how == "raises":
            raise ZeroDivisionError("division by zero in my law")
        if self.how == "nan":
            return ControlOutput(np.full(self.robot.n_a, np.nan))
        if self.how == "limits":
            return ControlOutput(np.full(self.robot.n_a, 2.0) * self.robot.torque_upper)
        if self.how == "shape":
            return ControlOutput(np.zeros(self.robot.n_a + 1))
        return np.zeros(self.robot.n_a)  # not a ControlOutput


@pytest.mark.parametrize("how", ["raises", "nan", "limits", "shape", "type"])
@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
def test_a_failing_controller_stops_the_run(seed_robot, how, plant_model):
    res = Simulator(seed_robot, Failing(seed_robot, how), plant_model=plant_model).run(0.2)
    stop = res.termination
    assert stop.reason == "controller_error"
    assert stop.time == pytest.approx(0.05)
    assert res.t.size == 5  # 0 .. 0.04 s
    words = {
        "raises": "ZeroDivisionError: division by zero",
        "nan": "finite torques",
        "limits": "outside the limits",
        "shape": "finite torques, got shape (4,)",
        "type": "must return a pcontrol.ControlOutput",
    }[how]
    assert words in stop.message
    assert np.all(np.isfinite(res.theta_des))  # its reference is logged
    assert np.all(np.isnan(res.u))  # not given by this controller: NaN, documented


def test_a_controller_failing_at_once_gives_an_empty_run(seed_robot):
    """Stopped at the first instant: no sample, every series of its width, metrics valid."""

    class AtOnce(Failing):
        def step(self, t, q, v, force=None):
            raise RuntimeError("not today")

    res = Simulator(seed_robot, AtOnce(seed_robot, "raises")).run(0.1)
    assert res.termination == Termination(
        "controller_error", "RuntimeError: not today", 0.0, "RuntimeError"
    )
    assert res.t.shape == (0,)
    assert res.theta.shape == (0, 2)
    assert res.tau_a.shape == (0, 3)
    assert res.multipliers.shape == (0, 4)
    metrics = res.metrics()
    assert metrics["samples"] == 0
    assert metrics["rms_error_rad"] is None
    assert "0 samples" in repr(res)


@pytest.mark.parametrize("jit", [True, False] if JIT_ENABLED else [False])
def test_a_state_that_goes_non_finite_stops_the_run(seed_robot, jit):
    """Unlimited torques of 1e140 N m: the plant's velocities overflow within a few periods."""
    robot = seed_robot.with_torque_limits(np.inf)
    ctrl = OpenLoop(robot, [1e140, -1e140, 1e140])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # numpy's overflow on the way
        res = Simulator(robot, ctrl, jit=jit).run(0.5, theta0=[1.0, 2.0])
    assert res.termination.reason in ("non_finite", "left_workspace")
    assert res.termination.time < 0.5
    assert np.all(np.isfinite(res.theta))  # what was logged is finite


def test_the_reasons_are_documented():
    assert TERMINATIONS[0] == "completed"
    for reason in TERMINATIONS:
        assert f'``"{reason}"``' in pcontrol.simulation.termination.__doc__ or reason in str(
            pcontrol.simulation.termination.TERMINATIONS
        )
    assert str(Termination()) == "completed"
    assert Termination.from_dict(Termination("non_finite", "x", 1.0).as_dict()).time == 1.0
