"""The default home's gaps that mutation testing found (docs/testing.md).

The seeded starts (within the limits, one-DoF joints only, reproducible), the chosen
assembly (closed loops read from Pinocchio's placements, the condition of A_d, the count
of starts), the error when nothing closes, and the signs the warning reports.
"""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
from description_cases import URDF_TEXT

import pcontrol
from pcontrol import LoopClosure
from pcontrol.errors import AssemblyModeWarning, LoopClosureError
from pcontrol.model.default_home import DefaultHome, _starts, assembly_mode_text, default_home

AXES = {"x": 0, "y": 1, "z": 2}


def limited_model():
    """Revolute joints limited to [-0.5, 0.5] and [0, 3], a continuous and a free one."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    for name, joint in (
        ("a", pin.JointModelRZ()),
        ("b", pin.JointModelRZ()),
        ("c", pin.JointModelRUBZ()),
        ("d", pin.JointModelRZ()),
    ):
        j = model.addJoint(0, joint, pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    model.lowerPositionLimit = np.array([-0.5, 0.0, -1.0, -1.0, -np.inf])
    model.upperPositionLimit = np.array([0.5, 3.0, 1.0, 1.0, np.inf])
    return model


def test_starts_are_seeded_within_the_limits():
    model = limited_model()
    starts = _starts(model, 60)
    assert len(starts) == 60
    np.testing.assert_array_equal(starts[0], pin.neutral(model))
    again = _starts(model, 60)
    for s, t in zip(starts, again, strict=True):
        np.testing.assert_array_equal(s, t)
    values = np.array(starts[1:])
    assert np.all(np.abs(values[:, 0]) <= 0.5)
    assert values[:, 0].std() > 0.1
    assert np.all((values[:, 1] >= 0.0) & (values[:, 1] <= 3.0))
    assert values[:, 1].max() > 2.0
    np.testing.assert_array_equal(values[:, 2:4], np.tile([1.0, 0.0], (59, 1)))  # continuous
    assert np.all(np.abs(values[:, 4]) <= np.pi)
    assert values[:, 4].std() > 1.0


def loop_gap(robot_model, closures, q):
    data = robot_model.createData()
    pin.framesForwardKinematics(robot_model, data, q)
    gaps = []
    for c in closures:
        p1 = data.oMf[robot_model.getFrameId(c.frame1)].translation
        p2 = data.oMf[robot_model.getFrameId(c.frame2)].translation
        gaps += [abs(p2[AXES[r]] - p1[AXES[r]]) for r in c.rows]
    return max(gaps)


@pytest.mark.parametrize("name", ["redundant_2dof", "five_bar", "3rrr"])
def test_the_default_home_closes_the_loops_and_reports_its_condition(name):
    robot = pcontrol.load_robot(name)
    chosen = default_home(robot.model, robot.closures, robot.independent_joints, name)
    assert isinstance(chosen.residual, float)
    assert chosen.residual <= 1e-10
    assert loop_gap(robot.model, robot.closures, chosen.q) <= 1e-10
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, chosen.q)
    pin.updateFramePlacements(robot.model, data)
    a = robot.kinematics.jacobian(data)
    independent = {robot.v_index(j) for j in robot.independent_joints}
    dependent = [i for i in range(robot.n) if i not in independent]
    assert chosen.condition == pytest.approx(np.linalg.cond(a[:, dependent]), rel=1e-12)
    # the neutral start (1) or the first random one (2) is good enough (cond < 100)
    assert chosen.guesses == {"redundant_2dof": 1, "five_bar": 2, "3rrr": 2}[name]
    again = default_home(robot.model, robot.closures, robot.independent_joints, name)
    np.testing.assert_array_equal(again.q, chosen.q)
    # without independent joints: the condition of A itself
    plain = default_home(robot.model, robot.closures, None, name)
    pin.computeJointJacobians(robot.model, data, plain.q)
    pin.updateFramePlacements(robot.model, data)
    assert plain.condition == pytest.approx(
        np.linalg.cond(robot.kinematics.jacobian(data)), rel=1e-12
    )


def test_no_start_closes_the_loops():
    seed = pcontrol.load_robot("redundant_2dof")
    model = pin.Model(seed.model)
    far = pin.SE3(np.eye(3), np.array([100.0, 0.0, 0.0]))
    model.addFrame(pin.Frame("far", 0, 0, far, pin.FrameType.OP_FRAME))
    closures = [LoopClosure("far", "tip1", "far", "point", "x y")]
    with pytest.raises(LoopClosureError, match="from none of 40 starting configurations") as info:
        default_home(model, closures, None, "far")
    err = info.value
    assert err.residual > 90.0
    np.testing.assert_array_equal(err.q, pin.neutral(model))


def test_the_warning_reports_the_elbow_signs():
    seed = pcontrol.load_robot("redundant_2dof")
    dependent = [seed.model.names[j] for j in range(1, seed.model.njoints)]
    dependent = [j for j in dependent if seed.v_index(j) in set(seed.idx_d.tolist())]
    chosen = DefaultHome(seed.home, 0.0, 9.8, 1)
    for angle, sign in [(0.0, "+"), (0.5, "+"), (-0.5, "-"), (4.0, "-"), (2 * np.pi + 0.5, "+")]:
        home = seed.home.copy()
        home[seed.q_index(dependent[0])] = angle
        text = assembly_mode_text(_AtHome(seed, home), chosen, "w")
        assert f"{dependent[0]} {sign}," in text or f"{dependent[0]} {sign}." in text


class _AtHome:
    """A stand-in robot with the seed's everything but its home (assembly_mode_text reads
    the home, the residual there, the joint names, the model and idx_d)."""

    def __init__(self, robot, home):
        self._robot, self.home = robot, home
        self.joint_names, self.model, self.idx_d = robot.joint_names, robot.model, robot.idx_d

    def residual(self, q):
        return self._robot.residual(q)


def test_the_assembly_mode_names_every_one_dof_dependent_joint(tmp_path):
    # phi1 unbounded (two coordinates): no sign for it, but for every dependent joint after it
    text = URDF_TEXT.replace(
        '<joint name="phi1" type="revolute">', '<joint name="phi1" type="continuous">'
    )
    text = re.sub(r"<pcontrol:home>.*</pcontrol:home>", "", text, flags=re.S)
    path = tmp_path / "unbounded.urdf"
    path.write_text(text)
    with pytest.warns(AssemblyModeWarning) as record:
        robot = pcontrol.load_robot(path)
    message = str(record[0].message)
    signs = message.split("signs of the dependent joints (elbows): ")[1].split(".")[0]
    model = robot.model
    expected = []
    for name in ("phi2", "theta3", "phi3"):
        angle = robot.home[model.idx_qs[model.getJointId(name)]]
        expected.append(f"{name} {'+' if np.sin(angle) >= 0 else '-'}")
    assert signs == ", ".join(expected)


def test_starts_on_joints_without_usable_limits_span_the_circle():
    # equal limits (a URDF <limit> without lower/upper: 0, 0) and limits wholly beyond
    # +pi (clipped to [4, pi], empty): both draw from the whole circle (-pi, pi)
    model = pin.Model()
    for name in ("unset", "beyond"):
        j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), name)
        model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    model.lowerPositionLimit = np.array([0.0, 4.0])
    model.upperPositionLimit = np.array([0.0, 5.0])
    values = np.array(_starts(model, 60)[1:])
    assert np.all(np.abs(values) <= np.pi)
    for column in values.T:
        assert column.min() < -2.0
        assert column.max() > 2.0


def planar_arm(prismatic_base: bool, goal: tuple[float, float]):
    """Two unit links (revolute z) in the plane, on a prismatic-x base if asked; the tip
    (1 m along the second link) is to meet a fixed frame at ``goal``."""
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    parent = 0
    joints = [("j1", pin.JointModelRZ(), np.zeros(3)), ("j2", pin.JointModelRZ(), np.eye(3)[0])]
    if prismatic_base:
        joints.insert(0, ("base", pin.JointModelPX(), np.zeros(3)))
    for name, joint, offset in joints:
        parent = model.addJoint(parent, joint, pin.SE3(np.eye(3), offset), name)
        model.appendBodyToJoint(parent, inertia, pin.SE3.Identity())
    model.addFrame(
        pin.Frame("tip", parent, 0, pin.SE3(np.eye(3), np.eye(3)[0]), pin.FrameType.OP_FRAME)
    )
    placement = pin.SE3(np.eye(3), np.array([goal[0], goal[1], 0.0]))
    model.addFrame(pin.Frame("goal", 0, 0, placement, pin.FrameType.OP_FRAME))
    model.lowerPositionLimit = np.full(model.nq, -np.pi)
    model.upperPositionLimit = np.full(model.nq, np.pi)
    if prismatic_base:
        model.lowerPositionLimit[0], model.upperPositionLimit[0] = -0.5, 0.5
    return model, [LoopClosure("loop", "tip", "goal", "point", "x y")]


def tip_gap(model, q, goal):
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return float(np.abs(data.oMf[model.getFrameId("tip")].translation[:2] - goal).max())


def test_a_singular_assembly_is_passed_over():
    # the neutral start is assembled already (the stretched arm reaches (2, 0)) but there
    # A_d (the two elbow columns) is exactly singular: a later start must be chosen
    model, closures = planar_arm(True, (2.0, 0.0))
    assert tip_gap(model, pin.neutral(model), (2.0, 0.0)) == 0.0
    chosen = default_home(model, closures, ["base"], "arm")
    assert chosen.guesses >= 2
    assert np.isfinite(chosen.condition)
    assert tip_gap(model, chosen.q, (2.0, 0.0)) <= 1e-10
    assert abs(np.sin(chosen.q[2])) > 1e-3  # the elbow is bent: not the stretched arm


def test_a_singular_newton_step_is_passed_over():
    # no degree of freedom (k = n = 2): Newton's square step; at the neutral start (arm
    # stretched along x) A is exactly singular and numpy raises: the next start is tried
    model, closures = planar_arm(False, (1.2, 0.5))
    chosen = default_home(model, closures, None, "arm")
    assert chosen.guesses >= 2
    assert tip_gap(model, chosen.q, (1.2, 0.5)) <= 1e-10
