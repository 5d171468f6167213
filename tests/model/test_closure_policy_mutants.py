"""The closure policy's gaps that mutation testing found (docs/testing.md).

ClosureTolerance's validation and its thresholds at their boundaries, the warning's
category and where it points, the errors' context, and check_closure against the loop
gaps read from Pinocchio's frame placements and a central difference of them.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

from pcontrol import ClosureTolerance, check_closure
from pcontrol.errors import ClosureWarning, InvalidInputError

AXES = {"x": 0, "y": 1, "z": 2}


def loop_gap(robot, q):
    """max |p2 - p1| over the closures' rows, from Pinocchio's frame placements."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    gaps = []
    for c in robot.closures:
        p1 = data.oMf[robot.model.getFrameId(c.frame1)].translation
        p2 = data.oMf[robot.model.getFrameId(c.frame2)].translation
        gaps += [abs(p2[AXES[r]] - p1[AXES[r]]) for r in c.rows]
    return max(gaps)


def velocity_gap(robot, q, v, h=1e-6):
    """max |d/dt (p2 - p1)| along v, by a central difference of the frame placements."""
    data = robot.model.createData()

    def gaps(qq):
        pin.framesForwardKinematics(robot.model, data, qq)
        out = []
        for c in robot.closures:
            p1 = data.oMf[robot.model.getFrameId(c.frame1)].translation
            p2 = data.oMf[robot.model.getFrameId(c.frame2)].translation
            out += [p2[AXES[r]] - p1[AXES[r]] for r in c.rows]
        return np.array(out)

    plus = gaps(pin.integrate(robot.model, q, h * v))
    minus = gaps(pin.integrate(robot.model, q, -h * v))
    return float(np.abs((plus - minus) / (2 * h)).max())


@pytest.mark.parametrize("name", ["warn", "error", "velocity_warn", "velocity_error"])
def test_thresholds_are_non_negative_numbers(name):
    for bad in (-1e-3, "a"):
        with pytest.raises(InvalidInputError) as info:
            ClosureTolerance(**{name: bad})
        assert info.value.name == name
    ClosureTolerance(warn=0.0, error=0.0, velocity_warn=0.0, velocity_error=0.0)
    ClosureTolerance(warn=np.inf, error=np.inf, velocity_warn=np.inf, velocity_error=np.inf)


@pytest.mark.parametrize(("low", "high"), [("warn", "error"), ("velocity_warn", "velocity_error")])
def test_warn_above_error_is_refused(low, high):
    with pytest.raises(InvalidInputError) as info:
        ClosureTolerance(**{low: 0.5, high: 0.25})
    err = info.value
    assert (err.name, err.expected, err.received) == (low, f"<= {high}", 0.5)
    assert str(err) == f"closure tolerance: {low} = 0.5 exceeds {high} = 0.25; need {low} <= {high}"
    ClosureTolerance(**{low: 0.25, high: 0.25})  # equal is fine


@pytest.mark.parametrize(
    ("which", "name", "unit"), [(0, "q", "m or rad"), (1, "v", "m/s or rad/s")]
)
def test_check_at_and_above_the_thresholds(which, name, unit):
    tol = ClosureTolerance(warn=1e-6, error=1e-2, velocity_warn=1e-6, velocity_error=1e-2)

    def check(value, where=""):
        values = [0.0, 0.0]
        values[which] = value
        return tol.check(*values, where=where)

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert check(1e-6) == (1e-6 * (which == 0), 1e-6 * (which == 1))  # at warn: quiet
    with pytest.warns(ClosureWarning) as record:
        result = check(1e-2)  # at error: a warning only
    assert len(record) == 1
    assert f"= 0.01 [{unit}] exceeds 1e-06" in str(record[0].message)
    assert type(result[0]) is float
    assert type(result[1]) is float
    value = 1.5e-2
    with pytest.raises(InvalidInputError) as info:
        check(value, where="robo")
    err = info.value
    assert err.name == name
    assert err.expected == f"<= 0.01 [{unit}]"
    assert err.received == value
    assert err.residual == value
    assert err.tolerance == 1e-2
    assert str(err).startswith("robo: the ")
    with pytest.raises(InvalidInputError) as info:  # NaN is not a residual: the argument named
        check(np.nan, where="robo")
    assert info.value.name == ("residual", "velocity_residual")[which]
    with pytest.raises(InvalidInputError) as info:
        check(0.5)
    assert str(info.value).startswith("the ")


def test_the_warning_points_away_from_the_policy():
    """The warning names a caller (stacklevel 3 by default), not the policy's own line."""
    tol = ClosureTolerance()

    def entry_point():  # what a public function calling check looks like
        return tol.check(1e-3, 0.0)

    with pytest.warns(ClosureWarning) as record:
        entry_point()
    assert not record[0].filename.endswith("closure_policy.py")
    with pytest.warns(ClosureWarning) as record:
        tol.check(1e-3, 0.0, stacklevel=1)
    assert record[0].filename.endswith("closure_policy.py")


def test_check_closure_measures_the_loop_gaps(seed):
    state = seed.reduced_state([1.05, 1.95], [0.3, -0.2])
    on = check_closure(seed, state.q, state.v)
    assert on.residual <= 1e-12
    assert on.velocity_residual <= 1e-12
    assert check_closure(seed, state.q) == (on.residual, 0.0)  # v defaults to zero
    rng = np.random.default_rng(7)
    for size in (1e-4, 3e-3):
        q = state.q + size * rng.normal(size=seed.nq)
        v = state.v + size * rng.normal(size=seed.n)
        with pytest.warns(ClosureWarning):
            off = check_closure(seed, q, v)
        assert off.residual == pytest.approx(loop_gap(seed, q), rel=1e-12)
        assert off.velocity_residual == pytest.approx(velocity_gap(seed, q, v), rel=1e-6)
        # in a Pinocchio data of one's own, with a tolerance of one's own
        quiet = check_closure(
            seed, q, v, tolerance=ClosureTolerance.ignore(), data=seed.model.createData()
        )
        assert quiet == off
    far = state.q + 0.2
    with pytest.raises(InvalidInputError, match="redundant_2dof: the configuration") as info:
        check_closure(seed, far)
    assert info.value.name == "q"
    assert check_closure(seed, far, tolerance=ClosureTolerance.ignore()).residual > 1e-2


@pytest.mark.parametrize(
    ("kwargs", "name", "words"),
    [
        ({"robot": "seed"}, "robot", "robot must be a pcontrol.Robot"),
        ({"q": np.zeros(2)}, "q", None),
        ({"q": np.full(6, np.nan)}, "q", None),
        ({"q": np.full(6, 1e7)}, "q", "[rad or m]"),
        ({"v": np.zeros(3)}, "v", None),
        ({"v": np.full(6, 1e200)}, "v", "[rad/s or m/s]"),
        ({"tolerance": 1e-3}, "tolerance", None),
        ({"data": "data"}, "data", None),
    ],
)
def test_check_closure_names_its_bad_argument(seed, kwargs, name, words):
    state = seed.reduced_state([1.05, 1.95], [0.3, -0.2])
    args = {"robot": seed, "q": state.q, "v": state.v, **kwargs}
    robot, q = args.pop("robot"), args.pop("q")
    with pytest.raises(InvalidInputError) as info:
        check_closure(robot, q, **args)
    assert info.value.name == name
    assert name in str(info.value)
    if words:
        assert words in str(info.value)
