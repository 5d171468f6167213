# ruff: noqa: E501 - the cases hold XML fragments, clearer on one line each
"""A generated catalogue of corrupted robot descriptions (URDF and MJCF), and the expected outcome.

Every case is a set of files written into a temporary folder and loaded with
``pcontrol.load_robot``; it either raises a :class:`pcontrol.PControlError` whose message
holds given words (and the file and line for file errors), or is a documented acceptance
whose loaded numbers are compared with the file's. The cases are generated, not written
one by one:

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

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pcontrol.robots import robot_directory

URDF_TEXT = (robot_directory() / "redundant_2dof.urdf").read_text()
MJCF_TEXT = (robot_directory() / "redundant_2dof.xml").read_text()
FIVE_BAR_TEXT = (robot_directory() / "five_bar.urdf").read_text()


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


# ------------------------------------------------------------------ numbers
# (tag, attribute, count, nth occurrence): count None = any number (at least one)
URDF_NUMERIC = [
    ("origin", "xyz", 3, 0),  # joint theta1's origin
    ("origin", "rpy", 3, 1),  # proximal1's inertial origin
    ("origin", "xyz", 3, 2),  # a visual origin
    ("mass", "value", 1, 0),
    *[("inertia", a, 1, 0) for a in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")],
    ("axis", "xyz", 3, 0),
    ("limit", "lower", 1, 0),
    ("limit", "upper", 1, 0),
    ("limit", "effort", 1, 0),
    ("limit", "velocity", 1, 0),
    ("pcontrol:actuator", "effort", 1, 0),
    ("pcontrol:actuator", "armature", 1, 1),
    ("pcontrol:gravity", "xyz", 3, 0),
    ("pcontrol:joint", "position", 1, 2),
    ("pcontrol:variant", "gravity", 3, 0),
    ("pcontrol:variant", "effort", 1, 0),
]
# inserted into the seed URDF so that they can be corrupted
URDF_INSERTED = {
    "dynamics": (
        '<axis xyz="0 0 1"/>',
        '<axis xyz="0 0 1"/><dynamics damping="0.1" friction="0.2"/>',
    ),
    "mimic": (
        '<axis xyz="0 0 1"/>',
        '<axis xyz="0 0 1"/><mimic joint="theta2" multiplier="1" offset="0"/>',
    ),
    "box": ('<cylinder radius="0.005" length="0.25"/>', '<box size="0.01 0.01 0.25"/>'),
}
URDF_NUMERIC_INSERTED = [
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
]
MJCF_NUMERIC = [
    ("inertial", "mass", 1, 0),
    ("inertial", "diaginertia", 3, 0),
    ("inertial", "pos", 3, 1),
    ("body", "pos", 3, 1),
    ("body", "euler", 3, 0),
    ("joint", "axis", 3, 0),
    ("joint", "ref", 1, 1),
    ("joint", "armature", 1, 0),
    ("geom", "size", (1, 3), 0),
    ("geom", "fromto", 6, 0),
    ("geom", "mass", 1, 2),
    ("site", "pos", 3, 0),
    ("connect", "anchor", 3, 0),
    ("motor", "gear", (1, 6), 0),
    ("motor", "ctrlrange", 2, 1),
    ("key", "qpos", 6, 0),
    ("option", "gravity", 3, 0),
    ("option", "timestep", 1, 0),
    ("numeric", "data", None, 0),
]
MJCF_INSERTED = {
    "fullinertia": (
        'diaginertia="3.75e-06 0.0015625 0.0015625"',
        'fullinertia="3.75e-06 0.0015625 0.0015625 0 0 0"',
    ),
    "quat": ('euler="0 0 1.0"', 'quat="0.8775825618903728 0 0 0.479425538604203"'),
    "range": ('armature="0.002"', 'armature="0.002" range="-6 6"'),
    "damping": ('armature="0.002"', 'armature="0.002" damping="0.01"'),
    "frictionloss": ('armature="0.002"', 'armature="0.002" frictionloss="0.01"'),
    "forcerange": ('gear="1" ctrlrange="-1 1"', 'gear="1" forcerange="-1 1"'),
}
MJCF_NUMERIC_INSERTED = [
    ("inertial", "fullinertia", 6),
    ("body", "quat", 4),
    ("joint", "range", 2),
    ("joint", "damping", 1),
    ("joint", "frictionloss", 1),
    ("motor", "forcerange", 2),
]


def _values(count) -> list[tuple[str, str, str]]:
    """(kind, value, expected words) of the bad values of an attribute with ``count``."""
    n = count if isinstance(count, int) else (count[0] if count else 1)
    if count is None:
        n = 2
    good = ["0.5"] * n
    out = [
        ("nan", " ".join(["nan", *good[1:]]), "is not finite"),
        ("inf", " ".join([*good[:-1], "-inf"]), "is not finite"),
        ("text", " ".join(["heavy", *good[1:]]), "is not a list of numbers"),
    ]
    if count is None:
        out.append(("count", "", "needs at least 1 number"))
    else:
        high = count if isinstance(count, int) else count[1]
        out.append(("count", " ".join(["0.5"] * (high + 1)), "needs"))
    return out


def numeric_cases() -> list[Case]:
    """Every numeric attribute set to NaN / inf / text / the wrong count (and a few more)."""
    cases = []
    for tag, attribute, count, nth in URDF_NUMERIC:
        local = tag.split(":")[-1]
        for kind, value, words in _values(count):
            text, line = edit(URDF_TEXT, tag, attribute, value, nth)
            cases.append(
                Case(
                    f"urdf-{local}-{attribute}-{nth}-{kind}",
                    {"robot.urdf": text},
                    "robot.urdf",
                    (f"<{local} {attribute}", words),
                    line,
                )
            )
    for tag, attribute, count in URDF_NUMERIC_INSERTED:
        base = URDF_TEXT
        if tag in URDF_INSERTED:
            base = replace(base, *URDF_INSERTED[tag])
        for kind, value, words in _values(count):
            text, line = edit(base, tag, attribute, value)
            cases.append(
                Case(
                    f"urdf-{tag}-{attribute}-{kind}",
                    {"robot.urdf": text},
                    "robot.urdf",
                    (f"<{tag} {attribute}", words),
                    line,
                )
            )
    for tag, attribute, count, nth in MJCF_NUMERIC:
        for kind, value, words in _values(count):
            text, line = edit(MJCF_TEXT, tag, attribute, value, nth)
            cases.append(
                Case(
                    f"mjcf-{tag}-{attribute}-{nth}-{kind}",
                    {"robot.xml": text},
                    "robot.xml",
                    (f"<{tag} {attribute}", words),
                    line,
                )
            )
    for tag, attribute, count in MJCF_NUMERIC_INSERTED:
        base = replace(MJCF_TEXT, *MJCF_INSERTED[attribute])
        for kind, value, words in _values(count):
            text, line = edit(base, tag, attribute, value)
            cases.append(
                Case(
                    f"mjcf-{tag}-{attribute}-{kind}",
                    {"robot.xml": text},
                    "robot.xml",
                    (f"<{tag} {attribute}", words),
                    line,
                )
            )
    # numbers beyond a double, hexadecimal, digit separators, empty
    for fmt, text, tag, attribute in (
        ("urdf", URDF_TEXT, "mass", "value"),
        ("mjcf", MJCF_TEXT, "inertial", "mass"),
    ):
        name = "robot.urdf" if fmt == "urdf" else "robot.xml"
        for kind, value, words in (
            ("overflow", "1e400", "not finite"),
            ("hex", "0x1p-2", "not a list of numbers"),
            ("separator", "1_000", "not a list of numbers"),
            ("comma", "0,3", "not a list of numbers"),
            ("empty", "", "needs 1 number"),
        ):
            edited, line = edit(text, tag, attribute, value)
            cases.append(
                Case(f"{fmt}-{tag}-{attribute}-{kind}", {name: edited}, name, (words,), line)
            )
    return cases


# ------------------------------------------------------------------ ranges and physics
def range_cases() -> list[Case]:
    """Values out of their range, non-physical inertials, 1e300 masses."""
    cases = []
    urdf = [
        ("mass-negative", "mass", "value", "-0.3", ("non-physical inertial", "mass -0.3 < 0")),
        ("mass-1e300", "mass", "value", "1e300", ("beyond the supported magnitude",)),
        ("inertia-1e30", "inertia", "izz", "1e30", ("beyond the supported magnitude",)),
        ("origin-1e13", "origin", "xyz", "1e13 0 0", ("beyond the supported magnitude",)),
        ("izz-negative", "inertia", "izz", "-0.0015625", ("non-physical", "not PSD")),
        ("ixy-not-psd", "inertia", "ixy", "0.01", ("non-physical", "not PSD")),
        ("triangle", "inertia", "ixx", "0.01", ("non-physical", "triangle inequality")),
        ("effort-negative", "limit", "effort", "-1", ("<limit effort", "must be >= 0")),
        ("velocity-negative", "limit", "velocity", "-1", ("<limit velocity", "must be >= 0")),
        ("axis-zero", "axis", "xyz", "0 0 0", ("<axis xyz", "zero vector")),
        ("actuator-effort-negative", "pcontrol:actuator", "effort", "-1", ("must be >= 0",)),
        ("armature-negative", "pcontrol:actuator", "armature", "-0.1", ("must be >= 0",)),
        ("variant-effort-negative", "pcontrol:variant", "effort", "-5", ("must be >= 0",)),
    ]
    for name, tag, attribute, value, words in urdf:
        text, line = edit(URDF_TEXT, tag, attribute, value)
        cases.append(Case(f"urdf-{name}", {"robot.urdf": text}, "robot.urdf", words, line))
    # zero mass with a nonzero inertia (not a massless frame link)
    text, line = edit(URDF_TEXT, "mass", "value", "0")
    cases.append(
        Case(
            "urdf-zero-mass-with-inertia",
            {"robot.urdf": text},
            "robot.urdf",
            ("zero mass with a nonzero rotational inertia",),
            line,
        )
    )
    # the limit's lower above its upper
    text, line = edit(URDF_TEXT, "limit", "lower", "7")
    cases.append(
        Case(
            "urdf-limit-inverted", {"robot.urdf": text}, "robot.urdf", ("lower above upper",), line
        )
    )
    # an actuator's lower limit above its upper one
    text = replace(
        URDF_TEXT,
        '<pcontrol:actuator joint="theta1" effort="1.0"',
        '<pcontrol:actuator joint="theta1" lower="1" upper="-1"',
    )
    cases.append(
        Case(
            "urdf-actuator-inverted",
            {"robot.urdf": text},
            "robot.urdf",
            ("lower limit 1 above its upper limit -1",),
            line_of(text, '<pcontrol:actuator joint="theta1"'),
        )
    )
    # every mass zero and no armature: M_bar = 0
    text = re.sub(r'<mass value="[^"]*"/>', '<mass value="0"/>', URDF_TEXT)
    text = re.sub(r'(i[xyz]{2})="[^"]*"', r'\1="0"', text)
    text = text.replace('armature="0.002"', 'armature="0"')
    cases.append(
        Case(
            "urdf-all-massless",
            {"robot.urdf": text},
            "robot.urdf",
            ("reduced mass matrix", "not positive definite"),
        )
    )
    mjcf = [
        (
            "mass-negative",
            "inertial",
            "mass",
            "-0.3",
            ("<inertial mass", "must be >= 0", "allow_nonphysical does not apply"),
        ),
        ("mass-1e300", "inertial", "mass", "1e300", ("beyond the supported magnitude",)),
        (
            "diaginertia-negative",
            "inertial",
            "diaginertia",
            "-1e-6 0.0015625 0.0015625",
            ("must be >= 0",),
        ),
        ("triangle", "inertial", "diaginertia", "0.001 0.001 0.005", ("triangle inequality",)),
        ("zero-mass-inertia", "inertial", "mass", "0", ("zero mass with a nonzero",)),
        ("armature-negative", "joint", "armature", "-0.002", ("<joint armature", ">= 0")),
        ("axis-zero", "joint", "axis", "0 0 0", ("zero vector",)),
        ("geom-mass-negative", "geom", "mass", "-1", ("<geom mass", ">= 0")),
        ("timestep-zero", "option", "timestep", "0", ("<option timestep", "must be >=")),
        ("ctrlrange-inverted", "motor", "ctrlrange", "1 -1", ("lower bound above its upper",)),
    ]
    for name, tag, attribute, value, words in mjcf:
        text, line = edit(MJCF_TEXT, tag, attribute, value)
        cases.append(Case(f"mjcf-{name}", {"robot.xml": text}, "robot.xml", words, line))
    for name, old, new, words in (
        (
            "fullinertia-not-psd",
            'diaginertia="3.75e-06 0.0015625 0.0015625"',
            'fullinertia="0.01 0.02 0.03 0.1 0.002 0.003"',
            ("not PSD",),
        ),
        (
            "two-orientations",
            'euler="0 0 1.0"',
            'euler="0 0 1.0" quat="1 0 0 0"',
            ("2 orientations",),
        ),
        ("quat-zero", 'euler="0 0 1.0"', 'quat="0 0 0 0"', ("zero vector",)),
        (
            "range-inverted",
            'armature="0.002"',
            'armature="0.002" range="1 -1"',
            ("lower bound above its upper",),
        ),
        (
            "damping-negative",
            'armature="0.002"',
            'armature="0.002" damping="-1"',
            ("<joint damping", ">= 0"),
        ),
        (
            "density-negative",
            'size="0.005" mass="0"',
            'size="0.005" density="-1"',
            ("<geom density", ">= 0"),
        ),
        (
            "inertial-both",
            'diaginertia="3.75e-06 0.0015625 0.0015625"',
            'diaginertia="3.75e-06 0.0015625 0.0015625" fullinertia="1 1 1 0 0 0"',
            ("exactly one of diaginertia and fullinertia",),
        ),
        (
            "inertial-neither",
            ' diaginertia="3.75e-06 0.0015625 0.0015625"',
            "",
            ("exactly one of diaginertia and fullinertia",),
        ),
    ):
        text = replace(MJCF_TEXT, old, new)
        cases.append(
            Case(
                f"mjcf-{name}",
                {"robot.xml": text},
                "robot.xml",
                words,
                line_of(text, new.strip() or 'mass="0.3"'),
            )
        )
    return cases


# ------------------------------------------------------------------ structure
def _urdf(old: str, new: str, count: int = 1) -> str:
    return replace(URDF_TEXT, old, new, count)


LINES = {
    # the loops cannot close near the home guess: the error points at <pcontrol:home>
    "loop-cannot-close": line_of(URDF_TEXT, "<pcontrol:home>"),
    "independent-count": line_of(URDF_TEXT, "<pcontrol:reference"),
}


def structure_cases() -> list[Case]:
    """Structural errors of URDF and MJCF, unknown and misspelled pcontrol names."""
    cases = []

    def add(name, text, words, fragment=None, fmt="urdf", line=None, error="PControlError"):
        file = "robot.urdf" if fmt == "urdf" else "robot.xml"
        if fragment is not None:
            line = line_of(text, fragment)
        cases.append(Case(f"{fmt}-{name}", {file: text}, file, words, line, error=error))

    # urdfdom's five failures, each saying what is wrong
    add(
        "missing-link",
        _urdf('<child link="distal1"/>', '<child link="distalX"/>'),
        ("child link 'distalX' is not defined",),
        '<child link="distalX"/>',
    )
    add(
        "duplicate-link",
        _urdf('<link name="tip1"/>', '<link name="tip1"/>\n  <link name="tip1"/>'),
        ("link 'tip1' is defined twice",),
        None,
        line=line_of(URDF_TEXT, '<link name="tip1"/>') + 1,
    )
    add(
        "bad-joint-type",
        _urdf('<joint name="theta1" type="revolute">', '<joint name="theta1" type="revolut">'),
        ("unknown type 'revolut'", "valid types"),
        '<joint name="theta1"',
    )
    add(
        "bad-origin",
        _urdf('<origin xyz="0.25 0 0" rpy="0 0 0"/>', '<origin xyz="0.25 0" rpy="0 0 0"/>'),
        ("<origin xyz", "needs 3 numbers, got 2"),
        '<origin xyz="0.25 0"',
    )
    add(
        "no-robot-name",
        _urdf('<robot name="redundant_2dof"', "<robot"),
        ("<robot> needs a non-empty 'name'",),
        "<robot xmlns",
    )
    # more structure
    add(
        "duplicate-joint",
        _urdf('<joint name="tip1_joint" type="fixed">', '<joint name="theta1" type="fixed">'),
        ("joint 'theta1' is defined twice",),
        '<joint name="theta1" type="fixed">',
    )
    add(
        "no-parent",
        _urdf('<parent link="proximal1"/>', ""),
        ("needs exactly one <parent",),
        '<joint name="phi1"',
    )
    add(
        "self-joint",
        _urdf('<child link="distal1"/>', '<child link="proximal1"/>'),
        ("already has a parent",),
        '<joint name="phi1"',
    )
    add(
        "two-parents",
        _urdf('<child link="tip1"/>', '<child link="distal2"/>'),
        ("already has a parent",),
        None,
        line=None,
    )
    add(
        "two-roots",
        _urdf('<link name="base"/>', '<link name="base"/>\n  <link name="island"/>'),
        ("2 trees", "island"),
        "<robot ",
    )
    add(
        "unknown-geometry",
        _urdf('<cylinder radius="0.005" length="0.25"/>', '<cone radius="0.005"/>'),
        ("<geometry> with one of box",),
        "<geometry><cone",
    )
    add(
        "visual-without-geometry",
        _urdf('<geometry><cylinder radius="0.005" length="0.25"/></geometry>', ""),
        ("needs a <geometry>",),
        None,
    )
    add(
        "revolute-without-limit",
        _urdf(
            '<limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0" velocity="20.0"/>',
            "",
        ),
        ("needs <limit effort=... velocity=...>",),
        '<joint name="theta1"',
    )
    add(
        "limit-without-velocity",
        _urdf(' effort="1.0" velocity="20.0"/>', ' effort="1.0"/>'),
        ("needs <limit effort=... velocity=...>",),
        '<limit lower="-6.283185307179586" upper="6.283185307179586" effort="1.0"/>',
    )
    add(
        "link-without-name",
        _urdf('<link name="tip1"/>', "<link/>"),
        ("<link> needs the attribute 'name'",),
        "<link/>",
    )
    add(
        "mass-without-value",
        _urdf('<mass value="0.3"/>', "<mass/>"),
        ("<mass> needs the attribute 'value'",),
        "<mass/>",
    )
    add(
        "inertia-missing-ixy",
        _urdf('ixy="0" ixz="0" iyy="0.0015625"', 'ixz="0" iyy="0.0015625"'),
        ("<inertia> needs the attribute 'ixy'",),
        'ixz="0" iyy="0.0015625"',
    )
    add(
        "inertial-without-inertia",
        re.sub(r"<inertia [^>]*/>", "", URDF_TEXT, count=1),
        ("needs <mass> and <inertia>",),
        None,
    )
    add("root-not-robot", "<?xml version='1.0'?>\n<mujoco/>", ("not a URDF file",))
    add("malformed", _urdf("</robot>", ""), ("malformed XML",))
    add("empty", "", ("malformed XML",))
    add("garbage", "\x00\x01\x02 not xml", ("malformed XML",))
    # what only urdfdom checks: its words, and the line of the link it names
    add(
        "urdfdom-mesh-without-filename",
        _urdf('<cylinder radius="0.005" length="0.25"/>', "<mesh/>"),
        ("urdfdom", "Mesh must contain a filename attribute"),
        '<link name="proximal1">',
    )
    # pcontrol's own elements and attributes
    for name, old, new, words in (
        (
            "unknown-element",
            "<pcontrol:gravity",
            "<pcontrol:gravitation",
            ("unknown element <gravitation>", "valid elements"),
        ),
        (
            "misspelled-effort",
            'effort="1.0" armature',
            'effrot="1.0" armature',
            ("unknown attribute 'effrot'", "effort, lower, upper, armature"),
        ),
        (
            "misspelled-armature",
            'armature="0.002"',
            'armatur="0.002"',
            ("unknown attribute 'armatur'", "armature"),
        ),
        (
            "misspelled-frame",
            'frame1="tip1" frame2="tip2"',
            'frame_1="tip1" frame2="tip2"',
            ("unknown attribute 'frame_1'", "frame1"),
        ),
        (
            "misspelled-position",
            'position="1.0"',
            'positon="1.0"',
            ("unknown attribute 'positon'", "name, position"),
        ),
        (
            "misspelled-joints",
            'joints="theta1 theta2"',
            'jionts="theta1 theta2"',
            ("unknown attribute 'jionts'", "joints"),
        ),
        (
            "misspelled-xyz",
            "<pcontrol:gravity xyz=",
            "<pcontrol:gravity xzy=",
            ("unknown attribute 'xzy'", "xyz"),
        ),
        (
            "misspelled-amplitude",
            'amplitude="0.2 0.2"',
            'amplitud="0.2 0.2"',
            ("unknown attribute 'amplitud'", "amplitude"),
        ),
        (
            "unknown-home-child",
            '<pcontrol:joint name="theta1" position="1.0"/>',
            '<pcontrol:joints name="theta1" position="1.0"/>',
            ("unknown element <joints> in <pcontrol:home>",),
        ),
        (
            "attribute-on-chain",
            "<pcontrol:closed_chain>",
            '<pcontrol:closed_chain version="2">',
            ("unknown attribute 'version'",),
        ),
        (
            "duplicate-gravity",
            '<pcontrol:gravity xyz="0 0 -9.81"/>',
            '<pcontrol:gravity xyz="0 0 -9.81"/><pcontrol:gravity xyz="0 0 -1"/>',
            ("given twice",),
        ),
        (
            "duplicate-actuator",
            '<pcontrol:actuator joint="theta2"',
            '<pcontrol:actuator joint="theta1"',
            ("actuated twice",),
        ),
        ("duplicate-loop", 'name="loop13"', 'name="loop12"', ("loop 'loop12' given twice",)),
        (
            "duplicate-home-joint",
            '<pcontrol:joint name="phi1"',
            '<pcontrol:joint name="theta1"',
            ("given twice",),
        ),
        (
            "effort-and-lower",
            'effort="1.0" armature',
            'effort="1.0" lower="-1" armature',
            ("both effort and lower/upper",),
        ),
        (
            "lower-without-upper",
            'joint="theta1" effort="1.0"',
            'joint="theta1" lower="-1"',
            ("needs the attribute 'upper'",),
        ),
        (
            "unknown-actuated-joint",
            'actuator joint="theta3"',
            'actuator joint="theta_3"',
            ("unknown joint 'theta_3'", "theta3"),
        ),
        ("unknown-frame", 'frame2="tip3"', 'frame2="tip_3"', ("unknown frame 'tip_3'",)),
        (
            "unknown-independent",
            'joints="theta1 theta2"',
            'joints="theta1 theta9"',
            ("unknown joint 'theta9'",),
        ),
        (
            "unknown-home-joint",
            '<pcontrol:joint name="phi3"',
            '<pcontrol:joint name="phi9"',
            ("unknown joint 'phi9'",),
        ),
        (
            "loop-type",
            'type="point" frame1="tip1" frame2="tip2"',
            'type="hinge" frame1="tip1" frame2="tip2"',
            ("unknown closure type 'hinge'",),
        ),
        (
            "loop-rows",
            'rows="x y"/>\n    <pcontrol:loop',
            'rows="x q"/>\n    <pcontrol:loop',
            ("invalid rows",),
        ),
        (
            "loop-same-body",
            'frame1="tip1" frame2="tip2"',
            'frame1="tip1" frame2="end_effector"',
            ("same body",),
        ),
        (
            "reference-count",
            'amplitude="0.2 0.2" frequency="5 8"',
            'amplitude="0.2 0.2 0.2" frequency="5 8 9"',
            ("3 amplitudes for 2",),
        ),
        (
            "frequency-count",
            'frequency="5 8"',
            'frequency="5"',
            ("<reference frequency", "needs 2"),
        ),
        (
            "loop-cannot-close",
            'origin xyz="0.225 -0.39 0"',
            'origin xyz="0.225 -2.39 0"',
            ("cannot close",),
        ),
        (
            "too-few-actuators",
            '<pcontrol:actuator joint="theta2" effort="1.0" armature="0.002"/>\n    <pcontrol:actuator joint="theta3" effort="1.0" armature="0.002"/>',
            "",
            ("1 actuators for 2 degrees of freedom",),
        ),
        (
            "independent-count",
            'joints="theta1 theta2"',
            'joints="theta1"',
            ("2 amplitudes for 1 independent",),
        ),
        ("empty-loop-name", 'name="loop12"', 'name=""', ("empty attribute 'name'",)),
    ):
        text = _urdf(old, new)
        line = _line_at(URDF_TEXT, old) if new.strip() else None
        add(name, text, words, line=LINES.get(name, line))
    text = _urdf('<pcontrol:independent joints="theta1 theta2"/>', "")
    text = replace(
        text, 'amplitude="0.2 0.2" frequency="5 8"', 'amplitude="0.2 0.2 0.2" frequency="5 8 9"'
    )
    add(
        "reference-count-at-build",
        text,
        ("reference amplitude must have shape (2,)",),
        "<pcontrol:reference",
    )
    # no closed-chain element, two of them
    start = URDF_TEXT.index("<pcontrol:closed_chain>")
    end = URDF_TEXT.index("</pcontrol:closed_chain>") + len("</pcontrol:closed_chain>")
    add(
        "no-closed-chain",
        URDF_TEXT[:start] + URDF_TEXT[end:],
        ("exactly one <pcontrol:closed_chain>", "closures="),
    )
    chain = URDF_TEXT[start:end]
    add("two-closed-chains", URDF_TEXT.replace(chain, chain + "\n" + chain), ("found 2",))
    # MJCF structure
    mj = MJCF_TEXT
    for name, old, new, words in (
        (
            "frame",
            '<body name="proximal2"',
            '<frame pos="1 0 0"/>\n      <body name="proximal2"',
            ("<frame> is not supported",),
        ),
        (
            "weld",
            '<connect name="loop13"',
            '<weld body1="distal1" body2="distal3"/>\n    <connect name="loop13"',
            ("<weld> is not supported",),
        ),
        (
            "general-actuator",
            '<motor name="motor3"',
            '<general name="g" joint="theta3"/>\n    <motor name="motor3"',
            ("<general> is not supported",),
        ),
        (
            "position-actuator",
            '<motor name="motor3"',
            '<position name="p" joint="theta3"/>\n    <motor name="motor3"',
            ("<position> is not supported",),
        ),
        ("connect-to-world", ' body2="distal2"', "", ("connect to the world",)),
        ("unknown-body", 'body2="distal2"', 'body2="distalX"', ("unknown body 'distalX'",)),
        (
            "unknown-motor-joint",
            'joint="theta3" gear',
            'joint="theta9" gear',
            ("unknown joint 'theta9'",),
        ),
        ("two-motors", 'joint="theta3" gear', 'joint="theta2" gear', ("two motors",)),
        (
            "unknown-custom",
            'name="pcontrol:independent"',
            'name="pcontrol:independant"',
            ("unknown pcontrol custom entry", "pcontrol:independent"),
        ),
        (
            "custom-kind",
            '<numeric name="pcontrol:reference_amplitude" data="0.2 0.2"/>',
            '<text name="pcontrol:reference_amplitude" data="0.2 0.2"/>',
            ("must be a <numeric> element",),
        ),
        (
            "reference-alone",
            '<numeric name="pcontrol:reference_frequency" data="5 8"/>',
            "",
            ("go together",),
        ),
        (
            "unknown-independent",
            'data="theta1 theta2"',
            'data="theta1 theta7"',
            ("unknown joint 'theta7'",),
        ),
        (
            "bad-joint-type",
            'type="hinge" axis="0 0 1" ref="1.0"',
            'type="hingy" axis="0 0 1" ref="1.0"',
            ("<joint> type", "hinge, slide, ball, free"),
        ),
        ("duplicate-connect-name", 'name="loop13"', 'name="loop12"', ("given twice",)),
    ):
        text = replace(mj, old, new)
        add(name, text, words, fmt="mjcf", line=_line_at(mj, old) if new.strip() else None)
    add(
        "no-connect",
        replace(mj, "<equality>", "<!--").replace("</equality>", "-->"),
        ("no <equality><connect>",),
        fmt="mjcf",
    )
    add("no-motor", re.sub(r"<motor [^>]*/>", "", mj), ("no <actuator><motor",), fmt="mjcf")
    add("root-not-mujoco", "<robot name='x'/>", ("not an MJCF file",), fmt="mjcf")
    add("malformed", replace(mj, "</mujoco>", ""), ("malformed XML",), fmt="mjcf")
    add(
        "key-count",
        edit(mj, "key", "qpos", "1 2 3 4 5")[0],
        ("<key qpos>", "Keyframe size"),
        fmt="mjcf",
        line=edit(mj, "key", "qpos", "1")[1],
    )
    return cases


# ------------------------------------------------------------------ includes
EXTRA = """<?xml version="1.0"?>
<robot name="SECRET_extra">
  <link name="SECRET_root">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>
    </inertial>
  </link>
  <joint name="SECRET_joint" type="fixed">
    <parent link="SECRET_root"/>
    <child link="SECRET_tip"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="SECRET_tip"/>
