"""Loading's gaps that mutation testing found (docs/testing.md).

The format from the suffix, the loader's own arguments (names split from a string, both
closures and actuated for a plain description, variants), the file and line an error of
the robot is located at, the massless-robot check, and the assembly-mode warning.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from description_cases import URDF_TEXT, line_of, replace

import pcontrol
from pcontrol import LoopClosure
from pcontrol.errors import (
    AssemblyModeWarning,
    InvalidInputError,
    RobotDescriptionError,
    UnknownNameError,
)
from pcontrol.model.loading import description_format, read_robot

SEED_CLOSURES = [
    LoopClosure("loop12", "tip1", "tip2", "point", "x y"),
    LoopClosure("loop13", "tip1", "tip3", "point", "x y"),
]


def plain_urdf() -> str:
    """The seed robot's URDF without its closed-chain element."""
    return re.sub(r"<pcontrol:closed_chain>.*</pcontrol:closed_chain>", "", URDF_TEXT, flags=re.S)


def test_the_format_from_the_suffix():
    assert description_format(Path("a.URDF")) == "urdf"
    assert description_format(Path("a.xml")) == description_format(Path("b.mjcf")) == "mjcf"
    assert description_format(Path("a.txt"), "urdf") == "urdf"
    with pytest.raises(RobotDescriptionError, match="cannot tell its format") as info:
        description_format(Path("dir/a.txt"))
    assert info.value.path == "dir/a.txt"
    with pytest.raises(InvalidInputError) as info:
        description_format(Path("a.urdf"), "sdf")
    assert info.value.name == "format"


def test_the_loaders_own_arguments(tmp_path):
    text_file = tmp_path / "seed.txt"
    text_file.write_text(URDF_TEXT)
    robot = pcontrol.load_robot(text_file, format="urdf", independent="theta1 theta2")
    assert robot.independent_joints == ("theta1", "theta2")
    with pytest.raises(InvalidInputError, match="load_robot"):
        pcontrol.load_robot(text_file, format="urdf", speed=1.0)
    with pytest.raises(InvalidInputError, match=r"\[m/s\^2\]") as info:
        pcontrol.load_robot(text_file, format="urdf", gravity=[0.0, 0.0, 1e7])
    assert info.value.name == "gravity"
    with pytest.raises(InvalidInputError) as info:
        pcontrol.load_robot(text_file, format="urdf", allow_nonphysical="yes")
    assert info.value.name == "allow_nonphysical"
    with pytest.raises(InvalidInputError) as info:
        read_robot(3)
    err = info.value
    assert (err.name, err.expected, err.received) == ("path", "str or os.PathLike", "int")
    assert str(err) == "a robot description path must be a string or a path, got int"


