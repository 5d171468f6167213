"""identify() on a 10 s excited run of the seed robot: base parameters, their map, the
physical fit, noise, several runs, and bad input."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, SolverNotInstalledError
from pcontrol.identification import identify
from pcontrol.model.parameters import physical_consistency


@pytest.fixture(scope="module")
def logged(seed_robot):
    """10 s of the paper's trajectory (two sines, 5 and 8 rad/s, 0.2 rad) on the true
    plant (pin.constraintDynamics, 3 s of wall time against 8 for the reduced plant),
    computed torque with the exact model, 10 ms zero-order hold."""
    ctrl = pcontrol.ComputedTorqueController(
        seed_robot, pcontrol.paper_trajectory(), seed_robot.parameters
    )
    return pcontrol.Simulator(seed_robot, ctrl, plant_model="constraint_dynamics").run(10.0)


@pytest.fixture(scope="module")
def identified(logged, seed_robot):
    return identify(logged, seed_robot)


def noisy(run, robot, sigma, seed=1):
    rng = np.random.default_rng(seed)
    q = run.q.copy()
    q[:, robot.qidx_i] += sigma * rng.standard_normal((q.shape[0], robot.m))
    return {"t": run.t, "q": q, "theta_dot": run.theta_dot, "tau_a": run.tau_a}


def test_base_parameters_without_noise(identified, seed_robot, record_property):
    out = identified
    p = seed_robot.parameters
    # the planar robot in a horizontal plane: 13 combinations (its masses, first moments
    # and z-inertias in the plane, and the armatures) are all the dynamics can see
    assert out.rank == 13
    error = out.base_error(p)
    record_property("base_error_noise_free", error)
    record_property("condition_number", out.condition_number)
    # measured 7.7e-10 (the plant's loop gap and RK4); the requirement is 1e-6
    assert error < 1e-8
    assert 1e3 < out.condition_number < 1e6
    assert out.singular_values[12] > 1e-7 * out.singular_values[0]
    assert out.singular_values[13] < 1e-12 * out.singular_values[0]
    assert out.residual_rms < 1e-9
    assert len(out.base_names) == 13
    assert all(out.base_names)


def test_base_map_against_the_reduced_dynamics(identified, seed_robot, rng):
    """Oracle independent of the energy form: any p with T p = T p_true gives the same
    reduced dynamics Y_bar p (State.regressor) at any state, and adding a null-space
    direction of T changes nothing."""
    out = identified
    p = seed_robot.parameters
    T = out.base_map
    null = np.linalg.svd(T)[2][out.rank :].T  # (n_p, n_p - r)
    other = p + null @ rng.normal(size=null.shape[1]) * 0.05
    assert np.abs(T @ other - T @ p).max() < 1e-14
    for _ in range(3):
        theta = seed_robot.state(seed_robot.home).theta + rng.uniform(-0.15, 0.15, 2)
        s = seed_robot.reduced_state(theta, rng.normal(size=2))
        Y = s.regressor(rng.normal(size=2), rng.normal(size=2))
        assert np.abs(Y @ other - Y @ p).max() < 1e-12 * np.abs(Y @ p).max()


def test_physical_fit_loads_into_a_robot(identified, seed_robot, rng):
    out = identified
    assert out.physical_problems == []
    assert out.fit.status == "optimal"
    assert out.fit.data_misfit < 1e-9
    robot = seed_robot.with_parameters(out.parameters)  # the load-time check passes
    assert physical_consistency(robot.model, robot.parameters) == []
    # the fitted robot has the true reduced dynamics (to the fit's accuracy)
    relative = np.linalg.norm(out.base_of(out.parameters) - out.base_parameters) / np.linalg.norm(
        out.base_parameters
    )
    # measured 1.0e-4: the weight 1e-6 of the prior pulls the least excited combinations
    # (singular values 1e-5 of the largest) a little; the data misfit is 3e-11
    assert relative < 1e-3
    theta = seed_robot.state(seed_robot.home).theta + 0.1
    s_true = seed_robot.reduced_state(theta, [0.5, -0.3])
    s_fit = robot.reduced_state(theta, [0.5, -0.3])
    assert np.abs(s_fit.M_bar - s_true.M_bar).max() < 1e-4 * np.abs(s_true.M_bar).max()


def test_noise_and_the_dynamic_form(logged, seed_robot, record_property):
    """1e-4 rad of position noise (independent coordinates, q re-assembled): the energy
    form's windows average it; the dynamic form is biased by the hold but noise-robust."""
    p = seed_robot.parameters
    run = noisy(logged, seed_robot, 1e-4)
    energy = identify(run, seed_robot, physical=False)
    single = identify(run, seed_robot, physical=False, interval=1)
    dynamic = identify(logged, seed_robot, method="dynamic", physical=False)
    errors = {
        "energy_noise_1e-4": energy.base_error(p),
        "energy_one_period_noise_1e-4": single.base_error(p),
        "dynamic_noise_free": dynamic.base_error(p),
    }
    for key, value in errors.items():
        record_property(key, value)
    # measured: 0.63 %, 3.1 %, 1.2 %
    assert errors["energy_noise_1e-4"] < 0.02
    assert errors["energy_one_period_noise_1e-4"] > errors["energy_noise_1e-4"]
    assert errors["dynamic_noise_free"] < 0.03


