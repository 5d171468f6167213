"""The force law's desired force, checked at every call (mutation testing,
docs/testing.md)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import ForceLaw, InvalidInputError


def test_a_desired_force_function_is_checked_at_each_call():
    law = ForceLaw(desired=lambda t: np.full(4, t))
    np.testing.assert_array_equal(law.desired_at(2.0, 4), np.full(4, 2.0))
    assert law.rho == 1e4  # with a desired force: DEFAULT_FORCE_WEIGHT
    for bad in (1e151, np.nan):
        with pytest.raises(InvalidInputError) as info:
            law.desired_at(bad, 4)
        assert info.value.name == "desired"
    with pytest.raises(InvalidInputError) as info:
        law.desired_at(0.0, 3)
    assert info.value.name == "desired"
    np.testing.assert_array_equal(ForceLaw().desired_at(1.0, 2), np.zeros(2))
    assert ForceLaw().rho == 0.0


def test_the_weight_defaults_and_its_checks():
    """rho: 0 without a desired force, DEFAULT_FORCE_WEIGHT = 1e4 with one, and an explicit
    weight kept either way (0 with a desired force: only logged); a weight is a real
    number in [0, 1e150]."""
    from pcontrol.control.force_law import DEFAULT_FORCE_WEIGHT

    assert DEFAULT_FORCE_WEIGHT == 1e4
    assert ForceLaw().weight == 0.0
    assert ForceLaw(desired=[1.0, 2.0]).weight == 1e4
    assert ForceLaw(desired=[1.0, 2.0], weight=0.0).rho == 0.0
    assert ForceLaw(desired=[1.0, 2.0], weight=0).weight == 0.0
    law = ForceLaw(weight=np.float32(2.0))
    assert type(law.weight) is float
    assert law.rho == 2.0
    assert ForceLaw(weight=1e150).rho == 1e150
    for bad in (-1.0, 1e151, "a", np.nan):
        with pytest.raises(InvalidInputError) as info:
            ForceLaw(weight=bad)
        assert (info.value.name, info.value.expected) == (
            "weight",
            "a real number >= 0 and <= 1e+150",
        )


@pytest.mark.parametrize("name", ["A_f", "gain"])
def test_filter_and_gain_are_real_scalars_vectors_or_matrices(name):
    """A scalar becomes a float in [-1e150, 1e150]; a vector or a matrix a read-only copy
    of its values (the caller's array may change afterwards), every entry finite and at
    most 1e150; anything else is refused by name."""
    law = ForceLaw(**{name: -3})
    assert getattr(law, name) == -3.0
    assert type(getattr(law, name)) is float
    source = np.array([-1.0, -2.0])
    vec = getattr(ForceLaw(**{name: source}), name)
    source[0] = 5.0
    np.testing.assert_array_equal(vec, [-1.0, -2.0])
    assert not vec.flags.writeable
    assert vec.dtype == np.float64
    tup = getattr(ForceLaw(**{name: (1, 2, 3)}), name)
    np.testing.assert_array_equal(tup, [1.0, 2.0, 3.0])
    assert tup.dtype == np.float64
    matrix = np.array([[-1.0, 0.5], [0.0, -2.0], [3.0, 4.0]])
    mat = getattr(ForceLaw(**{name: matrix.tolist()}), name)
    np.testing.assert_array_equal(mat, matrix)
    assert mat.shape == (3, 2)
    assert not mat.flags.writeable
    scalar = "a real number >= -1e+150 and <= 1e+150"
    cases = [
        (1e151, scalar, 1e151),
        (-1e151, scalar, -1e151),
        (np.nan, scalar, None),
        ("x", scalar, "'x'"),
        ({"a": 1}, "a real scalar, vector or matrix", "{'a': 1}"),
        (np.zeros((2, 2, 2)), "a real scalar, vector or matrix", repr(np.zeros((2, 2, 2)))[:60]),
        ([1e151, 0.0], f"|{name}| <= 1e+150", 1e151),
        ([[0.0], [1e151]], f"|{name}| <= 1e+150", 1e151),
        ([np.inf, 0.0], None, None),
    ]
    for value, expected, received in cases:
        with pytest.raises(InvalidInputError) as info:
            ForceLaw(**{name: value})
        assert info.value.name == name, value
        if expected is not None:
            assert info.value.expected == expected, value
        if received is not None:
            assert info.value.received == received, value
    with pytest.raises(InvalidInputError, match=rf"^{name} must be a real number, a vector or a"):
        ForceLaw(**{name: {"a": 1}})
    with pytest.raises(InvalidInputError, match=r"got ndarray$"):
        ForceLaw(**{name: np.zeros((2, 2, 2))})


def test_a_constant_desired_force_is_checked_a_function_called():
    """A constant lambda_d: a read-only float copy, checked against k by check_desired
    and returned by desired_at; a function: kept, called with t at every desired_at (its
    size checked there only)."""
    source = [1, 2]
    law = ForceLaw(desired=source)
    source[0] = 7
    np.testing.assert_array_equal(law.desired, [1.0, 2.0])
    assert not law.desired.flags.writeable
    law.check_desired(2)
    with pytest.raises(InvalidInputError) as info:
        law.check_desired(3)
    assert (info.value.name, info.value.expected, info.value.received) == ("desired", (3,), (2,))
    np.testing.assert_array_equal(law.desired_at(5.0, 2), [1.0, 2.0])
    with pytest.raises(InvalidInputError) as info:
        law.desired_at(0.0, 3)
    assert info.value.name == "desired"

    def f(t):
        return [t, 2 * t, 3 * t]

    function = ForceLaw(desired=f)
    assert function.desired is f
    function.check_desired(5)  # not called: a function is checked at each call
    np.testing.assert_array_equal(function.desired_at(0.5, 3), [0.5, 1.0, 1.5])
    ForceLaw().check_desired(4)
    with pytest.raises(InvalidInputError) as info:
        ForceLaw(desired=[np.nan, 0.0])
    assert info.value.name == "desired"
    with pytest.raises(InvalidInputError) as info:
        ForceLaw(desired={"a": 1})
    assert info.value.name == "desired"


@pytest.mark.parametrize("name", ["A_f", "gain", "desired"])
def test_a_ragged_value_is_refused_by_name(name):
    """A ragged nested list is not an array: an InvalidInputError naming the argument (not
    numpy's ValueError)."""
    with pytest.raises(InvalidInputError) as info:
        ForceLaw(**{name: [[1.0], [1.0, 2.0]]})
    assert info.value.name == name
    assert info.value.expected == "a real scalar, vector or matrix"
