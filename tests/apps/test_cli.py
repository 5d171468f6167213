"""The pcontrol console script."""

from __future__ import annotations

import json

from pcontrol.apps.cli import main


def test_robots(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "redundant_2dof" in out
    assert "urdf" in out
    assert "mjcf" in out


def test_info(capsys):
    assert main(["info", "redundant_2dof"]) == 0
    out = capsys.readouterr().out
    for text in (
        "joints n                  6",
        "loop rows k               4",
        "redundancy r              1",
        "theta1 theta2 theta3",
        "home pose",
        "0 0 -9.81",
        "[-1, 1]",
    ):
        assert text in out, text


def test_info_json_variant_and_mjcf(capsys):
    assert main(["info", "redundant_2dof", "--variant", "vertical", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["gravity"] == [0, -9.81, 0]
    assert info["torque_upper"] == [5.0, 5.0, 5.0]
    assert info["home_closure_residual"] < 1e-12
    assert main(["info", "redundant_2dof", "--format", "mjcf", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["k"] == 4


def test_info_errors_are_clear(capsys):
    assert main(["info", "no_such_robot"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'no_such_robot'" in err
    assert "redundant_2dof" in err
