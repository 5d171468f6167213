"""Includes' gaps that mutation testing found (docs/testing.md).

Copies with prefixed names (joints, mimics, materials, meshes resolved against the
included file's folder), the mount joint's placement read from Pinocchio, what redaction
hides, the roots and the package directory's errors, containment errors, and the order of
an MJCF include's children.
"""

from __future__ import annotations

import re
from pathlib import PurePosixPath
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from description_cases import MJCF_TEXT, URDF_TEXT, line_of, replace
from include_cases import EXTRA
from lxml import etree

import pcontrol
from pcontrol.errors import InvalidInputError, RobotDescriptionError
from pcontrol.model import includes
from pcontrol.model.includes import Provenance, _prefixed, include_roots
from pcontrol.model.urdf import composed_urdf_text
from pcontrol.model.xmltools import Source


def test_prefixed_copies(tmp_path):
    joint = etree.fromstring(
        '<joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
        '<mimic joint="k" multiplier="2"/></joint>'
    )
    joint.tail = "\n  "
    copied = _prefixed(joint, "p_", tmp_path)
    assert copied is not joint
    assert copied.tail is None
    assert (
        copied.get("name"),
        copied.find("parent").get("link"),
        copied.find("child").get("link"),
    ) == ("p_j", "p_a", "p_b")
    assert copied.find("mimic").get("joint") == "p_k"
    assert joint.get("name") == "j"
    assert joint.find("mimic").get("joint") == "k"
    bare = _prefixed(etree.fromstring('<joint name="j"><parent/><mimic/></joint>'), "p_", tmp_path)
    assert bare.find("parent").get("link") is None
    assert bare.find("mimic").get("joint") is None
    link = etree.fromstring(
        '<link name="l"><visual><geometry><mesh filename="m/part.stl"/></geometry>'
        '<material name="red"><texture filename="t.png"/></material></visual>'
        '<visual><geometry><mesh filename="package://x/y.stl"/></geometry>'
        '<material name=""/></visual>'
        '<collision><geometry><mesh filename="/abs/c.stl"/></geometry></collision></link>'
    )
    copied = _prefixed(link, "p_", tmp_path)
    meshes = [m.get("filename") for m in copied.iter("mesh")]
    assert meshes == [str((tmp_path / "m/part.stl").resolve()), "package://x/y.stl", "/abs/c.stl"]
    assert next(copied.iter("texture")).get("filename") == str((tmp_path / "t.png").resolve())
    assert [m.get("name") for m in copied.iter("material")] == ["p_red", ""]
    material = etree.fromstring(
        '<material name="blue"><texture filename="b.png"/><texture filename="package://p/t.png"/>'
        '<texture filename="/abs/t.png"/></material>'
    )
    copied = _prefixed(material, "p_", tmp_path)
    assert copied.get("name") == "p_blue"
    textures = [t.get("filename") for t in copied.iter("texture")]
    assert textures == [str((tmp_path / "b.png").resolve()), "package://p/t.png", "/abs/t.png"]
    nameless = _prefixed(etree.fromstring("<material/>"), "p_", tmp_path)
    assert nameless.get("name") == "p_"


def test_redaction_hides_included_values_longest_first(tmp_path):
    main = Source(tmp_path / "main.urdf")
    hidden = Source(tmp_path / "inc.urdf", quote=False)
    root = etree.fromstring(
        '<robot name="mainbot"><link name="ab"/><link name="abcd"/><link name="abcdef"/></robot>'
    )
    provenance = Provenance(main)
    for link in root.findall("link"):
        provenance.mark(link, hidden)
    text = "abcdef abcd ab mainbot"
    assert provenance.redact(text, root) == "<included> <included> ab mainbot"
    assert provenance.included == (hidden,)
    # longest first, not in reverse alphabetical order ("xyz" would cut "axyzb"); three
    # characters are enough to be hidden
    other = etree.fromstring(
        '<robot><link name="xyz"/><link name="axyzb"/><link name="ab3"/></robot>'
    )
    for link in other.findall("link"):
        provenance.mark(link, hidden)
    assert provenance.redact("axyzb xyz ab3 ab", other) == "<included> <included> <included> ab"
    provenance.strip(root)
    assert all(not el.attrib.get(includes._MARK) for el in root.iter())


