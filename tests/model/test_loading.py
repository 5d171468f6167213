"""Loading robots: bundled names, URDF with the loop specification, MJCF, and their errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import pcontrol
from pcontrol import LoopClosureError, RobotDescriptionError, UnknownNameError, load_robot
from pcontrol.robots import robot_directory

from conftest import reachable_states

URDF = robot_directory() / "redundant_2dof.urdf"


def test_bundled_robots_are_listed():
    robots = pcontrol.bundled_robots()
    assert set(robots["redundant_2dof"]) == {"urdf", "mjcf"}


def test_load_by_path_equals_by_name():
    a = load_robot(URDF)
    b = load_robot("redundant_2dof")
    assert np.array_equal(a.home, b.home)
    assert a.source == str(URDF)


def test_yourdfpy_and_pinocchio_agree_on_tip_positions(rng):
    """An independent URDF parser gives the same forward kinematics (1e-12)."""
    robot = load_robot("redundant_2dof")
    urdf = yourdfpy.URDF.load(str(URDF), build_scene_graph=True, load_meshes=False)
    assert tuple(urdf.actuated_joint_names) == robot.joint_names
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, robot.nq)
        urdf.update_cfg(q)
        for tip in ("tip1", "tip2", "tip3", "end_effector"):
            expected = urdf.get_transform(tip, "base")
            placement = robot.frame_placement(q, tip)
            assert np.abs(placement.translation - expected[:3, 3]).max() < 1e-12
            assert np.abs(placement.rotation - expected[:3, :3]).max() < 1e-12


def test_mjcf_and_urdf_give_the_same_numbers(rng):
    """The MJCF twin: same parameters, home, A, J, M, C, N, forward dynamics (1e-12)."""
    ru = load_robot("redundant_2dof")
    rm = load_robot("redundant_2dof", format="mjcf")
    assert rm.name == ru.name
    assert rm.joint_names == ru.joint_names
    assert rm.actuated_joints == ru.actuated_joints
    assert rm.independent_joints == ru.independent_joints
    assert np.array_equal(rm.torque_upper, ru.torque_upper)
    assert np.abs(rm.parameters - ru.parameters).max() < 1e-15
    assert np.abs(rm.home - ru.home).max() < 1e-12
    for su in reachable_states(ru, rng, count=5):
        sm = rm.reduced_state(su.theta, su.theta_dot, guess=su.q)
        assert np.abs(sm.q - su.q).max() < 1e-12
        for name in ("A", "A_dot", "J", "J_dot", "M", "C", "N"):
            assert np.abs(getattr(sm, name) - getattr(su, name)).max() < 1e-12, name
        tau_a = rng.normal(size=3)
        fu, fm = pcontrol.forward_dynamics(su, tau_a), pcontrol.forward_dynamics(sm, tau_a)
        assert np.abs(fu.q_ddot - fm.q_ddot).max() < 1e-10
        assert np.abs(fu.multipliers - fm.multipliers).max() < 1e-10


def test_mjcf_loops_come_from_pinocchio_constraint_models():
    rm = load_robot("redundant_2dof", format="mjcf")
    _, constraints, _ = pin.buildModelAndConstraintsFromMJCF(
        str(robot_directory() / "redundant_2dof.xml")
    )
    assert len(constraints) == len(rm.closures) == 2
    assert [c.name for c in rm.closures] == ["loop12", "loop13"]


def test_options_override_the_description():
    r = load_robot(
        "redundant_2dof", gravity=[0, -1.0, 0], torque_limits=2.5, independent=["theta2", "theta3"]
    )
    assert r.gravity.tolist() == [0, -1.0, 0]
    assert r.torque_upper.tolist() == [2.5] * 3
    assert r.independent_joints == ("theta2", "theta3")


# ------------------------------------------------------------------ the error catalogue
def write(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def urdf_text(**replace):
    text = URDF.read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    return text


def test_missing_file_and_unknown_names(tmp_path):
    with pytest.raises(RobotDescriptionError, match="not found") as info:
        load_robot(tmp_path / "nope.urdf")
    assert info.value.path.endswith("nope.urdf")
    with pytest.raises(UnknownNameError, match="redundant_2dof") as info:
        load_robot("no_such_robot")
    assert "redundant_2dof" in info.value.valid
    with pytest.raises(UnknownNameError, match="vertical"):
        load_robot("redundant_2dof", variant="upside_down")
    with pytest.raises(pcontrol.InvalidInputError, match="format"):
        load_robot("redundant_2dof", format="sdf")
    with pytest.raises(RobotDescriptionError, match="format"):
        load_robot(write(tmp_path, "<robot/>", "robot.txt"))


def test_malformed_xml(tmp_path):
    path = write(tmp_path, urdf_text(**{"</robot>": ""}))
    with pytest.raises(RobotDescriptionError, match="malformed XML") as info:
        load_robot(path)
    assert info.value.line > 0
    with pytest.raises(RobotDescriptionError, match="not a URDF"):
        load_robot(write(tmp_path, "<mujoco/>"))


def test_unknown_frame_lists_valid_ones(tmp_path):
    path = write(tmp_path, urdf_text(**{'frame2="tip3"': 'frame2="tip_3"'}))
    with pytest.raises(UnknownNameError, match="tip_3") as info:
        load_robot(path)
    assert "tip3" in info.value.valid


def test_unknown_joint_lists_valid_ones(tmp_path):
    path = write(tmp_path, urdf_text(**{'actuator joint="theta3"': 'actuator joint="theta_3"'}))
    with pytest.raises(UnknownNameError, match="theta_3") as info:
        load_robot(path)
    assert "theta3" in info.value.valid


def test_spec_errors(tmp_path):
    path = write(tmp_path, urdf_text(**{"<pcontrol:gravity": "<pcontrol:gravitation"}))
    with pytest.raises(RobotDescriptionError, match="unknown element <gravitation>") as info:
        load_robot(path)
    assert "gravity" in info.value.valid
    path = write(tmp_path, urdf_text(**{'xyz="0 0 -9.81"/>': 'xyz="0 0"/>'}))
    with pytest.raises(RobotDescriptionError, match="needs 3 numbers"):
        load_robot(path)
    path = write(tmp_path, urdf_text(**{'effort="1.0" armature': 'effort="one" armature'}))
    with pytest.raises(RobotDescriptionError, match="not a list of numbers"):
        load_robot(path)
    path = write(
        tmp_path,
        urdf_text(**{'rows="x y"/>\n    <pcontrol:loop': 'rows="x q"/>\n    <pcontrol:loop'}),
    )
    with pytest.raises(LoopClosureError, match="invalid rows"):
        load_robot(path)
    text = urdf_text()
    start = text.index("<pcontrol:closed_chain>")
    end = text.index("</pcontrol:closed_chain>") + len("</pcontrol:closed_chain>")
    with pytest.raises(RobotDescriptionError, match="exactly one <pcontrol:closed_chain>"):
        load_robot(write(tmp_path, text[:start] + text[end:]))


def test_closure_between_frames_of_one_body(tmp_path):
    path = write(
        tmp_path,
        urdf_text(**{'frame1="tip1" frame2="tip2"': 'frame1="tip1" frame2="end_effector"'}),
    )
    with pytest.raises(LoopClosureError, match="same body") as info:
        load_robot(path)
    assert info.value.frames == ("tip1", "end_effector")


def test_loop_that_cannot_close(tmp_path):
    """Leg 3's pivot moved 2 m away: its 0.5 m leg can never reach the end effector."""
    path = write(
        tmp_path, urdf_text(**{'origin xyz="0.225 -0.39 0"': 'origin xyz="0.225 -2.39 0"'})
    )
    with pytest.raises(LoopClosureError, match="cannot close") as info:
        load_robot(path)
    assert info.value.residual > 1.0


