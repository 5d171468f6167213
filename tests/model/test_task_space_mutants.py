"""Task spaces' gaps that mutation testing found (docs/testing.md): the refusals of
TaskSpace and TaskSpaceTrajectory with their context, and the planar task's view of a
frame against Pinocchio's placement."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol.errors import InvalidInputError, UnknownNameError
from pcontrol.model.task_space import TaskSpace, TaskSpaceTrajectory


@pytest.fixture(scope="module")
def seed():
    return pcontrol.load_robot("redundant_2dof")


def hold(robot, frame="end_effector"):
    home = robot.frame_placement(robot.home, frame)
    return lambda t: (home.translation[:2], np.zeros(2), np.zeros(2))


def test_task_space_refusals(seed):
    with pytest.raises(InvalidInputError) as info:
        TaskSpace("robot", "tip1")
    assert (info.value.name, info.value.expected) == ("robot", "a pcontrol.Robot")
    with pytest.raises(UnknownNameError, match="in redundant_2dof"):
        TaskSpace(seed, "nowhere", plane="xy")
    with pytest.raises(InvalidInputError) as info:
        TaskSpace(seed, "tip1", plane="yz")
    err = info.value
    assert (err.name, err.expected, err.received) == ("plane", "'xy' or SE3", "yz")
    assert str(err).startswith("unknown plane 'yz'")
    with pytest.raises(InvalidInputError) as info:
        TaskSpace(seed, "tip1", plane="xy", components="pose")
    err = info.value
    assert (err.name, err.expected, err.received) == ("components", 2, 3)
    assert "a planar pose task of frame 'tip1' has 3 coordinates" in str(err)
    assert "redundant_2dof has m = 2 degrees of freedom" in str(err)
    with pytest.raises(InvalidInputError) as info:
        TaskSpace(seed, "tip1", plane="xy", components="orientation")
    assert info.value.name == "components"
    task = TaskSpace(seed, "tip1", plane="xy")
    assert (task.kind, task.components, task.dimension) == ("planar", "position", 2)
    assert repr(task) == f"TaskSpace('tip1', planar, {task.names})"


def test_the_planar_view_of_a_frame(seed):
    angle = 0.3
    plane = pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, angle), np.array([0.1, -0.2, 0.0]))
    task = TaskSpace(seed, "tip1", plane=plane)
    placement = seed.frame_placement(seed.home, "tip1")
    local = plane.actInv(placement)
    np.testing.assert_allclose(task.pose(placement), local.translation[:2], atol=1e-15)
    tilted = pin.SE3(pin.rpy.rpyToMatrix(0.2, 0.0, 0.0), np.zeros(3))
    with pytest.raises(InvalidInputError, match="not in the task's plane") as info:
        task.pose(tilted)
    err = info.value
    assert (err.name, err.expected) == ("plane", "frame z along the plane normal")
    assert err.received == pytest.approx(np.cos(0.2))
    assert "of 0.2 rad with the plane's normal" in str(err)  # the tilt, arccos(R[2, 2])
    with pytest.raises(InvalidInputError) as info:
        task.pose("placement")
    assert info.value.name == "placement"
    with pytest.raises(InvalidInputError) as info:
        task.target([0.1, 1e7])
    assert info.value.name == "target pose"
    with pytest.raises(InvalidInputError) as info:
        task.rates([0.1], "velocity")
    assert info.value.name == "velocity"
    spatial = (
        TaskSpace(seed.with_independent_joints(seed.independent_joints), "tip1")
        if seed.m == 6
        else None
    )
    assert spatial is None


def test_trajectory_refusals(seed):
    other = pcontrol.load_robot("redundant_2dof")
    foreign = TaskSpace(other, "end_effector", plane="xy")
    with pytest.raises(InvalidInputError, match="another robot") as info:
        TaskSpaceTrajectory(seed, foreign, hold(seed))
    assert (info.value.name, info.value.received) == ("task", "redundant_2dof")
    with pytest.raises(InvalidInputError) as info:
        TaskSpaceTrajectory(seed, 3, hold(seed))
    assert (info.value.name, info.value.expected) == ("task", "a TaskSpace or a frame name")
    with pytest.raises(InvalidInputError) as info:
        TaskSpaceTrajectory(seed, "end_effector", "target", plane="xy")
    err = info.value
    assert (err.name, err.expected, err.received) == ("target", "callable", "str")
    for kwargs, name in (
        ({"max_time_step": 0.0}, "max_time_step"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"tolerance": 1.5}, "tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"max_iterations": 10_001}, "max_iterations"),
        ({"guess": np.zeros(3)}, "guess"),
        ({"guess": np.full(seed.nq, 1e7)}, "guess"),
        ({"start_time": np.nan}, "start_time"),
    ):
        with pytest.raises(InvalidInputError) as info:
            TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", **kwargs)
        assert info.value.name == name
    ok = TaskSpaceTrajectory(
        seed,
        "end_effector",
        hold(seed),
        plane="xy",
        tolerance=1.0,
        max_iterations=10_000,
        guess=seed.home,
    )
    assert ok.size == 2
    sample = ok(0.0)
    np.testing.assert_allclose(sample.position, seed.home[seed.qidx_i], atol=1e-9)


def test_from_samples_names_itself_in_an_unknown_option(seed):
    home = seed.frame_placement(seed.home, "end_effector")
    with pytest.raises(
        InvalidInputError, match=r"TaskSpaceTrajectory\.from_samples: unknown"
    ) as info:
        TaskSpaceTrajectory.from_samples(seed, "end_effector", [0.0, 1.0], [home, home], bogus=1)
    assert info.value.name == "bogus"