def test_include_roots_are_existing_folders(tmp_path):
    assert include_roots(None) == ()
    assert include_roots(tmp_path) == (tmp_path.resolve(),)
    assert include_roots([str(tmp_path)]) == (tmp_path.resolve(),)
    with pytest.raises(InvalidInputError) as info:
        include_roots(3)
    err = info.value
    assert (err.name, err.expected, err.received) == ("include_roots", "existing folders", "int")
    assert str(err) == "include_roots must be a folder or a list of folders, got int"
    for bad in (tmp_path / "missing", 3.5):
        with pytest.raises(InvalidInputError) as info:
            include_roots([bad])
        err = info.value
        assert (err.name, err.expected, err.received) == ("include_roots", "existing folders", bad)


def test_example_robot_data_directory(tmp_path, monkeypatch):
    found = includes.example_robot_data_directory()
    assert found.is_dir()
    assert found.as_posix().endswith("share/example-robot-data/robots")
    monkeypatch.setenv("EXAMPLE_ROBOT_DATA_MODEL_DIR", str(tmp_path))
    assert includes.example_robot_data_directory() == tmp_path
    monkeypatch.setenv("EXAMPLE_ROBOT_DATA_MODEL_DIR", str(tmp_path / "missing"))
    monkeypatch.setattr(includes.importlib.metadata, "distribution", _missing)
    monkeypatch.setattr(includes.importlib.util, "find_spec", lambda _name: None)
    monkeypatch.setattr(includes.sys, "prefix", str(tmp_path / "prefix"))
    with pytest.raises(RobotDescriptionError, match="not installed") as info:
        includes.example_robot_data_directory()
    err = info.value
    searched = (str(tmp_path / "missing"), str(tmp_path / "prefix/share/example-robot-data/robots"))
    assert (err.package, err.searched) == ("example-robot-data", searched)
    assert f"looked in {', '.join(searched)})" in str(err)


def _missing(_name):
    raise includes.importlib.metadata.PackageNotFoundError(_name)


def with_include(attributes: str) -> str:
    return replace(
        URDF_TEXT,
        "<pcontrol:closed_chain>",
        f"<pcontrol:closed_chain>\n    <pcontrol:include {attributes}/>",
    )


def test_an_included_tree_is_mounted_where_it_says(tmp_path):
    (tmp_path / "extra.urdf").write_text(EXTRA)
    main = tmp_path / "main.urdf"
    main.write_text(
        with_include(
            'file="extra.urdf" prefix="x_" parent="base" xyz="0.1 -0.2 0.3" rpy="0.4 -0.5 0.6"'
        )
    )
    robot = pcontrol.load_robot(main)
    model = robot.model
    assert model.existFrame("x_SECRET_root")
    assert model.existFrame("x_SECRET_tip")
    assert model.existFrame("x_mount")
    assert model.existFrame("x_SECRET_joint")
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.home)
    base = data.oMf[model.getFrameId("base")]
    mounted = data.oMf[model.getFrameId("x_SECRET_root")]
    expected = base * pin.SE3(pin.rpy.rpyToMatrix(0.4, -0.5, 0.6), np.array([0.1, -0.2, 0.3]))
    np.testing.assert_allclose(mounted.homogeneous, expected.homogeneous, atol=1e-12)
    # no xyz, no rpy: at the parent
    main.write_text(with_include('file="extra.urdf" prefix="" parent="base"'))
    robot = pcontrol.load_robot(main)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.home)
    np.testing.assert_allclose(
        data.oMf[robot.model.getFrameId("SECRET_root")].homogeneous,
        data.oMf[robot.model.getFrameId("base")].homogeneous,
        atol=1e-12,
    )


