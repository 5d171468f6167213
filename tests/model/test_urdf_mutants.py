"""The URDF reader's gaps that mutation testing found (docs/testing.md): actuator limits
(effort, lower/upper, the model's effort), located errors with their context, and the
composed text of a file with includes."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from description_cases import URDF_TEXT, line_of, replace
from include_cases import EXTRA
from lxml import etree

import pcontrol
from pcontrol.errors import AssemblyModeWarning, RobotDescriptionError, UnknownNameError
from pcontrol.model.urdf import composed_urdf_text

ACT1 = '<pcontrol:actuator joint="theta1" effort="1.0" armature="0.002"/>'
ACT2 = '<pcontrol:actuator joint="theta2" effort="1.0" armature="0.002"/>'
ACT3 = '<pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>'


def load(tmp_path, text, **kwargs):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssemblyModeWarning)
        return pcontrol.load_robot(path, **kwargs), path


def test_actuator_limits(tmp_path):
    text = replace(URDF_TEXT, ACT2, '<pcontrol:actuator joint="theta2" lower="-0.5" upper="2"/>')
    text = replace(text, ACT3, '<pcontrol:actuator joint="theta3"/>')
    robot, _ = load(tmp_path, text)
    effort3 = float(robot.model.effortLimit[robot.v_index("theta3")])
    np.testing.assert_array_equal(robot.torque_lower, [-1.0, -0.5, -effort3])
    np.testing.assert_array_equal(robot.torque_upper, [1.0, 2.0, effort3])
    np.testing.assert_allclose(
        robot.model.armature[[robot.v_index(j) for j in robot.actuated_joints]], [0.002, 0.0, 0.0]
    )
    text = replace(URDF_TEXT, ACT2, '<pcontrol:actuator joint="theta2" lower="1" upper="1"/>')
    robot, _ = load(tmp_path, text)
    assert (robot.torque_lower[1], robot.torque_upper[1]) == (1.0, 1.0)


@pytest.mark.parametrize(
    ("old", "new", "error", "words", "attributes"),
    [
        (
            ACT3,
            ACT3.replace("theta3", "theta1"),
            RobotDescriptionError,
            "joint 'theta1' is actuated twice",
            {"joint": "theta1"},
        ),
        (
            ACT2,
            '<pcontrol:actuator joint="theta2" effort="1" lower="-1"/>',
            RobotDescriptionError,
            "gives both effort and lower/upper",
            {},
        ),
        (
            ACT2,
            '<pcontrol:actuator joint="theta2" lower="1" upper="-1"/>',
            RobotDescriptionError,
            "lower limit 1 above its upper limit -1",
            {},
        ),
        (ACT2, '<pcontrol:actuator joint="theta2" lower="1"/>', RobotDescriptionError, "upper", {}),
        (
            ACT2,
            '<pcontrol:actuator joint="theta2" lower="x" upper="1"/>',
            RobotDescriptionError,
            "lower",
            {},
        ),
        (
            ACT2,
            '<pcontrol:actuator joint="theta2" effort="-1"/>',
            RobotDescriptionError,
            "effort",
            {},
        ),
        (
            ACT2,
            '<pcontrol:actuator joint="theta2" armature="1e30"/>',
            RobotDescriptionError,
            "armature",
            {},
        ),
        (
            'joints="theta1 theta2"',
            'joints="theta1 nothing"',
            UnknownNameError,
            "unknown joint 'nothing'",
            {},
        ),
        (
            '<pcontrol:loop name="loop12" type="point" frame1="tip1"',
            '<pcontrol:loop name="loop12" type="point"',
            RobotDescriptionError,
            "frame1",
            {},
        ),
        ('frame2="tip2"', "", RobotDescriptionError, "frame2", {}),
        (
            'amplitude="0.2 0.2" frequency="5 8"',
            'amplitude="0.2 0.2 0.1" frequency="5 8 3"',
            RobotDescriptionError,
            "gives 3 amplitudes for 2 independent coordinates",
            {"attribute": "amplitude"},
        ),
        (
            '<pcontrol:variant name="vertical" gravity="0 -9.81 0" effort="5.0"/>',
            '<pcontrol:variant name="vertical" gravity="0 -9.81 0"/>\n    '
            '<pcontrol:variant name="vertical" effort="2"/>',
            RobotDescriptionError,
            "variant 'vertical' given twice",
            {},
        ),
        ('effort="5.0"/>', 'effort="-5"/>', RobotDescriptionError, "effort", {}),
    ],
)
def test_located_errors(tmp_path, old, new, error, words, attributes):
    text = replace(URDF_TEXT, old, new)
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(error) as info:
        pcontrol.load_robot(path)
    err = info.value
    assert words in str(err)
    assert str(path) in str(err)
    for key, value in attributes.items():
        assert getattr(err, key) == value
    if new and "\n" not in new:
        line = (
            text.count("\n", 0, text.rindex(new)) + 1 if text.count(new) > 1 else line_of(text, new)
        )
        assert f"{path}:{line}" in str(err)


def test_a_loop_without_type_is_a_point(tmp_path):
    text = replace(URDF_TEXT, 'name="loop13" type="point"', 'name="loop13"')
    robot, _ = load(tmp_path, text)
    assert robot.closures[1].kind == "point"


def test_the_composed_text(tmp_path):
    (tmp_path / "extra.urdf").write_text(EXTRA)
    include = '<pcontrol:include file="extra.urdf" prefix="x_" parent="base"/>'
    main = tmp_path / "main.urdf"
    main.write_text(
        replace(URDF_TEXT, "<pcontrol:closed_chain>", "<pcontrol:closed_chain>\n    " + include)
    )
    text = composed_urdf_text(main)
    root = etree.fromstring(text.encode())
    assert root.tag == "robot"
    assert {"x_SECRET_root", "x_SECRET_tip"} <= {link.get("name") for link in root.iter("link")}
    assert "x_mount" in {joint.get("name") for joint in root.iter("joint")}
    assert "provenance" not in text
    assert "include" not in text
    assert "\n  <link" in text  # indented
    copy = tmp_path / "composed.urdf"
    copy.write_text(text)
    assert pcontrol.load_robot(copy).n == pcontrol.load_robot(main).n
    with pytest.raises(RobotDescriptionError):
        composed_urdf_text(tmp_path / "missing.urdf")


def test_the_composed_text_passes_its_options_on(tmp_path):
    # a non-physical inertia (triangle inequality broken): refused unless allowed
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        replace(
            URDF_TEXT,
            'iyy="0.0015625" iyz="0" izz="0.0015625"',
            'iyy="0.0015625" iyz="0" izz="0.01"',
        )
    )
    with pytest.raises(RobotDescriptionError, match="triangle inequality"):
        composed_urdf_text(bad)
    assert "<robot" in composed_urdf_text(bad, allow_nonphysical=True)
    # an include outside the main file's folder: allowed by include_roots
    (tmp_path / "parts").mkdir()
    (tmp_path / "parts" / "extra.urdf").write_text(EXTRA)
    (tmp_path / "main").mkdir()
    main = tmp_path / "main" / "main.urdf"
    include = '<pcontrol:include file="../parts/extra.urdf" prefix="x_" parent="base"/>'
    main.write_text(
        replace(URDF_TEXT, "<pcontrol:closed_chain>", "<pcontrol:closed_chain>\n    " + include)
    )
    with pytest.raises(RobotDescriptionError):
        composed_urdf_text(main)
    text = composed_urdf_text(main, include_roots=[tmp_path / "parts"])
    assert "x_SECRET_root" in text


def test_an_element_without_its_joint_is_located(tmp_path):
    old = '<pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>'
    new = '<pcontrol:actuator effort="1.0" armature="0.002"/>'
    text = replace(URDF_TEXT, old, new)
    with pytest.raises(RobotDescriptionError, match="needs the attribute 'joint'") as info:
        load(tmp_path, text)
    assert info.value.line == line_of(text, new)


def test_an_unknown_joint_lists_every_joint(tmp_path):
    old = '<pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>'
    text = replace(URDF_TEXT, old, old.replace("theta3", "nothing"))
    with pytest.raises(UnknownNameError) as info:
        load(tmp_path, text)
    assert tuple(info.value.valid) == ("theta1", "phi1", "theta2", "phi2", "theta3", "phi3")


ACTUATOR3 = '<pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>'


def test_actuator_limits_wide_and_of_one_number(tmp_path):
    for new, limits in (
        ('<pcontrol:actuator joint="theta3" effort="1e9"/>', (-1e9, 1e9)),
        ('<pcontrol:actuator joint="theta3" lower="-1e9" upper="2e9"/>', (-1e9, 2e9)),
    ):
        robot, _ = load(tmp_path, replace(URDF_TEXT, ACTUATOR3, new))
        assert (robot.torque_lower[2], robot.torque_upper[2]) == limits
    for new in (
        '<pcontrol:actuator joint="theta3" lower="-1 0" upper="2"/>',
        '<pcontrol:actuator joint="theta3" lower="-1" upper="2 3"/>',
    ):
        text = replace(URDF_TEXT, ACTUATOR3, new)
        with pytest.raises(RobotDescriptionError) as info:
            load(tmp_path, text)
        assert info.value.line == line_of(text, new)


def test_a_large_armature_is_read(tmp_path):
    # armatures are bounded like inertias (1e24), not like other numbers (1e12)
    new = '<pcontrol:actuator joint="theta3" effort="1.0" armature="1e13"/>'
    robot, _ = load(tmp_path, replace(URDF_TEXT, ACTUATOR3, new), allow_nonphysical=True)
    assert robot.model.armature[robot.v_index("theta3")] == 1e13


INDEPENDENT = '<pcontrol:independent joints="theta1 theta2"/>'
VARIANT = '<pcontrol:variant name="vertical" gravity="0 -9.81 0" effort="5.0"/>'


@pytest.mark.parametrize(
    ("old", "new", "located"),
    [
        (INDEPENDENT, "<pcontrol:independent/>", "<pcontrol:independent/>"),
        ('amplitude="0.2 0.2"', 'amplitude="0.2 x"', "<pcontrol:reference"),
        (VARIANT, '<pcontrol:variant gravity="0 -9.81 0"/>', "<pcontrol:variant gravity"),
        (
            VARIANT,
            VARIANT + '\n    <pcontrol:variant name="vertical" gravity="0 0 -1"/>',
            'gravity="0 0 -1"',
        ),
    ],
    ids=["independent-joints", "amplitude", "variant-name", "variant-twice"],
)
def test_chain_errors_are_located(tmp_path, old, new, located):
    text = replace(URDF_TEXT, old, new)
    with pytest.raises(RobotDescriptionError) as info:
        load(tmp_path, text)
    assert info.value.line == line_of(text, located)


def test_an_unknown_independent_joint_lists_every_joint(tmp_path):
    text = replace(URDF_TEXT, INDEPENDENT, '<pcontrol:independent joints="theta1 nothing"/>')
    with pytest.raises(UnknownNameError) as info:
        load(tmp_path, text)
    assert tuple(info.value.valid) == ("theta1", "phi1", "theta2", "phi2", "theta3", "phi3")


def test_a_variant_effort_is_not_magnitude_bounded(tmp_path):
    text = replace(URDF_TEXT, VARIANT, VARIANT.replace('effort="5.0"', 'effort="1e13"'))
    robot, _ = load(tmp_path, text, variant="vertical")
    np.testing.assert_array_equal(robot.torque_upper, [1e13] * 3)


def test_closed_chain_errors_name_and_locate(tmp_path):
    chain = URDF_TEXT[
        URDF_TEXT.index("<pcontrol:closed_chain>") : URDF_TEXT.index("</pcontrol:closed_chain>")
        + 24
    ]
    text = replace(
        URDF_TEXT,
        chain,
        chain + "\n  " + chain.replace("<pcontrol:closed_chain>", "<pcontrol:closed_chain >", 1),
    )
    with pytest.raises(RobotDescriptionError) as info:
        load(tmp_path, text)
    assert info.value.line == line_of(text, "<pcontrol:closed_chain >")
    text = replace(
        URDF_TEXT, "<pcontrol:closed_chain>", "<pcontrol:closed_chain>\n    <pcontrol:extra/>"
    )
    with pytest.raises(RobotDescriptionError) as info:
        load(tmp_path, text)
    assert info.value.name == "extra"
    text = replace(URDF_TEXT, "<pcontrol:home>", "<pcontrol:home>\n      <pcontrol:pose/>")
    with pytest.raises(RobotDescriptionError) as info:
        load(tmp_path, text)
    assert (info.value.name, info.value.valid) == ("pose", ("joint",))


def test_inverted_actuator_limits_are_the_reader_s_error(tmp_path):
    new = '<pcontrol:actuator joint="theta3" lower="2" upper="1"/>'
    text = replace(URDF_TEXT, ACTUATOR3, new)
    with pytest.raises(
        RobotDescriptionError, match="lower limit 2 above its upper limit 1"
    ) as info:
        load(tmp_path, text)
    assert info.value.line == line_of(text, new)


def test_a_non_physical_link_is_named(tmp_path):
    text = replace(
        URDF_TEXT, 'iyy="0.0015625" iyz="0" izz="0.0015625"', 'iyy="0.0015625" iyz="0" izz="0.01"'
    )
    with pytest.raises(RobotDescriptionError) as info:
        load(tmp_path, text)
    assert "link 'proximal1' has a non-physical inertial" in str(info.value).replace(
        "link='", "link '"
    )


def test_the_composed_text_needs_a_chain_and_passes_allow_nonphysical_on(tmp_path):
    import re

    plain = tmp_path / "plain.urdf"
    plain.write_text(
        re.sub(r"<pcontrol:closed_chain>.*</pcontrol:closed_chain>", "", URDF_TEXT, flags=re.S)
    )
    with pytest.raises(RobotDescriptionError, match="expected exactly one <pcontrol:closed_chain>"):
        composed_urdf_text(plain)
    bad = EXTRA.replace('iyy="1e-3" iyz="0" izz="1e-3"', 'iyy="1e-3" iyz="0" izz="1"', 1)
    assert bad != EXTRA
    (tmp_path / "extra.urdf").write_text(bad)
    include = '<pcontrol:include file="extra.urdf" prefix="x_" parent="base"/>'
    main = tmp_path / "main.urdf"
    main.write_text(
        replace(URDF_TEXT, "<pcontrol:closed_chain>", "<pcontrol:closed_chain>\n    " + include)
    )
    with pytest.raises(RobotDescriptionError, match="non-physical"):
        composed_urdf_text(main)
    assert "x_SECRET_root" in composed_urdf_text(main, allow_nonphysical=True)
