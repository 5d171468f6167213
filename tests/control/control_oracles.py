"""Oracles for the control tests that do not go through the controllers' own formulas."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pcontrol.trajectory import ReferenceSample


class Fixed:
    """A constant reference sample (single-step checks)."""

    def __init__(self, position, velocity, acceleration):
        self.size = len(position)
        self.sample = ReferenceSample(
            *(np.asarray(x, dtype=float) for x in (position, velocity, acceleration))
        )

    def __call__(self, t):
        return self.sample


def reduced_dynamics(model, state, p, v_r, a_r):
    """J^T (M (J a_r + Jdot v_r) + C(q, v) J v_r + N) for parameters p, with M, C, N from
    Pinocchio's crba, Coriolis matrix and gravity on a copy of the model carrying p."""
    nb = model.njoints - 1
    inertias = [pin.Inertia.FromDynamicParameters(p[10 * b : 10 * b + 10]) for b in range(nb)]
    other = pin.Model(model)
    for b, inertia in enumerate(inertias):
        other.inertias[b + 1] = inertia
    other.armature = np.asarray(p[10 * nb :], dtype=float)
    data = other.createData()
    q, v, J = state.q, state.v, state.J
    M = pin.crba(other, data, q)
    C = pin.computeCoriolisMatrix(other, data, q, v)
    N = pin.computeGeneralizedGravity(other, data, q)
    return J.T @ (M @ (J @ a_r + state.J_dot @ v_r) + C @ (J @ v_r) + N)


def reduced_regressor(state, v_r, a_r):
    """Y_bar(q, v, v_r, a_r) (m, n_p), column by column: the reduced dynamics are affine in
    p, so column c is (f(p0 + d e_c) - f(p0)) / d exactly up to rounding (d > 0 keeps
    every mass positive for Pinocchio's Inertia). Independent of State.regressor."""
    model = state.robot.model
    p0 = state.robot.parameters
    base = reduced_dynamics(model, state, p0, v_r, a_r)
    cols = []
    for c in range(p0.size):
        d = max(abs(float(p0[c])), 0.1)
        p = p0.copy()
        p[c] += d
        cols.append((reduced_dynamics(model, state, p, v_r, a_r) - base) / d)
    return np.column_stack(cols)
