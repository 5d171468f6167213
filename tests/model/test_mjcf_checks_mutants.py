"""The MJCF checks' gaps that mutation testing found (docs/testing.md): each refusal's
context attributes (element, attribute, valid, body, problems) and what is accepted."""

from __future__ import annotations

import warnings

import pytest
from description_cases import MJCF_TEXT, replace

import pcontrol
from pcontrol.errors import AssemblyModeWarning, RobotDescriptionError
from pcontrol.model.mjcf_checks import JOINT_TYPES

INERTIAL = '<inertial pos="0.125 0 0" mass="0.3" diaginertia="3.75e-06 0.0015625 0.0015625"/>'
JOINT3 = '<joint name="theta3" type="hinge" axis="0 0 1"'
BODY3 = '<body name="proximal3" pos="0.225 -0.39 0" euler="0 0 0.7897034237045601">'


@pytest.mark.parametrize(
    ("old", "new", "attributes", "words"),
    [
        (
            INERTIAL,
            INERTIAL.replace("<inertial", "<frame/><inertial"),
            {"element": "frame"},
            "<frame> is not supported",
        ),
        (
            JOINT3,
            JOINT3.replace("hinge", "wheel"),
            {"element": "joint", "attribute": "type", "valid": JOINT_TYPES},
            "<joint> type='wheel' is not one of hinge",
        ),
        (
            BODY3,
            BODY3.replace(">", ' quat="1 0 0 0">'),
            {"element": "body", "attribute": "euler"},
            "gives 2 orientations",
        ),
        (
            JOINT3,
            JOINT3 + ' range="1 -1"',
            {"element": "joint", "attribute": "range"},
            "<joint range='1.0 -1.0'> has its lower bound above",
        ),
        (
            INERTIAL,
            INERTIAL.replace(' diaginertia="3.75e-06 0.0015625 0.0015625"', ""),
            {"element": "inertial"},
            "of body 'proximal1' needs exactly one",
        ),
        (
            INERTIAL,
            INERTIAL.replace("3.75e-06 0.0015625 0.0015625", "1 1 3"),
            {"element": "inertial", "body": "proximal1"},
            "body 'proximal1' has a non-physical inertial: principal moments",
        ),
        (
            INERTIAL,
            INERTIAL.replace('mass="0.3"', 'mass="-0.3"'),
            {"element": "inertial"},
            "so allow_nonphysical does not apply",
        ),
    ],
    ids=[
        "unsupported",
        "joint-type",
        "orientations",
        "range",
        "inertia",
        "nonphysical",
        "negative",
    ],
)
def test_refusals_carry_their_context(tmp_path, old, new, attributes, words):
    path = tmp_path / "robot.xml"
    path.write_text(replace(MJCF_TEXT, old, new))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    err = info.value
    assert words in str(err)
    for key, value in attributes.items():
        assert getattr(err, key) == value, key
    if "body" in attributes:
        assert err.problems
        assert err.problems[0].startswith("principal moments")


def test_what_is_accepted(tmp_path):
    path = tmp_path / "robot.xml"
    # a range with equal bounds, a joint without a type (a hinge), a weld inside <default>
    text = replace(MJCF_TEXT, JOINT3, JOINT3 + ' range="-3 3"')
    text = replace(text, '<joint name="phi3" type="hinge"', '<joint name="phi3"')
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AssemblyModeWarning)
        robot = pcontrol.load_robot(path)
    assert robot.n == 6
    text = replace(MJCF_TEXT, INERTIAL, INERTIAL.replace("3.75e-06 0.0015625 0.0015625", "1 1 3"))
    path.write_text(text)
    assert pcontrol.load_robot(path, allow_nonphysical=True).n == 6


NOTE = "so allow_nonphysical does not apply"


@pytest.mark.parametrize(
    ("old", "new", "noted"),
    [
        # a negative mass or geom density: MuJoCo and Pinocchio's reader never load it
        (INERTIAL, INERTIAL.replace('mass="0.3"', 'mass="-0.3"'), True),
        ('size="0.005" mass="0"/>', 'size="0.005" density="-1"/>', True),
        # an inertial's number that is not negative but malformed: no such note
        (INERTIAL, INERTIAL.replace('mass="0.3"', 'mass="heavy"'), False),
        # a negative number elsewhere (a joint's damping): not about masses either
        (JOINT3, JOINT3 + ' damping="-1"', False),
    ],
)
def test_the_negative_mass_note_is_for_negative_masses_and_inertias(tmp_path, old, new, noted):
    path = tmp_path / "robot.xml"
    path.write_text(replace(MJCF_TEXT, old, new))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    assert (NOTE in str(info.value)) is noted
