"""The loop closures' gaps that mutation testing found (docs/testing.md).

LoopClosure's and as_closures' validation and their errors' context, ClosureKinematics'
refusals, the compiled kinematics' row layout against the Jacobian, Pinocchio's anchor
constraint models against A (Pinocchio's own constraint Jacobian, rotated to world axes),
a closure set mixing points and a weld (residual against the frame placements, Jacobian
against central differences off the loops), and the automatic row selection on small
models built here.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import LoopClosure
from pcontrol.errors import (
    InvalidInputError,
    LoopClosureError,
    RobotDescriptionError,
    UnknownNameError,
)
from pcontrol.model.closures import ClosureKinematics, as_closures


@pytest.fixture(scope="module")
def dual():
    return pcontrol.load_robot("dual_arm")


def kinematics_at(model, q):
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return data


# ---------------------------------------------------------------------- LoopClosure
@pytest.mark.parametrize("attribute", ["name", "frame1", "frame2"])
def test_loop_closure_names_its_bad_text(attribute):
    fields = {"name": "c", "frame1": "a", "frame2": "b", attribute: 3}
    with pytest.raises(InvalidInputError) as info:
        LoopClosure(**fields)
    assert info.value.name == attribute


def test_loop_closure_kind_and_rows():
    with pytest.raises(InvalidInputError, match="'point', 'weld'") as info:
        LoopClosure("c", "a", "b", kind="hinge")
    err = info.value
    assert (err.name, err.expected, err.received, err.closure) == (
        "kind", ("point", "weld"), "'hinge'", "c"
    )  # fmt: skip
    assert LoopClosure("c", "a", "b", rows="x y").rows == ("x", "y")
    assert LoopClosure("c", "a", "b", rows=["z"]).rows == ("z",)
    assert LoopClosure("c", "a", "b", kind="weld", rows="rx x").rows == ("rx", "x")
    for rows in ((), ("x", "x"), ("rx",), "x q"):
        with pytest.raises(LoopClosureError) as info:
            LoopClosure("c", "a", "b", rows=rows)
        err = info.value
        assert (err.closure, err.valid) == ("c", ("x", "y", "z"))
        assert err.rows == tuple(rows.split() if isinstance(rows, str) else rows)
    with pytest.raises(InvalidInputError) as info:
        LoopClosure("c", "a", "b", rows=[1])
    assert info.value.name == "rows"


def test_as_closures_accepts_one_or_many_and_names_the_bad_ones():
    c = LoopClosure("c", "a", "b")
    assert as_closures(c) == [c]
    assert as_closures({"name": "c", "frame1": "a", "frame2": "b"}) == [c]
    assert as_closures((c, {"name": "d", "frame1": "a", "frame2": "b", "rows": "x"}))[1].rows == (
        "x",
    )
    for bad in ([], None, "abc", 3):
        with pytest.raises(InvalidInputError) as info:
            as_closures(bad, "loops")
        err = info.value
        assert (err.name, err.expected, err.received) == (
            "loops", "a list of LoopClosure", type(bad).__name__
        )  # fmt: skip
        assert str(err).startswith(
            f"loops must be a non-empty list of pcontrol.LoopClosure, got {type(bad).__name__}"
        )
    with pytest.raises(InvalidInputError) as info:
        as_closures([{"name": "c", "frame": "a"}], "loops")
    err = info.value
    assert (err.name, err.expected, err.received) == (
        "loops", "name, frame1, frame2, kind, rows", {"name": "c", "frame": "a"}
    )  # fmt: skip
    assert str(err).startswith("loops: cannot build a LoopClosure from {'name': 'c', 'frame': 'a'}")
    with pytest.raises(InvalidInputError) as info:
        as_closures([c, 3], "loops")
    assert (info.value.name, info.value.expected) == ("loops", "a list of pcontrol.LoopClosure")


# ---------------------------------------------------------------------- ClosureKinematics
def test_closure_kinematics_refusals(seed):
    model = seed.model
    loop = LoopClosure("loop", "tip1", "tip2", rows="x y")
    with pytest.raises(InvalidInputError) as info:
        ClosureKinematics("model", [loop], "here")
    assert (info.value.name, info.value.expected) == ("model", "a pinocchio.Model")
    with pytest.raises(InvalidInputError) as info:
        ClosureKinematics(model, [loop], 3)
    assert info.value.name == "where"
    with pytest.raises(RobotDescriptionError, match="here: no loop closures") as info:
        ClosureKinematics(model, [], "here")
    assert info.value.where == "here"
    with pytest.raises(RobotDescriptionError) as info:
        ClosureKinematics(model, [loop, loop], "here")
    assert str(info.value) == "here: closure names must be unique"
    assert info.value.where == "here"
    with pytest.raises(UnknownNameError) as info:
        ClosureKinematics(model, [LoopClosure("loop", "tip1", "nowhere")], "here")
    err = info.value
    assert (err.kind, err.name) == ("frame", "nowhere")
    assert "unknown frame 'nowhere' in closure 'loop'; valid frames: " in str(err)
    assert "tip1" in err.valid
    same = model.frames[model.getFrameId("tip1")]
    others = [
        f.name for f in model.frames if f.parentJoint == same.parentJoint and f.name != "tip1"
    ]
    with pytest.raises(LoopClosureError, match="same body") as info:
        ClosureKinematics(model, [LoopClosure("loop", "tip1", others[0])], "here")
    assert info.value.joint == model.names[same.parentJoint]


@pytest.mark.parametrize("name", ["redundant_2dof", "dual_arm", "stewart"])
def test_row_layout_rebuilds_the_jacobian(name):
    robot = pcontrol.load_robot(name)
    kin = robot.kinematics
    data = kinematics_at(robot.model, robot.home)
    rows, row_weld, welds = kin.row_layout()
    assert rows.shape == (kin.k, 3)
    assert row_weld.shape == (kin.k,)
    assert rows.dtype == np.int64
    frames = kin.frame_ids
    lwa = pin.LOCAL_WORLD_ALIGNED
    J = [pin.getFrameJacobian(robot.model, data, f, lwa) for f in frames]
    rebuilt = np.array([J[i2][axis] - J[i1][axis] for i2, i1, axis in rows])
    np.testing.assert_allclose(rebuilt, kin.jacobian(data), atol=1e-12)  # on the loops
    n_welds = sum(c.kind == "weld" for c in kin.closures)
    assert welds.shape == (n_welds, 2)
    for (i2, i1, axis), w in zip(rows, row_weld, strict=True):
        if axis >= 3:
            assert w >= 0
            assert tuple(welds[w]) == (i1, i2)
        else:
            assert w == -1


@pytest.mark.parametrize("name", ["redundant_2dof", "dual_arm"])
def test_constraint_models_are_the_closures(name):
    robot = pcontrol.load_robot(name)
    kin = robot.kinematics
    model = robot.model
    data = kinematics_at(model, robot.home)
    anchors = kin.constraint_models()
    assert len(anchors) == len(kin.closures)
    parts = []
    for cm, c, rows in zip(anchors, kin.closures, kin.row_indices, strict=True):
        expected = (
            pin.PointAnchorConstraintModel if c.kind == "point" else pin.FrameAnchorConstraintModel
        )
        assert type(cm) is expected
        cd = cm.createData()
        cm.calc(model, data, cd)
        Jc = cm.jacobian(model, data, cd)  # in frame 1's axes
        R1 = data.oMf[model.getFrameId(c.frame1)].rotation
        world = np.vstack([R1 @ Jc[i : i + 3] for i in range(0, Jc.shape[0], 3)])
        parts.append(world[rows])
    np.testing.assert_allclose(np.vstack(parts), kin.jacobian(data), atol=1e-12)
    legacy = kin.constraint_models("legacy")
    assert len(legacy) == len(kin.pinocchio_constraints)
    for copy, original, c in zip(legacy, kin.pinocchio_constraints, kin.closures, strict=True):
        assert copy is not original
        assert (copy.joint1_id, copy.joint2_id, copy.name) == (
            original.joint1_id, original.joint2_id, c.name
        )  # fmt: skip
        point = c.kind == "point"
        assert copy.type == (pin.ContactType.CONTACT_3D if point else pin.ContactType.CONTACT_6D)
        assert copy.reference_frame == pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    with pytest.raises(InvalidInputError, match="unknown constraint model kind 'rigid'") as info:
        kin.constraint_models("rigid")
    err = info.value
    assert (err.name, err.expected, err.received) == ("kind", ("anchor", "legacy"), "rigid")


def test_selected_spells_the_rows_out(dual):
    kin = dual.kinematics
    selected = kin.selected()
    assert [c.rows for c in selected] == [tuple(r) for r in kin.row_names]
    again = ClosureKinematics(dual.model, selected, "again")
    assert again.row_names == kin.row_names
    assert again.k == kin.k


# ---------------------------------------------------------------------- points with a weld
def mixed(dual, order):
    """The dual arm's weld with point closures between other frames of its arms."""
    model = dual.model
    weld = dual.closures[0]
    j1 = model.frames[model.getFrameId(weld.frame1)].parentJoint
    j2 = model.frames[model.getFrameId(weld.frame2)].parentJoint
    # frames on other bodies than the weld's (parents of the weld's joints, and theirs)
    up1, up2 = model.parents[j1], model.parents[j2]
    p1 = next(f.name for f in model.frames if f.parentJoint == up1 and f.name)
    p2 = next(f.name for f in model.frames if f.parentJoint == up2 and f.name)
    q1 = next(f.name for f in model.frames if f.parentJoint == model.parents[up1] and f.name)
    q2 = next(f.name for f in model.frames if f.parentJoint == model.parents[up2] and f.name)
    points = {
        "p": LoopClosure("extra", p1, p2, "point", "x y z"),
        "q": LoopClosure("more", q1, q2, "point", "x y"),
    }
    closures = [weld if key == "w" else points[key] for key in order]
    return ClosureKinematics(model, closures, "mixed")


