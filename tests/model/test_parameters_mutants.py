"""Dynamic parameters' gaps that mutation testing found (docs/testing.md).

Massless bodies with off-diagonal inertia (against Pinocchio's inertia about the origin),
link parameters round trips, the names of multi-DoF armatures, the perturbation's factors,
the scales' groups and floor, and every refusal's context.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcontrol.errors import InvalidInputError
from pcontrol.model.inertia import dynamic_parameters, pseudo_inertia
from pcontrol.model.parameters import (
    LinkParameters,
    link_parameters,
    model_parameters,
    parameter_names,
    parameter_scales,
    parameters_from_links,
    perturb_parameters,
    physical_consistency,
    require_physical,
)


def ball_model():
    """A revolute body and a spherical one (three armatures)."""
    model = pin.Model()
    for name, joint in (("hinge", pin.JointModelRZ()), ("ball", pin.JointModelSpherical())):
        j = model.addJoint(model.njoints - 1, joint, pin.SE3.Identity(), name)
        model.appendBodyToJoint(
            j, pin.Inertia(1.0, np.array([0.1, 0.0, 0.0]), np.eye(3)), pin.SE3.Identity()
        )
    return model


def test_massless_bodies_keep_their_inertia():
    """A massless entry (not physical, but readable) keeps its inertia's entries."""
    model = ball_model()
    I_o = np.array([[2.0, 0.3, -0.2], [0.3, 1.5, 0.1], [-0.2, 0.1, 1.8]])
    p = model_parameters(model)
    p[10:20] = [
        0.0,
        0.0,
        0.0,
        0.0,
        I_o[0, 0],
        I_o[0, 1],
        I_o[1, 1],
        I_o[0, 2],
        I_o[1, 2],
        I_o[2, 2],
    ]
    links = link_parameters(model, p)
    np.testing.assert_allclose(links[1].inertia, I_o, atol=1e-15)
    assert links[1].mass == 0.0
    np.testing.assert_array_equal(links[1].com, np.zeros(3))


def test_link_parameters_round_trip(seed):
    links = link_parameters(seed.model)
    p = model_parameters(seed.model)
    np.testing.assert_allclose(parameters_from_links(seed.model, links), p, atol=1e-15)
    other = p.copy()
    other[0] *= 2.0
    assert link_parameters(seed.model, other)[0].mass == pytest.approx(2 * links[0].mass)
    arm = np.linspace(0.1, 0.6, seed.n)
    np.testing.assert_array_equal(parameters_from_links(seed.model, links, arm)[-seed.n :], arm)
    with pytest.raises(InvalidInputError) as info:
        parameters_from_links(seed.model, links, arm[:3])
    assert info.value.name == "armature"
    for bad, received in ((links[:2], 2), ("links", "str")):
        with pytest.raises(InvalidInputError) as info:
            parameters_from_links(seed.model, bad)
        err = info.value
        assert (err.name, err.expected, err.received) == ("links", 6, received)
        assert str(err) == f"links: need a list of 6 LinkParameters (one per body), got {received}"
    broken = list(links)
    for field, value, name in (
        (None, 3, "links[2]"),
        ("mass", "a", "links[2].mass"),
        ("com", [0.0, 0.0], "links[2].com"),
        ("inertia", np.eye(2), "links[2].inertia"),
    ):
        broken[2] = (
            value if field is None else LinkParameters(**{**links[2].__dict__, field: value})
        )
        with pytest.raises(InvalidInputError) as info:
            parameters_from_links(seed.model, broken)
        assert info.value.name == name


def test_names_of_multi_dof_armatures():
    names = parameter_names(ball_model())
    assert names[-4:] == (
        "hinge.armature",
        "ball[0].armature",
        "ball[1].armature",
        "ball[2].armature",
    )
    assert len(names) == 20 + 4


