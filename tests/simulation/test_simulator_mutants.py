"""The simulator's text and the constraint plant's residual (mutation testing,
docs/testing.md): texts written out by hand, the residual against Robot.residual."""

from __future__ import annotations

import numpy as np

from pcontrol import ExternalWrench, Faults, OpenLoop, Simulator
from pcontrol.simulation.plants import ConstraintPlant


def test_the_repr_names_the_plant_the_controller_and_the_options(seed_robot):
    ctrl = OpenLoop(seed_robot)
    head = "Simulator(plant='redundant_2dof', controller='open_loop', plant_model='reduced', "
    assert repr(Simulator(seed_robot, ctrl, jit=True)) == (
        head + "plant_step=0.001, period=0.01, jit=True)"
    )
    wrench = ExternalWrench("tip3", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    continuous = Simulator(seed_robot, ctrl, wrenches=[wrench], continuous=True, jit=False)
    assert repr(continuous) == head + "plant_step=0.001, continuous, wrenches=1, jit=False)"
    faulty = Simulator(seed_robot, ctrl, faults=Faults(), plant_step=5e-4, jit=False)
    assert repr(faulty) == head + "plant_step=0.0005, period=0.01, faults, jit=False)"
    both = Simulator(seed_robot, ctrl, wrenches=[wrench, wrench], faults=Faults(), jit=False)
    assert repr(both).endswith("period=0.01, wrenches=2, faults, jit=False)")


def test_the_constraint_plants_residual_is_the_robots(seed_robot):
    plant = ConstraintPlant(seed_robot, 1e-3, None)
    q = seed_robot.home.copy()
    q[1] += 1e-3
    plant.start(q, np.zeros(seed_robot.n))
    expected = float(np.abs(seed_robot.residual(q)).max())
    assert expected > 1e-4
    assert abs(plant.residual() - expected) < 1e-15
    plant.start(seed_robot.home, np.zeros(seed_robot.n))
    assert plant.residual() < 1e-12


def test_the_constraint_plants_reduced_inertia_is_the_states(seed_robot):
    plant = ConstraintPlant(seed_robot, 1e-3, None)
    state = seed_robot.reduced_state([1.05, 1.95], [0.0, 0.0])
    M = state.M_bar
    assert np.abs(plant.reduced_inertia(state.q) - M).max() < 1e-12 * np.abs(M).max()
