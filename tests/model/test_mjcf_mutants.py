"""The MJCF reader's gaps that mutation testing found (docs/testing.md).

Torque limits from forcerange, from ctrlrange and gear, none when unlimited (autolimits);
gravity from <option> or MuJoCo's default; the home keyframe; the custom independent
joints and reference; and errors located at their element's line.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pinocchio as pin
import pytest
from description_cases import MJCF_TEXT, line_of, replace

import pcontrol
from pcontrol.errors import AssemblyModeWarning, RobotDescriptionError, UnknownNameError


def load(tmp_path, text, **kwargs):
    path = tmp_path / "robot.xml"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssemblyModeWarning)
        return pcontrol.load_robot(path, **kwargs), path


MOTOR2 = '<motor name="motor2" joint="theta2" gear="1" ctrlrange="-1 1"/>'
MOTOR3 = '<motor name="motor3" joint="theta3" gear="1" ctrlrange="-1 1"/>'


def test_torque_limits_from_the_motors(tmp_path):
    text = replace(
        MJCF_TEXT,
        MOTOR2,
        '<motor name="motor2" joint="theta2" forcelimited="true" forcerange="-0.5 2"/>',
    )
    text = replace(text, MOTOR3, '<motor name="motor3" joint="theta3" gear="-2" ctrlrange="-1 3"/>')
    robot, _ = load(tmp_path, text)
    np.testing.assert_array_equal(robot.torque_lower, [-1.0, -0.5, -6.0])
    np.testing.assert_array_equal(robot.torque_upper, [1.0, 2.0, 2.0])
    # no range: unlimited; autolimits off: a range without ctrllimited is not a limit
    text = replace(MJCF_TEXT, MOTOR3, '<motor name="motor3" joint="theta3" gear="3"/>')
    robot, _ = load(tmp_path, text)
    np.testing.assert_array_equal(robot.torque_upper, [1.0, 1.0, np.inf])
    np.testing.assert_array_equal(robot.torque_lower, [-1.0, -1.0, -np.inf])
    text = replace(MJCF_TEXT, 'autolimits="true"', 'autolimits="false"')
    text = replace(
        text, MOTOR2, '<motor name="motor2" joint="theta2" ctrllimited="true" ctrlrange="-2 2"/>'
    )
    robot, _ = load(tmp_path, text)
    np.testing.assert_array_equal(robot.torque_upper, [np.inf, 2.0, np.inf])
    # no autolimits attribute: MuJoCo's default (true)
    text = replace(
        MJCF_TEXT, '<compiler angle="radian" autolimits="true"/>', '<compiler angle="radian"/>'
    )
    robot, _ = load(tmp_path, text)
    np.testing.assert_array_equal(robot.torque_upper, [1.0, 1.0, 1.0])


def test_gravity_home_independent_and_reference(tmp_path):
    robot, _path = load(tmp_path, replace(MJCF_TEXT, 'gravity="0 0 -9.81"', 'gravity="0.5 -1 -3"'))
    np.testing.assert_array_equal(robot.gravity, [0.5, -1.0, -3.0])
    robot, _ = load(tmp_path, replace(MJCF_TEXT, 'gravity="0 0 -9.81" ', ""))
    np.testing.assert_array_equal(robot.gravity, [0.0, 0.0, -9.81])
    seed = pcontrol.load_robot("redundant_2dof", format="mjcf")
    np.testing.assert_allclose(robot.home, seed.home, atol=1e-12)
    assert robot.independent_joints == ("theta1", "theta2")
    text = replace(MJCF_TEXT, 'data="theta1 theta2"', 'data="theta2 theta1"')
    robot, _ = load(tmp_path, text)
    assert robot.independent_joints == ("theta2", "theta1")
    text = replace(
        MJCF_TEXT,
        'name="pcontrol:reference_amplitude" data="0.2 0.2"',
        'name="pcontrol:reference_amplitude" data="0.3 0.1"',
    )
    robot, _ = load(tmp_path, text)
    reference = robot.reference_trajectory()
    assert reference.size == 2


@pytest.mark.parametrize(
    ("old", "new", "error", "words"),
    [
        (
            MOTOR3,
            '<motor name="motor3" joint="nothing" gear="1"/>',
            UnknownNameError,
            "unknown joint 'nothing'",
        ),
        (
            MOTOR3,
            '<motor name="motor3" joint="theta2" gear="1"/>',
            RobotDescriptionError,
            "has two motors",
        ),
        (
            MOTOR3,
            '<motor name="motor3" joint="theta3" ctrlrange="-1"/>',
            RobotDescriptionError,
            "ctrlrange",
        ),
        (MOTOR3, '<motor name="motor3" joint="theta3" gear="x"/>', RobotDescriptionError, "gear"),
        (
            MOTOR3,
            '<motor name="motor3" joint="theta3" forcelimited="true" forcerange="1 2 3"/>',
            RobotDescriptionError,
            "forcerange",
        ),
        ('body2="distal3"', 'body2="nowhere"', UnknownNameError, "unknown body 'nowhere'"),
        (
            'body2="distal3" anchor="0.25 0 0"',
            'body2="distal3" anchor="0.25 0"',
            RobotDescriptionError,
            "anchor",
        ),
        (
            'data="theta1 theta2"',
            'data="theta1 nothing"',
            UnknownNameError,
            "unknown joint 'nothing'",
        ),
        ('data="0.2 0.2"', 'data="0.2 x"', RobotDescriptionError, "data"),
        ('gravity="0 0 -9.81"', 'gravity="0 0"', RobotDescriptionError, "gravity"),
    ],
)
def test_errors_are_located(tmp_path, old, new, error, words):
    text = replace(MJCF_TEXT, old, new)
    path = tmp_path / "robot.xml"
    path.write_text(text)
    with pytest.raises(error) as info:
        pcontrol.load_robot(path)
    assert words in str(info.value)
    assert f"{path}:{line_of(text, new)}" in str(info.value)


def test_a_connect_without_anchor_is_anchored_at_the_body_origin(tmp_path):
    # MuJoCo's default anchor is the body's origin: omitting it reads as anchor="0 0 0"
    robots = []
    for anchor in ('anchor="0 0 0"', ""):
        text = replace(MJCF_TEXT, 'body2="distal3" anchor="0.25 0 0"', f'body2="distal3" {anchor}')
        robots.append(load(tmp_path, text)[0])
    zero, omitted = robots
    for frame in ("loop13_anchor1", "loop13_anchor2"):
        a = zero.model.frames[zero.model.getFrameId(frame)].placement
        b = omitted.model.frames[omitted.model.getFrameId(frame)].placement
        np.testing.assert_array_equal(a.homogeneous, b.homogeneous)
    seed = pcontrol.load_robot("redundant_2dof", format="mjcf").model
    moved = seed.frames[seed.getFrameId("loop13_anchor1")].placement.translation
    assert not np.allclose(moved, a.translation)  # the anchor is read, not ignored


def test_the_anchor_frames_hang_in_pinocchio_frame_tree():
    model = pcontrol.load_robot("redundant_2dof", format="mjcf").model
    for name in ("loop12_anchor1", "loop12_anchor2", "loop13_anchor1", "loop13_anchor2"):
        frame = model.frames[model.getFrameId(name)]
        parent = model.frames[frame.parentFrame]
        assert parent.parentJoint == frame.parentJoint != 0
        assert parent.type == pin.FrameType.JOINT


KEY = re.search(r'<key name="home" qpos="[^"]*"', MJCF_TEXT).group(0)


def test_pinocchio_refusals_are_located(tmp_path):
    # Pinocchio refuses a connect without body1: no line of ours, no keyframe note
    text = replace(MJCF_TEXT, 'body1="distal1" body2="distal2"', 'body2="distal2"')
    with pytest.raises(RobotDescriptionError, match="Pinocchio cannot read") as info:
        load(tmp_path, text)
    err = info.value
    assert (err.line, err.native) == (None, ())
    assert str(err).startswith(f"{tmp_path / 'robot.xml'}: ")
    assert "<key qpos>" not in str(err)
    assert not str(err).endswith("None")
    # ... and a home keyframe of the wrong size: at the key, with the note
    short = KEY.rsplit(" ", 1)[0] + '"'
    text = replace(MJCF_TEXT, KEY, short)
    with pytest.raises(RobotDescriptionError, match="Keyframe size") as info:
        load(tmp_path, text)
    err = info.value
    assert err.line == line_of(text, short)
    assert str(err).endswith("(<key qpos> needs one number per position coordinate)")


def test_custom_entries_after_a_foreign_one_are_checked(tmp_path):
    text = replace(
        MJCF_TEXT,
        "<custom>",
        '<custom>\n    <numeric name="someone_else" data="1"/>\n'
        '    <numeric name="pcontrol:typo" data="1"/>',
    )
    with pytest.raises(RobotDescriptionError, match="unknown pcontrol custom entry") as info:
        load(tmp_path, text)
    err = info.value
    assert err.name == "pcontrol:typo"
    assert err.valid == pcontrol.model.mjcf.CUSTOM_NAMES
    assert err.line == line_of(text, 'name="pcontrol:typo"')
