"""Dynamic parameters: layout, physical round trip, perturbation, consistency checks."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError, link_parameters, parameters_from_links, perturb_parameters
from pcontrol.model.parameters import parameter_names, physical_consistency


def test_layout_and_names(seed_robot):
    p = seed_robot.parameters
    assert p.shape == (6 * 10 + 6,)
    names = parameter_names(seed_robot.model)
    assert names[:3] == ("proximal1.m", "proximal1.mcx", "proximal1.mcy")
    assert names[10] == "distal1.m"
    assert names[-6] == "theta1.armature"
    # distal1 carries the 0.2 kg rod and the 0.3 kg end-effector point mass at 0.25 m
    assert p[10] == pytest.approx(0.5, abs=1e-15)
    assert p[11] == pytest.approx(0.2 * 0.125 + 0.3 * 0.25, abs=1e-15)
    assert p[60:].tolist() == [0.002, 0, 0.002, 0, 0.002, 0]


def test_physical_round_trip(seed_robot):
    links = link_parameters(seed_robot.model)
    assert links[0].name == "proximal1"
    assert links[0].mass == pytest.approx(0.3)
    assert np.allclose(links[0].com, [0.125, 0, 0], atol=1e-16)
    assert links[0].inertia[2, 2] == pytest.approx(0.3 * 0.25**2 / 12, rel=1e-14)
    p = parameters_from_links(seed_robot.model, links)
    assert np.abs(p - seed_robot.parameters).max() < 1e-16


def test_perturbation(seed_robot):
    p = seed_robot.parameters
    wrong = perturb_parameters(seed_robot.model, relative_error=0.1)
    assert np.allclose(wrong, 1.1 * p, rtol=1e-15, atol=0)
    a = perturb_parameters(seed_robot.model, relative_error=0.3, seed=7)
    b = perturb_parameters(seed_robot.model, relative_error=0.3, seed=7)
    c = perturb_parameters(seed_robot.model, relative_error=0.3, seed=8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    ratio = a[p != 0] / p[p != 0]
    assert ratio.min() >= 0.7 - 1e-12
    assert ratio.max() <= 1.3 + 1e-12
    # every body keeps its centre of mass
    for lp0, lp1 in zip(
        link_parameters(seed_robot.model), link_parameters(seed_robot.model, a), strict=True
    ):
        assert np.allclose(lp0.com, lp1.com, atol=1e-15)
    assert physical_consistency(seed_robot.model, a) == []
    with pytest.raises(InvalidInputError):
        perturb_parameters(seed_robot.model, relative_error=1.5)


def test_consistency_checks(seed_robot):
    p = seed_robot.parameters.copy()
    p[0] = -0.3
    assert any("mass" in msg for msg in physical_consistency(seed_robot.model, p))
    with pytest.raises(InvalidInputError, match="physically inconsistent"):
        seed_robot.with_parameters(p)
    p = seed_robot.parameters.copy()
    p[9] = -1.0  # Izz of proximal1 about its joint: negative
    assert any(
        "semi-definite" in msg or "triangle" in msg
        for msg in physical_consistency(seed_robot.model, p)
    )
    with pytest.raises(InvalidInputError, match="shape"):
        seed_robot.with_parameters(p[:-1])


def test_massless_bodies_round_trip(seed_robot):
    """A massless body (e.g. inside a universal joint) survives p -> model -> p."""
    p = seed_robot.parameters.copy()
    p[50:60] = 0.0  # distal3 (joint phi3) massless and inertia-free
    robot = seed_robot.with_parameters(p)
    assert np.all(np.isfinite(robot.parameters))
    assert np.abs(robot.parameters - p).max() < 1e-15
    links = link_parameters(robot.model)
    assert links[5].name == "distal3"
    assert links[5].mass == 0.0
    assert np.all(np.isfinite(links[5].com))


def test_one_physical_check_everywhere(seed_robot):
    """Loading, with_parameters, perturb_parameters and the controllers use the same
    pseudo-inertia test: a body that breaks only the triangle inequality (each moment >= 0,
    the inertia PSD) is refused by all of them, with the body's name."""
    import pinocchio as pin

    from pcontrol import AdaptiveHybridController, paper_trajectory

    p = seed_robot.parameters.copy()
    # proximal1 (body 0): moments (1, 1, 3) e-3 about its centre: PSD, but 1 + 1 < 3
    com = link_parameters(seed_robot.model)[0].com
    p[:10] = pin.Inertia(0.3, com, np.diag([1e-3, 1e-3, 3e-3])).toDynamicParameters()
    problems = physical_consistency(seed_robot.model, p)
    assert len(problems) == 1
    assert problems[0].startswith("proximal1:")
    assert "triangle" in problems[0]
    with pytest.raises(InvalidInputError, match="proximal1"):
        seed_robot.with_parameters(p)
    with pytest.raises(InvalidInputError, match="proximal1"):
        perturb_parameters(seed_robot.model, p, relative_error=0.1)
    with pytest.raises(InvalidInputError, match="proximal1"):
        AdaptiveHybridController(seed_robot, paper_trajectory(), p)
    p = seed_robot.parameters.copy()
    p[-1] = -1e-3
    assert any("armature" in msg for msg in physical_consistency(seed_robot.model, p))


