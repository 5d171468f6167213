"""Spatial robots: the Stewart generator, the dual arm's include mechanism, the 6D weld.

The parametrised suite (test_state, test_dynamics, test_controller, test_family) checks the
identities and the closed-loop tracking on every bundled robot, these included; here are
the specifics of their descriptions and of the weld's multipliers.
"""

from __future__ import annotations

import importlib.metadata
import importlib.util
import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from lxml import etree

import pcontrol
from pcontrol import (
    InvalidInputError,
    LoopClosureError,
    PinocchioConstraintSolver,
    RobotDescriptionError,
    UnknownNameError,
    forward_dynamics,
    load_robot,
)
from pcontrol.model.includes import example_robot_data_directory
from pcontrol.robots import (
    bundled_description,
    composed_urdf,
    robot_directory,
    stewart_geometry,
    stewart_urdf,
    write_bundled,
)

from conftest import reachable_states

DUAL_ARM = robot_directory() / "dual_arm.urdf"


@pytest.fixture(scope="module")
def stewart():
    return load_robot("stewart")


@pytest.fixture(scope="module")
def dual_arm():
    return load_robot("dual_arm")


# ---------------------------------------------------------------------- Stewart generator
def test_generator_reproduces_the_committed_files(tmp_path):
    """urdf/stewart*.urdf are exactly what the generator writes (regenerate, do not edit)."""
    texts = {stem: bundled_description(stem) for stem in ("stewart", "stewart_redundant")}
    for stem, text in texts.items():
        committed = (robot_directory() / f"{stem}.urdf").read_text()
        assert committed == text, f"urdf/{stem}.urdf differs: run python -m pcontrol.robots urdf/"
    written = {p.name for p in write_bundled(tmp_path)}
    assert {"stewart.urdf", "stewart_redundant.urdf"} <= written
    assert (tmp_path / "stewart.urdf").read_text() == texts["stewart"]
    # and the numbers in them are the geometry's: one model from the committed file, one
    # from a fresh generation
    a = pin.buildModelFromUrdf(str(robot_directory() / "stewart.urdf"))
    b = pin.buildModelFromXML(stewart_urdf(6))
    assert list(a.names) == list(b.names)
    for j in range(1, a.njoints):
        assert (
            np.abs(a.jointPlacements[j].homogeneous - b.jointPlacements[j].homogeneous).max() == 0
        )
        assert (
            np.abs(a.inertias[j].toDynamicParameters() - b.inertias[j].toDynamicParameters()).max()
            == 0
        )


@pytest.mark.parametrize(("name", "legs"), [("stewart", 6), ("stewart_redundant", 8)])
def test_stewart_dimensions_and_home(name, legs):
    robot = load_robot(name)
    n = 6 + 3 * (legs - 1)
    assert (robot.n, robot.k, robot.m, robot.n_a, robot.r) == (n, n - 6, 6, legs, legs - 6)
    assert robot.independent_joints == tuple(f"leg{i}_length" for i in range(1, 7))
    assert robot.actuated_joints == tuple(f"leg{i}_length" for i in range(1, legs + 1))
    assert all(rows == ("x", "y", "z") for rows in robot.closure_rows)
    assert np.array_equal(robot.torque_upper, [100.0] * legs)
    assert np.array_equal(robot.gravity, [0, 0, -9.81])
    # home: every leg 0.8 m, every revolute at 0, the platform level and centred
    geometry = stewart_geometry(legs)
    lengths = robot.home[robot.qidx_a]
    assert np.abs(lengths - 0.8).max() < 1e-12
    passive = np.setdiff1d(np.arange(robot.nq), robot.qidx_a)
    assert np.abs(robot.home[passive]).max() < 1e-10  # the file's numbers have 12 digits
    centre = robot.frame_placement(robot.home, "platform_center")
    assert np.abs(centre.rotation - np.eye(3)).max() < 1e-12
    assert np.abs(centre.translation - [0, 0, geometry.home_height]).max() < 1e-12
    for i in range(legs):
        tip = robot.frame_placement(robot.home, f"leg{i + 1}_tip").translation
        anchor = geometry.platform_points[i] + [0, 0, geometry.home_height]
        assert np.abs(tip - anchor).max() < 1e-12
        base = robot.frame_placement(robot.home, f"leg{i + 1}_cross").translation
        assert np.abs(base - geometry.base_points[i]).max() < 1e-12
    cond = robot.state(robot.home).conditioning
    assert cond.parametrisation < 40
    assert cond.actuation < 3


