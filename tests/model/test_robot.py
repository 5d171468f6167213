"""Robot description: dimensions, assembly, compatibility, singularities, variants."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import (
    AssemblyError,
    InvalidInputError,
    LoopClosure,
    LoopClosureError,
    Robot,
    RobotDescriptionError,
    SingularConfigurationError,
    SingularityThresholds,
    SingularityWarning,
    UnknownNameError,
)

from conftest import approach_boundary, walk_to


def paper_theta(t):
    """The paper's section 5 trajectory [rad]."""
    return np.array([1 + 0.2 * np.sin(5 * t), 2 + 0.2 * np.sin(8 * t)])


def test_dimensions(seed_variant):
    r = seed_variant
    assert (r.n, r.k, r.m, r.n_a, r.r) == (6, 4, 2, 3, 1)
    assert r.joint_names == ("theta1", "phi1", "theta2", "phi2", "theta3", "phi3")
    assert r.actuated_joints == ("theta1", "theta2", "theta3")
    assert r.independent_joints == ("theta1", "theta2")
    assert r.idx_i.tolist() == [0, 2]
    assert r.idx_d.tolist() == [1, 3, 4, 5]
    assert r.closure_rows == (("x", "y"), ("x", "y"))
    assert r.S.shape == (6, 3)
    assert np.array_equal(r.S.T @ np.arange(6.0), [0.0, 2.0, 4.0])
    assert np.array_equal(np.asarray(r.model.armature)[r.idx_a], [0.002] * 3)


def test_limits_and_gravity_variants(seed_variant):
    r = seed_variant
    vertical = r.gravity[1] != 0
    expected = 5.0 if vertical else 1.0
    assert np.array_equal(r.torque_upper, [expected] * 3)
    assert np.array_equal(r.torque_lower, [-expected] * 3)
    assert np.array_equal(r.gravity, [0, -9.81, 0] if vertical else [0, 0, -9.81])


def test_home_pose_and_assembly_mode(seed_variant):
    """At theta = (1, 2) the end effector is the LOWER circle intersection (0.259, -0.007)."""
    r = seed_variant
    assert np.abs(r.residual(r.home)).max() < 1e-12
    assert np.array_equal(r.home[r.qidx_i], [1.0, 2.0])
    tip = r.frame_placement(r.home, "tip1").translation
    assert np.allclose(tip[:2], [0.2587, -0.0069], atol=5e-5)
    # the two intersections of the distal circles of legs 1 and 2: ours is the lower one
    e1 = 0.25 * np.array([np.cos(1), np.sin(1)])
    e2 = np.array([0.45, 0]) + 0.25 * np.array([np.cos(2), np.sin(2)])
    mid, d = (e1 + e2) / 2, np.linalg.norm(e2 - e1)
    perp = np.array([-(e2 - e1)[1], (e2 - e1)[0]]) / d
    h = np.sqrt(0.25**2 - (d / 2) ** 2)
    lower = min(mid + h * perp, mid - h * perp, key=lambda p: p[1])
    assert np.abs(tip[:2] - lower).max() < 1e-12


def test_conditioning_along_the_paper_trajectory(seed_robot):
    """The branch stays regular: cond(A_d) within about 4..6 along the paper's trajectory."""
    q = seed_robot.home
    conds = []
    for t in np.linspace(0, 2 * np.pi, 300):
        q = seed_robot.assemble(paper_theta(t), guess=q).q
        s = seed_robot.state(q)
        conds.append(s.check_singularity().parametrisation)
    assert min(conds) > 3.5
    assert max(conds) < 6.5
    # one full period brings the same pose back: no branch jump
    assert (
        np.abs(q - seed_robot.assemble(paper_theta(2 * np.pi), guess=seed_robot.home).q).max()
        < 1e-10
    )


def test_assembly_at_random_reachable_poses(seed_variant, rng):
    """Residual < 1e-12 at random reachable poses, in few Newton iterations when warm."""
    r = seed_variant
    for _ in range(20):
        theta = r.home[r.qidx_i] + rng.uniform(-0.3, 0.3, 2)
        q = walk_to(r, theta)
        assert np.abs(r.residual(q)).max() < 1e-12
        assert np.array_equal(q[r.qidx_i], theta)
        warm = r.assemble(theta + 1e-3, guess=q)
        assert warm.residual < 1e-12
        assert warm.iterations <= 4


def test_unreachable_pose_raises_with_residual(seed_robot):
    with pytest.raises(AssemblyError, match="unreachable") as info:
        seed_robot.assemble([1.0, 2.0 + np.pi])  # elbows 0.6 m apart, links 0.25 m
    assert info.value.residual > 1e-3
    assert info.value.q.shape == (6,)
    assert info.value.iterations >= 1