def test_perturbation_factors(seed):
    p = model_parameters(seed.model)
    nb = seed.model.njoints - 1
    for seed_value in (None, 7):
        out = perturb_parameters(seed.model, relative_error=0.2, seed=seed_value)
        ratio = out[: 10 * nb].reshape(nb, 10)[:, 0] / p[: 10 * nb].reshape(nb, 10)[:, 0]
        if seed_value is None:
            np.testing.assert_allclose(ratio, 1.2)
        else:
            expected = 1.0 + 0.2 * np.random.default_rng(7).uniform(-1.0, 1.0, nb + seed.n)
            np.testing.assert_allclose(ratio, expected[:nb])
            np.testing.assert_allclose(out[10 * nb :], p[10 * nb :] * expected[nb:])
    fixed = perturb_parameters(seed.model, relative_error=0.2, armature=False)
    np.testing.assert_array_equal(fixed[10 * nb :], p[10 * nb :])
    np.testing.assert_array_equal(perturb_parameters(seed.model, relative_error=0.0), p)
    for value in (-0.1, 1.0):
        with pytest.raises(InvalidInputError) as info:
            perturb_parameters(seed.model, relative_error=value)
        err = info.value
        assert (err.name, err.expected, err.received) == ("relative_error", "[0, 1)", value)
        assert str(err) == f"relative_error must be in [0, 1), got {value}"
    for kwargs, name in (
        ({"seed": -1}, "seed"),
        ({"seed": 2**63}, "seed"),
        ({"armature": "x"}, "armature"),
    ):
        with pytest.raises(InvalidInputError) as info:
            perturb_parameters(seed.model, **kwargs)
        assert info.value.name == name
    perturb_parameters(seed.model, seed=2**63 - 1)


def test_scales_by_group_with_a_floor(seed):
    p = model_parameters(seed.model)
    nb = seed.model.njoints - 1
    scales = parameter_scales(seed.model)
    np.testing.assert_array_equal(parameter_scales(seed.model, p), scales)
    masses = p[0 : 10 * nb : 10]
    np.testing.assert_allclose(
        scales[0 : 10 * nb : 10], np.maximum(np.abs(masses), 0.1 * np.sqrt(np.mean(masses**2)))
    )
    zero = p.copy()
    zero[1] = 0.0  # a zero first moment still moves: the floor of its group
    moments = np.array([zero[10 * b + i] for b in range(nb) for i in (1, 2, 3)])
    assert parameter_scales(seed.model, zero, floor=0.5)[1] == pytest.approx(
        0.5 * np.sqrt(np.mean(moments**2))
    )
    assert parameter_scales(seed.model, zero, floor=0.0)[1] == 0.0
    for kwargs, name in (
        ({"floor": -1.0}, "floor"),
        ({"floor": "a"}, "floor"),
        ({"p": np.zeros(3)}, "p"),
    ):
        with pytest.raises(InvalidInputError) as info:
            parameter_scales(seed.model, **kwargs)
        assert info.value.name == name
    with pytest.raises(InvalidInputError, match="overflow") as info:
        parameter_scales(seed.model, np.full(p.size, 1e151))
    assert (info.value.name, info.value.expected) == ("p", "|p| <= 1e150")


def test_consistency_and_its_errors(seed):
    p = model_parameters(seed.model)
    assert physical_consistency(seed.model, p) == []
    bad = p.copy()
    bad[-1] = -1e-3
    assert physical_consistency(seed.model, bad) == [
        f"negative armature at velocity indices [{seed.n - 1}]"
    ]
    assert physical_consistency(seed.model, bad, tolerance=1e-2) == []
    with pytest.raises(InvalidInputError) as info:
        physical_consistency(seed.model, p, tolerance=-1.0)
    assert info.value.name == "tolerance"
    with pytest.raises(InvalidInputError) as info:
        require_physical(seed.model, bad, "estimate")
    err = info.value
    assert err.name == "estimate"
    assert err.expected == "every body's pseudo-inertia positive semi-definite, armatures >= 0"
    assert err.received == [f"negative armature at velocity indices [{seed.n - 1}]"]
    with pytest.raises(InvalidInputError) as info:
        require_physical(seed.model, p[:4], "estimate")
    assert info.value.name == "estimate"
    with pytest.raises(InvalidInputError) as info:
        model_parameters("model")
    assert (info.value.name, info.value.expected) == ("model", "a pinocchio.Model")


