"""Pseudo-inertia matrices: Pinocchio as the oracle, the physical test against the three
scalar conditions it replaces, and the natural metric against its trace formula."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcontrol.model.inertia import (
    PSEUDO_INERTIA_BASIS,
    check_bodies,
    dynamic_parameters,
    natural_metric,
    pseudo_inertia,
)


def random_bodies(rng, count):
    """Random rigid bodies (count, 10): second moments a, b, c > 0 about the centre of mass
    give principal moments b + c, a + c, a + b (a box of point masses), rotated."""
    out = []
    for _ in range(count):
        a, b, c = rng.uniform(0.01, 1.0, 3)
        R = pin.exp3(rng.normal(size=3))
        i_c = R @ np.diag([b + c, a + c, a + b]) @ R.T
        out.append(
            pin.Inertia(rng.uniform(0.1, 3.0), rng.normal(size=3), i_c).toDynamicParameters()
        )
    return np.array(out)


def scalar_conditions(pi):
    """The three scalar tests of a body: m > 0, I_c PSD, triangle inequality (oracle)."""
    m = pi[0]
    if m <= 0:
        return False
    c = pi[1:4] / m
    i_o = np.array([[pi[4], pi[5], pi[7]], [pi[5], pi[6], pi[8]], [pi[7], pi[8], pi[9]]])
    i_c = i_o - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    e = np.linalg.eigvalsh(i_c)
    return bool(e[0] >= 0 and e[0] + e[1] >= e[2])


def test_pseudo_inertia_is_pinocchios(rng):
    pi = random_bodies(rng, 20)
    J = pseudo_inertia(pi)
    for p, mine in zip(pi, J, strict=True):
        theirs = pin.Inertia.FromDynamicParameters(p).toPseudoInertia().toMatrix()
        assert np.abs(mine - theirs).max() < 1e-14
    assert np.abs(dynamic_parameters(J) - pi).max() < 1e-13 * np.abs(pi).max()
    # linear: J(pi) = sum pi_i E_i
    assert np.abs(np.einsum("bi,ijk->bjk", pi, PSEUDO_INERTIA_BASIS) - J).max() < 1e-15


def test_the_lmi_is_the_three_scalar_conditions(rng):
    """Random bodies near the boundary: J >= 0 exactly when m > 0, I_c >= 0 and the
    triangle inequality hold (Wensing, Kim and Slotine's theorem)."""
    agree = 0
    for _ in range(400):
        m = rng.uniform(0.1, 2.0)
        c = rng.normal(size=3) * 0.2
        moments = rng.uniform(-0.2, 1.0, 3)  # some negative, some breaking the triangle
        R = pin.exp3(rng.normal(size=3))
        i_c = R @ np.diag(moments) @ R.T
        pi = pin.Inertia(m, c, np.eye(3)).toDynamicParameters()  # layout, then the inertia
        i_o = i_c + m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        pi[[4, 5, 6, 7, 8, 9]] = i_o[[0, 0, 1, 0, 1, 2], [0, 1, 1, 2, 2, 2]]
        verdict = bool(check_bodies(pi[None], tolerance=0.0).physical[0])
        assert verdict == scalar_conditions(pi)
        agree += verdict
    assert 50 < agree < 350  # both sides of the boundary were sampled


def test_reasons_name_the_physics():
    rod = pin.Inertia(0.3, np.array([0.1, 0, 0]), np.diag([1e-6, 2e-3, 2e-3]))
    pi = rod.toDynamicParameters()
    assert check_bodies(pi).physical[0]
    negative = pi * -1.0
    assert "mass" in check_bodies(negative).reasons[0]
    triangle = pin.Inertia(0.3, np.zeros(3), np.diag([1e-3, 1e-3, 3e-3])).toDynamicParameters()
    check = check_bodies(triangle)
    assert not check.physical[0]
    assert "triangle" in check.reasons[0]
    # pin.Inertia refuses a negative moment: the pseudo-inertia of I_c = diag(-1, 1, 1) e-3
    sigma = 0.5 * 1e-3 * np.eye(3) - np.diag([-1e-3, 1e-3, 1e-3])
    not_psd = dynamic_parameters(np.block([[sigma, np.zeros((3, 1))], [np.zeros((1, 3)), 0.3]]))
    assert "semi-definite" in check_bodies(not_psd).reasons[0]
    massless = np.zeros(10)
    assert check_bodies(massless).physical[0]  # the empty body
    massless[9] = 1e-3
    assert "zero mass" in check_bodies(massless).reasons[0]
    # a lamina (zero thickness) and a point mass: singular pseudo-inertias, physical
    lamina = pin.Inertia(0.3, np.zeros(3), np.diag([1e-3, 2e-3, 3e-3])).toDynamicParameters()
    point = pin.Inertia(0.3, np.array([0.2, 0.1, 0]), np.zeros((3, 3))).toDynamicParameters()
    check = check_bodies(np.array([lamina, point]))
    assert check.physical.all()
    assert np.abs(check.eigenvalues[:, 0]).max() < 1e-15


def test_natural_metric_is_the_trace_formula(rng):
    pi = random_bodies(rng, 5)
    metric = natural_metric(pi)
    for b in range(5):
        W_inv = np.linalg.inv(pseudo_inertia(pi[b]))
        for _ in range(3):
            d = rng.normal(size=10)
            dJ = pseudo_inertia(d)
            expected = np.trace(W_inv @ dJ @ W_inv @ dJ)
            assert abs(d @ metric.G[b] @ d - expected) < 1e-10 * abs(expected)
        assert np.abs(metric.W_half[b] @ metric.W_half[b] - metric.W[b]).max() < 1e-13
    assert not metric.singular.any()


def test_natural_metric_is_the_hessian_of_the_log_det_divergence(rng):
    """Lee, Kwon and Park's divergence D(P || Q) = log det Q / det P + tr(Q^-1 P) - 4 has
    Hessian G at P = Q (second differences)."""
    pi = random_bodies(rng, 1)[0]
    W = pseudo_inertia(pi)
    G = natural_metric(pi[None]).G[0]

    def divergence(x):
        P = pseudo_inertia(pi + x)
        return (
            np.linalg.slogdet(W)[1] - np.linalg.slogdet(P)[1] + np.trace(np.linalg.solve(W, P)) - 4
        )

    d = rng.normal(size=10) * 1e-4 * np.abs(pi).max()
    h = 1.0
    second = (divergence(h * d) - 2 * divergence(0 * d) + divergence(-h * d)) / h**2
    # fourth-order terms ~ (1e-4)^2 relative, rounding ~ 1e-16 / 1e-8
    assert abs(second - d @ G @ d) < 1e-6 * abs(d @ G @ d)


def test_singular_bodies_get_a_regularised_metric():
    lamina = pin.Inertia(0.3, np.zeros(3), np.diag([1e-3, 2e-3, 3e-3])).toDynamicParameters()
    metric = natural_metric(lamina[None])
    assert metric.singular[0]
    assert np.linalg.eigvalsh(metric.G[0])[0] > 0


@pytest.mark.parametrize("tolerance", [0.0, 1e-12])
def test_every_bundled_body_is_physical(robot, tolerance):
    nb = robot.model.njoints - 1
    assert check_bodies(robot.parameters[: 10 * nb].reshape(nb, 10), tolerance).physical.all()
