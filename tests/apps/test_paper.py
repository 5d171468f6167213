"""The main job, `pcontrol reproduce`, end to end on a short horizon."""

from __future__ import annotations

import json

import pcontrol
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
