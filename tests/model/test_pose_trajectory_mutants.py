"""Pose trajectories' gaps that mutation testing found (docs/testing.md).

The right Jacobian's coefficients below the series' switch against a 50-digit closed form
(mpmath), the pose forms and their refusals, the samples' refusals, and a coordinates
trajectory that returns something else.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pinocchio as pin
import pytest

from pcontrol.errors import InvalidInputError
from pcontrol.model import pose_trajectory as pt
from pcontrol.model.pose_trajectory import PoseTrajectory, as_se3
from pcontrol.trajectory import Sinusoid

mpmath.mp.dps = 50


def closed_form(theta: float) -> tuple[float, ...]:
    """a, b and a'/theta, b'/theta of J_r, with 50 digits."""
    t = mpmath.mpf(theta)
    a = (1 - mpmath.cos(t)) / t**2
    b = (t - mpmath.sin(t)) / t**3
    da = mpmath.diff(lambda x: (1 - mpmath.cos(x)) / x**2, t) / t
    db = mpmath.diff(lambda x: (x - mpmath.sin(x)) / x**3, t) / t
    return tuple(float(x) for x in (a, b, da, db))


@pytest.mark.parametrize("theta", [1e-8, 1e-3, 0.005, 0.0199, 0.02, 0.05])
def test_coefficients_against_a_closed_form(theta):
    """The series (below 0.02 rad) to 1e-14; above, the closed form's cancellation in the
    derivatives costs up to 2e-8 relative at 0.02 rad, b's 3e-13 (measured)."""
    got = pt._coefficients(theta)
    want = closed_form(theta)
    series = theta < 0.02
    np.testing.assert_allclose(got[:2], want[:2], rtol=1e-14 if series else 1e-12, atol=0.0)
    np.testing.assert_allclose(got[2:], want[2:], rtol=1e-14 if series else 1e-7, atol=0.0)


def test_pose_forms_and_refusals():
    R = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    p = np.array([0.1, 0.2, -0.3])
    pose = pin.SE3(R, p)
    for form in (pose, pose.homogeneous, (p, R), (list(p), R.tolist())):
        np.testing.assert_allclose(as_se3(form).homogeneous, pose.homogeneous, atol=1e-15)
    copy = as_se3(pose)
    assert copy is not pose
    for bad, words in (
        (np.eye(3), "must be a pin.SE3"),
        ((p, np.eye(2)), "must be a pin.SE3"),
        ("abc", "a pin.SE3"),
        ((np.full(3, np.nan), R), "NaN or inf"),
        ((np.full(3, 1e7), R), "[m]"),
        ((p, 2.0 * R), "not a rotation matrix"),
        ((p, -R), "not a rotation matrix"),
    ):
        with pytest.raises(InvalidInputError) as info:
            as_se3(bad, "target")
        err = info.value
        assert err.name == "target"
        assert words in str(err)
        assert str(err).startswith("target")
    with pytest.raises(InvalidInputError) as info:
        as_se3(np.eye(3), "target")
    assert (info.value.expected, info.value.received) == ("SE3", "shape (3, 3)")
    with pytest.raises(InvalidInputError) as info:
        as_se3((p, 2.0 * R), "target")
    assert info.value.expected == "R^T R = I, det R = 1"
    np.testing.assert_array_equal(info.value.received, 2.0 * R)


def test_trajectory_refusals():
    base = pin.SE3.Identity()
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory("base", Sinusoid(np.zeros(6), [0.1] * 6, [1.0] * 6))
    assert info.value.name == "base"
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory(base, Sinusoid(np.zeros(3), [0.1] * 3, [1.0] * 3))
    err = info.value
    assert (err.name, err.expected, err.received) == ("coordinates", 6, 3)
    assert str(err).startswith("the pose coordinates must be a trajectory of size 6")
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory(base, lambda t: t)
    assert info.value.received is None

    class Odd:
        size = 6

        def __call__(self, t):
            return [np.zeros(6)] * 3 if t < 1.0 else np.zeros(6)

    trajectory = PoseTrajectory(base, Odd())
    with pytest.raises(InvalidInputError) as info:
        trajectory(0.5)
    err = info.value
    assert (err.name, err.expected, err.received) == (
        "coordinates",
        "a ReferenceSample of size 6",
        "list",
    )
    assert "at t = 0.5 s must give (position, velocity, acceleration), got list" in str(err)

    class Far:
        size = 6

        def __call__(self, t):
            return (np.full(6, 1e7), np.zeros(6), np.zeros(6))

    with pytest.raises(InvalidInputError, match="pose coordinates") as info:
        PoseTrajectory(base, Far())(0.0)
    assert info.value.name == "pose coordinates"
    shifted = PoseTrajectory.sinusoid(
        base, [0.1] + [0.0] * 5, [1.0] * 6, phase=[np.pi / 2] + [0.0] * 5
    )
    assert shifted(0.0).pose.translation[0] == pytest.approx(0.1, abs=1e-15)
    assert repr(PoseTrajectory.sinusoid(base, [0.0] * 6, [1.0] * 6)).startswith(
        "PoseTrajectory(base=[0, 0, 0] m, "
    )