def test_yourdfpy_agrees_on_the_stewart_tree(stewart, rng):
    """An independent URDF parser gives the generated tree the same kinematics (1e-12)."""
    urdf = yourdfpy.URDF.load(
        str(robot_directory() / "stewart.urdf"), build_scene_graph=True, load_meshes=False
    )
    assert tuple(urdf.actuated_joint_names) == stewart.joint_names
    for _ in range(3):
        q = stewart.home + rng.uniform(-0.3, 0.3, stewart.nq)
        urdf.update_cfg(q)
        for frame in ("platform_center", "leg4_tip", "platform_anchor4"):
            expected = urdf.get_transform(frame, "base")
            placement = stewart.frame_placement(q, frame)
            assert np.abs(placement.homogeneous - expected).max() < 1e-12


def test_stewart_generator_errors():
    with pytest.raises(InvalidInputError, match="even number of legs") as info:
        stewart_urdf(7)
    assert info.value.received == 7
    with pytest.raises(InvalidInputError, match="cannot reach"):
        stewart_urdf(6, leg_length=0.1)
    with pytest.raises(InvalidInputError, match="six distinct legs"):
        stewart_urdf(8, independent=(1, 2, 3, 4, 5, 5))
    with pytest.raises(InvalidInputError, match="joint_mass"):
        stewart_urdf(6, joint_mass=0.0)
    with pytest.raises(InvalidInputError, match="stroke"):
        stewart_urdf(6, stroke=0.9)


def test_stewart_independent_legs_that_do_not_parametrise(tmp_path):
    """Eight legs in 4-fold symmetry: some six-leg subsets are singular at home (clear error)."""
    path = tmp_path / "s8.urdf"
    path.write_text(stewart_urdf(8, independent=(1, 2, 3, 4, 5, 7)))
    with pytest.raises(RobotDescriptionError, match="do not parametrise") as info:
        load_robot(path)
    assert info.value.condition > 1e8


def test_stewart_leg_closures_are_spherical_joints(stewart, rng):
    """The closure multipliers are the forces of legs 2..6 on the platform: held at rest,
    every leg pushes it up."""
    s = stewart.state(stewart.home)
    # static equilibrium: the minimum-norm actuator forces that hold the mechanism
    tau_a = np.linalg.lstsq(s.J_a.T, s.N_bar, rcond=None)[0]
    fd = forward_dynamics(s, tau_a)
    assert np.abs(fd.theta_ddot).max() < 1e-10
    assert fd.multipliers.shape == (15,)
    assert np.all(fd.multipliers.reshape(5, 3)[:, 2] > 0)  # every leg pushes the platform up


# ---------------------------------------------------------------------- dual arm: include
def test_dual_arm_composition(dual_arm):
    r = dual_arm
    assert (r.n, r.k, r.m, r.n_a, r.r) == (12, 6, 6, 12, 6)
    names = [
        "shoulder_pan",
        "shoulder_lift",
        "elbow",
        "wrist_1",
        "wrist_2",
        "wrist_3",
    ]
    assert r.joint_names == tuple(f"arm{a}_{j}_joint" for a in (1, 2) for j in names)
    assert r.independent_joints == r.joint_names[:6]
    assert r.actuated_joints == r.joint_names
    assert r.closures[0].kind == "weld"
    assert r.closure_rows == (("x", "y", "z", "rx", "ry", "rz"),)
    assert np.array_equal(r.torque_upper, [150.0] * 3 + [28.0] * 3 + [150.0] * 3 + [28.0] * 3)
    # the two arms stand 0.8 m apart, arm 2 turned by pi about z
    m1 = r.frame_placement(r.home, "arm1_mount")
    m2 = r.frame_placement(r.home, "arm2_mount")
    assert np.abs(m1.translation - [-0.4, 0, 0]).max() < 1e-15
    assert np.abs(m2.translation - [0.4, 0, 0]).max() < 1e-15
    assert np.abs(m2.rotation - pin.rpy.rpyToMatrix(0, 0, math.pi)).max() < 1e-15
    # the box (2 kg) is part of arm 1's last body
    ur5 = pin.buildModelFromUrdf(
        str(example_robot_data_directory() / "ur_description/urdf/ur5_robot.urdf")
    )
    assert r.model.inertias[6].mass == pytest.approx(ur5.inertias[6].mass + 2.0, abs=1e-12)
    assert r.model.inertias[12].mass == pytest.approx(ur5.inertias[6].mass, abs=1e-12)