def test_mjcf_errors(tmp_path):
    text = (robot_directory() / "redundant_2dof.xml").read_text()
    path = write(
        tmp_path, text.replace("<equality>", "<!--").replace("</equality>", "-->"), "r.xml"
    )
    with pytest.raises(RobotDescriptionError, match="connect"):
        load_robot(path)
    path = write(tmp_path, text.replace('joint="theta3" gear', 'joint="theta9" gear'), "r.xml")
    with pytest.raises(UnknownNameError, match="theta9"):
        load_robot(path)


# ------------------------------------------------------------------ a plain URDF, closures in code
FIVE_BAR = robot_directory() / "five_bar.urdf"


def _plain(tmp_path, source=FIVE_BAR):
    text = source.read_text()
    start = text.index("<pcontrol:closed_chain>")
    end = text.index("</pcontrol:closed_chain>") + len("</pcontrol:closed_chain>")
    return write(tmp_path, text[:start] + text[end:], "plain.urdf")


def test_a_plain_urdf_with_closures_in_code_is_the_bundled_robot(tmp_path):
    """The five-bar without its pcontrol:closed_chain, the same loops given in one call."""
    bundled = load_robot("five_bar")
    robot = load_robot(
        _plain(tmp_path),
        closures=[pcontrol.LoopClosure("loop12", "tip1", "tip2", rows=("x", "y"))],
        actuated=["theta1", "theta2"],
        independent=["theta1", "theta2"],
        home=dict(zip(bundled.joint_names, bundled.home, strict=True)),
        torque_limits=1.0,
        armature=[0.002, 0.002],
    )
    assert (robot.n, robot.k, robot.m, robot.n_a) == (bundled.n, bundled.k, bundled.m, bundled.n_a)
    assert robot.independent_joints == bundled.independent_joints
    assert np.abs(robot.home - bundled.home).max() < 1e-14
    assert np.array_equal(robot.parameters, bundled.parameters)  # armature included
    assert np.array_equal(robot.torque_upper, bundled.torque_upper)
    theta = bundled.home[bundled.qidx_i] + [0.05, -0.1]
    a = robot.reduced_state(theta, [0.3, -0.4])
    b = bundled.reduced_state(theta, [0.3, -0.4])
    for name in ("A", "J", "J_dot", "M_bar", "C_bar", "N_bar"):
        assert np.abs(getattr(a, name) - getattr(b, name)).max() < 1e-12, name