def test_scales_bounds(seed):
    p = model_parameters(seed.model)
    parameter_scales(seed.model, p, floor=1.0)
    with pytest.raises(InvalidInputError) as info:
        parameter_scales(seed.model, p, floor=1.5)
    assert info.value.name == "floor"
    huge = p.copy()
    huge[3] = -1e200
    with pytest.raises(InvalidInputError) as info:
        parameter_scales(seed.model, huge)
    assert info.value.received == 1e200


def lever_model():
    """Three bodies: a centre of mass off the x axis (h_x = 0), one at the joint (h = 0),
    one on the x axis; the first moments differ, to tell the bodies' slices apart."""
    model = pin.Model()
    for name, lever in (
        ("off_axis", [0.0, 0.1, -0.05]),
        ("at_joint", [0.0, 0.0, 0.0]),
        ("on_axis", [0.3, 0.0, 0.0]),
    ):
        j = model.addJoint(model.njoints - 1, pin.JointModelRZ(), pin.SE3.Identity(), name)
        inertia = pin.Inertia(2.0, np.array(lever), np.diag([0.1, 0.2, 0.25]))
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    return model


def test_link_parameters_of_any_centre_of_mass():
    """mass and centre of mass as built (c = h / m: the lever given to pin.Inertia), for a
    first moment with h_x = 0 and for none at all."""
    model = lever_model()
    levers = ([0.0, 0.1, -0.05], [0.0, 0.0, 0.0], [0.3, 0.0, 0.0])
    for link, lever in zip(link_parameters(model), levers, strict=True):
        assert link.mass == 2.0
        np.testing.assert_allclose(link.com, lever, rtol=1e-15, atol=1e-17)
        np.testing.assert_allclose(link.inertia, np.diag([0.1, 0.2, 0.25]), atol=1e-15)


def test_a_body_without_a_centre_of_mass_is_named_with_its_first_moment():
    """The refusal names the body, its mass and its own first moment (not a neighbour's)."""
    model = lever_model()
    p = model_parameters(model)
    p[10] = 0.0  # at_joint loses its mass and gets a first moment
    p[11:14] = [0.25, -0.5, 0.125]
    with pytest.raises(InvalidInputError) as info:
        link_parameters(model, p)
    err = info.value
    assert (err.name, err.expected, err.received) == (
        "p",
        "bodies with a finite centre of mass and inertia",
        "at_joint",
    )
    assert str(err) == (
        "link_parameters: body 'at_joint' of p has no finite centre of mass or inertia "
        "(mass 0, first moment [0.25, -0.5, 0.125])"
    )


def test_physical_steps_tolerance_and_refusals(seed):
    """The tolerance reaches the bodies' test and bounds the armatures inclusively; it must
    lie in [0, 1]; a malformed P is refused with its shape."""
    from pcontrol.model.parameters import physical_steps

    model, p = seed.model, seed.parameters
    nb = model.njoints - 1
    P = np.array([p, p, p])
    P[1, 10 * nb] = -1e-3  # an armature exactly at the tolerance below: physical
    # body 1 pushed to a smallest pseudo-inertia eigenvalue of -tolerance / 2 (relative)
    J = pseudo_inertia(P[2, :10][None, :])[0]
    eig, vec = np.linalg.eigh(J)
    target = -0.5e-3 * np.abs(eig).max()
    P[2, :10] = dynamic_parameters((J + (target - eig[0]) * np.outer(vec[:, 0], vec[:, 0]))[None])[
        0
    ]
    want = [not physical_consistency(model, row, 1e-3) for row in P]
    assert want == [True, True, True]
    np.testing.assert_array_equal(physical_steps(model, P, tolerance=1e-3), want)
    assert physical_steps(model, P).tolist() == [True, False, False]  # default 1e-12
    for bad in (1.5, -0.1):
        with pytest.raises(InvalidInputError) as info:
            physical_steps(model, P, tolerance=bad)
        assert info.value.name == "tolerance"
    with pytest.raises(InvalidInputError) as info:
        physical_steps(model, P[:, 1:])
    n_p = P.shape[1]
    assert (info.value.expected, info.value.received) == (f"(T, {n_p})", (3, n_p - 1))