def test_dual_arm_home_holds_the_box_symmetrically(dual_arm):
    r = dual_arm
    assert np.abs(r.residual(r.home)).max() < 1e-14
    box = r.frame_placement(r.home, "object")
    assert np.abs(box.translation - [0, 0, 0.4]).max() < 1e-4  # the rounded home angles
    assert np.abs(box.rotation[:, 2] - [1, 0, 0]).max() < 1e-4  # the grasp axis along x
    # the half-turn symmetry: arm 2's assembled angles are arm 1's
    assert np.abs(r.home[6:] - r.home[:6]).max() < 1e-4
    tool2 = r.frame_placement(r.home, "arm2_tool0")
    grasp = r.frame_placement(r.home, "object_grasp2")
    assert np.abs(tool2.homogeneous - grasp.homogeneous).max() < 1e-14
    cond = r.state(r.home).conditioning
    assert cond.parametrisation < 20
    assert cond.actuation < 10


def test_composed_urdf_is_a_plain_urdf(dual_arm, tmp_path, rng):
    """composed_urdf gives a URDF that yourdfpy reads and load_robot loads identically."""
    text = composed_urdf("dual_arm")
    assert "pcontrol:include" not in text
    joints = [j.get("name") for j in etree.fromstring(text.encode()).findall("joint")]
    assert sum(j.startswith("arm1_") for j in joints) == 11  # 6 + 4 fixed + the mount
    assert sum(j.startswith("arm2_") for j in joints) == 11
    path = tmp_path / "dual_arm_composed.urdf"
    path.write_text(text)
    again = load_robot(path)
    assert again.joint_names == dual_arm.joint_names
    assert np.abs(again.home - dual_arm.home).max() == 0.0
    assert np.abs(again.parameters - dual_arm.parameters).max() == 0.0
    urdf = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    assert tuple(urdf.actuated_joint_names) == dual_arm.joint_names
    for _ in range(3):
        q = rng.uniform(-np.pi, np.pi, dual_arm.nq)
        urdf.update_cfg(q)
        for frame in ("object_grasp2", "arm2_tool0"):
            expected = urdf.get_transform(frame, "world")
            assert np.abs(dual_arm.frame_placement(q, frame).homogeneous - expected).max() < 1e-12


def _dual_arm_text(**replace):
    text = DUAL_ARM.read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    return text


