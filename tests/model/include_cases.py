# ruff: noqa: E501 - the cases hold XML fragments, clearer on one line each
"""Included files: containment and corrupted included files (see ``corrupted_descriptions.py``)."""

from __future__ import annotations

from description_cases import MJCF_TEXT, URDF_TEXT, Case, line_of, replace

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
    # a loop of symbolic links: Python < 3.13 resolves it to a RuntimeError (no strerror)
    cases.append(
        Case(
            "include-symlink-loop",
            {"robot.urdf": with_include("loop.urdf")},
            "robot.urdf",
            ("included file 'loop.urdf' cannot be resolved",),
            line,
            setup=lambda d: (d / "loop.urdf").symlink_to(d / "loop.urdf"),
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
            "mjcf-include-symlink-loop",
            {"robot.xml": mjcf_with_include("loop.xml")},
            "robot.xml",
            ("included file 'loop.xml' cannot be resolved",),
            mline,
            setup=lambda d: (d / "loop.xml").symlink_to(d / "loop.xml"),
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
