"""SimulationResult.save and .load: both formats round-trip; nothing foreign is overwritten."""

from __future__ import annotations

import json
from dataclasses import fields, replace

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, OutputError, SimulationResult, Termination
from pcontrol.simulation.result import sidecar_path


def _result(rng, n=7, m=2, nq=6, n_a=3, k=4, r=1, n_p=66) -> SimulationResult:
    """A result with random (seeded) series of every shape, NaN where the simulator puts it."""
    series = {
        "theta": (n, m),
        "theta_dot": (n, m),
        "theta_des": (n, m),
        "theta_dot_des": (n, m),
        "q": (n, nq),
        "tau_a": (n, n_a),
        "u": (n, m),
        "gamma": (n, r),
        "multipliers": (n, k),
        "closure_residual": (n,),
        "motion_residual": (n,),
        "p_hat": (n, n_p),
        "lyapunov": (n,),
        "lyapunov_motion": (n,),
    }
    arrays = {name: rng.normal(size=shape) for name, shape in series.items()}
    if n > 2:
        arrays["lyapunov"][2] = np.nan  # not defined for some controllers
    return SimulationResult(
        robot="redundant_2dof",
        controller="adaptive_hybrid",
        distribution="qp",
        settings={"period": 0.01, "plant_model": "reduced", "faults": None},
        t=np.arange(n) * 0.01,
        status=np.array(["ok", "saturated", "ok", "infeasible", "ok", "ok", "ok"][:n], dtype=str),
        torque_lower=-np.ones(n_a),
        torque_upper=np.ones(n_a) * 1.5,
        p_true=rng.normal(size=n_p),
        closure_residual_max=3.2e-15,
        label="run one",
        **arrays,
    )


def _assert_same(a: SimulationResult, b: SimulationResult) -> None:
    for f in fields(SimulationResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.shape == y.shape, f.name
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), f.name
        elif f.name == "provenance":  # recorded by save() when it was None
            assert y is not None
            assert y["pcontrol"] == pcontrol.__version__
            assert x is None or x == y
        else:
            assert x == y, f.name


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_save_then_load_gives_the_same_run(tmp_path, rng, suffix):
    result = _result(rng)
    path = result.save(tmp_path / f"run{suffix}")
    back = SimulationResult.load(path)
    _assert_same(result, back)  # every number exactly (%.17g in the CSV)
    meta = json.loads(sidecar_path(path).read_text())
    assert meta["metrics"]["controller"] == "adaptive_hybrid"
    assert sidecar_path(path).name == f"run{suffix}.json"
    assert meta["provenance"]["dependencies"]["pin"]  # what produced the run
    assert meta["termination"] == {
        "reason": "completed",
        "message": "",
        "time_s": None,
        "error": None,
    }
    assert meta["metrics"]["termination"]["reason"] == "completed"
    again = back.save(tmp_path / f"again{suffix}")  # the first provenance is kept
    assert json.loads(sidecar_path(again).read_text())["provenance"] == meta["provenance"]


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_a_stopped_run_round_trips_with_its_termination(tmp_path, rng, suffix):
    """A run that left the workspace: its termination comes back, and an empty run (it
    stopped at its first instant) saves and loads too."""
    stopped = Termination("left_workspace", "AssemblyError: no solution", 0.03, "AssemblyError")
    result = replace(_result(rng), termination=stopped)
    back = SimulationResult.load(result.save(tmp_path / f"run{suffix}"))
    _assert_same(result, back)
    assert back.termination == stopped
    assert back.metrics()["termination"]["time_s"] == 0.03
    assert "termination='left_workspace' at 0.03 s" in repr(back)
    empty = _result(rng, n=0)
    empty = replace(empty, termination=Termination("controller_error", "boom", 0.0, "X"))
    back = SimulationResult.load(empty.save(tmp_path / f"empty{suffix}"))
    _assert_same(empty, back)
    metrics = back.metrics()
    assert metrics["samples"] == 0
    assert metrics["rms_error_rad"] is None
    assert metrics["termination"]["reason"] == "controller_error"
    json.dumps(metrics, allow_nan=False)  # no NaN in what a JSON file gets


@pytest.mark.parametrize("r", [0, 2])
def test_no_null_space_and_wider_ones_round_trip(tmp_path, rng, r):
    result = _result(rng, r=r)
    _assert_same(result, SimulationResult.load(result.save(tmp_path / "run.csv")))


def test_save_never_overwrites_what_it_did_not_write(tmp_path, rng):
    result = _result(rng)
    mine = tmp_path / "data.json"  # a user's file next to data.csv: not the sidecar
    mine.write_text("my notes")
    result.save(tmp_path / "data.csv")
    assert mine.read_text() == "my notes"
    with pytest.raises(OutputError, match="exists") as info:
        result.save(tmp_path / "data.csv")
    assert info.value.reason == "exists"
    (tmp_path / "other.npz.json").write_text("{}")
    with pytest.raises(OutputError, match=r"other\.npz\.json exists"):
        result.save(tmp_path / "other.npz")
    assert not (tmp_path / "other.npz").exists()
    result.save(tmp_path / "data.csv", overwrite=True)
    result.save(tmp_path / "other.npz", overwrite=True)
    _assert_same(result, SimulationResult.load(tmp_path / "other.npz"))


def test_impossible_places_are_output_errors(tmp_path, rng):
    result = _result(rng)
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="cannot save the run"):
        result.save(tmp_path / "file" / "run.npz")
    (tmp_path / "folder.npz").mkdir()
    with pytest.raises(OutputError, match="is a folder"):
        result.save(tmp_path / "folder.npz")
    with pytest.raises(InvalidInputError, match=r"\.npz or \.csv"):
        result.save(tmp_path / "run.txt")


def test_a_failed_save_leaves_nothing(tmp_path, rng, monkeypatch):
    result = _result(rng)

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez_compressed", broken)
    with pytest.raises(OutputError, match="No space left"):
        result.save(tmp_path / "run.npz")
    assert list(tmp_path.iterdir()) == []


def test_load_refuses_foreign_files(tmp_path, rng):
    with pytest.raises(OutputError, match=r"metadata run\.npz\.json is missing"):
        SimulationResult.load(tmp_path / "run.npz")
    np.savez(tmp_path / "x.npz", a=np.zeros(2))
    (tmp_path / "x.npz.json").write_text('{"some": "thing"}')
    with pytest.raises(OutputError, match=r"not written by SimulationResult\.save"):
        SimulationResult.load(tmp_path / "x.npz")
    path = _result(rng).save(tmp_path / "run.csv")
    path.write_text("t\n0\n")  # truncated by someone else
    with pytest.raises(OutputError, match="cannot be read"):
        SimulationResult.load(path)