def rotation_angle(R):
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


@pytest.mark.parametrize("order", ["pw", "wp", "pqw"])
def test_points_and_a_weld_together(dual, order):
    kin = mixed(dual, order)
    model = dual.model
    rng = np.random.default_rng(3)
    q0 = dual.home + 0.3 * rng.normal(size=model.nq)  # off the loops
    data = kinematics_at(model, q0)
    H = kin.residual(data)
    row = 0
    for c, rows in zip(kin.closures, kin.row_indices, strict=True):
        part = H[row : row + rows.size]
        p1 = data.oMf[model.getFrameId(c.frame1)].translation
        p2 = data.oMf[model.getFrameId(c.frame2)].translation
        position = rows[rows < 3]
        np.testing.assert_allclose(part[: position.size], (p2 - p1)[position], atol=1e-14)
        if c.kind == "weld":
            R1 = data.oMf[model.getFrameId(c.frame1)].rotation
            R2 = data.oMf[model.getFrameId(c.frame2)].rotation
            rotation = np.linalg.norm(part[position.size :])
            assert rotation == pytest.approx(rotation_angle(R1.T @ R2), rel=1e-10)
        row += rows.size
    assert row == kin.k
    # A = dH/dq off the loops, by central differences along each velocity coordinate
    A = kin.jacobian(data)
    h = 1e-6
    fd = np.empty_like(A)
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = h
        plus = kin.residual(kinematics_at(model, pin.integrate(model, q0, e)))
        minus = kin.residual(kinematics_at(model, pin.integrate(model, q0, -e)))
        fd[:, i] = (plus - minus) / (2 * h)
    np.testing.assert_allclose(A, fd, atol=1e-8)