def test_actuator_compatibility(seed_robot, rng):
    q = walk_to(seed_robot, np.array([1.1, 1.9]))
    ok = seed_robot.actuator_compatibility(q[seed_robot.qidx_a])
    assert ok.compatible
    assert ok.residual < 1e-12
    assert np.abs(ok.q - q).max() < 1e-13  # 2.2e-16 measured
    bad = q[seed_robot.qidx_a] + np.array([0.0, 0.0, 0.05])
    result = seed_robot.actuator_compatibility(bad)
    assert not result.compatible
    assert result.residual > 1e-4
    with pytest.raises(InvalidInputError):
        seed_robot.actuator_compatibility([1.0, 2.0])


def test_singularity_thresholds(seed_robot):
    s = seed_robot.state(seed_robot.home)
    with pytest.warns(SingularityWarning, match="parametrisation"):
        s.check_singularity(SingularityThresholds(warn=2.0, error=1e9))
    with pytest.raises(SingularConfigurationError) as info:
        s.check_singularity(SingularityThresholds(warn=2.0, error=3.0))
    assert info.value.kind == "parametrisation"
    assert info.value.condition == pytest.approx(s.conditioning.parametrisation)
    with pytest.raises(InvalidInputError):
        SingularityThresholds(warn=10.0, error=1.0)


def test_drive_into_a_parametrisation_singularity(seed_robot):
    """The workspace boundary (a leg stretched) is a singularity of A_d.

    Lowering theta2 at theta1 = 1 moves the end effector away until one leg is stretched:
    beyond, the loops cannot close. Bisection on assembly success approaches the boundary;
    cond(A_d) grows without bound: warned near it, raised at it, assembly error beyond.
    """
    with pytest.raises(AssemblyError):
        seed_robot.assemble([1.0, 0.0])
    q, conds = approach_boundary(seed_robot, np.array([0.0, -1.0]), reach=2.0)
    assert conds[-1] > 1e5 > 1e3 * conds[0]
    near = seed_robot.state(q)
    with pytest.warns(SingularityWarning) as record:
        near.check_singularity()  # default thresholds: warn 1e3, error 1e8
    # the stretched leg's actuator speed blows up too: J_a is near-singular as well
    assert {str(w.message).split()[3] for w in record} == {"parametrisation", "actuation"}
    with pytest.raises(SingularConfigurationError) as info:
        near.check_singularity(SingularityThresholds(warn=10.0, error=1e3))
    assert info.value.kind == "parametrisation"
    assert info.value.condition > 1e5


def test_with_parameters_and_variants(seed_robot):
    p = seed_robot.parameters
    heavy = seed_robot.with_parameters(1.1 * p)
    assert np.allclose(heavy.parameters, 1.1 * p, rtol=1e-15, atol=0)
    assert np.array_equal(heavy.home, seed_robot.home)
    assert np.array_equal(seed_robot.parameters, p)  # the original is untouched
    s1, s2 = seed_robot.state(seed_robot.home), heavy.state(seed_robot.home)
    assert np.abs(s2.M - 1.1 * s1.M).max() < 1e-15
    lim = seed_robot.with_torque_limits((np.array([-1.0, -2, -3]), np.array([1.0, 2, 3])))
    assert lim.torque_upper.tolist() == [1, 2, 3]
    g = seed_robot.with_gravity([0, -9.81, 0])
    assert g.gravity.tolist() == [0, -9.81, 0]
    assert seed_robot.gravity.tolist() == [0, 0, -9.81]
    with pytest.raises(InvalidInputError, match="lower torque limit above the upper"):
        seed_robot.with_torque_limits((np.array([1.0, 0, 0]), np.array([0.0, 1, 1])))


def test_independent_coordinates_can_be_changed(seed_robot, rng):
    other = seed_robot.with_independent_joints(["theta2", "theta3"])
    assert other.idx_i.tolist() == [2, 4]
    s = other.state(seed_robot.home)
    assert np.abs(s.A @ s.J).max() < 1e-12
    assert np.abs(seed_robot.home - other.home).max() < 1e-12


def _open_tree():
    return pcontrol.load_robot("redundant_2dof").model


def test_programmatic_robot_and_automatic_choices():
    """Rows and independent coordinates chosen automatically from the model alone."""
    model = _open_tree()
    closures = [LoopClosure("a", "tip1", "tip2"), LoopClosure("b", "tip1", "tip3")]
    home = {"theta1": 1.0, "phi1": -2.05, "theta2": 2.0, "phi2": 2.36, "theta3": 0.79, "phi3": 1.39}
    robot = Robot(model, closures, ["theta1", "theta2", "theta3"], torque_limits=1.0, home=home)
    assert robot.closure_rows == (("x", "y"), ("x", "y"))  # the z rows dropped
    assert len(robot.independent_joints) == 2
    assert set(robot.independent_joints) <= {"theta1", "theta2", "theta3"}
    assert robot.state(robot.home).conditioning.parametrisation < 10


