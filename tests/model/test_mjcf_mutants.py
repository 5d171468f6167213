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


JOINTS = ("theta1", "phi1", "theta2", "phi2", "theta3", "phi3")
BODIES = ["base", "proximal1", "distal1", "proximal2", "distal2", "proximal3", "distal3"]


def refused(tmp_path, text, error=RobotDescriptionError, **kwargs):
    with pytest.raises(error) as info:
        load(tmp_path, text, **kwargs)
    return info.value


def test_the_names_an_error_lists(tmp_path):
    # a joint's name is not a body's: the connect's bodies are looked up among the bodies
    err = refused(
        tmp_path, replace(MJCF_TEXT, 'body2="distal3"', 'body2="theta3"'), UnknownNameError
    )
    assert (err.kind, err.name, list(err.valid)) == ("body", "theta3", BODIES)
    motor = '<motor name="motor3" joint="nothing" gear="1"/>'
    err = refused(tmp_path, replace(MJCF_TEXT, MOTOR3, motor), UnknownNameError)
    assert (err.name, tuple(err.valid)) == ("nothing", JOINTS)
    text = replace(MJCF_TEXT, 'data="theta1 theta2"', 'data="theta1 nothing"')
    assert tuple(refused(tmp_path, text, UnknownNameError).valid) == JOINTS
    err = refused(tmp_path, replace(MJCF_TEXT, MOTOR3, MOTOR3.replace("theta3", "theta2")))
    assert err.joint == "theta2"


def test_force_limits_follow_autolimits(tmp_path):
    # forcelimited="auto" (the default) with autolimits on: the range is a limit
    text = replace(MJCF_TEXT, MOTOR2, '<motor name="motor2" joint="theta2" forcerange="-0.5 2"/>')
    robot, _ = load(tmp_path, text)
    np.testing.assert_array_equal(robot.torque_upper, [1.0, 2.0, 1.0])


def test_no_motor_is_located(tmp_path):
    motors = MJCF_TEXT[MJCF_TEXT.index("  <actuator>") : MJCF_TEXT.index("</actuator>") + 11]
    text = replace(MJCF_TEXT, motors, "  <actuator>\n  </actuator>")
    err = refused(tmp_path, text)
    assert "no <actuator><motor" in str(err)
    assert err.line == line_of(text, "<actuator>")
    text = replace(MJCF_TEXT, motors, "")
    assert refused(tmp_path, text).line == line_of(text, "<mujoco")


def test_the_home_key_and_what_is_located_at_it(tmp_path):
    robot, path = load(tmp_path, MJCF_TEXT)
    assert robot.source == str(path)
    home = robot.home
    # another key with positions is not the home
    other = '<key name="other" qpos="0 0 0 0 0 0"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, KEY, f"{other}\n    {KEY}"))
    np.testing.assert_array_equal(robot.home, home)
    robot, _ = load(tmp_path, replace(MJCF_TEXT, KEY, f"{KEY}/>\n    {other[:-2]}"))
    np.testing.assert_array_equal(robot.home, home)
    # a home from which the loops do not close: located at the key
    far = KEY.replace('qpos="1.0 ', 'qpos="2.9 ')
    text = replace(MJCF_TEXT, KEY, far)
    err = refused(tmp_path, text, pcontrol.errors.PControlError)
    assert err.line == line_of(text, far)


def test_the_custom_entries_and_their_lines(tmp_path):
    # a foreign <text> entry is not the independent joints
    text = replace(MJCF_TEXT, "<custom>", '<custom>\n    <text name="note" data="hello"/>')
    robot, _ = load(tmp_path, text)
    assert robot.independent_joints == ("theta1", "theta2")
    # independent joints that do not parametrise the loops: at their entry
    text = replace(MJCF_TEXT, 'body2="distal2" anchor="0.25 0 0"', 'body2="distal2" anchor="0 0 0"')
    err = refused(tmp_path, text)
    assert err.line == line_of(text, 'name="pcontrol:independent"')
    # a reference amplitude without its frequency: the file and the entry's line
    entry = '<numeric name="pcontrol:reference_frequency" data="5 8"/>'
    text = replace(MJCF_TEXT, entry, "")
    path = tmp_path / "robot.xml"
    err = refused(tmp_path, text)
    assert (err.path, err.line) == (str(path), line_of(text, "pcontrol:reference_amplitude"))