</robot>
"""
_INCLUDE = '<pcontrol:include file="{file}" prefix="x_" parent="base" xyz="0 0 -0.5"/>'


def with_include(file: str, text: str = URDF_TEXT) -> str:
    """The seed URDF with an include of ``file`` (first in its closed-chain element)."""
    return replace(
        text,
        "<pcontrol:closed_chain>",
        "<pcontrol:closed_chain>\n    " + _INCLUDE.format(file=file),
    )


def _include_line() -> int:
    return line_of(with_include("extra.urdf"), "<pcontrol:include")


MJCF_PART = """<mujoco>
  <custom>
    <text name="SECRET_note" data="SECRET_data"/>
  </custom>
</mujoco>
"""


def mjcf_with_include(file: str) -> str:
    return replace(MJCF_TEXT, "<worldbody>", f'<include file="{file}"/>\n  <worldbody>')


def include_cases() -> list[Case]:
    """Contained includes; corrupted included files never quoted."""
    cases = []
    line = _include_line()
    main = with_include("extra.urdf")
    # corrupted included files: the error names the included file and its line, never its text
    corruptions = [
        ("unclosed", replace(EXTRA, "</robot>", "<SECRET_open>"), ("malformed XML", "ERR_"), None),
        (
            "attribute-without-value",
            replace(EXTRA, '<link name="SECRET_tip"/>', '<link name="SECRET_tip" SECRET_flag/>'),
            ("malformed XML",),
            15,
        ),
        ("root", "<SECRET_root/>\n", ("not a URDF",), 1),
        (
            "mass-text",
            replace(EXTRA, 'value="0.5"', 'value="SECRET_heavy"'),
            ("<mass value>", "not a list of numbers"),
            6,
        ),
        (
            "mass-nan",
            replace(EXTRA, 'value="0.5"', 'value="nan"'),
            ("<mass value>", "not finite"),
            6,
        ),
        ("mass-negative", replace(EXTRA, 'value="0.5"', 'value="-0.5"'), ("non-physical",), 6),
        ("joint-type", replace(EXTRA, 'type="fixed"', 'type="SECRET_type"'), ("unknown type",), 10),
        (
            "missing-child",
            replace(EXTRA, '<child link="SECRET_tip"/>', '<child link="SECRET_missing"/>'),
            ("is not defined",),
            12,
        ),
        (
            "duplicate-link",
            replace(
                EXTRA,
                '<link name="SECRET_tip"/>',
                '<link name="SECRET_tip"/><link name="SECRET_tip"/>',
            ),
            ("defined twice",),
            15,
        ),
        (
            "entity",
            '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY SECRET_e "SECRET_x">]>\n<robot name="&SECRET_e;"/>',
            ("entities",),
            1,
        ),
        ("binary", b"SECRET_\x00\x01\x02\xff", ("malformed XML",), None),
        (
            "geometry",
            replace(
                EXTRA,
                '<link name="SECRET_tip"/>',
                '<link name="SECRET_tip"><visual><geometry><SECRET_cone/></geometry></visual></link>',
            ),
            ("needs a <geometry>",),
            15,
        ),
    ]
    for name, text, words, inc_line in corruptions:
        cases.append(
            Case(
                f"include-{name}",
                {"robot.urdf": main, "extra.urdf": text},
                "robot.urdf",
                (*words, "included at", f"robot.urdf:{line}"),
                inc_line,
                error_file="extra.urdf",
                secret=True,
            )
        )
    # an included folder, a missing file
    cases.append(
        Case(
            "include-folder",
            {"robot.urdf": main, "extra.urdf/keep": ""},
            "robot.urdf",
            ("included file is a directory",),
            line,
            error_file="extra.urdf",
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-missing",
            {"robot.urdf": main},
            "robot.urdf",
            ("included file not found",),
            line,
            error_file="extra.urdf",
        )
    )
    # containment
    outside = {
        "robot/robot.urdf": with_include("../outside/extra.urdf"),
        "outside/extra.urdf": EXTRA,
    }
    cases.append(
        Case(
            "include-traversal",
            outside,
            "robot/robot.urdf",
            ("resolves outside the folders", "include_roots"),
            line,
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-absolute",
            {
                "robot/robot.urdf": with_include("{dir}/outside/extra.urdf"),
                "outside/extra.urdf": EXTRA,
            },
            "robot/robot.urdf",
            ("resolves outside the folders",),
            line,
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-etc",
            {"robot.urdf": with_include("/etc/passwd")},
            "robot.urdf",
            ("resolves outside the folders",),
            line,
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-symlink-out",
            {"robot/robot.urdf": main, "outside/extra.urdf": EXTRA},
            "robot/robot.urdf",
            ("resolves outside the folders",),
            line,
            secret=True,
            setup=lambda d: (d / "robot" / "extra.urdf").symlink_to(d / "outside" / "extra.urdf"),
        )
    )
    cases.append(
        Case(
            "include-package-traversal",
            {
                "robot.urdf": replace(
                    main,
                    'file="extra.urdf"',
                    'package="example-robot-data" file="../../../../../../etc/passwd"',
                )
            },
            "robot.urdf",
            ("resolves outside the folders",),
            line,
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-unknown-package",
            {
                "robot.urdf": replace(
                    main, 'file="extra.urdf"', 'package="robots" file="extra.urdf"'
                )
            },
            "robot.urdf",
            ("unknown package 'robots'",),
            error="UnknownNameError",
        )
    )
    cases.append(
        Case(
            "include-unknown-attribute",
            {
                "robot.urdf": replace(main, 'prefix="x_"', 'prefix="x_" pakage="p"'),
                "extra.urdf": EXTRA,
            },
            "robot.urdf",
            ("unknown attribute 'pakage'", "package, file, prefix"),
            line,
        )
    )
    cases.append(
        Case(
            "include-prefix-clash",
            {
                "robot.urdf": replace(main, 'prefix="x_"', 'prefix=""'),
                "extra.urdf": EXTRA.replace("SECRET_tip", "tip1"),
            },
            "robot.urdf",
            ("repeats the names",),
            line,
            secret=True,
        )
    )
    cases.append(
        Case(
            "include-parent",
            {"robot.urdf": replace(main, 'parent="base"', 'parent="floor"'), "extra.urdf": EXTRA},
            "robot.urdf",
            ("unknown link 'floor'",),
            error="UnknownNameError",
        )
    )
    cases.append(
        Case(
            "include-xyz",
            {
                "robot.urdf": replace(main, 'xyz="0 0 -0.5"', 'xyz="0 nan -0.5"'),
                "extra.urdf": EXTRA,
            },
            "robot.urdf",
            ("<include xyz", "not finite"),
            line,
        )
    )
    # MJCF includes
    mline = line_of(mjcf_with_include("part.xml"), "<include")
    for name, text, words, inc_line in (
        ("root", "<SECRET_root/>", ("not MJCF",), 1),
        ("malformed", "<mujoco><SECRET_x></mujoco>", ("malformed XML",), 1),
        (
            "mass",
            '<mujoco><worldbody><body name="SECRET_b"><inertial mass="SECRET_m" diaginertia="1 1 1"/></body></worldbody></mujoco>',
            ("<inertial mass>", "not a list of numbers"),
            1,
        ),
        (
            "frame",
            "<mujoco><worldbody><frame/></worldbody></mujoco>",
            ("<frame> is not supported",),
            1,
        ),
        (
            "custom",
            '<mujoco><custom><text name="pcontrol:SECRET" data="x"/></custom></mujoco>',
            ("unknown pcontrol custom entry",),
            1,
        ),
    ):
        cases.append(
            Case(
                f"mjcf-include-{name}",
                {"robot.xml": mjcf_with_include("part.xml"), "part.xml": text},
                "robot.xml",
                (*words, f"robot.xml:{mline}"),
                inc_line,
                error_file="part.xml",
                secret=name != "custom",
            )
        )
    cases.append(
        Case(
            "mjcf-include-missing",
            {"robot.xml": mjcf_with_include("part.xml")},
            "robot.xml",
            ("included file not found",),
            mline,
            error_file="part.xml",
        )
    )
    cases.append(
        Case(
            "mjcf-include-traversal",
            {"m/robot.xml": mjcf_with_include("../part.xml"), "part.xml": MJCF_PART},
            "m/robot.xml",
            ("resolves outside the folders",),
            mline,
            secret=True,
        )
    )
    cases.append(
        Case(
            "mjcf-include-twice",
            {
                "robot.xml": replace(
                    mjcf_with_include("part.xml"),
                    "<worldbody>",
                    '<include file="part.xml"/>\n  <worldbody>',
                ),
                "part.xml": MJCF_PART,
            },
            "robot.xml",
            ("included twice",),
        )
    )
    cases.append(
        Case(
            "mjcf-include-self",
            {"robot.xml": mjcf_with_include("robot.xml")},
            "robot.xml",
            ("included twice",),
            mline,
        )
    )
    return cases


# ------------------------------------------------------------------ entities
def entity_cases() -> list[Case]:
    """XML entity attacks: refused before anything is expanded or read."""
    laughs = (
        '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa">'
        '<!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;"><!ENTITY c "&b;&b;&b;&b;&b;&b;&b;&b;&b;&b;">'
        '<!ENTITY d "&c;&c;&c;&c;&c;&c;&c;&c;&c;&c;">]>\n'
    )
    body = URDF_TEXT.split("?>", 1)[1]
    cases = [
        Case(
            "entity-laughs",
            {"robot.urdf": laughs + body.replace('name="redundant_2dof"', 'name="&d;"')},
            "robot.urdf",
            ("entities",),
            1,
        ),
        Case(
            "entity-external-file",
            {
                "robot.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                + body.replace('name="redundant_2dof"', 'name="&x;"')
            },
            "robot.urdf",
            ("external entity",),
            secret=True,
        ),
        Case(
            "entity-parameter",
            {
                "robot.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;]>\n'
                + body
            },
            "robot.urdf",
            ("entities",),
        ),
        Case(
            "entity-internal-text",
            {
                "robot.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot [<!ENTITY m "0.3">]>\n'
                + body.replace('<mass value="0.3"/>', '<mass value="&m;"/>', 1)
            },
            "robot.urdf",
            ("entities",),
        ),
        Case(
            "entity-mjcf",
            {
                "robot.xml": '<!DOCTYPE mujoco [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n'
                + MJCF_TEXT.replace('model="redundant_2dof"', 'model="&x;"')
            },
            "robot.xml",
            ("external entity",),
        ),
    ]
    return cases


# ------------------------------------------------------------------ files
def file_cases() -> list[Case]:
    """Missing files, folders, over-long names, suffixes that say nothing."""
    return [
        Case("file-missing", {}, "nope.urdf", ("not found",), error_file="nope.urdf"),
        Case(
            "file-directory",
            {"dir.urdf/keep": ""},
            "dir.urdf",
            ("is a directory, not a file",),
            error_file="dir.urdf",
        ),
        Case("file-name-too-long", {}, "x" * 300 + ".urdf", ("too long",)),
        Case("file-suffix", {"robot.txt": URDF_TEXT}, "robot.txt", ("cannot tell the format",)),
        Case("file-mjcf-as-urdf", {"robot.urdf": MJCF_TEXT}, "robot.urdf", ("not a URDF file",)),
    ]


# ------------------------------------------------------------------ acceptances
def _body_mass(robot, joint: str) -> float:
    return float(robot.model.inertias[robot.model.getJointId(joint)].mass)


def _close(a, b, tol=1e-15) -> None:
    assert np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)).max() <= tol, (a, b)


def accepted_cases() -> list[Case]:
    """What loads, each with the reason and a check that the loaded numbers are the file's."""
    cases = []

    def add(name, files, main, reason, verify, **options):
        cases.append(
            Case(f"accept-{name}", files, main, accept=reason, verify=verify, options=options)
        )

    for value, reason in (
        (
            " 0.3 ",
            "surrounding spaces separate numbers; urdfdom would drop the inertial, "
            "pcontrol writes the canonical 0.3",
        ),
        ("3e-1", "scientific notation"),
        ("+0.3", "an explicit sign"),
        ("0.30000", "trailing zeros"),
    ):
        text, _ = edit(URDF_TEXT, "mass", "value", value)
        add(
            f"mass-{value.strip()}",
            {"robot.urdf": text},
            "robot.urdf",
            reason,
            lambda r: _close(_body_mass(r, "theta1"), 0.3),
        )
    text = re.sub(
        r'(<link name="end_effector">.*?<mass value=")0.3', r"\g<1>0", URDF_TEXT, flags=re.S
    )
    add(
        "massless-frame-link",
        {"robot.urdf": text},
        "robot.urdf",
        "a massless frame link (mass exactly 0, no inertia) is physical",
        lambda r: _close(_body_mass(r, "phi1"), 0.2),
    )
    text = re.sub(r'<mass value="[^"]*"/>', '<mass value="0"/>', URDF_TEXT)
    text = re.sub(r'(i[xyz]{2})="[^"]*"', r'\1="0"', text)
    add(
        "all-massless-with-rotors",
        {"robot.urdf": text},
        "robot.urdf",
        "massless links with rotor inertia: M_bar = J^T diag(armature) J is positive definite",
        lambda r: _close(r.parameters[: 10 * r.n], 0.0),
    )
    text, _ = edit(URDF_TEXT, "axis", "xyz", "0 0 2")
    add(
        "axis-not-unit",
        {"robot.urdf": text},
        "robot.urdf",
        "URDF axes are directions: urdfdom normalises (0, 0, 2) to (0, 0, 1)",
        lambda r: _close(r.state(r.home).J, _seed().state(_seed().home).J, 1e-12),
    )
    text, _ = edit(URDF_TEXT, "limit", "effort", "1e300")
    add(
        "effort-1e300",
        {"robot.urdf": text},
        "robot.urdf",
        "limits may be any finite number (compared, never multiplied)",
        lambda r: _close(r.model.effortLimit[0], 1e300),
    )
    text, _ = edit(URDF_TEXT, "limit", "lower", "6.283185307179586")
    add(
        "limit-equal",
        {"robot.urdf": text},
        "robot.urdf",
        "lower == upper is a valid range",
        lambda r: _close(r.model.lowerPositionLimit[0], 6.283185307179586),
    )
    # allow_nonphysical: loaded as written
    text, _ = edit(URDF_TEXT, "mass", "value", "-0.3")
    add(
        "negative-mass-allowed",
        {"robot.urdf": text},
        "robot.urdf",
        "allow_nonphysical=True loads a negative mass as written",
        lambda r: _close(_body_mass(r, "theta1"), -0.3),
        allow_nonphysical=True,
    )
    text, _ = edit(URDF_TEXT, "inertia", "ixx", "0.01")
    add(
        "triangle-allowed",
        {"robot.urdf": text},
        "robot.urdf",
        "allow_nonphysical=True loads an inertia breaking the triangle inequality",
        lambda r: _close(r.model.inertias[1].inertia[0, 0], 0.01),
        allow_nonphysical=True,
    )
    full = replace(
        MJCF_TEXT,
        'diaginertia="3.75e-06 0.0015625 0.0015625"',
        'fullinertia="0.02 0.02 0.03 0.001 0.002 0.003"',
    )
    add(
        "mjcf-fullinertia",
        {"robot.xml": full},
        "robot.xml",
        "MuJoCo's order ixx iyy izz ixy ixz iyz",
        lambda r: _close(
            r.model.inertias[1].inertia,
            [[0.02, 0.001, 0.002], [0.001, 0.02, 0.003], [0.002, 0.003, 0.03]],
        ),
    )
    nonpsd = replace(
        MJCF_TEXT,
        'diaginertia="3.75e-06 0.0015625 0.0015625"',
        'fullinertia="0.01 0.02 0.03 0.1 0.002 0.003"',
    )
    add(
        "mjcf-not-psd-allowed",
        {"robot.xml": nonpsd},
        "robot.xml",
        "allow_nonphysical=True loads a non-PSD fullinertia as written",
        lambda r: _close(r.model.inertias[1].inertia[0, 1], 0.1),
        allow_nonphysical=True,
    )
    text, _ = edit(MJCF_TEXT, "inertial", "mass", " 3e-1 ")
    add(
        "mjcf-mass-spaces",
        {"robot.xml": text},
        "robot.xml",
        "spaces and exponents",
        lambda r: _close(_body_mass(r, "theta1"), 0.3),
    )
    # includes that resolve where they may
    add(
        "include-sibling",
        {"robot.urdf": with_include("extra.urdf"), "extra.urdf": EXTRA},
        "robot.urdf",
        "an included file in the including file's folder",
        lambda r: r.model.existFrame("x_SECRET_tip"),
    )
    add(
        "include-subfolder",
        {"robot.urdf": with_include("parts/extra.urdf"), "parts/extra.urdf": EXTRA},
        "robot.urdf",
        "a subfolder of the including file's folder",
        lambda r: r.model.existFrame("x_SECRET_root"),
    )
    add(
        "include-allowed-traversal",
        {"robot/robot.urdf": with_include("../outside/extra.urdf"), "outside/extra.urdf": EXTRA},
        "robot/robot.urdf",
        "'..' into a folder the caller allowed (include_roots)",
        lambda r: r.model.existFrame("x_SECRET_tip"),
        include_roots=["{dir}/outside"],
    )
    add(
        "include-allowed-absolute",
        {"robot/robot.urdf": with_include("{dir}/outside/extra.urdf"), "outside/extra.urdf": EXTRA},
        "robot/robot.urdf",
        "an absolute path into a folder the caller allowed",
        lambda r: r.model.existFrame("x_SECRET_tip"),
        include_roots=["{dir}/outside"],
    )
    part = """<mujoco>
  <custom>
    <numeric name="pcontrol:reference_amplitude" data="0.1 0.1"/>
    <numeric name="pcontrol:reference_frequency" data="3 4"/>
  </custom>
</mujoco>
"""
    mj = replace(
        MJCF_TEXT,
        '<numeric name="pcontrol:reference_amplitude" data="0.2 0.2"/>\n    <numeric name="pcontrol:reference_frequency" data="5 8"/>',
        "",
    )
    add(
        "mjcf-include",
        {
            "robot.xml": replace(mj, "<worldbody>", '<include file="part.xml"/>\n  <worldbody>'),
            "part.xml": part,
        },
        "robot.xml",
        "MJCF <include> is honoured: the included reference is the robot's",
        lambda r: _close(r.reference_trajectory().frequency, [3, 4]),
    )
    add(
        "doctype-without-entities",
        {"robot.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot>\n' + URDF_TEXT.split("?>", 1)[1]},
        "robot.urdf",
        "a DOCTYPE without entity declarations declares nothing",
        lambda r: _close(r.parameters, _seed().parameters),
    )
    add(
        "external-dtd-not-loaded",
        {
            "robot.urdf": '<?xml version="1.0"?>\n<!DOCTYPE robot SYSTEM "http://example.com/robot.dtd">\n'
            + URDF_TEXT.split("?>", 1)[1]
        },
        "robot.urdf",
        "external DTDs are not loaded (no network); the document is the same",
        lambda r: _close(r.parameters, _seed().parameters),
    )
    add(
        "xinclude-ignored",
        {
            "robot.urdf": replace(
                URDF_TEXT,
                '<link name="base"/>',
                '<link name="base"/><xi:include xmlns:xi="http://www.w3.org/2001/XInclude" href="/etc/passwd" parse="text"/>',
            )
        },
        "robot.urdf",
        "XInclude is not processed: an unknown element, ignored by urdfdom like any other",
        lambda r: _close(r.parameters, _seed().parameters),
    )
    add(
        "gazebo-ignored",
        {
            "robot.urdf": replace(
                URDF_TEXT,
                '<link name="base"/>',
                '<link name="base"/><gazebo reference="base"><box size="nan"/></gazebo>',
            )
        },
        "robot.urdf",
        "gazebo elements are not read by urdfdom's model parser",
        lambda r: _close(r.parameters, _seed().parameters),
    )
    return cases


_SEED = []


def _seed():
    import pcontrol

    if not _SEED:
        _SEED.append(pcontrol.load_robot("redundant_2dof"))
    return _SEED[0]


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