def test_include_errors_say_where_and_never_quote(tmp_path):
    (tmp_path / "extra.urdf").write_text(EXTRA)
    main = tmp_path / "main.urdf"
    cases = [
        ('file="extra.urdf" parent="base"', RobotDescriptionError, "needs the attribute 'prefix'"),
        ('file="extra.urdf" prefix="x_"', RobotDescriptionError, "parent"),
        ('prefix="x_" parent="base"', RobotDescriptionError, "file"),
        (
            'file="extra.urdf" prefix="x_" parent="nowhere"',
            RobotDescriptionError,
            "(the include's parent)",
        ),
        ('file="extra.urdf" prefix="x_" parent="base" xyz="1 2"', RobotDescriptionError, "xyz"),
        ('file="extra.urdf" prefix="x_" parent="base" rpy="1 2"', RobotDescriptionError, "rpy"),
        (
            'file="../outside.urdf" prefix="x_" parent="base"',
            RobotDescriptionError,
            "resolves outside",
        ),
        ('file="missing.urdf" prefix="x_" parent="base"', RobotDescriptionError, "included file"),
    ]
    for attributes, error, words in cases:
        main.write_text(with_include(attributes))
        with pytest.raises(error) as info:
            pcontrol.load_robot(main)
        assert words in str(info.value), attributes
        assert str(main) in str(info.value), attributes
    main.write_text(with_include('file="../outside.urdf" prefix="x_" parent="base"'))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(main)
    assert info.value.file == "../outside.urdf"
    assert info.value.allowed == (str(tmp_path.resolve()),)
    assert f"({tmp_path.resolve()}): absolute paths" in str(info.value)
    main.write_text(with_include('file="missing.urdf" prefix="x_" parent="base"'))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(main)
    assert (info.value.file, info.value.reason) == ("missing.urdf", "not found")
    (tmp_path / "loop_a").symlink_to(tmp_path / "loop_b")
    (tmp_path / "loop_b").symlink_to(tmp_path / "loop_a")
    main.write_text(with_include('file="loop_a" prefix="x_" parent="base"'))
    with pytest.raises(RobotDescriptionError, match="cannot be resolved") as info:
        pcontrol.load_robot(main)
    assert str(info.value).startswith(f"{main}:")
    main.write_text(with_include('file="extra.urdf" parent="base"'))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(main)
    assert str(info.value).startswith(f"{main}:{line_of(main.read_text(), '<pcontrol:include')}: ")
    # a prefix that repeats this robot's names: they are listed
    clash = EXTRA.replace("SECRET_root", "base").replace("SECRET_tip", "tip1")
    (tmp_path / "clash.urdf").write_text(clash)
    main.write_text(with_include('file="clash.urdf" prefix="" parent="base"'))
    with pytest.raises(RobotDescriptionError, match="repeats the names of") as info:
        pcontrol.load_robot(main)
    err = info.value
    assert err.file == str((tmp_path / "clash.urdf").resolve())
    assert set(err.names) == {"base", "tip1"}
    assert "(base, tip1); choose another prefix" in str(err)
    # a joint's name, and the mount's, clash too
    (tmp_path / "joint.urdf").write_text(EXTRA.replace("SECRET_joint", "theta1"))
    main.write_text(with_include('file="joint.urdf" prefix="" parent="base"'))
    with pytest.raises(
        RobotDescriptionError, match="repeats the names of 1 links or joints"
    ) as info:
        pcontrol.load_robot(main)
    assert info.value.names == ("theta1",)
    main.write_text(
        with_include('file="extra.urdf" prefix="x_" parent="base"').replace(
            'name="tip1_joint"', 'name="x_mount"'
        )
    )
    with pytest.raises(
        RobotDescriptionError, match="repeats the names of 1 links or joints"
    ) as info:
        pcontrol.load_robot(main)
    assert info.value.names == ("x_mount",)
    # a clash with an earlier include's names: only the mount is this robot's own
    twice = with_include('file="extra.urdf" prefix="x_" parent="base"')
    again = '<pcontrol:include file="extra.urdf" prefix="x_" parent="base"/>'
    twice = replace(twice, "<pcontrol:closed_chain>", f"<pcontrol:closed_chain>\n    {again}")
    main.write_text(twice)
    with pytest.raises(RobotDescriptionError, match="repeats the names of 4 links") as info:
        pcontrol.load_robot(main)
    assert info.value.names == ("x_mount",)