def test_included_files_get_the_loaders_options(tmp_path):
    (tmp_path / "parts").mkdir()
    (tmp_path / "main").mkdir()
    part = tmp_path / "parts" / "part.xml"
    part.write_text(
        '<mujoco>\n  <body name="extra">\n'
        '    <inertial pos="0 0 0" mass="0.5" diaginertia="1e-6 1e-6 1"/>\n'
        "  </body>\n</mujoco>\n"
    )
    main = tmp_path / "main" / "robot.xml"
    include = '<body name="base">\n      <include file="../parts/part.xml"/>'
    main.write_text(replace(MJCF_TEXT, '<body name="base">', include))
    with pytest.raises(RobotDescriptionError, match="resolves outside"):
        pcontrol.load_robot(main, allow_nonphysical=True)
    roots = [tmp_path / "parts"]
    with pytest.raises(RobotDescriptionError) as info:  # not physical
        pcontrol.load_robot(main, include_roots=roots)
    err = info.value
    # an included file is never quoted: no body name, no detail
    assert "not physically consistent" in str(err)
    assert "extra" not in str(err)
    assert err.body is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssemblyModeWarning)
        robot = pcontrol.load_robot(main, include_roots=roots, allow_nonphysical=True)
    assert robot.model.existFrame("extra")


def test_the_negative_number_note(tmp_path):
    note = "so allow_nonphysical does not apply"
    text = replace(MJCF_TEXT, 'mass="0.3"', 'mass="-0.3"')
    assert note in str(refused(tmp_path, text))
    text = replace(
        MJCF_TEXT, MOTOR3, '<motor name="motor3" joint="theta3" gear="1" ctrlrange="1 -1"/>'
    )
    assert note not in str(refused(tmp_path, text))


def test_ranges_wide_or_empty_and_missing_attributes(tmp_path):
    # torque ranges are not magnitude-checked (1e9 is a limit), and may be a single value
    wide = '<motor name="motor3" joint="theta3" forcelimited="true" forcerange="-1e9 1e9"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, MOTOR3, wide))
    assert (robot.torque_lower[2], robot.torque_upper[2]) == (-1e9, 1e9)
    wide = '<motor name="motor3" joint="theta3" gear="2" ctrlrange="-1e9 1e9"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, MOTOR3, wide))
    assert (robot.torque_lower[2], robot.torque_upper[2]) == (-2e9, 2e9)
    single = '<motor name="motor3" joint="theta3" gear="1" ctrlrange="0.5 0.5"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, MOTOR3, single))
    assert (robot.torque_lower[2], robot.torque_upper[2]) == (0.5, 0.5)
    for old, new in (
        (MOTOR3, '<motor name="motor3" gear="1" ctrlrange="-1 1"/>'),
        (
            '<text name="pcontrol:independent" data="theta1 theta2"/>',
            '<text name="pcontrol:independent"/>',
        ),
    ):
        text = replace(MJCF_TEXT, old, new)
        err = refused(tmp_path, text)
        assert "needs the attribute" in str(err)
        assert err.line == line_of(text, new)


def test_checks_go_on_after_a_processing_instruction(tmp_path):
    inverted = MOTOR3.replace('ctrlrange="-1 1"', 'ctrlrange="1 -1"')
    text = replace(MJCF_TEXT, MOTOR3, "<?note x?>" + inverted)
    assert "lower bound above its upper one" in str(refused(tmp_path, text))


