"""Reading XML robot descriptions safely: parsing, numbers, required and known attributes.

Every error names the file and the line (``path:line``), the element and the attribute.
Files are parsed by lxml without entity expansion, DTD loading or network access;
a document that declares entities is refused (no "billion laughs", no external entities).

A :class:`Source` says which file an element comes from and whether its text may be
quoted in messages: an included file (``pcontrol:include``, MJCF ``<include>``) is never
quoted, so that an error about it names the file and the line, never its content.

Numbers follow one strict syntax (decimal, optional exponent: ``-1.5e-3``); NaN, inf,
hexadecimal, digit separators and anything else are errors. :func:`numbers` writes the
values it accepted back in canonical form (``repr`` of the float), so that urdfdom and
Pinocchio read exactly the numbers pcontrol checked.

Imports: lxml, numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, overload

import numpy as np
from lxml import etree

from ..errors import RobotDescriptionError, UnknownNameError

__all__ = [
    "MAX_INERTIA",
    "MAX_MAGNITUDE",
    "Source",
    "check_attributes",
    "numbers",
    "parse_xml",
    "required",
    "tag",
]

MAX_MAGNITUDE = 1e12
"""Largest magnitude of a number in a description (lengths [m], angles [rad], masses [kg]),
except limits (any finite value) and inertias (:data:`MAX_INERTIA`): beyond it, products in
the dynamics (M ~ m l^2, and its square in the solvers) approach the range of a double."""
MAX_INERTIA = 1e24
"""Largest magnitude of an inertia or armature entry [kg m^2] (1e12 kg at 1e6 m)."""

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?\Z")


@dataclass(frozen=True)
class Source:
    """Where XML elements come from.

    Attributes:
        path: The file.
        quote: Whether its text (values, names) may appear in messages; ``False`` for
            included files.
        included_from: ``path:line`` of the element that included it (empty for the file
            loaded).
    """

    path: Path
    quote: bool = True
    included_from: str = ""

    def at(self, element: etree._Element | None = None, line: int | None = None) -> str:
        """``path:line`` of an element (or of a line), ``(included at ...)`` when included."""
        line = element.sourceline if element is not None and line is None else line
        where = f"{self.path}:{line}" if line else str(self.path)
        return f"{where} (included at {self.included_from})" if self.included_from else where

    def show(self, value: object) -> str:
        """``=<repr>`` of an attribute's value when this source may be quoted, else nothing."""
        return f"={value!r}" if self.quote else ""

    def name(self, value: object) -> str:
        """`` <repr>`` of a name when this source may be quoted, else nothing."""
        return f" {value!r}" if self.quote and value is not None else ""

    def unknown(
        self, el: etree._Element | None, kind: str, name: str, valid: Iterable[str]
    ) -> UnknownNameError:
        """An :class:`UnknownNameError` at an element (with ``path`` and ``line``)."""
        error = UnknownNameError(kind, name, valid, where=self.at(el))
        error.relocate(path=str(self.path), line=el.sourceline if el is not None else None)
        return error

    def error(
        self, el: etree._Element | None, text: str, /, **context: object
    ) -> RobotDescriptionError:
        """A :class:`RobotDescriptionError` at an element: ``path:line: text``."""
        line = el.sourceline if el is not None else None
        return RobotDescriptionError(
            f"{self.at(el)}: {text}", path=str(self.path), line=line, **context
        )


def tag(element: etree._Element) -> str:
    """The local name of an element (``pcontrol:loop`` -> ``loop``)."""
    return etree.QName(element).localname


def _parser() -> etree.XMLParser:
    return etree.XMLParser(
        remove_comments=True,
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        huge_tree=False,
    )


def check_file(path: Path, what: str = "robot description file") -> None:
    """Raise unless ``path`` is a regular file (not found, a directory, too long...).

    Raises:
        RobotDescriptionError: With ``path`` and ``reason``.
    """
    try:
        mode = os.stat(path).st_mode
    except (FileNotFoundError, NotADirectoryError):
        reason = "not found"
    except OSError as exc:  # e.g. a name too long for the file system, no permission
        reason = _os_reason(exc)
    except ValueError:  # an embedded NUL character
        reason = "cannot be opened: its name holds a NUL character"
    else:
        if stat.S_ISREG(mode):
            return
        reason = "is a directory, not a file" if stat.S_ISDIR(mode) else "is not a regular file"
    shown = repr(str(path)) if "\x00" in str(path) else str(path)
    raise RobotDescriptionError(f"{what} {reason}: {shown}", path=str(path), reason=reason)


def _os_reason(exc: OSError) -> str:
    if exc.errno == errno.ENAMETOOLONG:
        return "cannot be opened: its name is too long for the file system"
    return f"cannot be read: {exc.strerror or exc}"


def parse_xml(path: Path, source: Source | None = None) -> etree._ElementTree:
    """The parsed XML tree of a file, comments removed, entities refused.

    Raises:
        RobotDescriptionError: Not a readable file, malformed XML, or entity declarations
            (with ``path`` and ``line``). For a source that may not be quoted, a syntax
            error is reported by libxml2's error code, line and column only.
    """
    source = source or Source(path)
    what = "included file" if source.included_from else "robot description file"
    check_file(path, what)
    try:
        tree = etree.parse(os.fspath(path), _parser())
    except etree.XMLSyntaxError as exc:
        entry = exc.error_log.last_error if exc.error_log else None
        column = getattr(entry, "column", None) or (exc.position[1] if exc.position else 0)
        if source.quote:
            detail = exc.msg
        else:
            code = getattr(entry, "type_name", "") or "syntax error"
            detail = f"{code} at column {column}"
        raise RobotDescriptionError(
            f"{source.at(line=exc.lineno)}: malformed XML: {detail}",
            path=str(path),
            line=exc.lineno,
        ) from None
    except OSError as exc:
        reason = _os_reason(exc)
        raise RobotDescriptionError(
            f"{what} {reason}: {path}", path=str(path), reason=reason
        ) from None
    dtd = tree.docinfo.internalDTD
    if dtd is not None and any(True for _ in dtd.iterentities()):
        raise RobotDescriptionError(
            f"{source.at(line=1)}: the document declares XML entities (<!ENTITY>); robot "
            "descriptions may not (entity expansion is refused)",
            path=str(path),
            line=1,
        )
    return tree