def test_an_mjcf_include_keeps_its_childrens_order(tmp_path):
    part = (
        '<mujoco>\n  <custom>\n    <numeric name="first" data="1"/>\n  </custom>\n'
        '  <custom>\n    <numeric name="second" data="2"/>\n  </custom>\n</mujoco>\n'
    )
    (tmp_path / "part.xml").write_text(part)
    (tmp_path / "nested.xml").write_text('<mujoco>\n  <include file="part.xml"/>\n</mujoco>\n')
    main = tmp_path / "main.xml"
    main.write_text(
        replace(MJCF_TEXT, "<worldbody>", '<include file="nested.xml"/>\n  <worldbody>')
    )
    root = etree.parse(str(main)).getroot()
    provenance = Provenance(Source(main))
    includes.expand_mjcf_includes(root, provenance, lambda _root, _source: None)
    names = [n.get("name") for n in root.iter("numeric")]
    assert names[:2] == ["first", "second"]
    tags = [c.tag for c in root if isinstance(c.tag, str)]
    assert tags.index("custom") < tags.index("worldbody")
    spliced = [c for c in root.iter("custom") if c.find("numeric") is not None]
    assert [c.find("numeric").get("name") for c in spliced[:2]] == ["first", "second"]
    assert all(c.tail is None for c in spliced[:2])
    assert [s.path.name for s in provenance.included] == ["part.xml"]  # nested holds no element
    assert str(provenance.source_of(next(root.iter("numeric"))).path).endswith("part.xml")
    robot = pcontrol.load_robot(main)
    assert robot.n == pcontrol.load_robot("redundant_2dof", format="mjcf").n


def _composed_with(tmp_path, extra):
    """The composed text of a main URDF including ``extra`` (inc/extra.urdf, prefix x_)."""
    (tmp_path / "inc").mkdir()
    (tmp_path / "inc" / "extra.urdf").write_text(extra)
    main = tmp_path / "main.urdf"
    main.write_text(with_include('file="inc/extra.urdf" prefix="x_" parent="base"'))
    return composed_urdf_text(main)


def test_only_links_joints_and_materials_are_copied(tmp_path):
    extra = EXTRA.replace(
        '<link name="SECRET_tip"/>',
        '<link name="SECRET_tip"><visual><geometry><mesh filename="parts/tip.stl"/></geometry>'
        '</visual></link>\n  <!-- a comment -->\n  <transmission name="t"/>\n'
        '  <material name="steel"/>',
    )
    text = _composed_with(tmp_path, extra)
    root = etree.fromstring(text.encode())
    assert root.find("transmission") is None
    assert "a comment" not in text
    assert "x_steel" in {m.get("name") for m in root.findall("material")}
    mesh = next(root.iter("mesh")).get("filename")
    assert mesh == str((tmp_path / "inc" / "parts" / "tip.stl").resolve())


def test_an_mjcf_include_needs_a_file(tmp_path):
    main = tmp_path / "main.xml"
    text = replace(MJCF_TEXT, "<worldbody>", "<include/>\n  <worldbody>")
    main.write_text(text)
    with pytest.raises(RobotDescriptionError, match="file") as info:
        pcontrol.load_robot(main)
    assert str(info.value).startswith(f"{main}:{line_of(text, '<include/>')}")


