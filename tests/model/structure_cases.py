# ruff: noqa: E501 - the cases hold XML fragments, clearer on one line each
"""Structural errors, entity attacks and file errors (see ``corrupted_descriptions.py``)."""

from __future__ import annotations

import re

from description_cases import (
    MJCF_TEXT,
    URDF_TEXT,
    Case,
    _line_at,
    edit,
    line_of,
    replace,
)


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
        Case("file-suffix", {"robot.txt": URDF_TEXT}, "robot.txt", ("cannot tell its format",)),
        Case("file-mjcf-as-urdf", {"robot.urdf": MJCF_TEXT}, "robot.urdf", ("not a URDF file",)),
        Case("file-nul", {}, "a\x00b.urdf", ("holds a NUL character",)),
        Case(
            "file-device", {}, "/dev/null", ("is not a regular file",), options={"format": "urdf"}
        ),
    ]
