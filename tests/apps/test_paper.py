"""The main job, `pcontrol reproduce`, end to end on a short horizon."""

from __future__ import annotations

import json

import pcontrol
from pcontrol import SimulationResult
from pcontrol.apps.cli import main
from pcontrol.apps.paper import CONTROLLER_ROLES, FORCE_TRACKING, PaperScenario

FIGURES = (
    "fig3_theta1.png",
    "fig4_constraint_force.png",
    "theta2.png",
    "tracking_errors.png",
    "torques.png",
    "parameter_estimates.png",
    "lyapunov.png",
    "mechanism.png",
)


def test_reproduce_end_to_end(tmp_path, capsys):
    out = tmp_path / "results"
    code = main(
        [
            "reproduce",
            "--out",
            str(out),
            "--duration",
            "0.3",
            "--no-progress",
            "--jobs",
            "2",
            "--gif",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "adaptive_hybrid" in printed
    assert "computed_torque_exact_model" in printed
    for name in (*FIGURES, "mechanism.gif", "metrics.json"):
        assert (out / name).stat().st_size > 1000, name
    metrics = json.loads((out / "metrics.json").read_text())
    runs = metrics["runs"]
    assert [(r["controller"], r["distribution"]) for r in runs] == PaperScenario().runs()
    assert {r["controller"] for r in runs} == {*CONTROLLER_ROLES, FORCE_TRACKING}
    assert metrics["provenance"]["pcontrol"] == pcontrol.__version__
    assert {r["distribution"] for r in runs} == {"min_norm", "qp", "exact_bounded"}
    for r in runs:
        assert len(r["rms_error_rad"]) == 2
        assert len(r["peak_abs_torque_Nm"]) == 3
        assert r["limit_violation_Nm"] == 0.0
        assert r["closure_residual_max"] < 1e-9
    # the three redistributions agree when no limit is active (unbounded optimum inside)
    adaptive = [r for r in runs if r["controller"] == "adaptive_hybrid"]
    reference = adaptive[0]["rms_error_rad"]
    for r in adaptive[1:]:
        assert max(abs(a - b) for a, b in zip(r["rms_error_rad"], reference, strict=True)) < 1e-10
    assert len(list((out / "runs").glob("*.npz"))) == len(runs)


def test_reproduce_options(tmp_path):
    out = tmp_path / "vertical"
    code = main(
        [
            "reproduce",
            "--out",
            str(out),
            "--duration",
            "0.2",
            "--no-progress",
            "--jobs",
            "1",
            "--variant",
            "vertical",
            "--distribution",
            "qp",
            "--qp-solver",
            "proxqp",
            "--seed",
            "3",
            "--parameter-error",
            "0.3",
            "--dt-control",
            "0.005",
        ]
    )
    assert code == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scenario"]["variant"] == "vertical"
    assert [r["distribution"] for r in metrics["runs"]] == ["qp"] * 5


def test_a_run_that_leaves_the_workspace_is_reported_and_the_others_go_on(tmp_path, capsys):
    """At 0.3 N m the non-adaptive baseline leaves the workspace at 3.4 s: its row says so,
    metrics.json has its termination and its partial run, the other runs complete."""
    out = tmp_path / "results"
    argv = [
        "reproduce",
        "--out",
        str(out),
        "--torque-limit",
        "0.3",
        "--distribution",
        "exact_bounded",
        "--duration",
        "3.6",
        "--no-progress",
        "--no-figures",
    ]
    assert main(argv) == 0
    table = capsys.readouterr().out
    rows = {line.split()[0]: line for line in table.splitlines()[2:7]}
    runs = {r["controller"]: r for r in json.loads((out / "metrics.json").read_text())["runs"]}
    stopped = runs["non_adaptive"]["termination"]
    assert stopped["reason"] == "left_workspace"
    assert stopped["error"] == "AssemblyError"
    assert 3.3 < stopped["time_s"] < 3.4  # where the plant leaves (chaotic to rounding)
    assert rows["non_adaptive"].endswith(f"left_workspace at {stopped['time_s']:.2f} s")
    assert rows["adaptive_hybrid"].endswith("completed")
    assert runs["adaptive_hybrid"]["termination"]["reason"] == "completed"
    assert runs["adaptive_hybrid"]["samples"] == 361  # t = 0 .. 3.6 s
    saved = SimulationResult.load(out / "runs" / "non_adaptive-exact_bounded.npz")
    assert saved.termination.reason == "left_workspace"
    # every sample up to the instant the plant could not be assembled, which is not logged
    assert runs["non_adaptive"]["samples"] == saved.t.size
    assert saved.t[-1] < stopped["time_s"] <= saved.t[-1] + 0.01 + 1e-12