def test_several_runs_and_plain_arrays(logged, seed_robot):
    half = logged.t.size // 2
    parts = [
        {
            "t": logged.t[s],
            "q": logged.q[s],
            "v": np.array(
                [
                    seed_robot.reduced_state(q[seed_robot.qidx_i], w).v
                    for q, w in zip(logged.q[s], logged.theta_dot[s], strict=True)
                ]
            ),
            "tau_a": logged.tau_a[s],
        }
        for s in (slice(0, half), slice(half, None))
    ]
    out = identify(parts, seed_robot, physical=False)
    assert out.rank == 13
    assert out.base_error(seed_robot.parameters) < 1e-8
    assert out.n_equations == logged.t.size - 2 * 10


def test_bad_input(logged, seed_robot, monkeypatch):
    with pytest.raises(InvalidInputError, match="method"):
        identify(logged, seed_robot, method="magic")
    with pytest.raises(InvalidInputError, match="tau_a"):
        identify({"t": logged.t, "q": logged.q, "theta_dot": logged.theta_dot}, seed_robot)
    with pytest.raises(InvalidInputError, match="shape"):
        identify(
            {
                "t": logged.t,
                "q": logged.q,
                "theta_dot": logged.theta_dot,
                "tau_a": logged.tau_a[:, :2],
            },
            seed_robot,
        )
    with pytest.raises(InvalidInputError, match="window"):
        identify(logged, seed_robot, method="dynamic", window=10)
    with pytest.raises(InvalidInputError, match="at least one"):
        identify([], seed_robot)
    still = {
        "t": logged.t[:50],
        "q": np.repeat(logged.q[:1], 50, axis=0),
        "theta_dot": np.zeros((50, 2)),
        "tau_a": np.zeros((50, 3)),
    }
    with pytest.raises(InvalidInputError, match="excite"):
        identify(still, seed_robot, physical=False)
    monkeypatch.setitem(sys.modules, "cvxpy", None)  # not installed
    with pytest.raises(SolverNotInstalledError, match="identification") as info:
        identify(logged, seed_robot)
    assert "pcontrol[identification]" in info.value.install


def test_base_error_of_a_truth_of_any_magnitude(identified, seed_robot):
    """A relative error: of the truth scaled by 1e200 it is about 1 (|T p|^2 would overflow)."""
    p = seed_robot.parameters
    beta, truth = identified.base_parameters, identified.base_of(p)
    far = identified.base_error(1e200 * p)
    exact = np.linalg.norm(beta / 1e200 - truth) / np.linalg.norm(truth)  # the same, scaled
    assert far == pytest.approx(exact, rel=1e-12)
    with pytest.raises(InvalidInputError, match="T p overflow") as info:
        identified.base_of(np.full(p.size, 1e308))
    assert info.value.name == "p"
    with pytest.raises(InvalidInputError, match="relative error overflows") as info:
        identified.base_error(np.full(p.size, 5e-324))
    assert info.value.name == "p_true"


def test_arguments_are_named(logged, seed_robot):
    with pytest.raises(
        InvalidInputError, match=r"^results: run must be a SimulationResult"
    ) as info:
        identify("a run", seed_robot, physical=False)
    assert info.value.name == "run"
    with pytest.raises(InvalidInputError, match=r"^results\[1\]: ") as info:
        identify([logged, {"t": [0.0]}], seed_robot, physical=False)
    with pytest.raises(InvalidInputError, match="rcond") as info:
        identify(logged, seed_robot, rcond=1.0, physical=False)
    with pytest.raises(InvalidInputError) as info:
        identify(logged, seed_robot, window=10**10, physical=False)
    assert info.value.name == "window"
