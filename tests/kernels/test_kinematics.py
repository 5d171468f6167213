"""The compiled closure kinematics against Pinocchio's frame Jacobians and pcontrol.State."""

from __future__ import annotations

import mpmath
import numpy as np
import pinocchio as pin
import pytest

from pcontrol import ClosureTolerance
from pcontrol.kernels import kinematics
from pcontrol.model.fused import kinematics_record, motions_view, placements_view


def rotations(rng):
    """(R, exact rotation vector): random rotations, and the awkward ones: identity, tiny
    angles, near pi."""
    axes = rng.normal(size=(21, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = [0.0, 1e-12, 1e-9, 1e-5, 2e-4, 0.3, 1.0, 2.5, np.pi - 1e-2, np.pi - 1e-6]
    angles += rng.uniform(0.0, 3.0, 11).tolist()
    return [(pin.exp3(a * ax), a * ax) for a, ax in zip(angles, axes, strict=True)]


def jlog3_reference(r):
    """I + [r]x / 2 + (1/theta^2 - (1 + cos)/(2 theta sin)) [r]x^2, at 50 digits."""
    with mpmath.workdps(50):
        rv = [mpmath.mpf(float(x)) for x in r]
        theta = mpmath.sqrt(sum(x * x for x in rv))
        if theta == 0:
            alpha = mpmath.mpf(1) / 12
        else:
            alpha = 1 / theta**2 - (1 + mpmath.cos(theta)) / (2 * theta * mpmath.sin(theta))
        K = mpmath.matrix([[0, -rv[2], rv[1]], [rv[2], 0, -rv[0]], [-rv[1], rv[0], 0]])
        J = mpmath.eye(3) + K / 2 + alpha * K * K
        return np.array(J.tolist(), dtype=float)


def test_log3_is_pinocchios_and_jlog3_its_derivative(rng):
    """log3 gives the rotation vector (5e-15; pin.log3's away from pi); jlog3 equals the
    closed form at 50 digits (3e-16) and is the right Jacobian of log3 (central
    differences, 1e-9). pin.Jlog3 agrees to 1e-14 except near 1e-4 rad, where its
    1 - cos(theta) cancels (errors to 1e-9)."""
    r, J = np.empty(3), np.empty((3, 3))
    r_plus, r_minus = np.empty(3), np.empty(3)
    for R, exact in rotations(rng):
        theta = kinematics.log3(R, r)
        assert theta == pytest.approx(np.linalg.norm(exact), abs=2e-15)
        near_pi = theta > np.pi - 1e-3  # the symmetric-part branch
        np.testing.assert_allclose(r, exact, atol=1e-9 if near_pi else 5e-15)
        if theta < np.pi - 0.1:  # pin.log3 loses digits near pi (3e-12 at pi - 0.01)
            np.testing.assert_allclose(r, pin.log3(R), atol=5e-15)
        kinematics.jlog3(theta, r, J)
        np.testing.assert_allclose(J, jlog3_reference(r), atol=3e-16)
        if not 1e-5 < theta < 1e-2:
            np.testing.assert_allclose(J, pin.Jlog3(R), atol=1e-14)
        if theta < np.pi - 1e-2:
            h = 1e-6
            for i in range(3):
                e = np.zeros(3)
                e[i] = h
                kinematics.log3(R @ pin.exp3(e), r_plus)
                kinematics.log3(R @ pin.exp3(-e), r_minus)
                np.testing.assert_allclose((r_plus - r_minus) / (2 * h), J[:, i], atol=1e-9)


def test_views_follow_the_data(seed_robot):
    """The placement and motion views read Pinocchio's data in place."""
    model, data = seed_robot.model, seed_robot.model.createData()
    oMi, velocities = placements_view(data), motions_view(data.v)
    q, v = seed_robot.home + 0.1, np.arange(seed_robot.n, dtype=float)
    pin.forwardKinematics(model, data, q, v)
    for j in range(model.njoints):
        np.testing.assert_array_equal(oMi[j, :9].reshape(3, 3).T, data.oMi[j].rotation)
        np.testing.assert_array_equal(oMi[j, 9:], data.oMi[j].translation)
        np.testing.assert_array_equal(velocities[j], data.v[j].vector)


def test_frame_jacobians_are_pinocchios(robot, rng):
    """LWA frame Jacobians and their time derivatives from data.J, data.dJ (1e-14)."""
    fk = kinematics_record(robot)
    model, data = robot.model, fk.data
    lwa = pin.LOCAL_WORLD_ALIGNED
    for _ in range(3):
        q = robot.home + 0.05 * rng.normal(size=robot.nq)  # off the closure manifold too
        v = rng.normal(size=robot.n)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        kinematics.closure_kinematics(fk.record, v)
        pin.updateFramePlacements(model, data)
        for i, f in enumerate(robot.kinematics.frame_ids):
            Jf = pin.getFrameJacobian(model, data, f, lwa)
            dJf = pin.getFrameJacobianTimeVariation(model, data, f, lwa)
            np.testing.assert_allclose(fk.p[i], data.oMf[f].translation, atol=1e-15)
            np.testing.assert_allclose(fk.Jf[i], Jf, atol=1e-14 * max(1.0, np.abs(Jf).max()))
            np.testing.assert_allclose(fk.dJf[i], dJf, atol=1e-13 * max(1.0, np.abs(dJf).max()))


def test_closure_kinematics_equal_the_states(robot, rng):
    """H, A, Adot, J, Jdot equal pcontrol.State's (independent code) to rounding, on and
    off the closure manifold (weld rotation rows: exact Jacobian off it)."""
    fk = kinematics_record(robot)
    for spread in (0.0, 0.02):
        q = robot.home + spread * rng.normal(size=robot.nq)
        v = rng.normal(size=robot.n)
        pin.computeJointJacobiansTimeVariation(robot.model, fk.data, q, v)
        assert kinematics.closure_kinematics(fk.record, v) == 0
        s = robot.state(q, v, closure_tolerance=ClosureTolerance.ignore())  # off on purpose
        for name in ("residual", "A", "A_dot", "J", "J_dot"):
            ref = getattr(s, name)
            np.testing.assert_allclose(
                getattr(fk, name), ref, atol=1e-13 * max(1.0, np.abs(ref).max()), err_msg=name
            )


def test_a_singular_A_d_is_reported(seed_robot):
    fk = kinematics_record(seed_robot)
    pin.computeJointJacobiansTimeVariation(
        seed_robot.model, fk.data, seed_robot.home, np.zeros(seed_robot.n)
    )
    kinematics.frame_jacobians(fk.record)
    kinematics.closure_jacobian(fk.record)
    fk.A[:, seed_robot.idx_d[0]] = 0.0
    assert kinematics.embedding(fk.record) != 0


def test_placements_and_joint_jacobians_from_q_are_pinocchios(robot, rng):
    """data.oMi by the kernels' forward kinematics, data.J from the placements: equal to
    pin.forwardKinematics and pin.computeJointJacobians (1e-15)."""
    from pcontrol.model.fused import joint_axes

    model = robot.model
    fk = kinematics_record(robot)
    kind, axis, joint = joint_axes(model)
    assert joint.tolist() == list(range(1, model.njoints))
    parents = np.array(list(model.parents), dtype=np.int64)
    rotations = np.array([model.jointPlacements[j].rotation for j in range(model.njoints)])
    translations = np.array([model.jointPlacements[j].translation for j in range(model.njoints)])
    for _ in range(3):
        q = robot.home + rng.normal(size=robot.nq)
        pin.computeJointJacobians(model, fk.data, q)
        oMi, J = fk.oMi.copy(), np.array(fk.data.J)
        fk.oMi[1:] = 0.0
        fk.data.J[:] = 0.0
        kinematics.forward_kinematics(fk.record, q, parents, rotations, translations, kind, axis)
        kinematics.world_jacobians(fk.record, kind, axis, joint)
        np.testing.assert_allclose(fk.oMi, oMi, atol=2e-15)
        np.testing.assert_allclose(fk.data.J, J, atol=5e-15)
