"""Closed-loop simulation: integration accuracy, the paper's claims, the independent plant."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pcontrol import InvalidInputError
from pcontrol.control import AdaptiveHybridController, ComputedTorqueController, ForceLaw
from pcontrol.model import perturb_parameters
from pcontrol.simulation import Simulator, check_reference
from pcontrol.trajectory import Sinusoid, paper_trajectory


@pytest.fixture(scope="module")
def plant():
    import pcontrol

    return pcontrol.load_robot("redundant_2dof")


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x) ** 2)))


@pytest.mark.parametrize("kind", ["computed_torque", "adaptive_hybrid"])
def test_exact_model_continuous_control_tracks_to_integration_error(plant, kind, record_property):
    """Exact model, exact start, no hold: the error stays at integration level (< 1e-8 rad;
    1.6e-10 measured).

    The same controller sampled every 10 ms (zero-order hold) shows the error the hold
    alone causes; it is reported (record_property) and must be far larger.
    """
    traj = paper_trajectory()

    def make(period):
        if kind == "computed_torque":
            return ComputedTorqueController(plant, traj, plant.parameters, period=period)
        return AdaptiveHybridController(plant, traj, plant.parameters, period=period)

    # 0.5 s: the hold's error peaks within it (1.03 mrad computed torque, 0.76 adaptive,
    # the same over 1 s), the continuous error is 1e-10 either way
    cont = Simulator(plant, make(1e-3), plant_step=1e-3, continuous=True).run(0.5)
    err_cont = float(np.abs(cont.error).max())
    assert err_cont < 1e-8
    assert cont.closure_residual_max < 1e-9
    held = Simulator(plant, make(0.01), plant_step=1e-3).run(0.5)
    err_hold = float(np.abs(held.error).max())
    record_property("max_error_continuous_rad", err_cont)
    record_property("max_error_10ms_hold_rad", err_hold)
    record_property("rms_error_10ms_hold_rad", rms(held.error))
    assert err_hold > 100 * err_cont
    assert err_hold < 5e-3


def test_rk4_converges_at_fourth_order(plant):
    """Halving the plant step divides the (open-loop) state error by ~16."""
    traj = paper_trajectory()
    ctrl = ComputedTorqueController(
        plant, traj, perturb_parameters(plant.model, relative_error=0.1), period=0.02
    )
    runs = [
        Simulator(plant, ctrl, plant_step=h).run(0.4, check=False)
        for h in (0.02 / 4, 0.02 / 8, 0.02 / 16)
    ]
    e1 = np.abs(runs[0].theta - runs[2].theta).max()
    e2 = np.abs(runs[1].theta - runs[2].theta).max()
    # errors against the finest run: e(h) ~ C h^4 (1 - 1/2^4...) ; ratio of successive ~ 16
    assert e2 < 1e-9
    assert 8 < e1 / e2 < 40


def test_adaptation_beats_no_adaptation_and_improves(plant, record_property):
    """10 % model error, the paper's 10 ms sampling: adaptive beats adaptation-off (same
    gains) over the last second, and its error falls over time, relative to the
    non-adaptive run in the same window (the windows see different phases of the
    reference, so the ratio is the fair measure) and in absolute terms."""
    traj = paper_trajectory()
    wrong = perturb_parameters(plant.model, relative_error=0.1)
    runs = {}
    for name, gain in (("adaptive", None), ("fixed", 0.0)):
        ctrl = AdaptiveHybridController(plant, traj, wrong, adaptation=gain)
        runs[name] = Simulator(plant, ctrl).run(6.0)
    t = runs["adaptive"].t

    def window(res, start):
        return rms(res.error[(t >= start) & (t < start + 1.0)])

    first = [window(runs[k], 0.0) for k in ("adaptive", "fixed")]
    last = [window(runs[k], 5.0) for k in ("adaptive", "fixed")]
    record_property("rms_first_second_adaptive_fixed_rad", first)
    record_property("rms_last_second_adaptive_fixed_rad", last)
    assert last[0] < 0.7 * last[1]
    assert last[0] / last[1] < 0.8 * first[0] / first[1]
    assert last[0] < first[0]
    assert runs["adaptive"].metrics()["saturated_steps"] == 0


def test_lyapunov_is_non_increasing_in_continuous_time(plant):
    """V = 1/2 r^T M_bar r + 1/2 p~^T Gamma p~ never increases (Lambda2 = 0, no hold)."""
    traj = paper_trajectory()
    wrong = perturb_parameters(plant.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(plant, traj, wrong, period=1e-3)
    res = Simulator(plant, ctrl, plant_step=1e-3, continuous=True).run(0.5)
    V = res.lyapunov_motion
    assert V[0] > 0
    increase = np.diff(V).max()
    # RK4 local errors of ~1e-13 relative; V falls by 1e-4 relative over the run
    assert increase < 1e-12 * V[0]
    assert V[-1] < V[0]


def test_constraint_dynamics_plant_agrees(plant):
    """The Baumgarte-stabilised pin.constraintDynamics plant follows the reduced one."""
    traj = paper_trajectory()
    wrong = perturb_parameters(plant.model, relative_error=0.1)
    results = []
    for model in ("reduced", "constraint_dynamics"):
        ctrl = AdaptiveHybridController(plant, traj, wrong)
        results.append(Simulator(plant, ctrl, plant_model=model).run(1.0))
    reduced, pinocchio = results
    # measured: closure 7e-12 with Baumgarte (400, 40) and RK4 at 1 ms; theta 3e-11 apart,
    # tau 3e-10, lambda 1.5e-9 (the two plants differ by the loop gap only)
    assert reduced.closure_residual_max < 1e-12
    assert pinocchio.closure_residual_max < 1e-9
    assert np.abs(reduced.theta - pinocchio.theta).max() < 1e-8
    assert np.abs(reduced.tau_a - pinocchio.tau_a).max() < 1e-7
    assert np.abs(reduced.multipliers - pinocchio.multipliers).max() < 1e-6


def test_results_save_and_metrics(plant, tmp_path):
    ctrl = AdaptiveHybridController(plant, paper_trajectory(), plant.parameters)
    res = Simulator(plant, ctrl).run(0.2)
    assert res.t.shape == (21,)
    assert res.tau_a.shape == (21, 3)
    assert res.gamma.shape == (21, 1)
    m = res.metrics()
    # the values, not just the keys (every metric: tests/simulation/test_metrics.py)
    err = res.theta - res.theta_des
    assert m["rms_error_rad"] == pytest.approx(np.linalg.norm(err, axis=0) / np.sqrt(21))
    assert m["rms_error_last_second_rad"] == pytest.approx(m["rms_error_rad"])  # 0.2 s < 1 s
    assert m["max_abs_error_rad"] == pytest.approx(np.abs(err).max(axis=0))
    assert m["peak_abs_torque_Nm"] == pytest.approx(np.abs(res.tau_a).max(axis=0))
    assert m["closure_residual_max"] < 1e-12
    assert m["constraint_force_rms_N"] == pytest.approx(
        np.linalg.norm(res.multipliers) / np.sqrt(res.multipliers.size)
    )
    assert m["limit_violation_Nm"] == 0.0
    path = res.save(tmp_path / "run.npz")
    data = np.load(path)
    assert np.array_equal(data["tau_a"], res.tau_a)
    meta = json.loads((tmp_path / "run.npz.json").read_text())
    assert meta["metrics"]["controller"] == "adaptive_hybrid"
    csv = res.save(tmp_path / "run.csv")
    lines = csv.read_text().splitlines()
    assert lines[0].startswith("t,theta_1,theta_2")
    assert len(lines) == 22
    with pytest.raises(InvalidInputError):
        res.save(tmp_path / "run.txt")


def test_bad_simulation_input(plant):
    ctrl = AdaptiveHybridController(plant, paper_trajectory(), plant.parameters)
    with pytest.raises(InvalidInputError, match="whole multiple"):
        Simulator(plant, ctrl, plant_step=0.003)
    with pytest.raises(InvalidInputError, match="plant_model"):
        Simulator(plant, ctrl, plant_model="magic")
    with pytest.raises(InvalidInputError, match="duration"):
        Simulator(plant, ctrl).run(0.0)
    far = Sinusoid([1.0, 2.0], [0.0, 2.0], [1.0, 1.0])  # theta2 swings out of the workspace
    with pytest.raises(InvalidInputError, match="leaves the workspace") as info:
        check_reference(plant, far, 3.0, 0.01)
    assert 0 < info.value.t < 3.0
    with pytest.raises(InvalidInputError, match="leaves the workspace"):
        Simulator(plant, AdaptiveHybridController(plant, far, plant.parameters)).run(3.0)


def commandable_error(plant, res, desired):
    """|B^T (lambda - lambda_d)| per instant, B the commandable closure-force directions."""
    return np.array(
        [
            np.linalg.norm(plant.state(q).commandable_forces.T @ (lam - desired))
            for q, lam in zip(res.q, res.multipliers, strict=True)
        ]
    )


def test_internal_force_command_in_closed_loop(record_property):
    """Exact model, continuous control: a preload command changes lambda, not the motion
    (1e-9), and is tracked; under a 10 ms hold the internal torque leaks into the motion
    between samples (J_a changes along the interval), which is reported."""
    import pcontrol

    plant = pcontrol.load_robot("redundant_2dof", torque_limits=100.0)
    preload = np.array([2.0, 0.0, -1.0, 1.0])
    runs = {}
    for name, desired in (("none", np.zeros(4)), ("preload", preload)):
        law = ForceLaw(desired=desired, weight=1e4)
        ctrl = AdaptiveHybridController(
            plant, paper_trajectory(), plant.parameters, period=1e-3, force_law=law
        )
        runs[name] = Simulator(plant, ctrl, continuous=True).run(0.5)
    assert np.abs(runs["none"].theta - runs["preload"].theta).max() < 1e-9
    assert np.abs(runs["none"].multipliers - runs["preload"].multipliers).max() > 0.5
    target = np.mean(
        [np.linalg.norm(plant.state(q).commandable_forces.T @ preload) for q in runs["preload"].q]
    )
    err = commandable_error(plant, runs["preload"], preload)
    assert err.max() < 1e-3 * target
    held = []
    for desired in (np.zeros(4), preload):
        ctrl = AdaptiveHybridController(
            plant,
            paper_trajectory(),
            plant.parameters,
            force_law=ForceLaw(desired=desired, weight=1e4),
        )
        held.append(Simulator(plant, ctrl).run(0.5))
    leak = float(np.abs(held[0].theta - held[1].theta).max())
    record_property("preload_motion_leak_10ms_hold_rad", leak)
    assert 1e-9 < leak < 1e-3