def test_lamina_bodies_are_physical():
    """The planar platform of 3rrr is a lamina (singular pseudo-inertia): physical."""
    import pcontrol

    robot = pcontrol.load_robot("3rrr")
    assert physical_consistency(robot.model, robot.parameters) == []
    assert physical_consistency(robot.model, perturb_parameters(robot.model, seed=1)) == []


def test_link_parameters_of_non_physical_p_convert_or_say_why(seed_robot):
    """p need not be physical here: a negative mass converts, a massless body too."""
    p = seed_robot.parameters.copy()
    p[0] = -0.3  # proximal1's mass; its first moment 0.0375 stays: com = h / m
    link = link_parameters(seed_robot.model, p)[0]
    assert link.mass == -0.3
    np.testing.assert_allclose(link.com, [0.0375 / -0.3, 0.0, 0.0], rtol=1e-15)
    # rotational inertia about the com: I_o - m (|c|^2 I - c c^T) (the parallel-axis rule)
    c = link.com
    i_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    np.testing.assert_allclose(
        link.inertia, i_o - p[0] * (c @ c * np.eye(3) - np.outer(c, c)), atol=1e-17
    )
    p = seed_robot.parameters.copy()
    p[:4] = 0.0  # massless, no first moment
    p[4] = -1.0  # a negative inertia (pin.Inertia would raise RuntimeError)
    link = link_parameters(seed_robot.model, p)[0]
    assert link.mass == 0.0
    assert not link.com.any()
    assert link.inertia[0, 0] == -1.0
    p[1] = 0.1  # a first moment without a mass: no centre of mass
    with pytest.raises(InvalidInputError, match="no finite centre of mass") as info:
        link_parameters(seed_robot.model, p)
    assert info.value.name == "p"


def test_physical_steps_are_the_rows_verdicts(seed_robot):
    """physical_steps(P)[t] == not physical_consistency(P[t]) on every kind of failure, at
    and around the tolerance; rows are judged independently."""
    from pcontrol.model.parameters import physical_steps

    model, p = seed_robot.model, seed_robot.parameters
    nb = model.njoints - 1
    rows = [p.copy() for _ in range(9)]
    rows[1][0] = -0.3  # a negative mass
    rows[2][10 * 2 + 9] = -1.0  # a negative moment: not positive semi-definite
    rows[3][10 * 1 : 10 * 2] = 0.0
    rows[3][10 * 1 + 1] = 1e-3  # no mass, a first moment
    rows[4][10 * 1 : 10 * 2] = 0.0  # an empty body: physical
    rows[5][10 * nb] = -1e-13  # an armature within the tolerance
    rows[6][10 * nb + 1] = -1e-9  # one beyond it
    rows[7][10 * (nb - 1) + 4 : 10 * nb] = [1.0, 0.0, 1.0, 0.0, 0.0, 3.0]  # triangle
    rows[8][-1] = 0.0
    P = np.array(rows)
    want = np.array([not physical_consistency(model, row) for row in P])
    assert want.tolist() == [True, False, False, False, True, True, False, False, True]
    np.testing.assert_array_equal(physical_steps(model, P), want)
    np.testing.assert_array_equal(physical_steps(model, P[::-1]), want[::-1])
    loose = physical_steps(model, P, tolerance=1e-6)
    assert loose[6]
    np.testing.assert_array_equal(loose, [not physical_consistency(model, r, 1e-6) for r in P])
    assert physical_steps(model, P[:0]).shape == (0,)
    with pytest.raises(InvalidInputError, match=r"P must be \(T, ") as info:
        physical_steps(model, P[:, :-1])
    assert info.value.name == "P"
    with pytest.raises(InvalidInputError):
        physical_steps(model, P[0])  # one row is (1, n_p)