def test_sample_refusals():
    base = pin.SE3.Identity()
    turned = pin.SE3(pin.exp3(np.array([0.0, 0.0, 3.05])), np.zeros(3))
    for poses, words in (
        (base, "a list of N poses"),
        ("x", "a list of N poses"),
        ([], "no pose samples"),
    ):
        with pytest.raises(InvalidInputError, match=words) as info:
            PoseTrajectory.from_samples([0.0, 1.0], poses)
        assert info.value.name == "poses"
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory.from_samples([0.0, 1.0], [base, "x"])
    assert info.value.name == "poses[1]"
    with pytest.raises(InvalidInputError, match=r"pose sample 1 is rotated by 3\.05 rad") as info:
        PoseTrajectory.from_samples([0.0, 1.0], [base, turned])
    assert info.value.name == "poses"


def test_from_samples_refusals():
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory.from_samples([0.0, 1.0], pin.SE3.Identity())
    err = info.value
    assert (err.name, err.expected, err.received) == ("poses", "a list of poses", "SE3")
    assert str(err).startswith("poses must be a list of N poses, got SE3 ")
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory.from_samples([], [])
    err = info.value
    assert (err.name, err.expected, err.received) == ("poses", "N >= 2", 0)
    # a rotation beyond 3 rad from the first sample, about each axis in turn
    for axis in np.eye(3):
        far = pin.SE3(pin.exp3(3.05 * axis), np.zeros(3))
        with pytest.raises(InvalidInputError, match=r"rotated by 3\.05 rad") as info:
            PoseTrajectory.from_samples([0.0, 1.0], [pin.SE3.Identity(), far])
        err = info.value
        assert (err.name, err.expected) == ("poses", "<= 3.0 rad")
        assert err.received == pytest.approx(3.05, abs=1e-12)


def test_coordinates_of_the_wrong_size_are_named():
    class Short:
        size = 6

        def __call__(self, t):
            return np.zeros(5), np.zeros(6), np.zeros(6)

    trajectory = PoseTrajectory(pin.SE3.Identity(), Short())
    with pytest.raises(InvalidInputError) as info:
        trajectory(0.0)
    assert info.value.name == "pose coordinates"


def test_as_se3_shapes():
    with pytest.raises(InvalidInputError) as info:
        as_se3((np.zeros((3, 1)), np.eye(3)), "pose")
    assert info.value.name == "pose"
    with pytest.raises(InvalidInputError) as info:
        as_se3((np.zeros(3), np.eye(2)), "pose")
    err = info.value
    assert (err.name, err.received) == ("pose", "shapes (3,) and (2, 2)")
    with pytest.raises(InvalidInputError) as info:
        as_se3((np.zeros(3), np.zeros(3)), "pose")
    assert info.value.name == "pose"


def test_as_se3_needs_a_rotation():
    for R in (1.1 * np.eye(3), np.diag([1.0, 1.0, 1.0 + 2e-9])):
        with pytest.raises(InvalidInputError, match="not a rotation matrix") as info:
            as_se3((np.zeros(3), R), "pose")
        assert info.value.expected == "R^T R = I, det R = 1"
    as_se3((np.zeros(3), np.diag([1.0, 1.0, 1.0 + 2e-10])), "pose")  # within 1e-9


def test_a_non_list_of_poses_is_shown_in_the_message():
    # the refused value itself is quoted (validation.brief: "[2.5]" for a number)
    with pytest.raises(InvalidInputError) as info:
        PoseTrajectory.from_samples([0.0, 1.0], 2.5)
    assert str(info.value) == "poses must be a list of N poses, got float [2.5]"


def test_a_rotation_of_exactly_three_radians_is_accepted():
    # the documented bound is inclusive ("within 3 rad"): a z rotation whose log3 has norm
    # exactly 3.0 (one ulp below 3 in the matrix's angle) is splined, not refused
    angle = np.nextafter(3.0, 0.0)
    c, s = np.cos(angle), np.sin(angle)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    assert np.linalg.norm(pin.log3(rotation)) == 3.0  # the input sits on the bound
    trajectory = PoseTrajectory.from_samples(
        [0.0, 1.0], [pin.SE3.Identity(), pin.SE3(rotation, np.zeros(3))]
    )
    end = trajectory(1.0).pose
    np.testing.assert_allclose(end.rotation, rotation, atol=1e-12)
