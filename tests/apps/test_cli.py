"""The pcontrol console script: its output, its one-line errors and exit statuses."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

import pcontrol
from pcontrol.apps import paper
from pcontrol.apps.cli import EXIT_FAILURE, EXIT_USAGE, main
from pcontrol.robots import robot_directory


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


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pcontrol: error: "), err
    return lines[0]


# ------------------------------------------------------------------ through a subprocess
def _run(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "pcontrol", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_python_m_pcontrol_version():
    done = _run("--version")
    assert done.returncode == 0
    assert done.stdout.strip() == f"pcontrol {pcontrol.__version__}"


def test_subprocess_usage_error_is_one_line_and_status_2(tmp_path):
    done = _run("reproduce", "--out", str(tmp_path / "r"), "--seed", "-1")
    assert done.returncode == EXIT_USAGE
    line = _one_error_line(done.stderr)
    assert "--seed" in line
    assert ">= 0" in line
    assert done.stdout == ""


def test_subprocess_runtime_errors_are_one_line_and_status_1(tmp_path):
    done = _run("reproduce", "--out", str(tmp_path / "r"), "--robot", "nope", "--jobs", "2")
    assert done.returncode == EXIT_FAILURE
    line = _one_error_line(done.stderr)  # the real error, not a BrokenProcessPool
    assert "unknown robot 'nope'" in line
    assert "redundant_2dof" in line
    assert not (tmp_path / "r").exists()
    assert list(tmp_path.iterdir()) == []  # no temporary folder left
    # a file urdfdom cannot read: its words in the line, nothing else on stderr
    text = (robot_directory() / "five_bar.urdf").read_text()
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('<mass value="0.24"/>', '<mass value="nan"/>', 1))
    done = _run("info", str(bad))
    assert done.returncode == EXIT_FAILURE
    line = _one_error_line(done.stderr)
    assert f"{bad}:" in line
    assert "<mass value='nan'> is not finite" in line


def test_subprocess_debug_shows_the_traceback():
    done = _run("--debug", "info", "no_such_robot")
    assert done.returncode == EXIT_FAILURE
    assert "Traceback (most recent call last)" in done.stderr
    assert done.stderr.strip().splitlines()[-1].startswith("pcontrol: error: unknown robot")


# ------------------------------------------------------------------ in process
USAGE_ERRORS = [
    (["reproduce", "--out", "r", "--duration", "0"], "--duration"),
    (["reproduce", "--out", "r", "--duration", "nan"], "not finite"),
    (["reproduce", "--out", "r", "--duration", "ten"], "not a number"),
    (["reproduce", "--out", "r", "--dt-control", "-0.01"], "--dt-control"),
    (["reproduce", "--out", "r", "--plant-step", "inf"], "not finite"),
    (["reproduce", "--out", "r", "--parameter-error", "1"], "must be < 1"),
    (["reproduce", "--out", "r", "--parameter-error", "-0.1"], ">= 0"),
    (["reproduce", "--out", "r", "--seed", "-1"], ">= 0"),
    (["reproduce", "--out", "r", "--seed", "1.5"], "not an integer"),
    (["reproduce", "--out", "r", "--jobs", "0"], ">= 1"),
    (["reproduce", "--out", "r", "--torque-limit", "0"], "> 0"),
    (["reproduce", "--out", ""], "an empty name"),
    (["reproduce", "--out", "  "], "an empty name"),
    (["reproduce", "--out", "r", "--distribution", "pinv"], "invalid choice"),
    (["reproduce", "--out", "r", "--frobnicate"], "unrecognized arguments"),
    (["reproduce"], "--out"),
    (["frobnicate"], "invalid choice"),
    ([], "command"),
    (["info"], "robot"),
    (["info", "five_bar", "--format", "sdf"], "invalid choice"),
]


@pytest.mark.parametrize(
    ("argv", "words"), USAGE_ERRORS, ids=[" ".join(a) for a, _ in USAGE_ERRORS]
)
def test_usage_errors_are_one_line_and_status_2(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == EXIT_USAGE
    captured = capsys.readouterr()
    assert words in _one_error_line(captured.err)
    assert captured.out == ""
    assert list(tmp_path.iterdir()) == []  # nothing written


def _runtime_errors(tmp_path):
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "old.png").write_text("mine")
    bad = tmp_path / "bad.urdf"
    bad.write_text(
        (robot_directory() / "redundant_2dof.urdf")
        .read_text()
        .replace('effort="1.0" armature', 'effrot="1.0" armature', 1)
    )
    out = str(tmp_path / "new")
    return [
        (["reproduce", "--out", str(tmp_path / "file")], "is not a folder"),
        (["reproduce", "--out", str(tmp_path / "file" / "r")], "is a file"),
        (["reproduce", "--out", str(tmp_path / "full")], "--overwrite"),
        (["reproduce", "--out", "/proc/pcontrol/r"], "cannot write the results"),
        (["reproduce", "--out", out, "--robot", "nope"], "unknown robot 'nope'"),
        (["reproduce", "--out", out, "--robot", str(bad)], "unknown attribute 'effrot'"),
        (["reproduce", "--out", out, "--robot", str(tmp_path)], "is a directory, not a file"),
        (
            [
                "reproduce",
                "--out",
                out,
                "--robot",
                "redundant_4leg",
                "--distribution",
                "exact_bounded",
            ],
            "exact_bounded handles r <= 1",
        ),
        (["reproduce", "--out", out, "--variant", "upside_down"], "unknown variant"),
        (["info", "x" * 300 + ".urdf"], "too long"),
        (["info", str(bad)], f"{bad}:"),
    ]


def test_runtime_errors_are_one_line_and_status_1(tmp_path, capsys):
    for argv, words in _runtime_errors(tmp_path):
        assert main(argv) == EXIT_FAILURE, argv
        captured = capsys.readouterr()
        assert words in _one_error_line(captured.err), argv
    assert (tmp_path / "full" / "old.png").read_text() == "mine"  # not overwritten
    assert not (tmp_path / "new").exists()
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["bad.urdf", "file", "full"]  # no temporary folder left behind


def test_a_failed_run_leaves_nothing_half_written(tmp_path, capsys, monkeypatch):
    def failing(*args, **kwargs):
        raise pcontrol.AssemblyError("the plant left its workspace", residual=1.0)

    monkeypatch.setattr(paper, "run_scenario", failing)
    out = tmp_path / "deep" / "er" / "results"
    assert main(["reproduce", "--out", str(out), "--no-progress"]) == EXIT_FAILURE
    assert "left its workspace" in _one_error_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []  # neither the results nor the folders made for them
    # and an existing folder kept as it was with --overwrite
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "old.png").write_text("mine")
    assert main(["reproduce", "--out", str(tmp_path / "full"), "--overwrite"]) == EXIT_FAILURE
    assert [p.name for p in (tmp_path / "full").iterdir()] == ["old.png"]


def test_overwrite_replaces_the_results_folder(tmp_path, capsys):
    out = tmp_path / "results"
    out.mkdir()
    (out / "stale.png").write_text("old")
    argv = [
        "reproduce",
        "--out",
        str(out),
        "--duration",
        "0.05",
        "--distribution",
        "min_norm",
        "--jobs",
        "1",
        "--no-progress",
        "--no-figures",
        "--overwrite",
    ]
    assert main(argv) == 0
    assert not (out / "stale.png").exists()
    assert (out / "metrics.json").is_file()
    assert len(list((out / "runs").glob("*.npz"))) == 5  # 4 controllers + force tracking
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]


# ------------------------------------------------------------------ reproduce any robot
def _field_spans(line: str) -> list[tuple[int, int]]:
    """Start and end of each field (fields are separated by two spaces or more)."""
    return [m.span() for m in re.finditer(r"\S+(?: \S+)*", line)]


def _assert_aligned(table: str, rows: int) -> None:
    lines = table.splitlines()
    header, rule, body = lines[0], lines[1], lines[2:]
    assert set(rule) == {"-"}
    assert len(body) == rows
    spans = _field_spans(header)
    assert len(spans) == 10  # the last: how the run ended
    for line in body:
        assert len(line) == len(header), line
        fields = _field_spans(line)
        assert len(fields) == 10, line
        assert [f[0] for f in fields[:2]] == [s[0] for s in spans[:2]]  # left-aligned
        assert [f[1] for f in fields[2:]] == [s[1] for s in spans[2:]]  # right-aligned


OTHER_ROBOTS = sorted(set(pcontrol.bundled_robots()) - {"redundant_2dof"})


@pytest.mark.parametrize("name", OTHER_ROBOTS)
def test_reproduce_runs_for_every_bundled_robot(name, tmp_path, capsys):
    """Its own reference trajectory and redistributions; a table aligned for its m and n_a."""
    robot = pcontrol.load_robot(name)
    out = tmp_path / "results"
    argv = [
        "reproduce",
        "--out",
        str(out),
        "--robot",
        name,
        "--duration",
        "0.2",
        "--distribution",
        "min_norm",
        "--jobs",
        "1",
        "--no-progress",
        "--no-figures",
    ]
    assert main(argv) == 0
    printed = capsys.readouterr()
    assert printed.err == ""
    # four controllers, and the force-tracking run where the robot has internal forces
    _assert_aligned(printed.out.split("\nfigures, runs")[0], rows=4 + (robot.r >= 1))
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["robot"] == name
    for run in metrics["runs"]:
        assert len(run["rms_error_rad"]) == robot.m
        assert len(run["peak_abs_torque_Nm"]) == robot.n_a
        assert run["closure_residual_max"] < 1e-9
        assert max(run["max_abs_error_rad"]) < 0.05  # it follows its own reference
        assert run["limit_violation_Nm"] == 0.0


def test_reproduce_default_redistributions_suit_the_robot(tmp_path):
    four = paper.PaperScenario(robot="redundant_4leg").for_robot(
        pcontrol.load_robot("redundant_4leg")
    )
    assert four.distributions == ("min_norm", "qp")  # r = 2
    five = paper.PaperScenario(robot="five_bar").for_robot(pcontrol.load_robot("five_bar"))
    assert five.distributions == ("min_norm", "qp", "exact_bounded")  # r = 0


def test_reproduce_a_users_urdf_with_figures(tmp_path, capsys):
    """A description file of one's own (the 3-RRR platform, m = 3), figures included."""
    path = tmp_path / "my_robot.urdf"
    path.write_text((robot_directory() / "3rrr.urdf").read_text())
    out = tmp_path / "results"
    argv = [
        "reproduce",
        "--out",
        str(out),
        "--robot",
        str(path),
        "--duration",
        "0.2",
        "--distribution",
        "exact_bounded",
        "--jobs",
        "1",
        "--no-progress",
    ]
    assert main(argv) == 0
    _assert_aligned(capsys.readouterr().out.split("\nfigures, runs")[0], rows=4)
    for figure in ("fig3_theta1.png", "theta2.png", "mechanism.png", "torques.png"):
        assert (out / figure).stat().st_size > 1000, figure
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"]["distributions"] == ["exact_bounded"]
    reference = pcontrol.load_robot(path).reference_trajectory()
    run = pcontrol.SimulationResult.load(out / "runs" / "adaptive_hybrid-exact_bounded.npz")
    assert np.abs(run.theta_des[5] - reference(run.t[5]).position).max() < 1e-15


def test_the_seed_robots_reference_is_the_papers():
    """So that reproduce's default scenario keeps the paper's trajectory, number for number."""
    ours = pcontrol.load_robot("redundant_2dof").reference_trajectory()
    theirs = pcontrol.paper_trajectory()
    for t in np.linspace(0.0, 10.0, 101):
        a, b = ours(t), theirs(t)
        assert np.array_equal(a.position, b.position)
        assert np.array_equal(a.velocity, b.velocity)
        assert np.array_equal(a.acceleration, b.acceleration)
