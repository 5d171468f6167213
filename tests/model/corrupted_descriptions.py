"""A generated catalogue of corrupted robot descriptions (URDF and MJCF), and the expected outcome.

Every case is a set of files written into a temporary folder and loaded with
``pcontrol.load_robot``; it either raises a :class:`pcontrol.PControlError` whose message
holds given words (and the file and line for file errors), or is a documented acceptance
whose loaded numbers are compared with the file's. The cases are generated, not written
one by one, family by family (each in its own module: :mod:`numeric_cases`,
:mod:`structure_cases`, :mod:`include_cases`, :mod:`accepted_cases`; the shared pieces in
:mod:`description_cases`):

* :func:`numeric_cases`: every numeric attribute pcontrol, urdfdom or Pinocchio reads, set
  to NaN, inf, text, the wrong count, a number beyond the range of a double, hexadecimal;
* :func:`range_cases`: values out of their range (negative masses, efforts, armatures,
  inverted limits, zero axes, 1e300 masses, non-physical inertias);
* :func:`structure_cases`: structural errors (urdfdom's five failures, trees, unknown and
  misspelled pcontrol elements and attributes, MJCF elements Pinocchio ignores);
* :func:`include_cases`: ``pcontrol:include`` and MJCF ``<include>``: traversal, absolute
  paths, symbolic links, allow-lists, and corrupted included files carrying a ``SECRET_``
  marker that no message may repeat;
* :func:`entity_cases`: XML entity attacks;
* :func:`file_cases`: missing files, folders, over-long names, wrong suffixes;
* :func:`accepted_cases`: what loads, each with the reason and a check of its numbers.
"""

from __future__ import annotations

from accepted_cases import accepted_cases
from description_cases import Case
from include_cases import include_cases
from numeric_cases import numeric_cases, range_cases
from structure_cases import entity_cases, file_cases, structure_cases

__all__ = ["Case", "catalogue"]


def catalogue() -> list[Case]:
    """Every case."""
    return [
        *numeric_cases(),
        *range_cases(),
        *structure_cases(),
        *include_cases(),
        *entity_cases(),
        *file_cases(),
        *accepted_cases(),
    ]
