"""Task-space references: inverse kinematics of the closed chain with a task frame.

Oracles: forward kinematics (assembly of the returned independent coordinates, then the
frame's placement) for the positions; finite differences of the positions for the
velocities, and of the velocities for the accelerations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import (
    AssemblyError,
    InvalidInputError,
    Sinusoid,
    TaskSpace,
    TaskSpaceTrajectory,
    Trajectory,
)
from pcontrol.model.pose_trajectory import PoseTrajectory

from conftest import central_difference

# (robot, frame, plane, components, amplitudes, frequencies): spatial 6D poses (the
# Stewart platform, the dual arm's box), a planar pose (the 3RRR's platform) and a planar
# position (the seed robot's end effector)
CASES = [
    ("stewart", "platform_center", None, None, [0.02, 0.02, 0.02, 0.03, 0.03, 0.03], None),
    ("dual_arm", "object", None, None, [0.03, 0.03, 0.03, 0.1, 0.1, 0.1], None),
    ("3rrr", "platform_centre", "xy", "pose", [0.01, 0.01, 0.1], None),
    ("redundant_2dof", "end_effector", "xy", "position", [0.02, 0.02], None),
]
FREQUENCIES = [2.0, 2.5, 3.0, 3.5, 4.0, 4.5]


def _trajectory(name, frame, plane, components, amplitude):
    robot = pcontrol.load_robot(name)
    home = robot.frame_placement(robot.home, frame)
    d = len(amplitude)
    if plane is None:
        target = PoseTrajectory.sinusoid(home, amplitude, FREQUENCIES)
    else:
        start = TaskSpace(robot, frame, plane=plane, components=components).pose(home)
        target = Sinusoid(start, amplitude, FREQUENCIES[:d])
    traj = TaskSpaceTrajectory(robot, frame, target, plane=plane, components=components)
    return robot, traj


@pytest.fixture(scope="module", params=CASES, ids=[c[0] for c in CASES])
def case(request):
    name, frame, plane, components, amplitude, _ = request.param
    return _trajectory(name, frame, plane, components, amplitude)


def test_forward_kinematics_meets_the_target(case):
    """Assembling the returned independent coordinates puts the frame on the target
    (measured 2e-16; the bound is Newton's acceptance, 10 x its 1e-13 tolerance)."""
    robot, traj = case
    assert isinstance(traj, Trajectory)
    assert traj.size == robot.m
    task = traj.task
    for t in (0.0, 0.4, 1.3, 2.9):
        sample = traj.solve(t)
        assert np.array_equal(traj(t).position, sample.reference.position)
        q = robot.assemble(traj(t).position, guess=sample.q).q
        assert np.abs(q - sample.q).max() < 1e-12  # the same assembly mode
        placement = robot.frame_placement(q, task.frame)
        goal = traj.target(t)[0]
        if task.plane is None:
            assert np.abs(placement.translation - goal.translation).max() < 1e-12
            assert np.abs(pin.log3(goal.rotation.T @ placement.rotation)).max() < 1e-12
        else:
            assert np.abs(task.pose(placement) - goal).max() < 1e-12
        assert sample.residual < 1e-12
        assert np.abs(robot.state(sample.q, sample.v).A @ sample.v).max() < 1e-12


def test_velocities_and_accelerations_are_the_derivatives(case):
    """Against 4th-order central differences at h = 1e-3. Positions are exact to Newton's
    accepted residual (<= 1e-12), so the rounding of the difference is at most
    1.5 x 1e-12 / h = 1.5e-9; truncation h^4 |theta^(5)| / 30 is ~1e-10 at these
    frequencies (<= 4.5 rad/s): 2e-9. Measured: 4e-13 .. 2e-11 (velocities),
    6e-13 .. 6e-11 (accelerations; the dual arm the largest)."""
    robot, traj = case
    for t in (0.3, 1.7):
        ref = traj(t)
        velocity = central_difference(lambda h, t=t: traj(t + h).position, h=1e-3)
        acceleration = central_difference(lambda h, t=t: traj(t + h).velocity, h=1e-3)
        assert np.abs(velocity - ref.velocity).max() < 2e-9
        assert np.abs(acceleration - ref.acceleration).max() < 2e-9
        # the joint velocities and accelerations are those of the closed chain
        sample = traj.solve(t)
        state = robot.state(sample.q, sample.v)
        assert np.abs(state.J @ ref.velocity - sample.v).max() < 1e-12
        expected = state.J @ ref.acceleration + state.J_dot @ ref.velocity
        assert np.abs(expected - sample.q_ddot).max() < 1e-12


def test_the_assembly_mode_is_kept_in_any_order():
    """Asked late first, the trajectory walks there by continuation: the same solutions
    as when asked in order, and the independent coordinates move continuously."""
    name, frame, plane, components, amplitude, _ = CASES[0]
    _, in_order = _trajectory(name, frame, plane, components, amplitude)
    _, jumping = _trajectory(name, frame, plane, components, amplitude)
    late = jumping.solve(3.0).q
    times = np.arange(0.0, 3.0 + 1e-9, 0.05)
    q = np.array([in_order.solve(t).q for t in times])
    assert np.abs(late - q[-1]).max() < 1e-12
    assert np.abs(np.diff(q, axis=0)).max() < 0.05
    # cached: the same object comes back
    assert in_order.solve(1.0) is in_order.solve(1.0)


def test_spatial_samples_through_a_spline():
    """Pose samples of the Stewart platform's centre: a clamped spline, met at the knots."""
    robot = pcontrol.load_robot("stewart")
    home = robot.frame_placement(robot.home, "platform_center")
    offsets = [np.zeros(3), [0.02, 0.0, 0.01], [0.0, -0.02, 0.02], np.zeros(3)]
    turns = [np.zeros(3), [0.0, 0.05, 0.0], [0.04, 0.0, -0.05], np.zeros(3)]
    poses = [
        pin.SE3(home.rotation @ pin.exp3(np.array(w, float)), home.translation + o)
        for o, w in zip(offsets, turns, strict=True)
    ]
    traj = TaskSpaceTrajectory.from_samples(robot, "platform_center", [0, 0.5, 1.0, 1.5], poses)
    for t, pose in zip([0, 0.5, 1.0, 1.5], poses, strict=True):
        q = robot.assemble(traj(t).position, guess=traj.solve(t).q).q
        reached = robot.frame_placement(q, "platform_center")
        assert np.abs(reached.homogeneous - pose.homogeneous).max() < 1e-10
    assert np.abs(traj(0.0).velocity).max() < 1e-12  # clamped: starts at rest
    assert np.abs(traj(0.0).position - robot.home[robot.qidx_i]).max() < 1e-12


def test_planar_samples():
    robot = pcontrol.load_robot("3rrr")
    task = TaskSpace(robot, "platform_centre", plane="xy")
    start = task.pose(robot.frame_placement(robot.home, "platform_centre"))
    poses = start + np.array([[0, 0, 0], [0.01, 0.005, 0.05], [0, 0, 0]])
    traj = TaskSpaceTrajectory.from_samples(robot, task, [0.0, 0.5, 1.0], poses)
    q = robot.assemble(traj(0.5).position, guess=traj.solve(0.5).q).q
    assert np.abs(task.pose(robot.frame_placement(q, "platform_centre")) - poses[1]).max() < 1e-10


def test_an_unreachable_pose_raises_with_the_residual_and_the_time():
    """The seed robot's end effector sent 0.4 m away: its legs are 0.5 m long."""
    robot = pcontrol.load_robot("redundant_2dof")
    task = TaskSpace(robot, "end_effector", plane="xy")
    start = task.pose(robot.frame_placement(robot.home, "end_effector"))
    traj = TaskSpaceTrajectory(robot, task, Sinusoid(start, [0.4, 0.0], [1.0, 1.0]))

    def follow():
        for t in np.arange(0.0, 2.0, 0.01):
            traj(t)

    with pytest.raises(AssemblyError) as info:
        follow()
    error = info.value
    assert isinstance(error, pcontrol.PControlError)
    assert error.residual > 1e-6
    assert 0.0 < error.t < 2.0
    assert f"t = {error.t:.6g} s" in str(error)
    # it was reachable just before
    traj(error.t - 0.02)


def test_invalid_tasks():
    seed = pcontrol.load_robot("redundant_2dof")
    with pytest.raises(InvalidInputError, match="m = 2"):
        TaskSpace(seed, "end_effector")  # a 6D pose for 2 DOF
    with pytest.raises(InvalidInputError, match="components"):
        TaskSpace(seed, "end_effector", plane="xy", components="orientation")
    with pytest.raises(pcontrol.UnknownNameError):
        TaskSpace(seed, "hand", plane="xy")
    with pytest.raises(InvalidInputError, match="plane"):
        TaskSpace(seed, "end_effector", plane="xz")
    # a plane whose normal is not the frame's rotation axis
    tilted = pin.SE3(pin.exp3(np.array([np.pi / 2, 0.0, 0.0])), np.zeros(3))
    task = TaskSpace(seed, "end_effector", plane=tilted)
    with pytest.raises(InvalidInputError, match="not in the task's plane"):
        task.pose(seed.frame_placement(seed.home, "end_effector"))
    with pytest.raises(InvalidInputError):
        TaskSpaceTrajectory(seed, task, "not a function")