def test_variants_and_overrides(tmp_path):
    path = tmp_path / "seed.urdf"
    path.write_text(URDF_TEXT)
    vertical = pcontrol.load_robot(path, variant="vertical")
    np.testing.assert_array_equal(vertical.gravity, [0.0, -9.81, 0.0])
    np.testing.assert_array_equal(vertical.torque_upper, [5.0] * 3)
    flat = pcontrol.load_robot(path)
    np.testing.assert_array_equal(flat.gravity, [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(flat.torque_upper, [1.0] * 3)
    with pytest.raises(UnknownNameError) as info:
        pcontrol.load_robot(path, variant="upside_down")
    err = info.value
    assert (err.kind, err.name, err.valid) == ("variant", "upside_down", ("vertical",))
    assert f"unknown variant 'upside_down' in {path}" in str(err)


def test_a_plain_description_with_loops_given_in_code(tmp_path):
    path = tmp_path / "plain.urdf"
    path.write_text(plain_urdf())
    with pytest.warns(AssemblyModeWarning) as record:
        robot = pcontrol.load_robot(path, closures=SEED_CLOSURES, actuated="theta1 theta2 theta3")
    assert robot.actuated_joints == ("theta1", "theta2", "theta3")
    assert str(record[0].message).startswith(f"{path}: no home pose given; pcontrol chose")
    assert robot.k == 4
    for kwargs, name in (
        ({"closures": SEED_CLOSURES}, "actuated"),
        ({"actuated": "theta1"}, "closures"),
    ):
        with pytest.raises(InvalidInputError, match="needs both closures= and actuated=") as info:
            pcontrol.load_robot(path, **kwargs)
        err = info.value
        assert (err.name, err.expected, err.received) == (name, "both closures and actuated", None)
    described = tmp_path / "seed.urdf"
    described.write_text(URDF_TEXT)
    with pytest.raises(RobotDescriptionError, match="describes its own loops") as info:
        pcontrol.load_robot(described, closures=SEED_CLOSURES, actuated="theta1")
    assert info.value.path == str(described)


@pytest.mark.parametrize(
    ("old", "new", "element"),
    [
        # a loop joining two frames of one body
        ('frame2="tip2"', 'frame2="tip1"', '<pcontrol:loop name="loop12"'),
        # dependent rows (z of a planar loop)
        ('frame2="tip2" rows="x y"', 'frame2="tip2" rows="x y z"', "<pcontrol:actuator"),
    ],
    ids=["loop", "rows"],
)
def test_robot_errors_are_located_in_the_file(tmp_path, old, new, element):
    path = tmp_path / "seed.urdf"
    text = replace(URDF_TEXT, old, new)
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    line = line_of(text, element)
    assert str(info.value).startswith(f"{path}:{line}: ")
    assert (info.value.path, info.value.line) == (str(path), line)


def test_a_massless_robot_is_refused(tmp_path):
    text = re.sub(r'<mass value="[^"]*"/>', '<mass value="0"/>', URDF_TEXT)
    text = re.sub(r'i(xx|yy|zz)="[^"]*"', r'i\1="0"', text)
    text = text.replace('armature="0.002"', 'armature="0"')
    path = tmp_path / "massless.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match="not positive definite") as info:
        pcontrol.load_robot(path)
    err = info.value
    assert str(err).startswith(f"{path}: the reduced mass matrix M_bar of 'redundant_2dof'")
    assert err.path == str(path)
    assert err.eigenvalues.shape == (2,)
    assert np.abs(err.eigenvalues).max() < 1e-12
    assert np.array2string(err.eigenvalues, precision=3) in str(err)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = pcontrol.load_robot(path, allow_nonphysical=True)
    assert robot.n == 6


GRAVITY = '<pcontrol:gravity xyz="0 0 -9.81"/>'
HUGE_GRAVITY = '<pcontrol:gravity xyz="0 0 -9.81e8"/>'


@pytest.mark.parametrize(
    ("old", "new", "element"),
    [
        # the robot refuses the file's gravity: located at <pcontrol:gravity>
        (GRAVITY, HUGE_GRAVITY, "<pcontrol:gravity"),
        # ... the file's reference: at <pcontrol:reference> (the file also gives gravity)
        ('amplitude="0.2 0.2"', 'amplitude="1e9 0.2"', "<pcontrol:reference"),
        # ... the file's home: the loops do not close there
        ('name="theta1" position="1.0"', 'name="theta1" position="2.9"', "<pcontrol:home"),
    ],
    ids=["gravity", "reference", "home"],
)
def test_the_line_of_each_specification(tmp_path, old, new, element):
    path = tmp_path / "seed.urdf"
    text = replace(URDF_TEXT, old, new)
    path.write_text(text)
    with pytest.raises(pcontrol.errors.PControlError) as info:
        pcontrol.load_robot(path)
    err = info.value
    line = line_of(text, element)
    assert str(err).startswith(f"{path}:{line}: ")
    assert (err.path, err.line) == (str(path), line)


def test_an_error_naming_its_file_is_left_as_it_is(tmp_path):
    # the robot's own message already names the file and no line applies
    path = tmp_path / "seed.urdf"
    text = replace(URDF_TEXT, 'joints="theta1 theta2"', 'joints="theta1 theta1"')
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    err = info.value
    assert str(err).startswith("robot 'redundant_2dof' (")
    assert getattr(err, "line", None) is None
    assert "line" not in err.context


def test_the_mass_check_is_relative_and_reports_the_eigenvalues(tmp_path):
    # a tiny robot (masses, inertias and armatures 1e-12 times the seed's) is not massless
    def scaled(match):
        return f'{match.group(1)}="{float(match.group(2)) * 1e-12!r}"'

    tiny = re.sub(r'(value|ixx|iyy|izz|armature)="([^"]*)"', scaled, URDF_TEXT)
    path = tmp_path / "tiny.urdf"
    path.write_text(tiny)
    assert pcontrol.load_robot(path).n == 6
    # massless links, armature on theta1 only: one motion without inertia
    text = re.sub(r'<mass value="[^"]*"/>', '<mass value="0"/>', URDF_TEXT)
    text = re.sub(r'i(xx|yy|zz)="[^"]*"', r'i\1="0"', text)
    text = text.replace('armature="0.002"', 'armature="0"').replace(
        'joint="theta1" effort="1.0" armature="0"', 'joint="theta1" effort="1.0" armature="0.002"'
    )
    path = tmp_path / "one.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match="not positive definite") as info:
        pcontrol.load_robot(path)
    err = info.value
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = pcontrol.load_robot(path, allow_nonphysical=True)
    m_bar = np.asarray(robot.state(robot.home).M_bar)
    np.testing.assert_allclose(err.eigenvalues, np.linalg.eigvalsh(m_bar), atol=1e-15)
    assert err.eigenvalues.max() > 1e-4
    assert np.array2string(err.eigenvalues, precision=3) in str(err)


def test_a_rank_error_without_actuators_is_located_at_the_chain(tmp_path):
    text = re.sub(r"\s*<pcontrol:actuator [^>]*/>", "", URDF_TEXT)
    text = replace(text, 'frame2="tip2" rows="x y"', 'frame2="tip2" rows="x y z"')
    path = tmp_path / "passive.urdf"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(path)
    assert info.value.line == line_of(text, "<pcontrol:closed_chain>")


FILE_HOME = {
    "theta1": 2.9,  # the file's home with theta1 moved: the loops do not close there
    "phi1": -2.0537,
    "theta2": 2.0,
    "phi2": 2.3557,
    "theta3": 0.7897,
    "phi3": 1.3868,
}


def test_a_callers_home_is_not_located_at_the_files_home(tmp_path):
    # the same unreachable home given as home=: the file's <pcontrol:home> is not to blame
    path = tmp_path / "seed.urdf"
    path.write_text(URDF_TEXT)
    with pytest.raises(pcontrol.errors.PControlError, match="not solved") as info:
        pcontrol.load_robot(path, home=FILE_HOME)
    err = info.value
    assert str(err).startswith(f"{path}: ")
    assert (err.path, err.line) == (str(path), None)


def test_an_error_without_a_line_is_prefixed_with_the_path(tmp_path):
    # a caller's torque_limits of the wrong shape: no line of the file applies
    path = tmp_path / "seed.urdf"
    path.write_text(URDF_TEXT)
    with pytest.raises(InvalidInputError) as info:
        pcontrol.load_robot(path, torque_limits=[1.0, 2.0])
    err = info.value
    assert str(err) == f"{path}: torque_limits must have shape (3,), got shape (2,)"
    assert (err.name, err.path, err.line) == ("torque_limits", str(path), None)
