"""Shared pieces of the catalogue of corrupted descriptions (``corrupted_descriptions.py``).

A :class:`Case` is a set of files and what loading them must do; :func:`edit`,
:func:`replace` and :func:`line_of` make them from the seed robot's URDF and MJCF.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from pcontrol.robots import robot_directory

URDF_TEXT = (robot_directory() / "redundant_2dof.urdf").read_text()
MJCF_TEXT = (robot_directory() / "redundant_2dof.xml").read_text()


@dataclass
class Case:
    """One description to load, and what must happen.

    Attributes:
        name: Identifier (pytest id).
        files: File name (relative to the case's folder) -> text (or bytes).
        main: The file loaded (relative), or an absolute-looking special (see ``setup``).
        words: Substrings the error message must hold (empty for acceptances).
        line: The line the error must name (``None``: no line required).
        error_file: The file the error must name (default: ``main``).
        accept: A documented acceptance: the reason it loads.
        verify: For acceptances, a check of the loaded robot's numbers against the file.
        options: Keyword arguments of ``load_robot`` (``"{dir}"`` in a string is replaced
            by the case's folder).
        secret: No message may contain ``SECRET``.
        setup: Called with the case's folder before loading (symbolic links, folders).
        error: The expected error class's name (default ``PControlError``).
    """

    name: str
    files: dict[str, str | bytes]
    main: str
    words: tuple[str, ...] = ()
    line: int | None = None
    error_file: str | None = None
    accept: str = ""
    verify: Callable | None = None
    options: dict = field(default_factory=dict)
    secret: bool = False
    setup: Callable[[Path], None] | None = None
    error: str = "PControlError"


def edit(text: str, tag: str, attribute: str, value: str, nth: int = 0) -> tuple[str, int]:
    """Set ``attribute`` of the ``nth`` ``<tag ...>`` element that has it; (text, its line)."""
    pattern = re.compile(rf'<{re.escape(tag)}\b[^>]*?\s{re.escape(attribute)}="([^"]*)"', re.S)
    matches = list(pattern.finditer(text))
    if nth >= len(matches):
        raise ValueError(f"no {nth}th <{tag} {attribute}> in the text")
    m = matches[nth]
    line = text.count("\n", 0, m.start()) + 1
    return text[: m.start(1)] + value + text[m.end(1) :], line


def replace(text: str, old: str, new: str, count: int = 1) -> str:
    """``text`` with ``old`` replaced (it must be there)."""
    if old not in text:
        raise ValueError(f"{old!r} not in the text")
    return text.replace(old, new, count)


def _line_at(text: str, old: str) -> int:
    """The line of the element holding the first occurrence of ``old`` (its ``<``)."""
    return text.count("\n", 0, text.rindex("<", 0, text.index(old) + 1)) + 1


def line_of(text: str, fragment: str) -> int:
    """The line of the first occurrence of ``fragment``."""
    return text.count("\n", 0, text.index(fragment)) + 1
