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


def test_the_planar_angle_error_is_wrapped():
    robot = pcontrol.load_robot("3rrr")
    task = TaskSpace(robot, "platform", plane="xy", components="pose")
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, robot.home)
    pin.updateFramePlacements(robot.model, data)
    pose = task.pose(data.oMf[task.frame_id])
    for offset in (0.1, -0.1):
        target = pose + np.array([0.0, 0.0, 2.0 * np.pi - offset])
        e, _ = task.error(data, target)
        assert e[2] == pytest.approx(offset, abs=1e-12)  # not offset - 2 pi


def test_refused_targets_and_failed_instants(seed):
    hold_home = hold(seed)

    def as_list(t):
        return list(hold_home(t))

    for target, received in ((as_list, "list"), (lambda t: hold_home(t)[:2], "tuple")):
        trajectory = TaskSpaceTrajectory(seed, "end_effector", target, plane="xy")
        with pytest.raises(InvalidInputError) as info:
            trajectory(0.0)
        err = info.value
        assert (err.name, err.expected, err.received) == (
            "target",
            "(pose, velocity, acceleration)",
            received,
        )
        assert str(err).startswith(
            f"the target at t = 0 s must give (pose, velocity, acceleration), got {received} "
        )
    far = TaskSpaceTrajectory(
        seed, "end_effector", lambda t: (np.array([5.0, 5.0]), np.zeros(2), np.zeros(2)), plane="xy"
    )
    with pytest.raises(pcontrol.errors.AssemblyError, match="unreachable") as info:
        far(0.0)
    err = info.value
    assert err.t == 0.0
    assert isinstance(err.iterations, int)
    assert 0 < err.iterations <= 50
    assert err.residual > 1.0
    assert err.q.shape == (seed.nq,)


def test_a_singular_task_is_refused(seed):
    # the base's frame does not move: its task Jacobian is zero
    trajectory = TaskSpaceTrajectory(seed, "base", hold(seed, "base"), plane="xy")
    with pytest.raises(pcontrol.errors.SingularConfigurationError) as info:
        trajectory(0.0)
    err = info.value
    assert (err.kind, err.threshold, err.t) == ("task", seed.singularity.error, 0.0)
    assert err.condition > seed.singularity.error


def test_the_cache_is_reset_when_full(seed, monkeypatch):
    from pcontrol.model import task_space

    monkeypatch.setattr(task_space, "_MAX_STEPS", 3)
    trajectory = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy")
    for t in (0.0, 0.01, 0.02, 0.03, 0.04):
        np.testing.assert_allclose(trajectory(t).position, seed.home[seed.qidx_i], atol=1e-9)
    assert len(trajectory._times) <= 3


def test_solving_counts_newton_iterations_and_refuses_far_instants(seed, monkeypatch):
    from pcontrol.model import task_space

    trajectory = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", guess=seed.home)
    first = trajectory.solve(0.0)
    assert first.iterations == 0  # the guess is the home pose, which realises the target
    assert trajectory.solve(0.0) is trajectory.solve(0.0)
    monkeypatch.setattr(task_space, "_MAX_STEPS", 3)
    with pytest.raises(InvalidInputError) as info:
        trajectory(1.0)  # 50 steps of 0.02 s from 0
    err = info.value
    assert (err.name, err.received) == ("t", 1.0)
    assert err.expected == "|t - 0| <= 3 max_time_step"
    assert str(err).startswith("t = 1 s is 1 s from the nearest solved instant (0 s)")
    trajectory(0.05)  # 3 steps: allowed
    with pytest.raises(InvalidInputError):
        trajectory(0.2)  # 8 steps from 0.05


def test_trajectory_and_target_refusals_name_their_arguments(seed):
    with pytest.raises(InvalidInputError) as info:
        TaskSpaceTrajectory("robot", "end_effector", hold(seed))
    assert (info.value.name, info.value.expected) == ("robot", "a pcontrol.Robot")
    with pytest.raises(InvalidInputError) as info:
        TaskSpaceTrajectory(seed, "end_effector", "target", plane="xy")
    assert str(info.value).startswith("target must be a function of time returning")
    one = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", max_iterations=1)
    assert one.max_iterations == 1
    with pytest.raises(InvalidInputError, match=r"\[rad or m\]"):
        TaskSpaceTrajectory(
            seed, "end_effector", hold(seed), plane="xy", guess=np.full(seed.nq, 1e7)
        )
    spatial = TaskSpace(pcontrol.load_robot("stewart"), "platform_center")
    with pytest.raises(InvalidInputError) as info:
        spatial.target(np.zeros(3))
    assert info.value.name == "target pose"
    with pytest.raises(InvalidInputError) as info:
        spatial.rates(np.full(6, 1e7), "velocity")
    assert info.value.name == "velocity"