def test_a_symlink_loop_says_why_it_cannot_be_resolved(tmp_path):
    (tmp_path / "loop.urdf").symlink_to(tmp_path / "loop.urdf")
    main = tmp_path / "main.urdf"
    main.write_text(with_include('file="loop.urdf" prefix="x_" parent="base"'))
    with pytest.raises(RobotDescriptionError) as info:
        pcontrol.load_robot(main)
    # Python < 3.13: pathlib's RuntimeError "Symlink loop from ..."; later the OS's words
    assert re.search(
        r"included file 'loop\.urdf' cannot be resolved: "
        r"(Symlink loop from .*loop\.urdf|Too many levels of symbolic links)",
        str(info.value),
    )


def _no_package_here(monkeypatch, tmp_path):
    """No variable, no distribution, sys.prefix an empty folder (the later candidates)."""
    monkeypatch.delenv("EXAMPLE_ROBOT_DATA_MODEL_DIR", raising=False)
    monkeypatch.setattr(includes.importlib.metadata, "distribution", _missing)
    monkeypatch.setattr(includes.sys, "prefix", str(tmp_path / "empty"))


def test_the_robots_beside_a_python_package(tmp_path, monkeypatch):
    # <prefix>/lib/pythonX.Y/site-packages/example_robot_data/__init__.py: <prefix>/share/...
    _no_package_here(monkeypatch, tmp_path)
    package = tmp_path / "prefix" / "lib" / "python3.11" / "site-packages" / "example_robot_data"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    robots = tmp_path / "prefix" / "share" / "example-robot-data" / "robots"
    robots.mkdir(parents=True)
    spec = SimpleNamespace(origin=str(package / "__init__.py"))
    monkeypatch.setattr(includes.importlib.util, "find_spec", lambda _name: spec)
    assert includes.example_robot_data_directory() == robots.resolve()


def test_a_failing_package_lookup_falls_back_to_the_prefix(tmp_path, monkeypatch):
    _no_package_here(monkeypatch, tmp_path)
    robots = tmp_path / "empty" / "share" / "example-robot-data" / "robots"
    robots.mkdir(parents=True)

    def broken(_name):
        raise ValueError("example_robot_data.__spec__ is None")

    monkeypatch.setattr(includes.importlib.util, "find_spec", broken)
    assert includes.example_robot_data_directory() == robots


def test_the_distributions_files_give_the_outermost_robots_folder(tmp_path, monkeypatch):
    # a robot folder of the package that itself holds share/example-robot-data/robots/
    _no_package_here(monkeypatch, tmp_path)
    marker = "share/example-robot-data/robots"
    listed = f"cmeel.prefix/{marker}/odd_description/{marker}/x.urdf"
    robots = tmp_path / "site" / "cmeel.prefix" / marker
    (robots / "odd_description" / marker).mkdir(parents=True)
    dist = SimpleNamespace(
        files=[PurePosixPath(listed)], locate_file=lambda head: tmp_path / "site" / head
    )
    monkeypatch.setattr(includes.importlib.metadata, "distribution", lambda _name: dist)
    monkeypatch.setattr(includes.importlib.util, "find_spec", lambda _name: None)
    assert includes.example_robot_data_directory() == robots


def test_only_meshes_and_textures_are_files(tmp_path):
    # a filename attribute of another element (unknown to URDF) is not a file: kept as is
    extra = EXTRA.replace(
        '<link name="SECRET_tip"/>',
        '<link name="SECRET_tip"><visual><geometry><box size="1 1 1"/></geometry>'
        '<material name="m"><texture filename="t.png"/></material></visual>'
        '<sensor filename="notes.txt"/></link>\n'
        '  <material name="steel"><texture filename="s.png"/><extra filename="e.txt"/>'
        "</material>",
    )
    root = etree.fromstring(_composed_with(tmp_path, extra).encode())
    folder = (tmp_path / "inc").resolve()
    textures = [t.get("filename") for t in root.iter("texture")]
    assert textures == [str(folder / "t.png"), str(folder / "s.png")]
    assert next(root.iter("sensor")).get("filename") == "notes.txt"
    assert next(root.iter("extra")).get("filename") == "e.txt"