def test_description_errors_in_code():
    model = _open_tree()
    act = ["theta1", "theta2", "theta3"]
    home = {"theta1": 1.0, "phi1": -2.05, "theta2": 2.0, "phi2": 2.36, "theta3": 0.79, "phi3": 1.39}
    loops = [LoopClosure("a", "tip1", "tip2"), LoopClosure("b", "tip1", "tip3")]
    with pytest.raises(UnknownNameError) as info:
        Robot(model, [LoopClosure("a", "tip1", "nope")], act)
    assert info.value.name == "nope"
    assert "tip2" in info.value.valid
    with pytest.raises(LoopClosureError, match="same body"):
        Robot(model, [LoopClosure("a", "distal1", "tip1")], act)
    with pytest.raises(LoopClosureError, match="invalid rows"):
        LoopClosure("a", "tip1", "tip2", rows=("x", "w"))
    with pytest.raises(InvalidInputError, match="unknown closure type 'hinge'") as info:
        LoopClosure("a", "tip1", "tip2", kind="hinge")  # type: ignore[arg-type]
    assert info.value.name == "kind"
    assert info.value.expected == ("point", "weld")
    under = Robot(model, loops, ["theta1"], home=home)  # under-actuated: a valid robot
    assert (under.n_a, under.m, under.r) == (1, 2, -1)
    with pytest.raises(UnknownNameError, match="joint"):
        Robot(model, loops, ["theta1", "bogus"], home=home)
    with pytest.raises(RobotDescriptionError, match="needs m distinct"):
        Robot(model, loops, act, independent_joints=["theta1"], home=home)
    # a pendulum hanging from the base is in no loop: its column of A is zero, so it cannot
    # be a dependent coordinate, and (theta1, theta2, theta3) do not parametrise the robot
    extra = pin.Model(model)
    jid = extra.addJoint(
        0, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([1.0, 0, 0])), "pendulum"
    )
    extra.appendBodyToJoint(jid, pin.Inertia.FromCylinder(0.1, 0.01, 0.2), pin.SE3.Identity())
    with pytest.raises(RobotDescriptionError, match="do not parametrise") as info:
        Robot(extra, loops, act, independent_joints=act, home=home)
    assert info.value.independent == tuple(act)
    # a loop that cannot close: tip 3 pinned to a point 1 m away from every reachable one
    far = pin.Model(model)
    fid = far.getFrameId("tip3")
    frame = far.frames[fid]
    far.frames[fid] = pin.Frame(
        frame.name,
        frame.parentJoint,
        frame.parentFrame,
        pin.SE3(np.eye(3), np.array([3.0, 0, 0])),
        frame.type,
    )
    with pytest.raises(LoopClosureError, match="cannot close") as info:
        Robot(far, loops, act, home=home)
    assert info.value.residual > 0.1


def test_assemble_from_all_actuators(seed_robot):
    """Consistent redundant actuator positions assemble; inconsistent ones raise."""
    q = walk_to(seed_robot, np.array([1.1, 1.9]))
    result = seed_robot.assemble_actuated(q[seed_robot.qidx_a])
    assert result.residual < 1e-12
    assert np.abs(result.q - q).max() < 1e-13  # 2.2e-16 measured
    with pytest.raises(AssemblyError, match="mutually inconsistent") as info:
        seed_robot.assemble_actuated(q[seed_robot.qidx_a] + np.array([0.0, 0.0, 0.05]))
    assert info.value.residual > 1e-4
    assert info.value.q.shape == (6,)


def test_an_unknown_joint_says_which_argument_gave_it(seed_robot):
    def build(**kw):
        args = {
            "actuated_joints": seed_robot.actuated_joints,
            "home": seed_robot.home,
            **kw,
        }
        return Robot(
            seed_robot.model,
            seed_robot.kinematics.selected(),
            args.pop("actuated_joints"),
            **args,
        )

    for kw, argument in (
        ({"actuated_joints": ["theta1", "bogus", "theta3"]}, "actuated_joints"),
        ({"independent_joints": ["theta1", "bogus"]}, "independent_joints"),
        ({"home": {"bogus": 1.0}}, "home"),
    ):
        with pytest.raises(UnknownNameError, match=f"'bogus'.*\\(in {argument}\\)") as info:
            build(**kw)
        assert info.value.kind == "joint"
        assert "theta1" in info.value.valid
    with pytest.raises(RobotDescriptionError, match="independent_joints gives 0 coordinates"):
        build(independent_joints=())
    with pytest.raises(InvalidInputError) as info:
        build(actuated_joints=np.array("theta1"))  # a 0-d array is not a list of names
    assert info.value.name == "actuated_joints"
