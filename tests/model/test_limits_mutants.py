"""Torque limits' and armature's gaps that mutation testing found (docs/testing.md)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcontrol.errors import InvalidInputError
from pcontrol.model.limits import add_armature, resolve_torque_limits, selection_matrix

ACT = ("a", "b", "c")


def limits(value, name="torque_limits"):
    return resolve_torque_limits(value, np.array([1.0, 2.0, 3.0]), ACT, "robot 'r'", name)


def test_the_forms_of_torque_limits():
    lower, upper = limits(None)
    np.testing.assert_array_equal(lower, [-1.0, -2.0, -3.0])
    np.testing.assert_array_equal(upper, [1.0, 2.0, 3.0])
    for arr in (lower, upper):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0
    np.testing.assert_array_equal(limits(np.inf)[1], [np.inf] * 3)
    np.testing.assert_array_equal(limits(2.5)[0], [-2.5] * 3)
    np.testing.assert_array_equal(limits([1.0, np.inf, 0.0])[0], [-1.0, -np.inf, 0.0])
    lower, upper = limits(([-1.0, -np.inf, 0.0], [2.0, 3.0, 0.0]))
    np.testing.assert_array_equal(lower, [-1.0, -np.inf, 0.0])
    np.testing.assert_array_equal(upper, [2.0, 3.0, 0.0])
    for arr in (lower, upper):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 0.0
    # a tuple of two scalars is not (lower, upper): an effort of two values, refused
    with pytest.raises(InvalidInputError):
        limits((1.0, 2.0))


def test_torque_limit_errors_carry_their_context():
    with pytest.raises(InvalidInputError) as info:
        limits(([0.0, 0.0], [1.0, 1.0, 1.0]), name="limits")
    assert str(info.value).startswith("robot 'r': the lower limits: ")
    assert info.value.name == "limits"
    with pytest.raises(InvalidInputError) as info:
        limits(([0.0] * 3, [np.nan] * 3))
    assert str(info.value).startswith("robot 'r': the upper limits: ")
    with pytest.raises(InvalidInputError) as info:
        limits([1.0, -2.0, 3.0])
    err = info.value
    assert (err.name, err.expected) == ("torque_limits", "effort >= 0")
    np.testing.assert_array_equal(err.received, [1.0, -2.0, 3.0])
    assert str(err).startswith("robot 'r': torque_limits given as an effort must be >= 0")
    with pytest.raises(InvalidInputError) as info:
        limits("a", name="effort")
    assert info.value.name == "effort"
    with pytest.raises(InvalidInputError) as info:
        limits(([0.0, 2.0, 0.0], [1.0, 1.0, 0.0]))
    err = info.value
    assert (err.name, err.expected, err.joints) == ("torque_limits", "lower <= upper", ("b",))
    np.testing.assert_array_equal(err.received[0], [0.0, 2.0, 0.0])
    np.testing.assert_array_equal(err.received[1], [1.0, 1.0, 0.0])
    assert "for ['b']: lower=[2.], upper=[1.]" in str(err)


def test_armature_and_selection():
    model = pin.Model()
    for name in ("j0", "j1", "j2"):
        j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    model.armature[:] = 0.5
    idx_a = np.array([2, 0])
    add_armature(model, idx_a, None, "r")
    np.testing.assert_array_equal(model.armature, [0.5, 0.5, 0.5])
    add_armature(model, idx_a, [0.25, 0.0], "r")
    np.testing.assert_array_equal(model.armature, [0.5, 0.5, 0.75])
    with pytest.raises(InvalidInputError) as info:
        add_armature(model, idx_a, [0.25, -1.0], "robot 'r'")
    err = info.value
    assert (err.name, err.expected) == ("armature", ">= 0")
    np.testing.assert_array_equal(err.received, [0.25, -1.0])
    assert str(err) == "robot 'r': armature must be >= 0, got [ 0.25 -1.  ]"
    with pytest.raises(InvalidInputError) as info:
        add_armature(model, idx_a, [0.25], "r")
    assert info.value.name == "armature"
    S = selection_matrix(3, idx_a)
    np.testing.assert_array_equal(S, [[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match="read-only"):
        S[0, 0] = 1.0