def _write(tmp_path, text, name="dual.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_include_errors(tmp_path):
    ur5 = 'file="ur_description/urdf/ur5_robot.urdf"\n                      prefix="arm2_"'
    packaged = f'package="example-robot-data" {ur5}'
    # a missing file
    path = _write(tmp_path, _dual_arm_text(**{ur5: ur5.replace("ur5_robot", "ur6_robot")}))
    with pytest.raises(RobotDescriptionError, match="included file not found") as info:
        load_robot(path)
    assert info.value.path.endswith("ur6_robot.urdf")
    # a file relative to the including one (no package): also resolved, also checked
    path = _write(
        tmp_path,
        _dual_arm_text(**{packaged: 'file="arm.urdf" prefix="arm2_"'}),
    )
    with pytest.raises(RobotDescriptionError, match="included file not found") as info:
        load_robot(path)
    assert info.value.path == str(tmp_path / "arm.urdf")
    # an unknown package
    path = _write(tmp_path, _dual_arm_text(**{'package="example-robot-data"': 'package="robots"'}))
    with pytest.raises(UnknownNameError, match="unknown package 'robots'") as info:
        load_robot(path)
    assert "example-robot-data" in info.value.valid
    # an unknown parent link, listing the valid ones
    path = _write(
        tmp_path,
        _dual_arm_text(**{'prefix="arm2_" parent="world"': 'prefix="arm2_" parent="floor"'}),
    )
    with pytest.raises(UnknownNameError, match="floor") as info:
        load_robot(path)
    assert "world" in info.value.valid
    assert "arm1_tool0" in info.value.valid
    # the same prefix twice
    path = _write(tmp_path, _dual_arm_text(**{'prefix="arm2_"': 'prefix="arm1_"'}))
    with pytest.raises(RobotDescriptionError, match="repeats the names"):
        load_robot(path)
    # an included file that is not a URDF
    (tmp_path / "arm.xml").write_text("<mujoco/>")
    path = _write(
        tmp_path,
        _dual_arm_text(**{packaged: 'file="arm.xml" prefix="arm2_"'}),
    )
    with pytest.raises(RobotDescriptionError, match="not a URDF"):
        load_robot(path)
    # an include without its prefix
    path = _write(tmp_path, _dual_arm_text(**{'prefix="arm2_" ': ""}))
    with pytest.raises(RobotDescriptionError, match="'prefix'"):
        load_robot(path)


def test_unknown_frame_in_a_weld_lists_the_prefixed_frames(tmp_path):
    path = _write(tmp_path, _dual_arm_text(**{'frame2="arm2_tool0"': 'frame2="tool0"'}))
    with pytest.raises(UnknownNameError, match="'tool0'") as info:
        load_robot(path)
    assert "arm2_tool0" in info.value.valid


def test_weld_between_frames_of_one_body(tmp_path):
    path = _write(tmp_path, _dual_arm_text(**{'frame2="arm2_tool0"': 'frame2="arm1_tool0"'}))
    with pytest.raises(LoopClosureError, match="same body"):
        load_robot(path)


def test_a_weld_that_cannot_close(tmp_path):
    """Arm 2 moved 3 m away: it cannot reach the box."""
    path = _write(tmp_path, _dual_arm_text(**{'xyz="0.4 0 0"': 'xyz="3.4 0 0"'}))
    with pytest.raises(LoopClosureError, match="cannot close"):
        load_robot(path)


def test_example_robot_data_is_found_and_its_absence_is_clear(monkeypatch, tmp_path):
    found = example_robot_data_directory()
    assert (found / "ur_description" / "urdf" / "ur5_robot.urdf").is_file()
    monkeypatch.setenv("EXAMPLE_ROBOT_DATA_MODEL_DIR", str(found))
    assert example_robot_data_directory() == found

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    monkeypatch.delenv("EXAMPLE_ROBOT_DATA_MODEL_DIR")
    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    monkeypatch.setattr("sys.prefix", str(tmp_path))
    with pytest.raises(RobotDescriptionError, match="pip install example-robot-data") as info:
        example_robot_data_directory()
    assert str(tmp_path) in info.value.searched[-1]
    with pytest.raises(RobotDescriptionError, match="example-robot-data package is not"):
        load_robot("dual_arm")


# ---------------------------------------------------------------------- the weld's multipliers
def _wrench_torques(robot, q, wrench):
    """Joint torques N - A^T w: the wrench w (world axes, at frame 2's origin) applied to
    body 2 and its opposite to body 1, through Pinocchio's RNEA with external forces."""
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    closure = robot.closures[0]
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    f, n = wrench[:3], wrench[3:]
    for frame, sign in ((closure.frame2, 1.0), (closure.frame1, -1.0)):
        fid = model.getFrameId(frame)
        p = data.oMf[fid].translation
        joint = model.frames[fid].parentJoint
        world = pin.Force(sign * f, sign * (n + np.cross(p, f)))  # about the world origin
        fext[joint] = fext[joint] + data.oMi[joint].actInv(world)
    return np.array(pin.rnea(model, data, q, np.zeros(robot.n), np.zeros(robot.n), fext))


def test_weld_multipliers_are_the_wrench_on_body_2(dual_arm, rng):
    """Torques that balance gravity and a wrench w applied to arm 2's flange (and -w to the
    box) hold the chain still with lambda = w: pcontrol's rows are the force and moment the
    closure applies to body 2, world axes, at the origin of frame 2. Pinocchio's
    constraintDynamics agrees (CONTACT_6D in LOCAL_WORLD_ALIGNED: lambda_c = -lambda)."""
    solver = PinocchioConstraintSolver(dual_arm)
    for s in reachable_states(dual_arm, rng, count=3):
        q = s.q
        wrench = rng.normal(size=6) * [20, 20, 20, 2, 2, 2]
        tau = _wrench_torques(dual_arm, q, wrench)
        rest = dual_arm.state(q)
        fd = forward_dynamics(rest, tau=tau)
        assert np.abs(fd.q_ddot).max() < 1e-9
        assert np.abs(fd.multipliers - wrench).max() < 1e-9
        pd = solver(q, np.zeros(dual_arm.n), tau)
        assert np.abs(pd.q_ddot).max() < 1e-8
        assert np.abs(pd.multipliers - wrench).max() < 1e-8
        assert np.abs(pd.raw_multipliers + wrench).max() < 1e-8


def test_weld_multiplier_mapping_in_motion(dual_arm, rng):
    """With velocity and random torques: reduced dynamics, pin.constraintDynamics (LWA) and
    a LOCAL CONTACT_6D model, whose multipliers are in frame 1's axes: lambda = -R1 lambda_c."""
    model = dual_arm.model
    closure = dual_arm.closures[0]
    f1, f2 = (model.frames[model.getFrameId(f)] for f in (closure.frame1, closure.frame2))
    local = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_6D,
        model,
        f1.parentJoint,
        f1.placement,
        f2.parentJoint,
        f2.placement,
        pin.ReferenceFrame.LOCAL,
    )
    models = pin.StdVec_RigidConstraintModel()
    models.append(local)
    datas = pin.StdVec_RigidConstraintData()
    datas.append(local.createData())
    data = model.createData()
    pin.initConstraintDynamics(model, data, models, datas)
    settings = pin.ProximalSettings(1e-13, 1e-9, 20)
    solver = PinocchioConstraintSolver(dual_arm)
    for s in reachable_states(dual_arm, rng, count=3):
        tau_a = rng.uniform(-1, 1, 12) * dual_arm.torque_upper * 0.2
        fd = forward_dynamics(s, tau_a)
        tau = s.generalized_torque(tau_a)
        pd = solver(s.q, s.v, tau)
        assert np.abs(pd.q_ddot - fd.q_ddot).max() < 1e-8
        assert np.abs(pd.multipliers - fd.multipliers).max() < 1e-8
        a = pin.constraintDynamics(model, data, s.q, s.v, tau, models, datas, settings)
        assert np.abs(a - fd.q_ddot).max() < 1e-8
        r1 = dual_arm.frame_placement(s.q, closure.frame1).rotation
        rotate = np.kron(np.eye(2), r1)
        assert np.abs(-rotate @ np.array(data.lambda_c) - fd.multipliers).max() < 1e-8


