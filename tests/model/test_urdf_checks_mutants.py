"""The URDF checks' gaps that mutation testing found (docs/testing.md): each structural
refusal's context (element, attribute, valid, roots, link, problems) and its line."""

from __future__ import annotations

import pytest
from description_cases import URDF_TEXT, line_of, replace

import pcontrol
from pcontrol.errors import RobotDescriptionError
from pcontrol.model.urdf_checks import JOINT_TYPES

LIMIT1 = (
    '<limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0" velocity="20.0"/>'
)
INERTIAL1 = '<origin xyz="0.125 0 0" rpy="0 0 0"/>\n      <mass value="0.3"/>'
PROXIMAL1 = '<inertia ixx="3.75e-06" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/>'


@pytest.mark.parametrize(
    ("old", "new", "words", "attributes"),
    [
        (
            '<robot name="redundant_2dof"',
            '<robot name=""',
            "<robot> needs a non-empty 'name'",
            {"attribute": "name"},
        ),
        (
            LIMIT1,
            LIMIT1.replace('lower="-6.283185307179586"', 'lower="7"'),
            "(7.0 > 6.283185307179586)",
            {"element": "limit", "attribute": "lower"},
        ),
        (
            '<joint name="theta1" type="revolute">',
            '<joint name="theta1" type="hinge">',
            "type",
            {"element": "joint", "attribute": "type", "valid": JOINT_TYPES},
        ),
        (
            '<link name="distal1">',
            '<link name="proximal1">',
            "link names must be unique",
            {"element": "link"},
        ),
        (
            '<joint name="phi1" type="revolute">',
            '<joint name="theta1" type="revolute">',
            "joint names must be unique",
            {"element": "joint"},
        ),
        (
            '<parent link="proximal1"/>\n    <child link="distal1"/>',
            '<child link="distal1"/>',
            "needs exactly one <parent link=...>",
            {"element": "parent"},
        ),
        (
            '<parent link="proximal1"/>\n    <child link="distal1"/>',
            '<parent link="proximal1"/>\n    <child link="nothing"/>',
            "nothing",
            {"element": "child"},
        ),
        (
            '<parent link="proximal1"/>\n    <child link="distal1"/>',
            '<parent link="distal1"/>\n    <child link="distal1"/>',
            "connects a link to itself",
            {"element": "child"},
        ),
        (
            '<parent link="proximal1"/>\n    <child link="distal1"/>',
            '<parent link="proximal1"/>\n    <child link="proximal1"/>',
            "",
            {"element": "child"},
        ),
        (
            PROXIMAL1,
            PROXIMAL1.replace('ixx="3.75e-06"', 'ixx="1"'),
            "has a non-physical inertial: principal moments",
            {"element": "inertial", "link": "proximal1"},
        ),
        (
            INERTIAL1,
            '<origin xyz="0.125 0 0" rpy="0 0"/>\n      <mass value="0.3"/>',
            "rpy",
            {"attribute": "rpy"},
        ),
        ('<mass value="0.3"/>', "", "needs <mass> and <inertia>", {"element": "inertial"}),
    ],
)
def test_refusals_carry_their_context(tmp_path, old, new, words, attributes):
    text = replace(URDF_TEXT, old, new)
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    err = info.value
    assert words in str(err), str(err)
    assert str(err).startswith(str(path))
    for key, value in attributes.items():
        assert getattr(err, key) == value, key
    if "link" in attributes:
        assert err.problems
        assert err.problems[0].startswith("principal moments")


def test_two_roots_are_named(tmp_path):
    text = replace(
        URDF_TEXT,
        '<parent link="base"/>\n    <child link="proximal1"/>',
        '<parent link="loose"/>\n    <child link="proximal1"/>',
    )
    text = replace(
        text, '<link name="proximal1">', '<link name="loose"/>\n  <link name="proximal1">'
    )
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match="exactly one root") as info:
        pcontrol.load_robot(path)
    assert set(info.value.roots) == {"base", "loose"}


def test_a_cycle_of_joints_is_located(tmp_path):
    text = replace(
        URDF_TEXT,
        '<parent link="base"/>\n    <child link="proximal1"/>',
        '<parent link="distal1"/>\n    <child link="proximal1"/>',
    )
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    err = info.value
    assert "is on a cycle of joints" in str(err) or "root" in str(err)
    assert err.line is not None
    assert str(path) in str(err)
    assert line_of(text, "<link") <= err.line


PHI1 = '<joint name="phi1" type="revolute">'


def _refused(tmp_path, text):
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    return info.value, path


