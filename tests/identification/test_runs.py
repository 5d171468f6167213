"""The closed chain's equations on logged runs: the power balance is exact under a
zero-order hold, the filtered dynamic form nearly so."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol.identification import as_run, dynamic_rows, energy_rows


@pytest.fixture(scope="module")
def short_run(seed_robot):
    ctrl = pcontrol.ComputedTorqueController(
        seed_robot, pcontrol.paper_trajectory(), seed_robot.parameters
    )
    return pcontrol.Simulator(seed_robot, ctrl).run(1.0)


def test_power_balance_is_exact_under_the_hold(short_run, seed_robot):
    """(E_{k+w} - E_k) = work of the held torques, E from pin.computeKineticEnergy (which
    includes the armature) as an independent oracle of the regressor rows."""
    import pinocchio as pin

    run = as_run(short_run, seed_robot)
    H, y = energy_rows(seed_robot, run, interval=1)
    p = seed_robot.parameters
    # the RK4 plant at 1 ms: energy exact to ~1e-12 of the work per period
    assert np.abs(H @ p - y).max() < 1e-9 * np.abs(y).max()
    model = seed_robot.model
    data = model.createData()
    kinetic = [
        pin.computeKineticEnergy(
            model, data, q, seed_robot.reduced_state(q[seed_robot.qidx_i], w).v
        )
        for q, w in zip(run.q[:2], run.theta_dot[:2], strict=True)
    ]
    assert abs(H[0] @ p - (kinetic[1] - kinetic[0])) < 1e-14  # gravity normal to the plane
    H5, y5 = energy_rows(seed_robot, run, interval=5)
    assert np.abs(H5[0] - H[:5].sum(axis=0)).max() < 1e-15
    assert abs(y5[0] - y[:5].sum()) < 1e-15
    # the trapezoid (continuous torques) is not the hold's exact work
    Ht, yt = energy_rows(seed_robot, run, hold=False, interval=1)
    assert np.abs(Ht @ p - yt).max() > 1e3 * np.abs(H @ p - y).max()


def test_vertical_gravity_enters_the_potential(seed_robot):
    robot = pcontrol.load_robot("redundant_2dof", variant="vertical")
    ctrl = pcontrol.ComputedTorqueController(robot, pcontrol.paper_trajectory(), robot.parameters)
    res = pcontrol.Simulator(robot, ctrl).run(0.3)
    H, y = energy_rows(robot, as_run(res, robot), interval=1)
    assert np.abs(H @ robot.parameters - y).max() < 1e-9 * np.abs(y).max()


def test_dynamic_rows_close_the_reduced_equations(short_run, seed_robot):
    run = as_run(short_run, seed_robot)
    H, y = dynamic_rows(seed_robot, run, window=11)
    p = seed_robot.parameters
    inner = slice(2 * 10, -2 * 10)  # away from the filter's ends
    rel = np.abs(H[inner] @ p - y[inner]).max() / np.abs(y).max()
    # the held torques' average against a smoothed acceleration: measured 1.3e-3
    assert rel < 5e-3
    H0, y0 = dynamic_rows(seed_robot, run, window=11, hold=False)
    assert np.abs(H0[inner] @ p - y0[inner]).max() / np.abs(y).max() > 2 * rel
