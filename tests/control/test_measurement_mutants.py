"""The measurement's checks: the overflow error names the measurement that caused it.

Mutation testing (docs/testing.md): the expected sizes and names are written out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError
from pcontrol.control.measurement import overflow_error, reference_sample
from pcontrol.trajectory import ReferenceSample


def test_overflow_names_the_largest_of_velocity_and_force():
    err = overflow_error("here", np.array([3.0, -4.0]), np.array([0.5, -0.25]), None)
    assert isinstance(err, InvalidInputError)
    assert (err.name, err.received) == ("v", 0.5)
    assert err.expected == "a measurement at which the law is finite"
    assert str(err).startswith("here: the control law overflows at this measurement")
    assert "max |q| = 4, max |v| = 0.5, max |force| = 0)" in str(err)
    err = overflow_error("there", [1.0], np.array([-2.0, 1.0]), np.array([5.0, -2e3]))
    assert (err.name, err.received) == ("force", 2e3)
    assert "max |q| = 1, max |v| = 2, max |force| = 2e+03)" in str(err)
    # empty measurements (no joints, no closure rows) have size 0, not an error
    err = overflow_error("empty", np.zeros(0), np.zeros(0), np.zeros(0))
    assert (err.name, err.received) == ("v", 0.0)
    assert "max |q| = 0, max |v| = 0, max |force| = 0)" in str(err)
    # a tie goes to the velocity
    err = overflow_error("tie", [0.0], [-0.5], [0.5])
    assert err.name == "v"


class _Samples:
    size = 2

    def __init__(self, sample):
        self.sample = sample

    def __call__(self, t):
        return self.sample


def test_reference_checks_name_the_bad_part():
    good = ReferenceSample(np.zeros(2), np.ones(2), -np.ones(2))
    out = reference_sample(_Samples(good), 0.0, 2)
    # integers (lists of them) are read as floats: the fused step needs float64
    ints = reference_sample(_Samples(([1, 2], [0, 0], [3, -1])), 0.0, 2)
    assert all(part.dtype == np.float64 for part in ints)
    assert isinstance(out, ReferenceSample)
    np.testing.assert_array_equal(out.velocity, [1.0, 1.0])
    np.testing.assert_array_equal(out.acceleration, [-1.0, -1.0])
    bad = ReferenceSample(np.zeros(2), np.array([0.0, np.inf]), np.array([np.nan, 0.0]))
    with pytest.raises(InvalidInputError, match=r"velocity, acceleration at t = 0\.5") as info:
        reference_sample(_Samples(bad), 0.5, 2)
    assert (info.value.name, info.value.expected) == ("reference velocity", "finite values")
    assert info.value.t == 0.5
    assert len(info.value.received) == 3
    np.testing.assert_array_equal(info.value.received[1], [0.0, np.inf])
    with pytest.raises(InvalidInputError, match="beyond") as info:
        reference_sample(_Samples((np.full(2, 1e151), np.zeros(2), np.zeros(2))), 0.0, 2)
    assert info.value.name == "reference position"
    with pytest.raises(
        InvalidInputError, match=r"shape \(2,\), got \[\(2,\), \(3,\), \(2,\)\]"
    ) as info:
        reference_sample(_Samples((np.zeros(2), np.zeros(3), np.zeros(2))), 0.0, 2)
    assert info.value.received == [(2,), (3,), (2,)]
    assert (info.value.name, info.value.expected) == ("reference", (2,))
    with pytest.raises(InvalidInputError, match="got int") as info:
        reference_sample(_Samples(5), 0.0, 2)
    assert info.value.received == []
    with pytest.raises(InvalidInputError, match="shape"):
        reference_sample(_Samples((np.zeros(2), np.zeros(2))), 0.0, 2)