def test_a_keyframe_in_an_included_file_is_located_there(tmp_path):
    # Pinocchio's keyframe refusal names no file: pcontrol locates it at the <key>, which
    # here is in the included file (not quoted), "included at" the main file's <include>
    keys = tmp_path / "keys.xml"
    keys.write_text(
        '<mujoco>\n  <keyframe>\n    <key name="home" qpos="1 2"/>\n  </keyframe>\n</mujoco>\n'
    )
    block = MJCF_TEXT[MJCF_TEXT.index("  <keyframe>") : MJCF_TEXT.index("</keyframe>") + 11]
    text = replace(MJCF_TEXT, block, '  <include file="keys.xml"/>')
    err = refused(tmp_path, text)
    assert (err.path, err.line) == (str(keys), 3)
    assert f"(included at {tmp_path / 'robot.xml'}:{line_of(text, '<include')})" in str(err)
    assert "Keyframe size" in str(err)


BOUND = '<compiler angle="radian" autolimits="true" boundinertia="0.001"/>'
DISTAL2 = (
    '<inertial pos="0.125 0 0" mass="0.2" diaginertia="2.5e-06 0.0010416666666666667 '
    '0.0010416666666666667"/>\n          <geom type="capsule" fromto="0 0 0 0.25 0 0" '
    'size="0.005" mass="0"/>\n          <site name="tip2"'
)
MASSLESS = '<inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>'


def test_the_built_model_is_checked_too(tmp_path):
    # MuJoCo's <compiler boundinertia> raises every diagonal inertia to the bound, also that
    # of a massless body (mass 0 and no inertia, which the file check accepts): the built
    # model has a massless body with inertia, which only allow_nonphysical admits
    text = replace(MJCF_TEXT, '<compiler angle="radian" autolimits="true"/>', BOUND)
    text = replace(text, DISTAL2, DISTAL2.replace(DISTAL2.split("\n")[0], MASSLESS))
    err = refused(tmp_path, text)
    line = line_of(text, 'name="distal2"')
    assert str(err) == (
        f"{tmp_path / 'robot.xml'}:{line}: body='distal2' "
        "of the built model is not sound: zero mass with a nonzero rotational inertia (a "
        "massless frame link has none)"
    )
    assert (err.path, err.line) == (str(tmp_path / "robot.xml"), line)
    # located at the <body> so named, not at an earlier element of that name (a site)
    site = '<site name="tip1" pos="0.25 0 0"/>'
    named = replace(text, site, f'{site}\n          <site name="distal2" pos="0 0 0"/>')
    assert refused(tmp_path, named).line == line_of(named, '<body name="distal2"')
    robot, _ = load(tmp_path, text, allow_nonphysical=True)
    inertia = robot.model.inertias[robot.model.getJointId("phi2")]
    assert inertia.mass == 0.0
    np.testing.assert_array_equal(inertia.inertia, 0.001 * np.eye(3))


def test_the_built_models_unsound_body_without_a_name_or_included(tmp_path):
    extra = (
        '<body pos="0.25 0 0">\n            <joint name="extra" type="hinge" axis="0 0 1"/>\n'
        f"            {MASSLESS}\n          </body>"
    )
    text = replace(MJCF_TEXT, '<compiler angle="radian" autolimits="true"/>', BOUND)
    text = replace(text, KEY, KEY[:-1] + ' 0"')  # the extra joint's position
    site = '<site name="tip3" pos="0.25 0 0"/>'
    # an unnamed body (Pinocchio names it after its parent): the main file, no line
    err = refused(tmp_path, replace(text, site, f"{site}\n          {extra}"))
    assert err.line is None
    assert str(err).startswith(f"{tmp_path / 'robot.xml'}: body='distal3Bis' of the built")
    # the same named body in an included file: there, and neither named nor quoted
    part = tmp_path / "part.xml"
    named = extra.replace("<body ", '<body name="hidden" ')
    part.write_text(f"<mujoco>\n  {named}\n</mujoco>\n")
    err = refused(tmp_path, replace(text, site, f'{site}\n          <include file="part.xml"/>'))
    assert (err.path, err.line) == (str(part), 2)
    assert "hidden" not in str(err)
    assert str(err).endswith(
        ": body of the built model is not sound: not physically consistent or not finite"
    )