def test_without_a_home_pose_pcontrol_says_which_assembly_mode_it_chose(tmp_path):
    closures = [{"name": "loop12", "frame1": "tip1", "frame2": "tip2"}]  # mappings work too
    with pytest.warns(pcontrol.AssemblyModeWarning) as record:
        robot = load_robot(_plain(tmp_path), closures=closures, actuated=["theta1", "theta2"])
    message = str(record[0].message)
    assert "no home pose given" in message
    assert "closure residual" in message
    assert "home=" in message  # how to choose another
    residual = float(np.abs(robot.residual(robot.home)).max())
    assert residual < 1e-12
    for joint, value in zip(robot.joint_names, robot.home, strict=True):
        assert f"{joint}={value:.4f}" in message
    for joint in ("phi1", "phi2"):  # the dependent joints' (elbows') signs
        q = robot.home[robot.joint_names.index(joint)]
        sign = "+" if (q + np.pi) % (2 * np.pi) - np.pi >= 0 else "-"
        assert f"{joint} {sign}" in message


def test_a_closed_chain_file_without_home_warns_too(tmp_path):
    text = URDF.read_text()
    start, end = text.index("<pcontrol:home>"), text.index("</pcontrol:home>") + 16
    with pytest.warns(pcontrol.AssemblyModeWarning, match="chose an assembly mode"):
        robot = load_robot(write(tmp_path, text[:start] + text[end:]))
    assert np.abs(robot.residual(robot.home)).max() < 1e-12