def test_weld_jacobian_is_exact_off_the_manifold(dual_arm, rng):
    """The weld's rotation rows carry the Jlog3 correction: exact dH/dq 0.3 rad away."""
    for _ in range(3):
        q = dual_arm.home + rng.uniform(-0.3, 0.3, dual_arm.nq)
        d = rng.normal(size=dual_arm.n)
        h = 1e-6
        fd = (
            dual_arm.residual(pin.integrate(dual_arm.model, q, h * d))
            - dual_arm.residual(pin.integrate(dual_arm.model, q, -h * d))
        ) / (2 * h)
        off = pcontrol.ClosureTolerance.ignore()  # 0.3 rad off the manifold on purpose
        exact = dual_arm.state(q, closure_tolerance=off).A @ d
        assert np.abs(fd - exact).max() < 1e-8
        # while the plain LOCAL_WORLD_ALIGNED difference J2 - J1 is not dH/dq here
        lwa = pin.LOCAL_WORLD_ALIGNED
        model, data = dual_arm.model, dual_arm.model.createData()
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        ids = [model.getFrameId(f) for f in ("object_grasp2", "arm2_tool0")]
        diff = pin.getFrameJacobian(model, data, ids[1], lwa) - pin.getFrameJacobian(
            model, data, ids[0], lwa
        )
        assert np.abs(diff @ d - exact).max() > 1e-3


