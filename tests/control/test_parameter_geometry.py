"""The physical parameter geometry: its metric, its projection (checked by the projection
theorem, not by its formula), its gain scaling, and the controller's option."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import AdaptiveHybridController, InvalidInputError, perturb_parameters
from pcontrol.control.parameter_geometry import PhysicalGeometry, excitation
from pcontrol.model.inertia import pseudo_inertia
from pcontrol.model.parameters import physical_consistency
from pcontrol.trajectory import paper_trajectory


@pytest.fixture(scope="module")
def physical(seed_robot):
    wrong = perturb_parameters(seed_robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(
        seed_robot, paper_trajectory(), wrong, parameter_geometry="physical"
    )
    return ctrl, ctrl._metric, wrong


def random_outside(rng, p0, n_b, spread=0.8):
    """Estimates pushed well outside the physical set (every parameter moved by up to 80 %
    of its magnitude, some first moments and inertias flipped)."""
    x = p0 * (1.0 + spread * rng.uniform(-2.0, 2.0, p0.size))
    x += spread * rng.normal(size=p0.size) * np.abs(p0).max() * 1e-2
    return x


def test_gain_is_the_natural_metric_scaled_per_body(physical, rng):
    ctrl, metric, p0 = physical
    n_b = ctrl.robot.model.njoints - 1
    G_inv = ctrl._gamma_inv
    assert G_inv.shape == (p0.size, p0.size)
    assert np.abs(G_inv - G_inv.T).max() == 0.0
    assert np.linalg.eigvalsh(G_inv)[0] > 0
    # block diagonal: no coupling between bodies, nor with the armatures
    mask = np.zeros_like(G_inv, dtype=bool)
    for b in range(n_b):
        mask[10 * b : 10 * b + 10, 10 * b : 10 * b + 10] = True
    mask[np.arange(10 * n_b, p0.size), np.arange(10 * n_b, p0.size)] = True
    assert np.abs(G_inv[~mask]).max() == 0.0
    # within a body Gamma_b = c w_b G_b: 1/2 p~^T Gamma p~ is c w_b/2 ||W^-1/2 dJ W^-1/2||^2
    d = rng.normal(size=p0.size) * 1e-3
    gamma = np.linalg.inv(G_inv)
    assert abs(metric.energy(d) - 0.5 * d @ gamma @ d) < 1e-7 * metric.energy(d)  # see below
    W0_inv = np.linalg.inv(pseudo_inertia(p0[:10]))
    dJ = pseudo_inertia(d[:10])
    natural = np.trace(W0_inv @ dJ @ W0_inv @ dJ)
    block = d[:10] @ gamma[:10, :10] @ d[:10]
    ratio = block / natural
    # the same ratio in any direction: a multiple of G (inverting Gamma^-1 costs digits:
    # cond(G_b) ~ (lambda_max / lambda_min of a thin rod's W_b)^2 ~ 1e11)
    d2 = rng.normal(size=p0.size) * 1e-3
    dJ2 = pseudo_inertia(d2[:10])
    assert abs(
        d2[:10] @ gamma[:10, :10] @ d2[:10] / np.trace(W0_inv @ dJ2 @ W0_inv @ dJ2) - ratio
    ) < (1e-7 * ratio)


def test_frequency_along_the_reference(physical, seed_robot):
    """lambda_max(Gamma^-1 E) = omega_a^2 with omega_a = half the damping rate (20 rad/s)."""
    ctrl, metric, p0 = physical
    E = excitation(seed_robot, p0, paper_trajectory())
    omega2 = np.max(np.linalg.eigvals(ctrl._gamma_inv @ E).real)
    assert abs(np.sqrt(omega2) - 20.0) < 1e-9 * 20.0
    assert abs(metric.frequency - 20.0) < 1e-9
    slow = AdaptiveHybridController(
        seed_robot,
        paper_trajectory(),
        p0,
        parameter_geometry=PhysicalGeometry(frequency=5.0),
    )
    assert (
        np.abs(slow._gamma_inv - ctrl._gamma_inv / 16.0).max()
        < 1e-12 * np.abs(ctrl._gamma_inv).max()
    )


def test_projection_is_the_metric_projection(physical, rng):
    """Pi(x) is in the set, leaves inside points alone, and satisfies the projection
    theorem in the metric Gamma: (x - Pi x)^T Gamma (y - Pi x) <= 0 for every y in the set,
    hence ||Pi x - y||_Gamma <= ||x - y||_Gamma (the Lyapunov function cannot grow)."""
    ctrl, metric, p0 = physical
    n_b = ctrl.robot.model.njoints - 1
    gamma = np.linalg.inv(ctrl._gamma_inv)
    inside = [perturb_parameters(ctrl.robot.model, p0, 0.5, seed=s) for s in range(20)]
    inside.append(ctrl.robot.parameters)
    moved = 0
    for trial in range(30):
        x = random_outside(rng, p0, n_b)
        px = metric.project(x.copy())
        assert metric.inside(px, tolerance=1e-10)
        assert physical_consistency(ctrl.robot.model, px) == []
        assert np.array_equal(metric.project(px.copy()), px)  # idempotent
        moved += not metric.inside(x)
        for y in inside:
            assert metric.inside(y)
            assert (x - px) @ gamma @ (y - px) <= 1e-10 * (x - px) @ gamma @ (x - px) + 1e-300
            assert (px - y) @ gamma @ (px - y) <= (x - y) @ gamma @ (x - y) * (1 + 1e-12)
        assert trial >= 0
    assert moved >= 25  # the test points were outside
    for y in inside:
        assert np.array_equal(metric.project(y.copy()), y)


def test_projection_keeps_the_margin(physical, rng):
    ctrl, metric, p0 = physical
    n_b = ctrl.robot.model.njoints - 1
    x = random_outside(rng, p0, n_b, spread=3.0)
    px = metric.project(x.copy())
    J = pseudo_inertia(px[: 10 * n_b].reshape(n_b, 10))
    W = pseudo_inertia(p0[: 10 * n_b].reshape(n_b, 10))
    for b in range(n_b):  # J_b >= eps W_b: the generalised eigenvalues
        lam = np.linalg.eigvals(np.linalg.solve(W[b], J[b])).real
        # the projection leaves eigenvalues within 1e-10 of the margin where they are
        # (_ROUNDING); measured: within 1.6e-12 of it (cond(W_b) ~ 2e5)
        assert lam.min() >= 1e-3 - 1e-10
        assert np.linalg.eigvalsh(J[b])[0] > 0  # positive definite
    assert np.all(px[10 * n_b :] >= 0)


def test_step_update_and_option_validation(seed_robot, physical):
    ctrl, metric, p0 = physical
    s = seed_robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    ctrl.reset()
    out = ctrl.step(0.0, s.q, s.v)
    ref = paper_trajectory()(0.0)
    e_m = s.theta - ref.position
    v_r = ref.velocity - ctrl.Lambda1 @ e_m
    a_r = ref.acceleration - ctrl.Lambda1 @ (s.theta_dot - ref.velocity)
    r = s.theta_dot - v_r
    Y = s.regressor(v_r, a_r)
    expected = metric.project(p0 - ctrl.period * ctrl._gamma_inv @ (Y.T @ r))
    assert np.abs(ctrl.parameters - expected).max() < 1e-12 * np.abs(p0).max()
    assert np.array_equal(out.p_hat, p0)
    traj = paper_trajectory()
    with pytest.raises(InvalidInputError, match="parameter_geometry"):
        AdaptiveHybridController(seed_robot, traj, p0, parameter_geometry="riemann")
    with pytest.raises(InvalidInputError, match="parameter_bounds"):
        AdaptiveHybridController(
            seed_robot, traj, p0, parameter_geometry="physical", parameter_bounds=None
        )
    with pytest.raises(InvalidInputError, match="scalar"):
        AdaptiveHybridController(
            seed_robot, traj, p0, parameter_geometry="physical", adaptation=np.ones(p0.size)
        )
    with pytest.raises(InvalidInputError, match="margin"):
        PhysicalGeometry(margin=1.0)
    with pytest.raises(InvalidInputError, match="frequency"):
        PhysicalGeometry(frequency=0.0)
    off = AdaptiveHybridController(
        seed_robot, traj, p0, parameter_geometry="physical", adaptation=0.0
    )
    assert not off.adapting


def test_projection_is_the_nearest_point(physical, rng):
    """Optimality: from Pi(x), any step towards x leaves the set (else a nearer point
    would exist); together with the projection theorem above this pins Pi down."""
    ctrl, metric, p0 = physical
    n_b = ctrl.robot.model.njoints - 1
    for _ in range(20):
        x = random_outside(rng, p0, n_b)
        if metric.inside(x):
            continue
        px = metric.project(x.copy())
        # a short step (the clipped eigenvalues of K(x) are between -1e3 and -1e-2 here)
        assert not metric.inside(px + 1e-7 * (x - px), tolerance=0.0)