@pytest.mark.parametrize(
    ("old", "new", "located", "element"),
    [
        (PHI1, '<joint type="revolute">', '<joint type="revolute">', None),
        (PHI1, '<joint name="phi1">', '<joint name="phi1">', None),
        ('<parent link="proximal1"/>', "<parent/>", "<parent/>", None),
        (
            '<link name="proximal1">',
            '<link name="proximal1">\n    <visual/>',
            "<visual/>",
            "visual",
        ),
    ],
    ids=["joint-name", "joint-type", "parent-link", "visual-geometry"],
)
def test_structure_errors_are_located(tmp_path, old, new, located, element):
    text = replace(URDF_TEXT, old, new)
    err, _ = _refused(tmp_path, text)
    assert err.line == line_of(text, located)
    if element is not None:
        assert err.element == element


def test_names_given_twice_say_where_first(tmp_path):
    link = '<link name="base"/>'
    text = replace(URDF_TEXT, "<pcontrol:closed_chain>", f"{link}\n  <pcontrol:closed_chain>")
    err, path = _refused(tmp_path, text)
    first = line_of(URDF_TEXT, '<link name="base"')
    assert f"(first at {path}:{first})" in str(err)
    joint = URDF_TEXT[
        URDF_TEXT.index(PHI1) : URDF_TEXT.index("</joint>", URDF_TEXT.index(PHI1)) + 8
    ]
    text = replace(URDF_TEXT, "<pcontrol:closed_chain>", f"{joint}\n  <pcontrol:closed_chain>")
    err, path = _refused(tmp_path, text)
    assert f"(first at {path}:{line_of(URDF_TEXT, PHI1)})" in str(err)
    assert err.element == "joint"


def test_a_revolute_joint_needs_its_limit(tmp_path):
    start = URDF_TEXT.index(PHI1)
    limit_start = URDF_TEXT.index("<limit", start)
    limit_end = URDF_TEXT.index("/>", limit_start) + 2
    text = URDF_TEXT[:limit_start] + URDF_TEXT[limit_end:]
    err, _ = _refused(tmp_path, text)
    assert err.element == "limit"
    assert err.line == line_of(text, PHI1)


def _with(extra):
    return replace(URDF_TEXT, "<pcontrol:closed_chain>", f"{extra}\n  <pcontrol:closed_chain>")


def _joint(name, parent, child):
    return (
        f'<joint name="{name}" type="fixed"><parent link="{parent}"/>'
        f'<child link="{child}"/></joint>'
    )


def test_cycles_second_parents_and_self_joints(tmp_path):
    cycle = (
        '<link name="c1"/><link name="c2"/>' + _joint("j12", "c1", "c2") + _joint("j21", "c2", "c1")
    )
    text = _with(cycle)
    err, _ = _refused(tmp_path, text)
    assert "is on a cycle of joints" in str(err)
    assert err.line == line_of(text, '<link name="c1"/>')
    text = _with(_joint("again", "base", "distal1"))
    err, _ = _refused(tmp_path, text)
    assert "its child link 'distal1' already has a parent" in str(err)
    text = _with(_joint("self", "base", "base"))
    err, _ = _refused(tmp_path, text)
    assert "connects a link to itself" in str(err)
    assert err.line == line_of(text, '<joint name="self"')


def test_an_inertial_without_mass_names_its_link(tmp_path):
    start = URDF_TEXT.index('<link name="proximal1">')
    mass = URDF_TEXT.index("<mass", start)
    text = URDF_TEXT[:mass] + URDF_TEXT[URDF_TEXT.index("/>", mass) + 2 :]
    err, _ = _refused(tmp_path, text)
    assert "<inertial> of link='proximal1' needs <mass> and <inertia>" in str(err)


def test_an_inertial_without_origin_and_an_included_one(tmp_path):
    from include_cases import EXTRA

    start = URDF_TEXT.index('<link name="proximal1">')
    origin = URDF_TEXT.index("<origin", start)
    text = URDF_TEXT[:origin] + URDF_TEXT[URDF_TEXT.index("/>", origin) + 2 :]
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    assert pcontrol.load_robot(path).n == 6  # the inertial's frame is the link's
    # a non-physical inertial of an included file: the problem is not quoted
    bad = EXTRA.replace(
        'ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"',
        'ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1"',
        1,
    )
    assert bad != EXTRA
    (tmp_path / "extra.urdf").write_text(bad)
    include = '<pcontrol:include file="extra.urdf" prefix="x_" parent="base"/>'
    main = tmp_path / "main.urdf"
    main.write_text(
        replace(URDF_TEXT, "<pcontrol:closed_chain>", "<pcontrol:closed_chain>\n    " + include)
    )
    with pytest.raises(RobotDescriptionError, match="non-physical inertial") as info:
        pcontrol.load_robot(main)
    assert "principal moments [" not in str(info.value)  # the generic text, no numbers
    assert "positive semi-definite with principal moments satisfying" in str(info.value)
    assert info.value.link is None