def test_constraint_dynamics_plant_with_a_weld(dual_arm):
    """The Baumgarte-stabilised pin.constraintDynamics plant (6D, LWA) follows the reduced one."""
    wrong = pcontrol.perturb_parameters(dual_arm.model, relative_error=0.1)
    results = []
    for plant_model in ("reduced", "constraint_dynamics"):
        ctrl = pcontrol.AdaptiveHybridController(dual_arm, dual_arm.reference_trajectory(), wrong)
        results.append(pcontrol.Simulator(dual_arm, ctrl, plant_model=plant_model).run(0.3))
    reduced, pinocchio = results
    # measured: loop gap 1.8e-12, theta 4e-12 apart, tau 1e-9, lambda 1e-8 (0.5 s)
    assert pinocchio.closure_residual_max < 1e-10
    assert np.abs(reduced.theta - pinocchio.theta).max() < 1e-9
    assert np.abs(reduced.multipliers - pinocchio.multipliers).max() < 1e-6


def test_a_planar_weld_keeps_three_rows(seed_robot, rng):
    """Legs 1 and 2 of the seed robot welded at their tips (in the plane: x, y, rz are the
    rows that are not identically zero): automatic row selection, the exact Jacobian of the
    selected rotation row, and the solver's mapping of the selected rows of CONTACT_6D."""
    robot = pcontrol.Robot(
        seed_robot.model,
        [pcontrol.LoopClosure("weld12", "tip1", "tip2", "weld")],
        ["theta1", "theta2", "theta3"],
        home=seed_robot.home,
    )
    assert robot.closure_rows == (("x", "y", "rz"),)
    assert (robot.n, robot.k, robot.m) == (6, 3, 3)
    for _ in range(3):
        q = robot.home + rng.uniform(-0.3, 0.3, robot.nq)
        d = rng.normal(size=robot.n)
        h = 1e-6
        fd = (
            robot.residual(pin.integrate(robot.model, q, h * d))
            - robot.residual(pin.integrate(robot.model, q, -h * d))
        ) / (2 * h)
        off = pcontrol.ClosureTolerance.ignore()  # off the manifold on purpose
        assert np.abs(fd - robot.state(q, closure_tolerance=off).A @ d).max() < 1e-8
    solver = PinocchioConstraintSolver(robot)
    for s in reachable_states(robot, rng, count=2, spread=0.05):
        tau = s.generalized_torque(rng.uniform(-0.2, 0.2, robot.n_a))
        fd = forward_dynamics(s, tau=tau)
        pd = solver(s.q, s.v, tau)
        assert np.abs(pd.q_ddot - fd.q_ddot).max() < 1e-8
        assert np.abs(pd.multipliers - fd.multipliers).max() < 1e-8


def test_python_m_pcontrol_robots_regenerates_the_committed_files(tmp_path):
    """``python -m pcontrol.robots DIR`` writes every generated file, equal to the committed."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "pcontrol.robots", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    written = sorted(p.name for p in tmp_path.iterdir())
    assert len(written) == 8
    assert proc.stdout.count("\n") == 8
    for name in written:
        assert (tmp_path / name).read_text() == (robot_directory() / name).read_text(), name