def test_a_connect_between_sites_needs_body1(tmp_path):
    # Pinocchio reads a connect between two sites; pcontrol's closures need the bodies
    text = replace(
        MJCF_TEXT, 'body1="distal1" body2="distal2" anchor="0.25 0 0"', 'site1="tip1" site2="tip2"'
    )
    err = refused(tmp_path, text)
    where = f"{tmp_path / 'robot.xml'}:{line_of(text, 'site1=')}"
    assert str(err) == f"{where}: <connect> needs the attribute 'body1'"
    assert (err.element, err.attribute) == ("connect", "body1")


def test_connects_are_matched_by_their_bodies_not_their_order(tmp_path):
    # Pinocchio returns the constraints sorted by name: loop "z" (distal1-distal2) comes
    # after loop "a" (distal1-distal3), both anchored at distal1's tip
    text = replace(MJCF_TEXT, 'name="loop12"', 'name="z"')
    robot, _ = load(tmp_path, replace(text, 'name="loop13"', 'name="a"'))
    model = robot.model
    joints = {
        f: model.names[model.frames[model.getFrameId(f)].parentJoint]
        for f in ("z_anchor1", "z_anchor2", "a_anchor1", "a_anchor2")
    }
    assert joints == {
        "z_anchor1": "phi1",
        "z_anchor2": "phi2",
        "a_anchor1": "phi1",
        "a_anchor2": "phi3",
    }


def test_the_anchor_frames_hang_from_their_joints_frame_even_if_a_body_is_named_alike(tmp_path):
    # a body named like a later joint: its BODY frame comes first among the frames so named
    robot, _ = load(tmp_path, replace(MJCF_TEXT, 'name="proximal1"', 'name="phi3"'))
    model = robot.model
    frame = model.frames[model.getFrameId("loop13_anchor2")]
    parent = model.frames[frame.parentFrame]
    assert (parent.name, parent.type) == ("phi3", pin.FrameType.JOINT)
    assert parent.parentJoint == frame.parentJoint == model.getJointId("phi3")


def test_a_second_home_key_of_the_wrong_size_is_refused_at_its_line(tmp_path):
    # Pinocchio keeps the first key of a name and ignores the second; pcontrol reads every
    # <key name="home">, so it checks the second's size itself
    second = '<key name="home" qpos="1 2 3 4 5"'
    text = replace(MJCF_TEXT, KEY, f"{KEY}/>\n    {second}")
    err = refused(tmp_path, text)
    assert str(err) == (
        f"{tmp_path / 'robot.xml'}:{line_of(text, second)}: "
        "<key qpos='1.0 2.0 3.0 4.0 5.0'> needs 6 numbers, got 5"
    )


def test_torque_ranges_beyond_the_description_magnitude_are_limits(tmp_path):
    # limits take any finite value (xmltools.MAX_MAGNITUDE, 1e12, bounds other numbers)
    wide = '<motor name="motor3" joint="theta3" forcelimited="true" forcerange="-1e13 1e13"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, MOTOR3, wide))
    assert (robot.torque_lower[2], robot.torque_upper[2]) == (-1e13, 1e13)
    wide = '<motor name="motor3" joint="theta3" gear="1" ctrlrange="-1e13 1e13"/>'
    robot, _ = load(tmp_path, replace(MJCF_TEXT, MOTOR3, wide))
    assert (robot.torque_lower[2], robot.torque_upper[2]) == (-1e13, 1e13)