def test_a_weld_residual_and_jacobian_off_the_loops(dual):
    """The weld alone: the rotation rows' size is the angle, A is dH/dq (central differences)."""
    kin = dual.kinematics
    model = dual.model
    q0 = dual.home + 0.2 * np.random.default_rng(4).normal(size=model.nq)
    data = kinematics_at(model, q0)
    H = kin.residual(data)
    weld = kin.closures[0]
    R1 = data.oMf[model.getFrameId(weld.frame1)].rotation
    R2 = data.oMf[model.getFrameId(weld.frame2)].rotation
    assert np.linalg.norm(H[3:]) == pytest.approx(rotation_angle(R1.T @ R2), rel=1e-10)
    A = kin.jacobian(data)
    h = 1e-6
    for i in range(model.nv):
        e = np.zeros(model.nv)
        e[i] = h
        plus = kin.residual(kinematics_at(model, pin.integrate(model, q0, e)))
        minus = kin.residual(kinematics_at(model, pin.integrate(model, q0, -e)))
        np.testing.assert_allclose(A[:, i], (plus - minus) / (2 * h), atol=1e-8)


# ---------------------------------------------------------------------- automatic rows
def slider_model(axis_of_second="x", offset=(0.0, 0.0, 0.0)):
    """Two bodies on prismatic joints from the world; frames 'a' (on the first), 'b'."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    j1 = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "s1")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    joint = {"x": pin.JointModelPX(), "rz": pin.JointModelRZ()}[axis_of_second]
    j2 = model.addJoint(0, joint, pin.SE3.Identity(), "s2")
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    place = pin.SE3(np.eye(3), np.array(offset))
    model.addFrame(pin.Frame("a", j1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("b", j2, 0, place, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit[:] = -1.0
    model.upperPositionLimit[:] = 1.0
    return model


def test_automatic_rows_drop_what_moves_alike():
    """A slider along x on a body that moves along y: only the x row of the gap moves."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    j1 = model.addJoint(0, pin.JointModelPY(), pin.SE3.Identity(), "lift")
    model.appendBodyToJoint(j1, inertia, pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelPX(), pin.SE3.Identity(), "slide")
    model.appendBodyToJoint(j2, inertia, pin.SE3.Identity())
    model.addFrame(pin.Frame("a", j1, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("b", j2, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    kin = ClosureKinematics(model, [LoopClosure("c", "a", "b")], "slider")
    assert kin.row_names == (("x",),)


def test_automatic_rows_keep_one_or_refuse_none():
    kin = ClosureKinematics(slider_model("x"), [LoopClosure("c", "a", "b")], "sliders")
    assert kin.row_names == (("x",),)
    assert kin.k == 1
    # 'b' on the axis of a revolute joint never moves: only 'a' does, along x
    kin = ClosureKinematics(slider_model("rz"), [LoopClosure("c", "a", "b")], "slider")
    assert kin.row_names == (("x",),)
    # a frame on the rotation axis and one at the world origin: no row ever moves
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "r")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    other = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "elsewhere")
    model.appendBodyToJoint(other, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    model.addFrame(pin.Frame("axis", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.addFrame(pin.Frame("origin", 0, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    with pytest.raises(LoopClosureError, match="every row of its Jacobian is zero") as info:
        ClosureKinematics(model, [LoopClosure("still", "axis", "origin")], "still")
    assert info.value.closure == "still"
