"""Pseudo-inertias' and the link checks' gaps that mutation testing found (docs/testing.md).

The basis (built at import, so called here) against Pinocchio's own pseudo-inertia, the
inverse map on batches of asymmetric matrices, the test's scale per body, the reasons in
physical terms (principal moments from Pinocchio's inertia), the natural metric's
regularisation of singular bodies, and the per-link and per-model problems on small
models built here.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial.transform import Rotation

import pcontrol.model.inertia as inertia_module
from pcontrol.errors import InvalidInputError
from pcontrol.model.inertia import check_bodies, dynamic_parameters, natural_metric, pseudo_inertia
from pcontrol.model.inertia_checks import _one_body_model, link_problems, model_problems


def body(mass, moments, c=(0.0, 0.0, 0.0), rotation=None):
    """Dynamic parameters (10,) of a body from its principal moments about its centre of
    mass (parallel axes; any signs, which pin.Inertia would refuse)."""
    R = np.eye(3) if rotation is None else rotation
    c = np.asarray(c, dtype=float)
    I_o = R @ np.diag(moments) @ R.T + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array(
        [mass, *(mass * c), I_o[0, 0], I_o[0, 1], I_o[1, 1], I_o[0, 2], I_o[1, 2], I_o[2, 2]]
    )


def pin_pseudo(pi):
    return pin.Inertia.FromDynamicParameters(np.asarray(pi)).toPseudoInertia().toMatrix()


def test_the_basis_is_pinocchios_pseudo_inertia():
    E = inertia_module._basis()  # the module's constant is built at import: build it again
    rng = np.random.default_rng(1)
    for _ in range(5):
        pi = body(
            rng.uniform(0.5, 2.0),
            rng.uniform(0.5, 1.0, 3),
            rng.normal(size=3),
            Rotation.random(random_state=rng).as_matrix(),
        )
        np.testing.assert_allclose(np.tensordot(pi, E, axes=1), pin_pseudo(pi), atol=1e-12)
        np.testing.assert_allclose(pseudo_inertia(pi), pin_pseudo(pi), atol=1e-12)
    np.testing.assert_array_equal(E, inertia_module.PSEUDO_INERTIA_BASIS)


def test_the_inverse_map_symmetrises_batches():
    rng = np.random.default_rng(2)
    pis = rng.normal(size=(3, 10))
    J = pseudo_inertia(pis)
    skew = rng.normal(size=(3, 4, 4))
    skew = skew - np.swapaxes(skew, -1, -2)
    np.testing.assert_allclose(dynamic_parameters(J + skew), pis, atol=1e-12)
    np.testing.assert_allclose(dynamic_parameters([list(map(list, J[0]))]), pis[:1], atol=1e-12)


def test_each_body_is_judged_at_its_own_scale():
    good = body(1.0, (1.0, 1.0, 1.0))
    big = body(1e6, (1e6, 1e6, 1e6))
    # a tiny body slightly outside the cone: -1e-9 of its own scale, 1e-15 absolute
    tiny_bad = body(1e-6, (1e-6, 1e-6, 2e-6 + 2e-15))
    # a large body whose smallest eigenvalue is -5e-13 of its scale: rounding, physical
    J = pseudo_inertia(big)
    lam, U = np.linalg.eigh(J)
    lam[0] = -5e-13 * lam[-1]
    big_rounded = dynamic_parameters((U * lam) @ U.T)
    check = check_bodies(np.array([good, big, tiny_bad, big_rounded]))
    assert check.physical.tolist() == [True, True, False, True]
    np.testing.assert_allclose(check.scale, np.abs(check.eigenvalues).max(axis=1))
    assert check.reasons[0] == check.reasons[1] == check.reasons[3] == ""
    assert check.reasons[2]
    # a small mass with inertia: massless relative to its scale, so not a body
    light = np.zeros(10)
    light[0] = 5e-13
    light[4] = light[6] = light[9] = 10.0  # Ixx, Iyy, Izz about the origin
    assert check_bodies(light).physical.tolist() == [False]
    assert check_bodies(np.zeros(10)).physical.tolist() == [True]  # the empty body


def test_reasons_in_physical_terms():
    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=rng).as_matrix()
    moments = np.array([1.23456, 1.5, 3.1])  # 3.1 > 1.23456 + 1.5: the triangle inequality
    pi = body(1.0, moments, (0.1, 0.2, 0.3), R)
    reason = check_bodies(pi).reasons[0]
    eig = np.linalg.eigvalsh(pin_pseudo(pi))
    assert reason == (
        f"principal moments {np.array2string(moments, precision=3)} kg m^2 violate the "
        f"triangle inequality: pseudo-inertia not positive semi-definite (eigenvalues "
        f"{np.array2string(eig, precision=3)})"
    )
    negative = np.array([-1.23456, 2.5, 2.75])
    pi = body(2.0, negative, (0.1, 0.0, 0.0), R)
    reason = check_bodies(pi).reasons[0]
    assert reason.startswith(
        f"inertia about the centre of mass not positive semi-definite (principal moments "
        f"{np.array2string(negative, precision=3)} kg m^2): "
    )
    pi = body(1.0, (1.0, 1.0, 1.0))
    pi[0] = 1e-301  # a mass below any scale: zero
    assert check_bodies(pi).reasons[0].startswith("zero mass with a nonzero first moment")
    pi[0] = -2.0
    assert check_bodies(pi).reasons[0].startswith("mass -2 kg < 0: ")


def test_natural_metric_regularises_singular_bodies():
    rod = body(0.5, (0.0, 0.2, 0.2))  # a rod: singular pseudo-inertia (lambda_max ~ 0.25)
    solid = body(3.0, (1.0, 2.0, 2.5))
    nearly = pseudo_inertia(body(10.0, (5.0, 5.0, 5.0)))
    lam, U = np.linalg.eigh(nearly)
    lam[0] = 0.5e-9 * lam[-1]  # singular by the 1e-9 rule at a scale of ~10
    nearly = dynamic_parameters((U * lam) @ U.T)
    metric = natural_metric(np.array([rod, solid, nearly]))
    assert metric.singular.tolist() == [True, False, True]
    for k, pi in enumerate((rod, solid, nearly)):
        J = pseudo_inertia(pi)
        top = np.linalg.eigvalsh(J)[-1]
        shift = 1e-6 * top if metric.singular[k] else 0.0
        np.testing.assert_allclose(metric.W[k], J + shift * np.eye(4), atol=1e-15 * max(1, top))
        np.testing.assert_allclose(
            metric.W_half[k] @ metric.W_half[k], metric.W[k], atol=1e-12 * top
        )
        np.testing.assert_allclose(metric.W_inv_half[k] @ metric.W_half[k], np.eye(4), atol=1e-8)
    bad = body(1.0, (1.0, 1.0, 3.0))
    with pytest.raises(InvalidInputError) as info:
        natural_metric(np.array([solid, bad]))
    err = info.value
    assert (err.name, err.expected, err.received) == ("pi", "pseudo-inertias >= 0", [1])
    assert (
        str(err)
        == "the natural metric needs physical bodies; bodies [1] are not: "
        + check_bodies(bad).reasons[0]
    )


# ---------------------------------------------------------------------- link checks
def test_the_one_body_helper_model():
    model = _one_body_model()
    assert (model.njoints, model.nv, model.names[1]) == (2, 1, "body")
    assert model.joints[1].shortname() == "JointModelRZ"
    assert model.parents[1] == 0
    assert model.jointPlacements[1].isIdentity()


def test_link_problems_words_and_scale():
    rng = np.random.default_rng(4)
    R = Rotation.random(random_state=rng).as_matrix()
    assert link_problems(1.0, R @ np.diag([1.0, 2.0, 2.999]) @ R.T) == []
    triangle = np.diag([1.0, 1.0, 3.0])
    words = link_problems(1.0, triangle)
    assert words == [
        "principal moments [1. 1. 3.] kg m^2 violate the triangle inequality: pseudo-inertia "
        "not positive semi-definite (eigenvalues [-0.5  1.   1.5  1.5])"
    ]
    # tiny masses are checked per unit mass (an absolute tolerance would pass them)
    assert link_problems(1e-9, 1e-9 * triangle) == [words[0] + " (per unit mass)"]
    assert link_problems(1e-9, 1e-9 * R @ np.diag([1.0, 2.0, 2.999]) @ R.T) == []
    assert link_problems(2.0, 2.0 * triangle)[0].endswith(")")  # no per-unit-mass suffix
    assert "(per unit mass)" not in link_problems(2.0, 2.0 * triangle)[0]
    # an off-diagonal entry in x z: physical; the same in y z would break the triangle
    assert link_problems(1.0, np.array([[1.0, 0.0, 0.6], [0.0, 2.0, 0.0], [0.6, 0.0, 2.0]])) == []
    assert link_problems(1.0, np.array([[1.0, 0.0, 0.0], [0.0, 2.0, 0.6], [0.0, 0.6, 2.0]]))
    assert link_problems(-0.3, np.eye(3)) == ["mass -0.3 < 0"]
    assert link_problems(0.0, np.eye(3))[0].startswith("zero mass with a nonzero rotational")
    assert link_problems(0.0, np.zeros((3, 3))) == []


def two_body_model():
    model = pin.Model()
    inertia = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 1.0]))
    for name in ("j1", "j2"):
        j = model.addJoint(model.njoints - 1, pin.JointModelRZ(), pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame("link_a", 1, 0, pin.SE3.Identity(), pin.FrameType.BODY))
    model.addFrame(pin.Frame("tool", 2, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    return model


def test_model_problems_on_small_models():
    model = two_body_model()
    assert model_problems(model) == []
    bad = pin.Model(model)
    bad.inertias[2] = pin.Inertia(1.0, np.zeros(3), np.diag([1.0, 1.0, 3.0]))
    ((where, what),) = model_problems(bad)
    assert where == "j2"
    assert what.startswith("principal moments")
    assert model_problems(bad, physical=False) == []
    bad.inertias[1] = pin.Inertia(np.nan, np.zeros(3), np.eye(3))
    assert [p[0] for p in model_problems(bad)] == ["link_a", "j2", "parameters"]
    assert model_problems(bad)[0] == ("link_a", "non-finite inertia")
    moved = pin.Model(model)
    moved.jointPlacements[1] = pin.SE3(np.eye(3), np.array([np.nan, 0.0, 0.0]))
    assert ("j1", "non-finite joint placement") in model_problems(moved)
    moved = pin.Model(model)
    frame = moved.frames[moved.getFrameId("tool")]
    frame.placement = pin.SE3(np.eye(3), np.array([0.0, np.inf, 0.0]))
    moved.frames[moved.getFrameId("tool")] = frame
    assert model_problems(moved) == [("tool", "non-finite frame placement")]
    for armature, physical, reported in (
        ([-1.0, 0.0], True, True),
        ([-1.0, 0.0], False, False),
        ([np.nan, 0.0], False, True),
    ):
        arm = pin.Model(model)
        arm.armature = np.array(armature)
        assert ("armature" in [p[0] for p in model_problems(arm, physical=physical)]) == reported
    limits = pin.Model(model)
    limits.effortLimit = np.array([np.nan, 1.0])
    assert model_problems(limits) == [("effortLimit", "NaN")]


def test_dynamic_parameters_read_the_symmetric_part():
    # an antisymmetric part of J carries no parameter; stacked (..., 4, 4) as a single one
    rng = np.random.default_rng(7)
    pi = rng.normal(size=(2, 10))
    skew = rng.normal(size=(2, 4, 4))
    skew -= np.swapaxes(skew, -1, -2)
    J = np.stack([pseudo_inertia(p) for p in pi]) + skew
    np.testing.assert_allclose(dynamic_parameters(J), pi, atol=1e-12)
    np.testing.assert_allclose(dynamic_parameters(J[1]), pi[1], atol=1e-12)


def test_link_problems_read_each_product_of_inertia():
    # I_xz = 1.5 (not I_yz): principal moments 0.5, 2, 3.5 break the triangle inequality
    inertia = np.array([[2.0, 0.0, 1.5], [0.0, 2.0, 0.0], [1.5, 0.0, 2.0]])
    moments = np.linalg.eigvalsh(inertia)
    assert moments[0] + moments[1] < moments[2]
    assert link_problems(1.0, inertia)
    assert link_problems(1.0, inertia.T[[1, 0, 2]][:, [1, 0, 2]]) != []  # I_yz = 1.5 too
    assert link_problems(1.0, np.diag([2.0, 2.0, 2.0])) == []


def test_a_zero_principal_moment_that_breaks_the_triangle_inequality():
    # moments 0, 1, 3 (a rod-like 0, but 0 + 1 < 3): positive semi-definite, so the reason
    # is the triangle inequality, not an indefinite inertia
    moments = np.array([0.0, 1.0, 3.0])
    pi = body(1.0, moments)
    reason = check_bodies(pi).reasons[0]
    assert reason.startswith(
        f"principal moments {np.array2string(moments, precision=3)} kg m^2 violate the "
        "triangle inequality: "
    )


def test_the_inverse_map_on_a_batch_of_batches():
    # (..., 4, 4) with two leading axes: (2, 3) bodies at once, each Pinocchio's own
    rng = np.random.default_rng(8)
    masses = rng.uniform(0.5, 2.0, size=6)
    pis = np.array([body(m, rng.uniform(1.0, 1.5, 3), rng.normal(size=3)) for m in masses])
    J = np.array([pin_pseudo(p) for p in pis]).reshape(2, 3, 4, 4)
    # measured error 7e-15 on parameters up to 11
    np.testing.assert_allclose(dynamic_parameters(J), pis.reshape(2, 3, 10), atol=1e-13)
