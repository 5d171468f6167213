"""Pose trajectories in SE(3): the right Jacobian of exp3 and its derivative, exact
velocities and accelerations, splines through pose samples."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pcontrol import InvalidInputError, Polynomial
from pcontrol.model.pose_trajectory import (
    PoseTrajectory,
    as_se3,
    right_jacobian,
    right_jacobian_derivative,
)

from conftest import central_difference


@pytest.mark.parametrize("angle", [0.0, 1e-5, 0.015, 0.025, 0.7, 2.5, 3.1])
def test_right_jacobian_and_its_derivative(angle, rng):
    """J_r equals Pinocchio's Jexp3 (an independent implementation), and its time
    derivative the finite difference along the rate, on both sides of the series switch."""
    axis = rng.normal(size=3)
    phi = angle * axis / np.linalg.norm(axis)
    rate = rng.normal(size=3)
    assert np.abs(right_jacobian(phi) - pin.Jexp3(phi)).max() < 1e-13
    fd = central_difference(lambda h: right_jacobian(phi + h * rate), h=1e-3)
    # 4th-order difference at h = 1e-3: rounding eps / h ~ 1e-13 (measured 3e-14 .. 4e-13)
    assert np.abs(fd - right_jacobian_derivative(phi, rate)).max() < 1e-11


def _world_rate(pose_at, t, h=1e-3):
    """omega from the 4th-order central difference of R: [omega]x = Rdot R^T."""
    W = central_difference(lambda x: pose_at(t + x).rotation, h=h) @ pose_at(t).rotation.T
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def test_velocity_and_acceleration_are_the_derivatives(rng):
    base = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(size=3))
    traj = PoseTrajectory.sinusoid(
        base, [0.1, 0.2, 0.05, 0.6, 0.9, 0.4], [1.0, 2.0, 3.0, 4.0, 5.0, 2.5], [0, 1, 2, 3, 4, 5]
    )
    for t in (0.0, 0.37, 1.9):
        s = traj(t)
        # 4th-order differences at h = 1e-3, truncation h^4 |f^(5)| / 30: measured 4e-13
        # (positions), 5e-10 (rotations and accelerations: |f^(5)| ~ (0.9 x 5 rad/s)^5 x 10)
        linear = central_difference(lambda h, t=t: traj(t + h).pose.translation, h=1e-3)
        assert np.abs(linear - s.velocity[:3]).max() < 1e-11
        assert np.abs(_world_rate(lambda x: traj(x).pose, t) - s.velocity[3:]).max() < 2e-9
        acc = central_difference(lambda h, t=t: traj(t + h).velocity, h=1e-3)
        assert np.abs(acc - s.acceleration).max() < 2e-9
    # the sinusoid starts at the base pose when the phases are zero
    start = PoseTrajectory.sinusoid(base, [0.1] * 6, [1.0] * 6)(0.0).pose
    assert np.abs(start.homogeneous - base.homogeneous).max() < 1e-15


def test_samples_are_interpolated_and_held(rng):
    times = [0.0, 0.5, 1.2, 2.0]
    poses = [pin.SE3(pin.exp3(0.8 * rng.normal(size=3)), rng.normal(size=3)) for _ in times]
    traj = PoseTrajectory.from_samples(times, poses)
    for t, pose in zip(times, poses, strict=True):
        assert np.abs(traj(t).pose.homogeneous - pose.homogeneous).max() < 1e-14
    # clamped: at rest at both ends, then held
    assert np.abs(traj(0.0).velocity).max() < 1e-13
    assert np.abs(traj(2.0).velocity).max() < 1e-13
    after = traj(3.0)
    assert np.abs(after.pose.homogeneous - poses[-1].homogeneous).max() < 1e-14
    assert not after.velocity.any()
    assert not after.acceleration.any()
    # velocities inside are the derivatives (measured 3e-13, 9e-11: truncation at h = 1e-3)
    s = traj(0.8)
    linear = central_difference(lambda h: traj(0.8 + h).pose.translation, h=1e-3)
    assert np.abs(linear - s.velocity[:3]).max() < 1e-11
    assert np.abs(_world_rate(lambda x: traj(x).pose, 0.8) - s.velocity[3:]).max() < 5e-9


def test_polynomial_coordinates():
    """Any trajectory of size 6 moves the pose: a rest-to-rest quintic."""
    traj = PoseTrajectory(pin.SE3.Identity(), Polynomial.quintic([0] * 6, [0.1] * 6, 1.0))
    end = traj(1.0)
    assert np.allclose(end.pose.translation, 0.1)
    assert np.allclose(pin.log3(end.pose.rotation), 0.1)
    assert np.abs(end.velocity).max() < 1e-12


def test_invalid_inputs(rng):
    with pytest.raises(InvalidInputError):
        as_se3(np.eye(3))
    with pytest.raises(InvalidInputError):
        as_se3(2.0 * np.eye(4))  # not a rotation
    with pytest.raises(InvalidInputError):
        as_se3((np.zeros(3), np.full((3, 3), np.nan)))
    assert np.array_equal(as_se3((np.ones(3), np.eye(3))).translation, np.ones(3))
    with pytest.raises(InvalidInputError):
        PoseTrajectory(pin.SE3.Identity(), Polynomial([[0.0, 0.0]]))  # size 2, not 6
    far = [pin.SE3.Identity(), pin.SE3(pin.exp3(np.array([0.0, 0.0, 3.1])), np.zeros(3))]
    with pytest.raises(InvalidInputError, match="rotated by"):
        PoseTrajectory.from_samples([0.0, 1.0], far)


@pytest.mark.parametrize(
    "value",
    [
        np.eye(4, dtype=bool),  # numpy would read True as 1.0
        [["1", "0", "0", "0"], ["0", "1", "0", "0"], ["0", "0", "1", "0"], ["0", "0", "0", "1"]],
        (np.zeros(3, dtype=complex), np.eye(3)),
        ([True, False, False], np.eye(3)),
    ],
)
def test_a_pose_is_real_numbers(value):
    with pytest.raises(InvalidInputError, match=r"real numbers|boolean") as info:
        as_se3(value, "plane")
    assert info.value.name == "plane"
