"""The XML tools' gaps that mutation testing found (docs/testing.md): where a source says
an element is, files that cannot be read, malformed XML of a quoted and an unquoted
source, external entities never fetched, and the number and attribute checks' context."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from pcontrol.errors import RobotDescriptionError
from pcontrol.model.xmltools import (
    Source,
    check_attributes,
    check_file,
    numbers,
    optional_numbers,
    parse_xml,
    required,
)


def test_where_a_source_says_it_is(tmp_path):
    main = Source(tmp_path / "a.urdf")
    el = etree.fromstring("<robot>\n<link/></robot>").find("link")
    assert main.at(el) == f"{tmp_path / 'a.urdf'}:2"
    assert main.at(el, line=7) == f"{tmp_path / 'a.urdf'}:7"
    assert main.at() == str(tmp_path / "a.urdf")
    inc = Source(tmp_path / "b.urdf", quote=False, included_from="a.urdf:3")
    assert inc.at(line=4) == f"{tmp_path / 'b.urdf'}:4 (included at a.urdf:3)"
    err = inc.error(None, "bad")
    assert (err.line, err.path) == (None, str(tmp_path / "b.urdf"))
    unknown = main.unknown(el, "joint", "j", ["a"])
    assert (unknown.path, unknown.line) == (str(tmp_path / "a.urdf"), 2)
    assert main.unknown(None, "joint", "j", ["a"]).line is None


def test_files_that_cannot_be_read(tmp_path):
    for path, reason in (
        (tmp_path / "missing.urdf", "not found"),
        (tmp_path, "is a directory, not a file"),
        (Path("/dev/null"), "is not a regular file"),
    ):
        with pytest.raises(RobotDescriptionError) as info:
            check_file(path, "included file")
        err = info.value
        assert (err.path, err.reason) == (str(path), reason)
        assert str(err) == f"included file {reason}: {path}"
    with pytest.raises(RobotDescriptionError) as info:
        check_file(Path("a\x00b.urdf"))
    assert str(info.value).endswith(repr("a\x00b.urdf"))
    with pytest.raises(RobotDescriptionError, match="name is too long") as info:
        check_file(tmp_path / ("x" * 300))
    with pytest.raises(RobotDescriptionError) as info:
        parse_xml(tmp_path / "missing.urdf", Source(tmp_path / "missing.urdf", included_from="m:1"))
    assert str(info.value).startswith("included file not found")


def test_malformed_xml_quoted_or_not(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text('<robot name="SECRET">\n  <link name="x">\n</robot>\n')
    with pytest.raises(RobotDescriptionError) as info:
        parse_xml(path)
    err = info.value
    assert str(err).startswith(f"{path}:3: malformed XML: ")
    assert (err.path, err.line) == (str(path), 3)
    with pytest.raises(RobotDescriptionError) as info:
        parse_xml(path, Source(path, quote=False, included_from="main.urdf:9"))
    text = str(info.value)
    assert "SECRET" not in text
    assert "at column " in text
    assert not text.endswith("at column 0")
    assert "(included at main.urdf:9): malformed XML: ERR_" in text


def test_external_entities_are_never_read(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET")
    path = tmp_path / "entity.urdf"
    path.write_text(
        f'<!DOCTYPE robot [<!ENTITY x SYSTEM "file://{secret}">]>\n<robot>&x;</robot>\n'
    )
    with pytest.raises(RobotDescriptionError, match="declares XML entities") as info:
        parse_xml(path)
    assert "SECRET" not in str(info.value)
    assert info.value.line == 1


def test_numbers_and_attributes(tmp_path):
    source = Source(tmp_path / "a.urdf")
    el = etree.fromstring('<joint xyz="1 2 3" big="5" few="1" type="x"/>')
    np.testing.assert_array_equal(numbers(el, "xyz", source, 3), [1.0, 2.0, 3.0])
    for attribute, kwargs, words in (
        ("missing", {}, "<joint> needs the attribute 'missing'"),
        ("big", {"maximum": 4.0}, "<joint big='5'> must be <= 4"),
        ("big", {"magnitude": 4.0}, "big='5'"),
        ("xyz", {"count": 2}, "needs 2 numbers, got 3"),
        ("few", {"count": (2, None)}, "few='1'"),
        ("type", {}, "is not a list of numbers"),
    ):
        with pytest.raises(RobotDescriptionError) as info:
            numbers(el, attribute, source, **kwargs)
        err = info.value
        assert words in str(err), (attribute, str(err))
        assert (err.element, err.attribute) == ("joint", attribute)
    assert numbers(el, "big", source, maximum=5.0)[0] == 5.0
    np.testing.assert_array_equal(
        optional_numbers(el, "absent", source, 2, default=[1, 2]), [1.0, 2.0]
    )
    assert optional_numbers(el, "absent", source, 2) is None
    assert required(el, "type", source) == "x"
    with pytest.raises(RobotDescriptionError) as info:
        required(el, "name", source)
    assert (info.value.element, info.value.attribute) == ("joint", "name")
    with pytest.raises(RobotDescriptionError) as info:
        check_attributes(el, ("xyz", "type"), source)
    err = info.value
    assert (err.element, err.name, err.valid) == ("joint", "big", ("xyz", "type"))
    ns = etree.fromstring('<a xmlns:p="urn:p" p:odd="1"/>')
    with pytest.raises(RobotDescriptionError) as info:
        check_attributes(ns, (), source)
    assert info.value.name == "odd"
    assert "none" in str(info.value)


def test_the_reason_of_an_os_error():
    import errno

    from pcontrol.model.xmltools import _os_reason

    assert (
        _os_reason(OSError(errno.EACCES, "Permission denied"))
        == "cannot be read: Permission denied"
    )
    assert _os_reason(OSError("disk on fire")) == "cannot be read: disk on fire"
    assert _os_reason(OSError(errno.ENAMETOOLONG, "File name too long")).endswith(
        "too long for the file system"
    )
