"""The compiled kinematics' binding: gaps mutation testing found (docs/testing.md)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import pcontrol
from pcontrol.model.fused import joint_axes, kinematics_record


def test_joint_axes_of_every_one_dof_kind():
    model = pin.Model()
    inertia = pin.Inertia.FromSphere(1.0, 0.1)
    axis = np.array([0.6, 0.0, 0.8])
    for joint in (
        pin.JointModelRX(),
        pin.JointModelPY(),
        pin.JointModelRevoluteUnaligned(axis),
        pin.JointModelPrismaticUnaligned(-axis),
    ):
        j = model.addJoint(model.njoints - 1, joint, pin.SE3.Identity(), f"j{model.njoints}")
        model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
    kind, axes, joints = joint_axes(model)
    np.testing.assert_array_equal(kind, [0, 1, 0, 1])
    np.testing.assert_allclose(axes, [[1, 0, 0], [0, 1, 0], axis, -axis], atol=1e-15)
    np.testing.assert_array_equal(joints, [1, 2, 3, 4])
    model.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    assert joint_axes(model) is None


def test_the_record_reads_the_data_given():
    robot = pcontrol.load_robot("redundant_2dof")
    data = robot.model.createData()
    assert kinematics_record(robot, data).data is data
    assert kinematics_record(robot).data is not robot.workspace
