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


def test_an_upside_down_frame_makes_an_angle_of_pi_with_the_normal(seed):
    # as_se3 accepts rotations orthonormal to 1e-9: R[2, 2] may be -1 - 4e-10 (a frame
    # turned upside down, up to rounding); the angle reported is still pi, not nan
    task = TaskSpace(seed, "tip1", plane="xy")
    scale = 1.0 + 4e-10
    flipped = (np.zeros(3), np.diag([1.0, -scale, -scale]))
    with pytest.raises(InvalidInputError) as info:
        task.pose(flipped)
    err = info.value
    assert err.received == -scale
    assert f"of {np.pi:.3g} rad with the plane's normal" in str(err)


def test_planar_samples_name_the_poses_in_their_refusals(seed):
    with pytest.raises(InvalidInputError) as info:
        TaskSpaceTrajectory.from_samples(
            seed, "end_effector", [0.0, 1.0], [[0.1, 0.2], [1e7, 0.0]], plane="xy"
        )
    err = info.value
    assert err.name == "poses"
    assert err.context["name"] == "poses"
    assert str(err).startswith("poses: positions must have entries of magnitude <= 1e+06")


def test_spatial_samples_keep_the_boundary_condition():
    # a natural spline through two samples is the straight line at constant velocity
    robot = pcontrol.load_robot("stewart")
    start = robot.frame_placement(robot.home, "platform_center")
    step = np.array([0.01, -0.02, 0.03])
    end = pin.SE3(start.rotation, start.translation + step)
    trajectory = TaskSpaceTrajectory.from_samples(
        robot, "platform_center", [0.0, 2.0], [start, end], boundary="natural"
    )
    for t in (0.0, 1.0, 2.0):
        np.testing.assert_allclose(trajectory.target(t).velocity[:3], step / 2.0, atol=1e-12)


def test_planar_samples_pass_the_options_on(seed):
    home = seed.frame_placement(seed.home, "end_effector").translation[:2]
    trajectory = TaskSpaceTrajectory.from_samples(
        seed,
        "end_effector",
        [0.0, 1.0],
        [home, home],
        plane="xy",
        max_iterations=7,
        tolerance=1e-9,
        max_time_step=0.01,
        start_time=0.5,
    )
    assert trajectory.task.kind == "planar"
    assert (trajectory.max_iterations, trajectory.tolerance) == (7, 1e-9)
    assert (trajectory.max_time_step, trajectory.start_time) == (0.01, 0.5)
    np.testing.assert_allclose(trajectory(0.5).position, seed.home[seed.qidx_i], atol=1e-9)


def test_malformed_spatial_rates_are_named():
    spatial = TaskSpace(pcontrol.load_robot("stewart"), "platform_center")
    with pytest.raises(InvalidInputError) as info:
        spatial.rates(np.zeros(3), "velocity")
    assert info.value.name == "velocity"


def test_refused_target_values_are_named_and_shown(seed):
    home = seed.frame_placement(seed.home, "end_effector").translation[:2]
    trajectory = TaskSpaceTrajectory(seed, "end_effector", lambda t: 3.5, plane="xy")
    with pytest.raises(InvalidInputError) as info:
        trajectory(0.0)
    assert str(info.value) == (
        "the target at t = 0 s must give (pose, velocity, acceleration), got float [3.5]"
    )
    for velocity, acceleration, name in (
        (np.zeros(3), np.zeros(2), "target velocity"),
        (np.zeros(2), np.zeros(3), "target acceleration"),
    ):
        bad = TaskSpaceTrajectory(
            seed,
            "end_effector",
            lambda t, v=velocity, a=acceleration: (home, v, a),
            plane="xy",
        )
        with pytest.raises(InvalidInputError) as info:
            bad(0.0)
        assert info.value.name == name


def test_a_singular_task_says_where(seed):
    trajectory = TaskSpaceTrajectory(seed, "base", hold(seed, "base"), plane="xy")
    with pytest.raises(pcontrol.errors.SingularConfigurationError) as info:
        trajectory(0.0)
    assert str(info.value).startswith(
        "redundant_2dof: the task Jacobian of frame 'base' is singular at t = 0 s "
        "(condition number "
    )


def test_a_singular_newton_system_ends_in_an_assembly_error(seed):
    # the base does not move: the task rows of Newton's system are zero; off the loops
    # Newton must iterate, cannot solve, and reports the instant as unreachable
    trajectory = TaskSpaceTrajectory(
        seed, "base", hold(seed, "base"), plane="xy", guess=seed.home + 0.01
    )
    with pytest.raises(pcontrol.errors.AssemblyError) as info:
        trajectory(0.0)
    assert info.value.iterations == 1


def test_newton_counts_each_iteration_once(seed):
    trajectory = TaskSpaceTrajectory(
        seed, "end_effector", hold(seed), plane="xy", guess=seed.home + 0.001, max_iterations=1
    )
    with pytest.raises(pcontrol.errors.AssemblyError) as info:
        trajectory(0.0)  # one iteration from 1e-3 rad off is not enough for 1e-13
    assert info.value.iterations == 1


def test_continuation_steps_and_their_limit(seed, monkeypatch):
    from pcontrol.model import task_space

    # 0.75 s is exactly 3 steps of 0.25 s: allowed at the limit of 3, solved in 3 steps
    trajectory = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy")
    slow = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", max_time_step=0.25)
    slow(0.75)
    assert repr(slow).endswith("solved instants=4)")  # 0, 0.25, 0.5, 0.75
    monkeypatch.setattr(task_space, "_MAX_STEPS", 3)
    limit = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", max_time_step=0.25)
    np.testing.assert_allclose(limit(0.75).position, seed.home[seed.qidx_i], atol=1e-9)
    late = TaskSpaceTrajectory(seed, "end_effector", hold(seed), plane="xy", start_time=0.5)
    with pytest.raises(InvalidInputError) as info:
        late(2.0)
    assert str(info.value).startswith("t = 2 s is 1.5 s from the nearest solved instant (0.5 s)")
    # the cache holds at most _MAX_STEPS solutions
    for t in (0.0, 0.01, 0.02, 0.03, 0.04):
        trajectory(t)
        count = int(repr(trajectory).split("solved instants=")[1].rstrip(")"))
        assert count <= 3
