"""The adaptive controller's options and diagnostics, case by case.

Mutation testing (docs/testing.md): expected values written out from Pinocchio's
parameter layout (m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz per body, then the
armatures)."""

from __future__ import annotations

import numpy as np

from pcontrol.control import default_parameter_bounds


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
