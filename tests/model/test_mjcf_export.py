"""The MJCF export: read back by pcontrol's own MJCF reader, and by MuJoCo (mass matrix,
bias forces, frames and closures against Pinocchio)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

import pcontrol
from pcontrol import InvalidInputError
from pcontrol.model.mjcf_export import DEFAULT_SOLIMP, _joint_kind, mjcf_string, write_mjcf

from conftest import reachable_states

POINT_ROBOTS = ["redundant_2dof", "five_bar", "3rrr", "4rrr", "redundant_4leg", "stewart"]


@pytest.mark.parametrize("name", POINT_ROBOTS)
def test_round_trip_through_pcontrols_reader(name, tmp_path, rng):
    """Written and loaded back by pcontrol.load_robot (Pinocchio's MJCF parser and
    pcontrol.model.mjcf): the same joints, home pose, closures, actuation and dynamics."""
    robot = pcontrol.load_robot(name)
    back = pcontrol.load_robot(write_mjcf(robot, tmp_path / f"{name}.xml"))
    assert back.joint_names == robot.joint_names
    assert back.actuated_joints == robot.actuated_joints
    assert back.independent_joints == robot.independent_joints
    assert back.closure_rows == robot.closure_rows
    assert np.array_equal(back.torque_lower, robot.torque_lower)
    assert np.array_equal(back.torque_upper, robot.torque_upper)
    assert np.array_equal(back.gravity, robot.gravity)
    assert np.abs(back.home - robot.home).max() < 1e-15
    for s in reachable_states(robot, rng, count=2):
        other = back.state(s.q, s.v)
        assert np.abs(other.residual).max() < 1e-12
        assert np.abs(other.M - s.M).max() < 1e-12
        assert np.abs(other.nonlinear_effects - s.nonlinear_effects).max() < 1e-12


def test_what_is_written(seed_robot):
    xml = etree.fromstring(mjcf_string(seed_robot, timestep=2e-4, integrator="RK4"))
    option = xml.find("option")
    assert option.get("timestep") == "0.0002"
    assert option.get("integrator") == "RK4"
    assert np.array_equal(np.fromstring(option.get("gravity"), sep=" "), seed_robot.gravity)
    motors = xml.findall("actuator/motor")
    assert [m.get("joint") for m in motors] == list(seed_robot.actuated_joints)
    assert all(m.get("ctrlrange") == "-1.0 1.0" for m in motors)
    for connect in xml.findall("equality/connect"):
        assert np.allclose(np.fromstring(connect.get("solref"), sep=" "), [4e-4, 1.0])
        assert np.allclose(np.fromstring(connect.get("solimp"), sep=" "), DEFAULT_SOLIMP)
    joints = {j.get("name"): j for j in xml.iter("joint")}
    assert float(joints["theta1"].get("armature")) == 0.002
    assert float(joints["theta2"].get("ref")) == 2.0
    no_limits = etree.fromstring(mjcf_string(seed_robot, joint_limits=False))
    assert all(j.get("range") is None for j in no_limits.iter("joint"))
    with pytest.raises(InvalidInputError, match="integrator"):
        mjcf_string(seed_robot, integrator="leapfrog")
    with pytest.raises(InvalidInputError, match="timestep"):
        mjcf_string(seed_robot, timestep=0.0)
    with pytest.raises(InvalidInputError, match="revolute, prismatic"):
        _joint_kind(pin.JointModelSpherical(), "ball")


# ---------------------------------------------------------------------- MuJoCo's view
def _mujoco_model(robot):
    mujoco = pytest.importorskip("mujoco")
    model = mujoco.MjModel.from_xml_string(mjcf_string(robot))
    return mujoco, model, mujoco.MjData(model)


def _mass_matrix(mujoco, model, data):
    """MuJoCo's joint-space inertia, column by column (mj_mulM: stable across versions)."""
    M = np.zeros((model.nv, model.nv))
    column = np.zeros(model.nv)
    for j in range(model.nv):
        e = np.zeros(model.nv)
        e[j] = 1.0
        mujoco.mj_mulM(model, data, column, e)
        M[:, j] = column
    return M


def test_mujoco_dynamics_equal_pinocchios(robot, rng):
    """At random configurations of the open tree (loops open) and velocities: MuJoCo's mass
    matrix equals Pinocchio's CRBA, armature included (asked: 1e-10; measured <= 2e-15
    relative: bound 1e-13), its
    bias force C v + N Pinocchio's nonLinearEffects, and its sites the frames."""
    mujoco, model, data = _mujoco_model(robot)
    pdata = robot.model.createData()
    assert model.nv == robot.n
    for _ in range(3):
        q = robot.home + rng.uniform(-0.3, 0.3, robot.nq)
        v = rng.normal(size=robot.n)
        data.qpos[:], data.qvel[:] = q, v  # one-DoF joints: qpos = q, same order
        mujoco.mj_forward(model, data)
        M = _mass_matrix(mujoco, model, data)
        scale = max(1.0, np.abs(M).max())
        assert np.abs(M - pin.crba(robot.model, pdata, q)).max() < 1e-13 * scale
        bias = pin.nonLinearEffects(robot.model, pdata, q, v)
        assert np.abs(data.qfrc_bias - bias).max() < 1e-13 * max(1.0, np.abs(bias).max())
        pin.framesForwardKinematics(robot.model, pdata, q)
        for closure in robot.closures:
            for frame in (closure.frame1, closure.frame2):
                site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, frame)
                if site >= 0:
                    placement = pdata.oMf[robot.frame_id(frame)]
                    assert np.abs(data.site_xpos[site] - placement.translation).max() < 1e-12


def test_mujoco_closures_hold_where_pcontrols_do(robot, rng):
    """The connects' second anchors and the welds' relative poses (computed by MuJoCo at
    qpos0 = home) are right: at reachable states MuJoCo sees no constraint violation."""
    mujoco, model, data = _mujoco_model(robot)
    for s in reachable_states(robot, rng, count=3):
        data.qpos[:] = s.q
        mujoco.mj_forward(model, data)
        equality = data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        assert equality.sum() >= robot.k
        assert np.abs(data.efc_pos[equality]).max() < 1e-12


@pytest.mark.parametrize(
    ("index", "value"),
    [(0, 0.0), (0, 1.0), (1, -0.1), (2, 0.0), (2, 2e6), (3, 1.0), (4, 0.5), (4, 2e6)],
)
def test_solimp_is_within_mujocos_ranges(seed_robot, index, value):
    solimp = list(DEFAULT_SOLIMP)
    solimp[index] = value
    with pytest.raises(InvalidInputError, match="outside MuJoCo's range") as info:
        mjcf_string(seed_robot, solimp=solimp)
    assert info.value.name == "solimp"
    solimp[index] = (0.5, 0.5, 1e6, 0.5, 1.0)[index]  # a bound that is in the range
    assert "<mujoco" in mjcf_string(seed_robot, solimp=solimp)
