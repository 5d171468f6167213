"""SimulationResult's text and its JSON helper, case by case (mutation testing,
docs/testing.md): the expected texts are written out by hand."""

from __future__ import annotations

from collections import namedtuple
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pcontrol import Faults, SimulationResult, Termination
from pcontrol.simulation.result import _jsonable


def _result(t, theta, theta_des, termination=None) -> SimulationResult:
    n = len(t)
    nan = np.full((n, 2), np.nan)
    return SimulationResult(
        robot="redundant_2dof",
        controller="mine",
        distribution="qp",
        settings={},
        t=np.asarray(t, dtype=float),
        theta=np.asarray(theta, dtype=float).reshape(n, 2),
        theta_dot=nan,
        theta_des=np.asarray(theta_des, dtype=float).reshape(n, 2),
        theta_dot_des=nan,
        q=np.zeros((n, 6)),
        tau_a=np.zeros((n, 3)),
        u=nan,
        gamma=np.zeros((n, 1)),
        multipliers=np.zeros((n, 4)),
        closure_residual=np.zeros(n),
        status=np.array(["ok"] * n),
        motion_residual=np.zeros(n),
        p_hat=np.zeros((n, 0)),
        lyapunov=np.zeros(n),
        lyapunov_motion=np.zeros(n),
        torque_lower=-np.ones(3),
        torque_upper=np.ones(3),
        p_true=np.zeros(66),
        closure_residual_max=0.0,
        termination=termination or Termination(),
    )


def test_the_repr_gives_the_span_the_names_and_the_rms_error():
    # errors: column 0 (3, -4, 0) -> rms sqrt(25/3) = 2.89; column 1 (1, 1, 1) -> 1
    theta = [[3.0, 1.0], [-4.0, 1.0], [0.0, 1.0]]
    res = _result([0.5, 0.6, 0.8], theta, np.zeros((3, 2)))
    assert repr(res) == (
        "SimulationResult('redundant_2dof', 'mine', 'qp', 3 samples over 0.3 s, "
        "termination='completed', rms error [2.89, 1])"
    )
    # completed with a time: no "at"; stopped: "at"
    done = replace(res, termination=Termination("completed", "", 0.8))
    assert "termination='completed'," in repr(done)
    stopped = replace(res, termination=Termination("plant_error", "boom", 0.85))
    assert "termination='plant_error' at 0.85 s," in repr(stopped)
    # no reference: no error
    free = _result([0.5, 0.6, 0.8], theta, np.full((3, 2), np.nan))
    assert repr(free).endswith("3 samples over 0.3 s, termination='completed')")
    empty = _result([], np.zeros((0, 2)), np.zeros((0, 2)))
    assert repr(empty) == (
        "SimulationResult('redundant_2dof', 'mine', 'qp', 0 samples, termination='completed')"
    )


def test_json_forms_of_dataclasses_named_tuples_and_paths():
    assert _jsonable(np.arange(3)) == [0, 1, 2]
    assert _jsonable(np.float64(2.5)) == 2.5
    faults = _jsonable(Faults(position_noise=0.1, seed=3))
    assert faults["position_noise"] == 0.1
    assert faults["seed"] == 3
    Pair = namedtuple("Pair", "a b")
    assert _jsonable(Pair(1, 2)) == {"a": 1, "b": 2}
    assert _jsonable(Path("/tmp/x.npz")) == "/tmp/x.npz"
    with pytest.raises(TypeError, match=r"^type is not JSON serialisable$"):
        _jsonable(Faults)  # a dataclass type, not an instance
    with pytest.raises(TypeError, match=r"^object is not JSON serialisable$"):
        _jsonable(object())
