"""The MuJoCo plant against pcontrol's rigid reduced plant (skipped without mujoco).

The oracle is pcontrol's own integration of the closed chain in reduced coordinates
(``forward_dynamics`` + ``rk4`` + ``robot.reduced_state``, written here, not the
simulator): the same torques, held over the same periods, must give the same motion."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, forward_dynamics, inverse_dynamics
from pcontrol.simulation.integrators import rk4

from conftest import reachable_states

mujoco = pytest.importorskip("mujoco")

from pcontrol.simulation.mujoco_plant import MujocoPlant  # noqa: E402


@pytest.fixture(scope="module")
def paper_run():
    """The exact inverse-dynamics torques of the paper's trajectory at its desired states,
    held over 1 ms periods for 1 s, played open loop in MuJoCo (default export: RK4 at
    1 ms, solref (2 ms, 1), solimp 0.9999) and in the reduced plant (RK4 at 1 ms)."""
    robot = pcontrol.load_robot("redundant_2dof")
    traj = pcontrol.paper_trajectory()
    period, steps = 1e-3, 1000
    q, torques = robot.home, []
    for k in range(steps):
        ref = traj(k * period)
        s = robot.reduced_state(ref.position, ref.velocity, guess=q)
        q = s.q
        result = inverse_dynamics(s, ref.acceleration)
        assert result.status == "ok"
        torques.append(result.tau_a)
    start = traj(0.0)
    plant = MujocoPlant(robot)
    plant.reset_reduced(start.position, start.velocity)
    mj, mj_q, lam_mj = [plant.q[robot.qidx_i]], [plant.q], []
    for tau in torques:
        plant.step(tau, period)
        mj.append(plant.q[robot.qidx_i])
        mj_q.append(plant.q)
    lam_mj = plant.closure_forces()
    m, guess = robot.m, [robot.home]
    y = np.concatenate([start.position, start.velocity])
    reduced = [y[:m].copy()]
    for tau in torques:

        def deriv(_, z, tau=tau):
            s = robot.reduced_state(z[:m], z[m:], guess=guess[0])
            guess[0] = s.q
            return np.concatenate([z[m:], forward_dynamics(s, tau).theta_ddot])

        y = rk4(deriv, 0.0, y, period)
        reduced.append(y[:m].copy())
    return robot, plant, np.array(mj), np.array(mj_q), np.array(reduced), torques, lam_mj


def test_open_loop_paper_trajectory_agrees_with_the_reduced_plant(paper_run):
    """Asked: 1e-5 rad over 1 s. Measured 1.7e-8 rad (1.7e-10 at a 0.1 ms MuJoCo step);
    the loops stay closed to 2.5e-9 m. Both drift 2e-3 rad from the desired trajectory
    (open loop under a 1 ms hold), identically."""
    robot, plant, mj, mj_q, reduced, _, _ = paper_run
    assert plant.time == pytest.approx(1.0)
    assert np.abs(mj - reduced).max() < 1e-7
    desired = np.array([pcontrol.paper_trajectory()(0.001 * k).position for k in range(1001)])
    assert np.abs(reduced - desired).max() > 1e-3  # the comparison is not vacuous
    gaps = [np.abs(robot.residual(q)).max() for q in mj_q]
    assert max(gaps) < 1e-8


def test_closure_forces_are_the_rigid_ones_to_the_softness(paper_run):
    """At the end of the run: MuJoCo's equality forces, mapped to pcontrol's rows and sign,
    against the rigid multipliers at the same state and torques (measured 2.2e-5 relative:
    MuJoCo's impedance is capped at 0.9999, a 1e-4 softness)."""
    robot, plant, _, _, _, torques, lam_mj = paper_run
    s = plant.state()
    rigid = forward_dynamics(robot.reduced_state(s.theta, s.theta_dot, guess=s.q), torques[-1])
    scale = np.abs(rigid.multipliers).max()
    assert np.abs(lam_mj - rigid.multipliers).max() < 2e-4 * scale


def test_the_force_map_is_exact(robot, rng):
    """Connects: the mapped forces are minus MuJoCo's own rows (world axes, pcontrol's
    selection); every closure kind: A^T lambda is MuJoCo's generalised equality force."""
    plant = MujocoPlant(robot)
    for s in reachable_states(robot, rng, count=2):
        plant.reset(s.q, s.v)
        limit = np.where(np.isfinite(robot.torque_upper), robot.torque_upper, 1.0)
        plant.apply(0.2 * rng.uniform(-1, 1, robot.n_a) * limit)
        lam = plant.closure_forces()
        data = plant.data
        equality = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        generalised = np.zeros(robot.n)
        mujoco.mj_mulJacTVec(plant.model, data, generalised, np.where(equality, data.efc_force, 0))
        scale = max(1.0, np.abs(generalised).max())
        assert np.abs(s.A.T @ lam - generalised).max() < 1e-13 * scale
        if all(c.kind == "point" for c in robot.closures):
            rows = np.concatenate([3 * i + r for i, r in enumerate(robot.closure_row_indices)])
            assert np.abs(-data.efc_force[equality][rows] - lam).max() < 1e-13 * scale


def test_state_round_trip_and_stepping(seed_robot, rng):
    plant = MujocoPlant(seed_robot, timestep=5e-4)
    s = reachable_states(seed_robot, rng, count=1)[0]
    plant.reset(s.q, s.v)
    assert np.array_equal(plant.q, s.q)
    assert np.array_equal(plant.v, s.v)
    assert plant.time == 0.0
    plant.step(np.zeros(3), 0.01)
    assert plant.time == pytest.approx(0.01)
    plant.step(np.zeros(3))
    assert plant.time == pytest.approx(0.0105)
    with pytest.raises(InvalidInputError, match="limits"):
        plant.step([1.5, 0.0, 0.0])  # the seed robot's limits are 1 N m
    with pytest.raises(InvalidInputError, match="whole number"):
        plant.step(np.zeros(3), 0.0012)
    with pytest.raises(InvalidInputError):
        plant.step(np.zeros(2))


def test_the_paper_scenario_in_closed_loop_in_mujoco():
    """Simulator(plant_model="mujoco"): the adaptive law at 10 ms on MuJoCo's robot (10 %
    model error, 2 s) tracks within 2 x the reduced plant's error (measured: the same RMS
    errors to 1e-7 rad, 0.33 and 0.81 mrad; MuJoCo's loops soft to 8e-9 m)."""
    robot = pcontrol.load_robot("redundant_2dof")
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    runs = {}
    for model in ("reduced", "mujoco"):
        ctrl = pcontrol.AdaptiveHybridController(robot, pcontrol.paper_trajectory(), wrong)
        sim = pcontrol.Simulator(robot, ctrl, plant_model=model)
        with warnings.catch_warnings():  # MuJoCo's soft loops: |A v| ~ 2e-6, reported once
            warnings.simplefilter("ignore", pcontrol.ClosureWarning)
            runs[model] = sim.run(2.0)
    reduced, soft = runs["reduced"].metrics(), runs["mujoco"].metrics()
    assert runs["mujoco"].termination.completed
    assert runs["mujoco"].settings["plant_model"] == "mujoco"
    for a, b in zip(soft["rms_error_rad"], reduced["rms_error_rad"], strict=True):
        assert a <= 2.0 * b
    assert soft["closure_residual_max"] < 1e-6
    assert soft["limit_violation_Nm"] == 0.0
    assert np.abs(runs["mujoco"].theta - runs["reduced"].theta).max() < 1e-5
    with pytest.raises(InvalidInputError, match="continuous"):
        pcontrol.Simulator(robot, ctrl, plant_model="mujoco", continuous=True)
