"""Demonstration references: joint-space sinusoids, or sinusoids of a frame's pose."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import InvalidInputError, Sinusoid, TaskSpaceTrajectory, UnknownNameError
from pcontrol.model.reference import resolve_reference


def test_bundled_references_are_task_space():
    """The Stewart platforms' and the dual arm's demonstration trajectories are poses of
    their platform and box; the planar robots keep joint-space sinusoids."""
    for name, frame in (
        ("stewart", "platform_center"),
        ("stewart_redundant", "platform_center"),
        ("dual_arm", "object"),
    ):
        robot = pcontrol.load_robot(name)
        traj = robot.reference_trajectory()
        assert isinstance(traj, TaskSpaceTrajectory)
        assert traj.task.frame == frame
        assert np.abs(traj(0.0).position - robot.home[robot.qidx_i]).max() < 1e-12
        t = 0.7
        q = robot.assemble(traj(t).position, guess=traj.solve(t).q).q
        reached = robot.frame_placement(q, frame)
        goal = traj.target(t).pose
        assert np.abs(pin.log6(goal.actInv(reached)).vector).max() < 1e-10
    assert isinstance(pcontrol.load_robot("five_bar").reference_trajectory(), Sinusoid)


def test_resolve_reference(seed_robot):
    model = seed_robot.model
    default = resolve_reference(model, None, 2, "here")
    assert default.frame is None
    assert np.array_equal(default.amplitude, [0.05, 0.05])
    assert np.array_equal(default.frequency, [2.0, 3.0])
    joint_space = resolve_reference(model, ([0.1, 0.2], [1.0, 2.0], None), 2, "here")
    assert joint_space.frame is None
    pose = resolve_reference(model, ([0.01] * 6, [1.0] * 6, "tip1"), 2, "here")
    assert pose.frame == "tip1"
    with pytest.raises(InvalidInputError):
        resolve_reference(model, ([0.01] * 2, [1.0] * 2, "tip1"), 2, "here")  # a pose: 6
    with pytest.raises(UnknownNameError):
        resolve_reference(model, ([0.01] * 6, [1.0] * 6, "hand"), 2, "here")
    # a robot carries it through its variants
    robot = pcontrol.load_robot("stewart")
    heavier = robot.with_gravity([0.0, 0.0, -12.0])
    assert isinstance(heavier.reference_trajectory(), TaskSpaceTrajectory)