def test_closures_in_code_need_a_plain_file_and_both_arguments(tmp_path):
    loop = pcontrol.LoopClosure("loop12", "tip1", "tip2")
    with pytest.raises(RobotDescriptionError, match="describes its own loops"):
        load_robot(FIVE_BAR, closures=[loop], actuated=["theta1", "theta2"])
    with pytest.raises(pcontrol.InvalidInputError, match="both closures= and actuated="):
        load_robot(_plain(tmp_path), closures=[loop])
    with pytest.raises(pcontrol.InvalidInputError, match="LoopClosure"):
        load_robot(_plain(tmp_path), closures=[("loop12", "tip1")], actuated=["theta1"])
    with pytest.raises(pcontrol.InvalidInputError, match="list of at least 1 name") as info:
        load_robot(_plain(tmp_path), closures=[loop], actuated=[1, 2])
    assert info.value.name == "actuated"
    with pytest.raises(UnknownNameError, match="tip9"):
        load_robot(
            _plain(tmp_path),
            closures=[pcontrol.LoopClosure("l", "tip1", "tip9")],
            actuated=["theta1", "theta2"],
            home=np.zeros(4),
        )
    with pytest.raises(RobotDescriptionError, match="closures="):  # plain, no closures given
        load_robot(_plain(tmp_path))


def test_loops_that_close_from_no_guess(tmp_path):
    text = FIVE_BAR.read_text().replace('<origin xyz="0.2 0 0"', '<origin xyz="2.2 0 0"', 1)
    path = _plain(tmp_path, write(tmp_path, text, "far.urdf"))
    with pytest.raises(LoopClosureError, match="from none of 40 starting configurations"):
        load_robot(
            path,
            closures=[pcontrol.LoopClosure("l", "tip1", "tip2")],
            actuated=["theta1", "theta2"],
        )


# ------------------------------------------------------------------ options and arguments
def test_allow_nonphysical_relaxes_only_the_physics(tmp_path):
    path = write(tmp_path, urdf_text(**{'<mass value="0.3"/>': '<mass value="-0.3"/>'}))
    with pytest.raises(RobotDescriptionError, match="allow_nonphysical=True"):
        load_robot(path)
    robot = load_robot(path, allow_nonphysical=True)
    assert robot.model.inertias[1].mass == -0.3
    path = write(tmp_path, urdf_text(**{'<mass value="0.3"/>': '<mass value="nan"/>'}))
    with pytest.raises(RobotDescriptionError, match="not finite"):
        load_robot(path, allow_nonphysical=True)


def test_include_roots_must_be_folders(tmp_path):
    with pytest.raises(pcontrol.InvalidInputError, match="include_roots"):
        load_robot("redundant_2dof", include_roots=[tmp_path / "nope"])
    assert load_robot("redundant_2dof", include_roots=str(tmp_path)).n == 6


def test_bad_arguments_are_invalid_input(tmp_path):
    for value in (None, 123, "", 1.5):
        with pytest.raises(pcontrol.InvalidInputError, match="name or a path"):
            load_robot(value)
    with pytest.raises(pcontrol.InvalidInputError, match="valid options: format, ") as info:
        load_robot("redundant_2dof", homme=[0] * 6)
    assert info.value.received == ("homme",)
    assert info.value.name == "homme"
    assert {"home", "armature", "closure_tolerance", "variant"} <= set(info.value.expected)
    (tmp_path / "folder.urdf").mkdir()
    with pytest.raises(RobotDescriptionError, match="is a directory, not a file"):
        load_robot(tmp_path / "folder.urdf")
    with pytest.raises(RobotDescriptionError, match="too long"):
        load_robot(tmp_path / ("x" * 300 + ".urdf"))


def test_urdfdom_messages_are_captured_not_printed(capfd):
    """What C++ writes on file descriptor 2 inside the block is captured, not shown."""
    import os

    from pcontrol.model.native import captured_stderr, native_messages

    with captured_stderr() as err:
        os.write(
            2, b"Error:   Joint [j] has no known type [x]\n         at line 566 in /a/joint.cpp\n"
        )
    assert native_messages(err.text) == ["Joint [j] has no known type [x]"]
    assert capfd.readouterr().err == ""
    os.write(2, b"after\n")
    assert capfd.readouterr().err == "after\n"  # restored
