"""Names to indices: q_index, v_index, frame_id, on every joint of every bundled robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import UnknownNameError
from pcontrol.model import coordinates


def test_every_joint_indexes_its_own_coordinates(robot):
    """Moving one joint's coordinates by pin.integrate changes exactly q[q_index] and is
    seen by exactly v[v_index]: the indices agree with the model's own layout."""
    model = robot.model
    seen_q, seen_v = [], []
    for name in robot.joint_names:
        qi, vi = robot.q_index(name), robot.v_index(name)
        dv = np.zeros(robot.n)
        dv[vi] = 0.1
        moved = pin.integrate(model, robot.home, dv)
        changed = np.flatnonzero(np.abs(moved - robot.home) > 0)
        assert changed.tolist() == np.arange(robot.nq)[np.atleast_1d(qi)].tolist()
        assert np.array_equal(pin.difference(model, robot.home, moved) != 0, dv != 0)
        seen_q += np.arange(robot.nq)[np.atleast_1d(qi)].tolist()
        seen_v += np.arange(robot.n)[np.atleast_1d(vi)].tolist()
    # every coordinate belongs to exactly one joint
    assert sorted(seen_q) == list(range(robot.nq))
    assert sorted(seen_v) == list(range(robot.n))
    # the actuated and independent index arrays are the lookups of their names
    assert [robot.v_index(j) for j in robot.actuated_joints] == robot.idx_a.tolist()
    assert [robot.q_index(j) for j in robot.independent_joints] == robot.qidx_i.tolist()


def test_frame_ids(robot):
    for fid, frame in enumerate(robot.model.frames):
        if frame.name == "universe":
            continue
        found = robot.frame_id(frame.name)
        # names may repeat across frame types (a link and its joint); the first is returned
        assert robot.model.frames[found].name == frame.name
        assert found <= fid
    for closure in robot.closures:
        fid = robot.frame_id(closure.frame1)
        placement = robot.frame_placement(robot.home, closure.frame1)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.home)
        assert np.array_equal(placement.homogeneous, data.oMf[fid].homogeneous)


def test_multi_coordinate_joints_give_slices():
    """A continuous joint (nq = 2, nv = 1) and a spherical one (nq = 4, nv = 3)."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    j1 = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "wheel")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    j3 = model.addJoint(j2, pin.JointModelRX(), pin.SE3.Identity(), "hinge")
    model.appendBodyToJoint(j3, inertia, pin.SE3.Identity())
    assert coordinates.q_index(model, "wheel") == slice(0, 2)
    assert coordinates.v_index(model, "wheel") == 0
    assert coordinates.q_index(model, "ball") == slice(2, 6)
    assert coordinates.v_index(model, "ball") == slice(1, 4)
    assert coordinates.q_index(model, "hinge") == 6
    assert coordinates.v_index(model, "hinge") == 4
    q = pin.neutral(model)
    assert q[coordinates.q_index(model, "ball")].tolist() == [0, 0, 0, 1]


def test_unknown_names_list_the_valid_ones(seed_robot):
    for lookup, kind in (
        (seed_robot.q_index, "joint"),
        (seed_robot.v_index, "joint"),
        (seed_robot.frame_id, "frame"),
    ):
        with pytest.raises(UnknownNameError) as info:
            lookup("theta9")
        assert info.value.kind == kind
        assert info.value.name == "theta9"
        assert "theta1" in info.value.valid
        assert "theta1" in str(info.value)
    # the universe is a frame but not a joint of the tree
    with pytest.raises(UnknownNameError):
        seed_robot.q_index("universe")
    assert seed_robot.frame_id("universe") == 0
    with pytest.raises(pcontrol.UnknownNameError):
        seed_robot.frame_placement(seed_robot.home, "nowhere")
