"""Coordinates' gaps that mutation testing found (docs/testing.md).

Names to indices with their errors' context, one-DoF checks on a small model with a
continuous and a spherical joint, the independent coordinates (given, refused, chosen by
enumeration and by the pivoted QR fallback) and configurations given as mappings.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg

import pcontrol.model.coordinates as coordinates
from pcontrol.errors import InvalidInputError, RobotDescriptionError, UnknownNameError
from pcontrol.model.coordinates import (
    choose_independent,
    frame_id,
    joint_id,
    one_dof_indices,
    q_index,
    resolve_configuration,
    resolve_independent,
    v_index,
)
from pcontrol.model.singularity import SingularityThresholds


@pytest.fixture(scope="module")
def mixed_model():
    """A revolute 'r', a continuous 'c' (nq 2, nv 1) and a spherical 's' joint."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    for name, joint in (
        ("r", pin.JointModelRZ()),
        ("c", pin.JointModelRUBZ()),
        ("s", pin.JointModelSpherical()),
    ):
        j = model.addJoint(0, joint, pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    return model


def a_home(robot):
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, robot.home)
    pin.updateFramePlacements(robot.model, data)
    return robot.kinematics.jacobian(data)


def test_names_to_indices_say_where(mixed_model):
    with pytest.raises(InvalidInputError) as info:
        joint_id(mixed_model, 3)
    assert info.value.name == "joint"
    for lookup in (joint_id, q_index, v_index, lambda m, j, w: one_dof_indices(m, j, w)):
        with pytest.raises(UnknownNameError, match="unknown joint 'x' in robot 'm'"):
            lookup(mixed_model, "x", "robot 'm'")
    with pytest.raises(UnknownNameError, match="unknown joint 'universe' in here"):
        joint_id(mixed_model, "universe", "here")
    with pytest.raises(UnknownNameError, match="unknown frame 'x' in here") as info:
        frame_id(mixed_model, "x", "here")
    assert info.value.valid == ("universe",)
    assert (q_index(mixed_model, "c"), v_index(mixed_model, "c")) == (slice(1, 3), 1)
    assert (q_index(mixed_model, "s"), v_index(mixed_model, "s")) == (slice(3, 7), slice(2, 5))


def test_one_dof_joints_only(mixed_model):
    assert one_dof_indices(mixed_model, "r", "m") == (0, 0)
    for joint, nq, nv in (("c", 2, 1), ("s", 4, 3)):
        with pytest.raises(RobotDescriptionError) as info:
            one_dof_indices(mixed_model, joint, "robot 'm'")
        assert info.value.joint == joint
        assert str(info.value).startswith(f"robot 'm': joint {joint!r} has nq={nq}, nv={nv}; ")


def test_configuration_from_a_mapping(mixed_model):
    neutral = pin.neutral(mixed_model)
    np.testing.assert_array_equal(resolve_configuration(mixed_model, None, "home", "m"), neutral)
    q = resolve_configuration(mixed_model, {"r": 0.5}, "home", "m")
    np.testing.assert_array_equal(q, np.r_[0.5, neutral[1:]])
    with pytest.raises(UnknownNameError, match="in robot 'm'"):
        resolve_configuration(mixed_model, {"x": 0.5}, "home", "robot 'm'")
    with pytest.raises(RobotDescriptionError) as info:
        resolve_configuration(mixed_model, {"s": 0.5}, "home", "robot 'm'")
    assert info.value.joint == "s"
    assert str(info.value).startswith("robot 'm': home position given for multi-DoF joint 's'")
    with pytest.raises(InvalidInputError) as info:
        resolve_configuration(mixed_model, {"r": "a"}, "home", "m")
    assert info.value.name == "home['r']"
    for value in ({"r": 1e7}, np.full(mixed_model.nq, 1e7)):
        with pytest.raises(InvalidInputError, match=r"\[rad or m\]") as info:
            resolve_configuration(mixed_model, value, "home", "m")
        assert info.value.name == "home"
    with pytest.raises(InvalidInputError) as info:
        resolve_configuration(mixed_model, np.zeros(3), "home", "m")
    assert info.value.name == "home"


def test_independent_coordinates_given(seed):
    model, a = seed.model, a_home(seed)
    args = (a, seed.idx_a, seed.actuated_joints, seed.k, seed.singularity, "robot 's'")
    names, idx_i, _qidx_i, idx_d = resolve_independent(
        model, a, list(seed.independent_joints), *args[1:]
    )
    assert names == seed.independent_joints
    np.testing.assert_array_equal(idx_i, seed.idx_i)
    np.testing.assert_array_equal(idx_d, seed.idx_d)
    first = seed.independent_joints[0]
    for bad in ((first,), (first, first), ()):
        with pytest.raises(RobotDescriptionError) as info:
            resolve_independent(model, a, bad, *args[1:])
        assert (info.value.m, info.value.received) == (2, bad)
    with pytest.raises(InvalidInputError) as info:
        resolve_independent(model, a, "theta1 theta2", *args[1:])
    assert info.value.name == "independent_joints"
    # a parametrisation whose A_d is finite but above the error threshold
    strict = SingularityThresholds(warn=1.0, error=1.0)
    with pytest.raises(RobotDescriptionError, match="do not parametrise") as info:
        resolve_independent(model, a, list(seed.independent_joints), *args[1:4], strict, "s")
    cond = np.linalg.cond(a[:, seed.idx_d])
    assert np.isfinite(cond)
    assert info.value.condition == pytest.approx(cond, rel=1e-12)
    assert info.value.independent == seed.independent_joints


def test_independent_coordinates_chosen(seed, monkeypatch):
    """The best-conditioned m actuated joints; the pivoted QR when none is good enough."""
    model, a = seed.model, a_home(seed)
    actuated = seed.actuated_joints
    best = min(
        itertools.combinations(range(seed.n_a), seed.m),
        key=lambda c: np.linalg.cond(
            a[:, [i for i in range(seed.n) if i not in set(seed.idx_a[list(c)].tolist())]]
        ),
    )
    expected = tuple(actuated[i] for i in best)
    assert choose_independent(model, a, seed.idx_a, actuated, seed.m, 1e3) == expected
    # exactly as many combinations as allowed: still enumerated
    monkeypatch.setattr(coordinates, "_MAX_COMBINATIONS", 3)
    assert choose_independent(model, a, seed.idx_a, actuated, seed.m, 1e3) == expected
    # too many, or none below warn: the complement of the k first pivots of A's QR
    _, _, piv = scipy.linalg.qr(a, pivoting=True, mode="economic")
    dependent = set(piv[: seed.k].tolist())
    by_qr = tuple(
        model.names[int(np.flatnonzero(np.asarray(model.idx_vs) == i)[-1])]
        for i in range(seed.n)
        if i not in dependent
    )
    assert choose_independent(model, a, seed.idx_a, actuated, seed.m, 1.0) == by_qr
    monkeypatch.setattr(coordinates, "_MAX_COMBINATIONS", 2)
    assert choose_independent(model, a, seed.idx_a, actuated, seed.m, 1e3) == by_qr
    names, *_ = resolve_independent(
        model, a, None, seed.idx_a, actuated, seed.k, SingularityThresholds(), "s"
    )
    assert names == by_qr
    assert by_qr != expected
