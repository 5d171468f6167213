# ruff: noqa: E501 - the cases hold XML fragments, clearer on one line each
"""Documented acceptances: what loads, and the check of its numbers (see ``corrupted_descriptions.py``)."""

from __future__ import annotations

import re

import numpy as np
from description_cases import MJCF_TEXT, URDF_TEXT, Case, edit, replace
from include_cases import EXTRA, with_include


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
