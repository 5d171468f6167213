"""The adaptive controller's options and diagnostics, case by case.

Mutation testing (docs/testing.md): expected values written out from Pinocchio's
parameter layout (m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz per body, then the
armatures)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import AdaptiveHybridController, ControlOutput, InvalidInputError
from pcontrol.control import default_parameter_bounds
from pcontrol.trajectory import paper_trajectory


def test_default_bounds_are_the_masses_diagonal_inertias_and_armatures(seed_robot):
    lower, upper = default_parameter_bounds(seed_robot)
    n_b = seed_robot.model.njoints - 1
    expected = np.full(10 * n_b + seed_robot.n, -np.inf)
    for b in range(n_b):
        expected[10 * b + np.array([0, 4, 6, 9])] = 0.0  # m, Ixx, Iyy, Izz
    expected[10 * n_b :] = 0.0
    np.testing.assert_array_equal(lower, expected)
    assert lower[9] == 0.0  # the first body's Izz
    assert lower[10] == 0.0  # the second body's mass
    assert np.isneginf(lower[8])  # Iyz is free
    np.testing.assert_array_equal(upper, np.full(expected.size, np.inf))


def test_lyapunov_needs_an_output_of_this_law(seed_robot):
    ctrl = AdaptiveHybridController(seed_robot, paper_trajectory(), seed_robot.parameters)
    M = np.eye(2)
    with pytest.raises(InvalidInputError, match="got tuple") as info:
        ctrl.lyapunov((1, 2), M, seed_robot.parameters)
    assert (info.value.name, info.value.expected, info.value.received) == (
        "output",
        "ControlOutput",
        "tuple",
    )
    bare = ControlOutput(np.zeros(3))  # a ControlOutput without r, e_m, e_f, p_hat
    with pytest.raises(InvalidInputError, match="got ControlOutput") as info:
        ctrl.lyapunov(bare, M, seed_robot.parameters)
    assert info.value.received == "ControlOutput"