def numbers(
    element: etree._Element,
    attribute: str,
    source: Source,
    count: int | tuple[int, int | None] | None = None,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    magnitude: float | None = MAX_MAGNITUDE,
    nonzero: bool = False,
    canonical: bool = True,
) -> np.ndarray:
    """The numbers of a required attribute, checked.

    Args:
        element: The element.
        attribute: The attribute's name.
        source: Where the element comes from (for messages).
        count: How many numbers: exactly ``n``, ``(low, high)`` (``high`` None: no upper
            bound) or ``None`` (at least one).
        minimum: Lower bound of every number (inclusive).
        maximum: Upper bound of every number (inclusive).
        magnitude: Largest absolute value (``None``: any finite value).
        nonzero: The numbers (a direction) may not all be zero.
        canonical: Write the values back in canonical form.

    Returns:
        The values (count,).

    Raises:
        RobotDescriptionError: Missing, not numbers, NaN or inf, wrong count, out of range
            (with ``path``, ``line``, ``element``, ``attribute``).
    """
    text = element.get(attribute)
    name = tag(element)

    def fail(what: str) -> RobotDescriptionError:
        return source.error(
            element,
            f"<{name} {attribute}{source.show(text)}> {what}",
            element=name,
            attribute=attribute,
        )

    if text is None:
        raise source.error(
            element,
            f"<{name}> needs the attribute {attribute!r}",
            element=name,
            attribute=attribute,
        )
    tokens = text.split()
    bad = [t for t in tokens if not _NUMBER.match(t)]
    if bad:
        special = {t.lower().lstrip("+-") for t in bad} & {"nan", "inf", "infinity"}
        raise fail("is not finite" if special else "is not a list of numbers")
    values = np.array([float(t) for t in tokens])
    if not np.all(np.isfinite(values)):  # e.g. 1e400
        raise fail("is not finite (beyond the range of a double)")
    low, high = (count, count) if isinstance(count, int) else (count or (1, None))
    if values.size < low or (high is not None and values.size > high):
        wanted = (
            f"{low}"
            if low == high
            else f"{low} to {high}"
            if high is not None
            else f"at least {low}"
        )
        raise fail(f"needs {wanted} number{'s' if high != 1 else ''}, got {values.size}")
    if magnitude is not None and values.size and np.abs(values).max() > magnitude:
        raise fail(f"is beyond the supported magnitude {magnitude:g}")
    if minimum is not None and np.any(values < minimum):
        raise fail(f"must be >= {minimum:g}")
    if maximum is not None and np.any(values > maximum):
        raise fail(f"must be <= {maximum:g}")
    if nonzero and not np.any(values):
        raise fail("is a zero vector; a direction needs a nonzero one")
    if canonical:
        element.set(attribute, " ".join(repr(float(v)) for v in values))
    return values


@overload
def optional_numbers(
    element: etree._Element,
    attribute: str,
    source: Source,
    *args: Any,
    default: None = None,
    **kwargs: Any,
) -> np.ndarray | None: ...


@overload
def optional_numbers(
    element: etree._Element,
    attribute: str,
    source: Source,
    *args: Any,
    default: np.ndarray | Sequence[float],
    **kwargs: Any,
) -> np.ndarray: ...


def optional_numbers(
    element: etree._Element,
    attribute: str,
    source: Source,
    *args: Any,
    default: np.ndarray | Sequence[float] | None = None,
    **kwargs: Any,
) -> np.ndarray | None:
    """As :func:`numbers` for an optional attribute: ``default`` when it is absent."""
    if element.get(attribute) is None:
        return None if default is None else np.asarray(default, dtype=float)
    return numbers(element, attribute, source, *args, **kwargs)


def required(element: etree._Element, attribute: str, source: Source) -> str:
    """The text of an attribute that must be present (and not empty)."""
    value = element.get(attribute)
    if value is None or not value.strip():
        name = tag(element)
        what = "needs the attribute" if value is None else "has an empty attribute"
        raise source.error(
            element, f"<{name}> {what} {attribute!r}", element=name, attribute=attribute
        )
    return value


def check_attributes(element: etree._Element, valid: Iterable[str], source: Source) -> None:
    """Raise on an attribute of ``element`` that is not in ``valid`` (listing the valid).

    Raises:
        RobotDescriptionError: With ``name`` (the unknown attribute) and ``valid``.
    """
    valid = tuple(valid)
    for key in element.attrib:
        local = etree.QName(key).localname if key.startswith("{") else key
        if key.startswith("{") or local not in valid:
            name = tag(element)
            shown = ", ".join(valid) if valid else "none"
            raise source.error(
                element,
                f"unknown attribute {local!r} of <{name}>; valid attributes: {shown}",
                element=name,
                name=local,
                valid=valid,
            )
