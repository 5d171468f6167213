"""The validation layer: what each coercion accepts, and the error of what it refuses."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol.errors import InvalidInputError
from pcontrol.validation import (
    MAX_MAGNITUDE,
    as_choice,
    as_flag,
    as_instance,
    as_integer,
    as_mapping,
    as_matrix,
    as_names,
    as_real_array,
    as_scalar,
    as_spd,
    as_text,
    as_vector,
    brief,
    check_magnitude,
    check_options,
)

NOT_REAL = [None, "1.5", "abc", True, np.bool_(False), 1 + 2j, {"a": 1}, object(), [1, None]]


def _id(value: object) -> str:
    """A test id that is the same in every process (an object's repr has its address)."""
    return "object()" if type(value) is object else repr(value)


def _refused(fn, value, name="x"):
    with pytest.raises(InvalidInputError) as info:
        fn(value)
    err = info.value
    assert err.name == name
    assert err.expected is not None
    return err


@pytest.mark.parametrize("value", NOT_REAL, ids=_id)
def test_as_vector_refuses_what_is_not_real(value):
    _refused(lambda v: as_vector(v, 1, "x"), value)
    _refused(lambda v: as_vector([v, 1.0], 2, "x"), value)


def test_as_vector_refuses_complex_arrays_and_text_arrays():
    _refused(lambda v: as_vector(v, 2, "x"), np.array([1.0 + 0j, 2.0]))
    _refused(lambda v: as_vector(v, 2, "x"), np.array(["1", "2"]))
    _refused(lambda v: as_vector(v, 2, "x"), [[1.0], [2.0, 3.0]])  # ragged


def test_as_vector_shapes_and_finiteness():
    assert np.array_equal(as_vector([1, 2], 2, "x"), [1.0, 2.0])
    assert as_vector(3, 1, "x").shape == (1,)
    assert as_vector(np.float32(3), 1, "x").dtype == float
    assert np.array_equal(as_vector([1, np.inf], 2, "x", allow_inf=True), [1.0, np.inf])
    err = _refused(lambda v: as_vector(v, 3, "x"), [1.0, 2.0])
    assert err.expected == (3,)
    assert err.received == (2,)
    _refused(lambda v: as_vector(v, 2, "x"), [1.0, np.nan])
    _refused(lambda v: as_vector(v, 2, "x"), [1.0, np.inf])
    _refused(lambda v: as_vector(v, 2, "x", allow_inf=True), [1.0, np.nan])


@pytest.mark.parametrize("value", NOT_REAL, ids=_id)
def test_as_scalar_refuses_what_is_not_real(value):
    _refused(lambda v: as_scalar(v, "x"), value)


def test_as_scalar_ranges():
    assert as_scalar(2, "x") == 2.0
    assert as_scalar(np.float64(2.5), "x", minimum=0.0, strict=True) == 2.5
    assert as_scalar(np.array(3.0), "x") == 3.0
    assert as_scalar(0.0, "x", minimum=0.0) == 0.0
    assert as_scalar(np.inf, "x", allow_inf=True) == np.inf
    _refused(lambda v: as_scalar(v, "x", minimum=0.0, strict=True), 0.0)
    _refused(lambda v: as_scalar(v, "x", minimum=0.0), -1e-300)
    _refused(lambda v: as_scalar(v, "x", maximum=1.0), 1.0 + 1e-15)
    _refused(lambda v: as_scalar(v, "x"), np.inf)
    _refused(lambda v: as_scalar(v, "x", allow_inf=True), np.nan)
    _refused(lambda v: as_scalar(v, "x"), np.ones(2))
    err = _refused(lambda v: as_scalar(v, "x", minimum=1.0, maximum=2.0), 3.0)
    assert "x must be a real number >= 1 and <= 2" in str(err)


def test_as_integer():
    assert as_integer(3, "x") == 3
    assert as_integer(np.int64(3), "x", minimum=0) == 3
    assert as_integer(3.0, "x") == 3
    for bad in (3.5, True, "3", None, np.nan, np.inf, [3]):
        _refused(lambda v: as_integer(v, "x"), bad)
    _refused(lambda v: as_integer(v, "x", minimum=0), -1)
    _refused(lambda v: as_integer(v, "x", maximum=5), 6)


def test_as_flag_text_choice_and_options():
    assert as_flag(np.bool_(True), "x") is True
    for bad in (0, 1, "yes", None):
        _refused(lambda v: as_flag(v, "x"), bad)
    assert as_text("a", "x") == "a"
    for bad in ("", None, 1, b"a"):
        _refused(lambda v: as_text(v, "x"), bad)
    assert as_text("", "x", allow_empty=True) == ""
    assert as_choice("b", "x", ("a", "b")) == "b"
    err = _refused(lambda v: as_choice(v, "x", ("a", "b")), "c")
    assert err.expected == ("a", "b")
    assert "'a', 'b'" in str(err)
    _refused(lambda v: as_choice(v, "x", ("a", "b")), None)
    check_options({"a": 1}, ("a", "b"), "f")
    with pytest.raises(InvalidInputError, match="unknown option 'c'; valid options: a, b") as info:
        check_options({"c": 1}, ("a", "b"), "f")
    assert info.value.name == "c"


def test_as_matrix_and_spd():
    assert np.array_equal(as_matrix(2.0, (2, 2), "x"), 2 * np.eye(2))
    assert np.array_equal(as_matrix([1.0, 2.0], (2, 2), "x"), np.diag([1.0, 2.0]))
    _refused(lambda v: as_matrix(v, (2, 3), "x"), 1.0)
    _refused(lambda v: as_matrix(v, (2, 2), "x"), None)
    _refused(lambda v: as_matrix(v, (2, 2), "x"), "abc")
    _refused(lambda v: as_matrix(v, (2, 2), "x"), np.eye(2) * (1 + 1j))
    spd = as_spd([[2.0, 1.0], [1.0 + 1e-12, 2.0]], 2, "x")  # rounding: symmetrised
    assert np.array_equal(spd, spd.T)
    assert abs(spd[0, 1] - (1.0 + 0.5e-12)) < 1e-15
    _refused(lambda v: as_spd(v, 2, "x"), [[1.0, 2.0], [0.0, 1.0]])  # not symmetric
    _refused(lambda v: as_spd(v, 2, "x"), [[1.0, 2.0], [2.0, 1.0]])  # indefinite
    _refused(lambda v: as_spd(v, 2, "x"), 0.0)
    assert np.array_equal(as_spd(0.0, 2, "x", semi=True), np.zeros((2, 2)))


def test_magnitude_bounds_vectors_and_matrices():
    from pcontrol.validation import LARGEST

    assert np.array_equal(as_vector([1e150, -1e150], 2, "x", magnitude=LARGEST), [1e150, -1e150])
    err = _refused(lambda v: as_vector(v, 2, "x", magnitude=LARGEST), [1.0, -1e200])
    assert "1e+150" in str(err)
    assert as_vector([1e200, np.inf], 2, "x", magnitude=None, allow_inf=True)[0] == 1e200
    _refused(lambda v: as_vector(v, 2, "x", magnitude=LARGEST, allow_inf=True), [1e200, np.inf])
    assert np.isinf(as_vector([1.0, np.inf], 2, "x", magnitude=LARGEST, allow_inf=True)[1])
    _refused(lambda v: as_matrix(v, (2, 2), "x", magnitude=10.0), 11.0)
    _refused(lambda v: as_spd(v, 2, "x", magnitude=LARGEST), [1.0, 1e200])
    assert as_spd([1.0, 1e149], 2, "x", magnitude=LARGEST)[1, 1] == 1e149


def test_check_magnitude():
    arr = np.array([1.0, -MAX_MAGNITUDE])
    assert check_magnitude(arr, "x") is arr
    assert check_magnitude(np.zeros(0), "x").size == 0
    err = _refused(lambda v: check_magnitude(v, "x", unit="rad"), np.array([0.0, -2e6]))
    assert err.received == 2e6
    assert "[rad]" in str(err)
    assert "index [[1]]" in str(err)
    _refused(lambda v: check_magnitude(v, "x", bound=1.0), np.array([1.0 + 1e-15]))


def test_as_instance():
    assert as_instance(3, int, "x") == 3
    assert as_instance(3.0, (int, float), "x") == 3.0
    err = _refused(lambda v: as_instance(v, (int, float), "x"), None)
    assert err.expected == "an int or float"
    err = _refused(lambda v: as_instance(v, dict, "x", "a mapping"), [1])
    assert "x must be a mapping, got list [1]" in str(err)


@pytest.mark.parametrize("value", [None, "ab", b"ab", 3, {"a": 1}, ["a", ""], ["a", 1], [None]])
def test_as_names_refuses(value):
    _refused(lambda v: as_names(v, "x"), value)


def test_as_names():
    assert as_names(["a", "b"], "x") == ("a", "b")
    assert as_names(("a",), "x") == ("a",)
    assert as_names("a  b", "x", split=True) == ("a", "b")
    assert as_names([], "x", minimum=0) == ()
    _refused(lambda v: as_names(v, "x"), [])
    err = _refused(lambda v: as_names(v, "x"), ["a", "b", "a"])
    assert "repeats 'a'" in str(err)
    assert as_names(["a", "a"], "x", unique=False) == ("a", "a")


def test_as_mapping():
    assert as_mapping({"a": 1}, "x") == {"a": 1}
    assert as_mapping({}, "x") == {}
    for value in (None, [], "a", 1.0, {1: 2}, [("a", 1)]):
        _refused(lambda v: as_mapping(v, "x"), value)


def test_as_real_array():
    assert as_real_array(2.0, "x").shape == (1,)
    assert as_real_array([[1, 2]], "x", 2).shape == (1, 2)
    assert as_real_array([1, 2], "x", (1, 2)).shape == (2,)
    assert as_real_array(np.zeros((0, 3)), "x", 2).shape == (0, 3)
    assert np.isinf(as_real_array([np.inf], "x", allow_inf=True)).all()
    for value in (None, "a", [True], [1j], [[1], [1, 2]], [np.nan], [np.inf], {"a": 1}):
        _refused(lambda v: as_real_array(v, "x"), value)
    err = _refused(lambda v: as_real_array(v, "x", 2), [1.0, 2.0])
    assert err.received == (2,)
    _refused(lambda v: as_real_array(v, "x", 0), [1.0])


def test_brief():
    assert brief([1, 2.5]) == "[1, 2.5]"
    assert brief(np.array([[1.0, 2.0]])) == "[1, 2]"
    assert brief(np.arange(12.0).reshape(3, 4)) == "(3, 4) in [0, 11]"
    assert brief([1.0] * 6 + [np.nan]) == "(7,) in [1, 1], 1 not finite"
    assert brief([np.nan] * 8) == "(8,), 8 not finite"
    assert brief("abc") == "'abc'"
