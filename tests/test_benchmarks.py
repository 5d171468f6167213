"""Each benchmark's quick mode runs once, so that the scripts cannot rot.

No timing is asserted here (timings belong to the scripts' output); the checks are that a
script runs, prints its table and writes the JSON it documents.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from script_runner import run_batch

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def check_common(data: dict) -> dict:
    assert data["quick"] is True
    assert data["machine"]["logical_cores"] >= 1
    assert data["versions"]["pin"].startswith("4.")
    return data


def run_quick(name: str, tmp_path: Path, *extra: str) -> dict:
    """One benchmark's quick mode in its own process (the sweep starts worker processes)."""
    return run_quick_output(name, tmp_path, *extra)[0]


def run_quick_output(name: str, tmp_path: Path, *extra: str) -> tuple[dict, str]:
    """A script's quick run in its own process: its JSON and what it printed."""
    out = tmp_path / f"{name}.json"
    proc = subprocess.run(
        [sys.executable, str(BENCHMARKS / f"{name}.py"), "--quick", "--json", str(out), *extra],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=BENCHMARKS,
        env={**os.environ, **JIT},
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    return check_common(json.loads(out.read_text())), proc.stdout


JIT = {"PCONTROL_NO_JIT": "0"}  # they time the compiled path too
BATCH = ("controller_step", "distribution", "simulation", "scaling", "identification")
"""The quick modes run one after the other in one process (tests/script_runner.py)."""


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The JSON of each benchmark of :data:`BATCH`, from one run of them all."""
    folder = tmp_path_factory.mktemp("benchmarks")
    argv = {"distribution": ["--plot", str(folder / "d.png")]}
    specs = [
        {
            "script": BENCHMARKS / f"{name}.py",
            "argv": ["--quick", "--json", str(folder / f"{name}.json"), *argv.get(name, [])],
            "cwd": str(BENCHMARKS),
        }
        for name in BATCH
    ]
    results = dict(zip(BATCH, run_batch(specs, folder, env=JIT, timeout=900), strict=True))

    def get(name: str) -> tuple[dict, Path, str]:
        result = results[name]
        assert result["status"] == 0, result["stderr"][-3000:]
        assert result["stdout"].strip()  # the table
        data = check_common(json.loads((folder / f"{name}.json").read_text()))
        return data, folder, result["stdout"]

    return get


def test_distribution_quick(quick):
    data, folder, _ = quick("distribution")
    methods = {row["method"] for row in data["rows"]}
    assert {
        "min_norm (closed form)",
        "exact_bounded (r = 1)",
        "qp osqp in place (warm start)",
    } <= methods
    for row in data["rows"]:
        assert row["median_us"] > 0
        if not row["method"].startswith("solve_qp rebuilt"):
            # pcontrol's methods never violate a limit; the naive call's violation (its
            # solver's default tolerance) is what the benchmark reports
            assert row["limit_violation_Nm"] == 0.0
    exact = [r for r in data["rows"] if r["method"].startswith(("qp osqp in place", "qp quadprog"))]
    assert all(r["max_diff_to_exact_Nm"] < 1e-6 for r in exact)
    assert (folder / "d.png").stat().st_size > 1000


PLACO_ROW = "PlaCo whole step (DynamicsSolver QP), same robot"


def test_controller_step_quick(quick):
    data, _, printed = quick("controller_step")
    names = [row["what"] for row in data["step"]]
    assert names[0].startswith("kernel floor")
    assert {"step, min_norm, fused", "step, min_norm, numpy path"} <= set(names)
    assert all(row["median_us"] > 0 for row in data["step"])
    assert len(data["block_ratios"]["fused min_norm / kernel floor"]) >= 2
    # PlaCo is optional (--placo-python): without it, its row says so and nothing is timed
    assert data["placo"] == {"measured": False, "reason": "no --placo-python given"}
    assert f"{PLACO_ROW}: not measured (--placo-python PATH)" in printed
    assert PLACO_ROW not in names
    assert "fused min_norm / PlaCo" not in data["block_ratios"]


@pytest.mark.skipif(
    not os.environ.get("PCONTROL_PLACO_PYTHON"),
    reason="PlaCo's comparison needs PCONTROL_PLACO_PYTHON: a Python with placo installed",
)
def test_controller_step_placo_quick(tmp_path):
    """With PlaCo's Python, its whole step is timed block by block beside pcontrol's and its
    solution is checked against pcontrol's model of the same robot."""
    python = os.environ["PCONTROL_PLACO_PYTHON"]
    data, printed = run_quick_output("controller_step", tmp_path, "--placo-python", python)
    rows = {row["what"]: row for row in data["step"]}
    assert rows[PLACO_ROW]["median_us"] > 0
    blocks = data["raw_samples_s"]
    ratios = data["block_ratios"]["fused min_norm / PlaCo"]
    assert len(ratios) == len(blocks[PLACO_ROW]) == len(blocks["step, min_norm, fused"]) >= 2
    placo = data["placo"]
    assert placo["measured"] is True
    assert placo["interpreter"] == python
    assert placo["ratio_fused_min_norm_over_placo"] == pytest.approx(
        rows["step, min_norm, fused"]["median_us"] / rows[PLACO_ROW]["median_us"], rel=1e-12
    )
    assert "fused min_norm / PlaCo" in printed
    for name in ("as_is", "closures_corrected"):
        check, track = placo["check"][name], placo["check"][name]["tracking"]
        assert check["success"]
        assert check["torques_finite"]
        assert track["all_solved_finite"]
        # tracking from 1 mrad off: 0.50 -> 0.027 mm in 0.1 s (quick), both variants
        assert track["last_error_m"] < 0.1 * track["first_error_m"]
    # corrected, PlaCo's loops hold to rounding and its torques are pcontrol's minimum-norm
    # inverse dynamics of its accelerations (measured 3.3e-6 Nm: PlaCo's 1e-8
    # regularisation of every QP variable against its torque cost 1e-3)
    oracle = placo["oracle"]["closures_corrected"]
    assert oracle["closure_acceleration_residual"] < 1e-10  # measured 5e-14 m/s^2
    assert oracle["max_torque_difference_Nm"] < 1e-4
    assert placo["check"]["closures_corrected"]["tracking"]["max_closure_error_m"] < 1e-4
    if placo["placo"] == "0.10.2":
        # as PlaCo computes it, the loops' acceleration misses its velocity products (what
        # the README states for this version): 0.91 m/s^2 at this state
        assert placo["oracle"]["as_is"]["closure_acceleration_residual"] > 0.1


def test_simulation_quick(quick):
    data, _, _ = quick("simulation")
    plants = {row["plant"]: row for row in data["rows"]}
    assert "pcontrol reduced plant (default), compiled" in plants
    assert all(row["sim_per_wall"] > 0 for row in data["rows"])
    # the same scenario on every plant: the same tracking to a fraction of a milliradian
    # (MuJoCo's soft loops differ more)
    errors = [r["rms_error_mrad"] for r in data["rows"] if not r["plant"].startswith("MuJoCo")]
    assert max(errors) - min(errors) < 0.1


def test_scaling_quick(quick):
    data, _, _ = quick("scaling")
    assert len(data["rows"]) >= 3
    assert "planar_step" in data["fits"]


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    """The sweep's quick run per executor, computed once for the module."""
    cache: dict[str, dict] = {}

    def get(executor: str) -> dict:
        if executor == "dask":
            pytest.importorskip("dask.distributed")
        if executor not in cache:
            path = tmp_path_factory.mktemp(f"sweep-{executor}")
            cache[executor] = run_quick("sweep", path, "--workers", "2", "--executor", executor)
        return cache[executor]

    return get


@pytest.mark.parametrize("executor", ["processes", "dask"])
def test_sweep_quick(sweeps, executor):
    data = sweeps(executor)
    assert data["settings"]["executor"] == executor
    # 2 errors x 2 seeds x (adaptation off, box, physical)
    assert len(data["runs"]) == 12
    assert {cell["geometry"] for cell in data["cells"]} == {"box", "physical"}
    assert all(
        cell["nonphysical_steps"] == 0 for cell in data["cells"] if cell["geometry"] == "physical"
    )
    assert {cell["error"] for cell in data["cells"]} == {"+-10 %", "+-30 %"}
    assert all(r["rms_error_rad"] > 0 for r in data["runs"])


TASK_KEYS = ("error", "Lambda1", "damping_rate", "seed", "adaptive", "geometry", "duration")


def test_sweep_executors_give_the_same_runs(sweeps):
    """The same seeds give the same runs whatever the executor: every number of every run
    (errors, peak torque, saturation, non-physical steps) to 1e-12 relative, the wall
    time aside."""
    by_task = {}
    for executor in ("processes", "dask"):
        runs = sweeps(executor)["runs"]
        by_task[executor] = {tuple(run[k] for k in TASK_KEYS if k in run): run for run in runs}
        assert len(by_task[executor]) == len(runs) == 12  # the task keys identify a run
    assert by_task["processes"].keys() == by_task["dask"].keys()
    for task, a in by_task["processes"].items():
        b = by_task["dask"][task]
        assert a.keys() == b.keys()
        for key, x in a.items():
            if key == "wall_s" or not isinstance(x, (int, float)) or isinstance(x, bool):
                assert x == b[key] or key == "wall_s", (task, key)
                continue
            assert abs(x - b[key]) <= 1e-12 * max(1.0, abs(x)), (task, key, x, b[key])


def test_identification_quick(quick):
    data, _, _ = quick("identification")
    rows = {(r["reference"], r["noise"], r["form"]): r for r in data["rows"]}
    exact = rows[("paper (5, 8 rad/s)", "0", "energy, 10 periods")]
    assert exact["error_median"] < 1e-6
    assert all(r["physical_fit_ok"] == "passes" for r in data["rows"])
