"""Corrupted numbers and values out of range (see ``corrupted_descriptions.py``)."""

from __future__ import annotations

import re

from description_cases import MJCF_TEXT, URDF_TEXT, Case, edit, line_of, replace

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
        ("izz-negative", "inertia", "izz", "-0.0015625", ("non-physical", "semi-definite")),
        ("ixy-not-psd", "inertia", "ixy", "0.01", ("non-physical", "semi-definite")),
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
            ("semi-definite",),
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
