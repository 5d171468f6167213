"""Reading XML robot descriptions: parsing with lxml, numeric and required attributes.

Every error names the file and the line (``path:line``) and the attribute.

Imports: lxml, numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lxml import etree

from ..errors import RobotDescriptionError

__all__ = ["floats", "parse_xml", "required"]


def parse_xml(path: Path) -> etree._ElementTree:
    """The parsed XML tree of a file, comments removed."""
    try:
        return etree.parse(str(path), etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as exc:
        raise RobotDescriptionError(
            f"malformed XML in {path}: {exc.msg} (line {exc.lineno})",
            path=str(path),
            line=exc.lineno,
        ) from None
    except OSError as exc:
        raise RobotDescriptionError(f"cannot read {path}: {exc}", path=str(path)) from None


def floats(
    element: etree._Element, attribute: str, path: Path, size: int | None = None
) -> np.ndarray:
    """The numbers of an attribute, checked (present, numeric, ``size`` of them if given)."""
    text = element.get(attribute)
    tag = etree.QName(element).localname
    if text is None:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag}> needs the attribute {attribute!r}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    try:
        values = np.array([float(x) for x in text.split()])
    except ValueError:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag} {attribute}={text!r}> is not a list of numbers",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        ) from None
    if size is not None and values.size != size:
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag} {attribute}> needs {size} numbers, "
            f"got {values.size}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    return values


def required(element: etree._Element, attribute: str, path: Path) -> str:
    """The text of an attribute that must be present."""
    value = element.get(attribute)
    if value is None:
        tag = etree.QName(element).localname
        raise RobotDescriptionError(
            f"{path}:{element.sourceline}: <{tag}> needs the attribute {attribute!r}",
            path=str(path),
            line=element.sourceline,
            attribute=attribute,
        )
    return value
