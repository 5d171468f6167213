"""Input validation shared by every public entry point: types, shapes, finiteness, ranges.

Every public function and constructor of pcontrol coerces and checks its arguments
through these functions, at its boundary only (never on the internal hot path). A wrong
input is an :class:`~pcontrol.errors.InvalidInputError` naming the argument (``name``),
what was expected (``expected``) and what came (``received``).

Rules common to all of them: ``None`` is refused unless the caller allows it (where a
docstring says what ``None`` means); numbers are real (complex values, booleans and text
are refused, even text that looks like a number); NaN is always refused, infinities
unless allowed. ``magnitude=`` (vectors and matrices) or ``maximum=`` (scalars) bounds
a value's size, through one check (:func:`check_magnitude`). pcontrol uses two bounds:
:data:`MAX_MAGNITUDE` (1e6) for coordinate-like quantities (positions, velocities,
frequencies, gravity), beyond which the arithmetic loses its meaning, and :data:`LARGEST`
(1e150) for quantities that are squared or multiplied on the way (gains, weights,
torques, forces): beyond it a square overflows double precision (about 1.8e308), so no
norm, energy or least-squares problem of the value is finite.

Imports: numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = [
    "LARGEST",
    "MAX_MAGNITUDE",
    "as_choice",
    "as_flag",
    "as_instance",
    "as_integer",
    "as_mapping",
    "as_matrix",
    "as_names",
    "as_real_array",
    "as_scalar",
    "as_spd",
    "as_text",
    "as_vector",
    "brief",
    "check_magnitude",
    "check_options",
]

LARGEST = 1e150
"""The largest magnitude accepted where a value gets squared (its square stays finite).

Gains, weights, torques, forces, parameters: beyond it a square overflows double precision
(about 1.8e308), so no norm, energy or least-squares problem of the value is finite."""

MAX_MAGNITUDE = 1e6
"""Largest magnitude accepted for a coordinate-like quantity (``check_magnitude``).

Positions [rad or m], velocities [rad/s or m/s], frequencies [rad/s], gravity [m/s^2]:
beyond it the arithmetic loses its meaning (an angle of 1e16 rad has no fractional part;
products of velocities overflow near 1e154), so such a value is refused, not computed."""

_REAL_KINDS = frozenset("fiu")  # float, signed and unsigned integer dtypes


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _holds_booleans(value: Any) -> bool:
    """Whether a Python sequence holds booleans (numpy would read True as 1.0)."""
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, (list, tuple)):
        return any(_holds_booleans(v) for v in value)
    return False


def _real_array(value: Any, name: str, expected: Any) -> np.ndarray:
    """``value`` as a float array, refusing None, text, booleans, complex and objects."""
    if value is None or _holds_booleans(value):
        raise InvalidInputError(
            f"{name} is {'None' if value is None else 'boolean'}; expected {expected}",
            name=name,
            expected=expected,
            received=None,
        )
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise InvalidInputError(
            f"{name} must be numeric ({expected}); could not read {_describe(value)}: {exc}",
            name=name,
            expected=expected,
            received=_describe(value),
        ) from None
    if arr.dtype.kind not in _REAL_KINDS:
        kind = {
            "b": "booleans",
            "c": "complex numbers",
            "U": "text",
            "S": "bytes",
            "O": "objects",
        }.get(arr.dtype.kind, f"dtype {arr.dtype}")
        raise InvalidInputError(
            f"{name} must be real numbers ({expected}), got {kind}: {_describe(value)}",
            name=name,
            expected=expected,
            received=_describe(value),
        )
    return arr.astype(float)


def as_scalar(
    value: Any,
    name: str,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    strict: bool = False,
    allow_inf: bool = False,
) -> float:
    """A real number, finite unless ``allow_inf``, within ``[minimum, maximum]``.

    Args:
        value: The input.
        name: The argument's name (for the error).
        minimum: Smallest valid value (exclusive when ``strict``).
        maximum: Largest valid value.
        strict: ``value > minimum`` instead of ``>=``.
        allow_inf: Accept +-inf.

    Raises:
        InvalidInputError: Not a real number, NaN, inf (unless allowed), out of range.
    """
    bound = ""
    if minimum is not None:
        bound = f"{'>' if strict else '>='} {minimum:g}"
    if maximum is not None:
        bound += (" and " if bound else "") + f"<= {maximum:g}"
    expected = "a real number" + (f" {bound}" if bound else "")
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise InvalidInputError(
            f"{name} must be {expected}, got {type(value).__name__} {_describe(value)}",
            name=name,
            expected=expected,
            received=_describe(value),
        )
    arr = _real_array(value, name, expected)
    if arr.shape not in ((), (1,)):
        raise InvalidInputError(
            f"{name} must be {expected}, got an array of shape {arr.shape}",
            name=name,
            expected=expected,
            received=arr.shape,
        )
    x = float(arr.reshape(()))
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise InvalidInputError(
            f"{name} must be {'a number' if allow_inf else 'finite'}, got {x}",
            name=name,
            expected=expected,
            received=x,
        )
    low = minimum is not None and (x <= minimum if strict else x < minimum)
    high = maximum is not None and x > maximum
    if low or high:
        raise InvalidInputError(
            f"{name} must be {expected}, got {x:g}",
            name=name,
            expected=expected,
            received=x,
        )
    return x


def as_integer(
    value: Any, name: str, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """An integer (an int, or a float with an integral value) within ``[minimum, maximum]``.

    Raises:
        InvalidInputError: Not an integer (booleans included), or out of range.
    """
    bound = []
    if minimum is not None:
        bound.append(f">= {minimum}")
    if maximum is not None:
        bound.append(f"<= {maximum}")
    expected = "an integer" + (f" {' and '.join(bound)}" if bound else "")
    integral = isinstance(value, (numbers.Integral, np.integer)) and not isinstance(
        value, (bool, np.bool_)
    )
    if not integral and isinstance(value, (float, np.floating)) and float(value).is_integer():
        integral = True
    if not integral:
        raise InvalidInputError(
            f"{name} must be {expected}, got {type(value).__name__} {_describe(value)}",
            name=name,
            expected=expected,
            received=_describe(value),
        )
    n = int(value)
    if (minimum is not None and n < minimum) or (maximum is not None and n > maximum):
        raise InvalidInputError(
            f"{name} must be {expected}, got {n}", name=name, expected=expected, received=n
        )
    return n


def as_flag(value: Any, name: str) -> bool:
    """A boolean (True or False, numpy booleans included; not 0/1 or text).

    Raises:
        InvalidInputError: Anything else.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise InvalidInputError(
        f"{name} must be True or False, got {type(value).__name__} {_describe(value)}",
        name=name,
        expected="True or False",
        received=_describe(value),
    )


def as_text(value: Any, name: str, *, allow_empty: bool = False) -> str:
    """A string (non-empty unless ``allow_empty``).

    Raises:
        InvalidInputError: Not a string, or empty.
    """
    if not isinstance(value, str) or (not value and not allow_empty):
        raise InvalidInputError(
            f"{name} must be a {'' if allow_empty else 'non-empty '}string, got "
            f"{type(value).__name__} {_describe(value)}",
            name=name,
            expected="a string",
            received=_describe(value),
        )
    return value


def as_choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """One of the given names.

    Raises:
        InvalidInputError: Anything else; the error lists the valid names (``expected``).
    """
    valid = tuple(choices)
    if not isinstance(value, str) or value not in valid:
        raise InvalidInputError(
            f"unknown {name} {_describe(value)}; valid: {', '.join(repr(c) for c in valid)}",
            name=name,
            expected=valid,
            received=_describe(value),
        )
    return value


def check_options(options: Mapping[str, Any], valid: Iterable[str], where: str) -> None:
    """Refuse keyword options that are not among ``valid`` (listing the valid ones).

    Raises:
        InvalidInputError: With ``name`` the first unknown option and ``expected`` the valid.
    """
    allowed = tuple(valid)
    unknown = sorted(set(options) - set(allowed))
    if unknown:
        raise InvalidInputError(
            f"{where}: unknown option{'s' if len(unknown) > 1 else ''} "
            f"{', '.join(map(repr, unknown))}; valid options: {', '.join(allowed)}",
            name=unknown[0],
            expected=allowed,
            received=tuple(unknown),
        )


def as_vector(
    value: Any,
    size: int,
    name: str,
    *,
    allow_inf: bool = False,
    magnitude: float | None = None,
) -> np.ndarray:
    """Convert ``value`` to a float vector of shape (size,), checking it.

    A scalar is accepted for ``size == 1``.

    Args:
        value: Array-like input.
        size: Expected length.
        name: Name used in error messages.
        allow_inf: Accept +-inf (never NaN).
        magnitude: Largest absolute value of a finite entry (e.g. :data:`LARGEST`);
            default no bound.

    Raises:
        InvalidInputError: None, non-numeric (text, booleans, complex), wrong shape, NaN,
            inf when not allowed, or an entry beyond ``magnitude``; the error carries
            ``name``, ``expected`` and ``received``.
    """
    arr = _real_array(value, name, f"a real vector of shape ({size},)")
    if arr.ndim == 0 and size == 1:
        arr = arr.reshape(1)
    if arr.shape != (size,):
        raise InvalidInputError(
            f"{name} must have shape ({size},), got shape {arr.shape}",
            name=name,
            expected=(size,),
            received=arr.shape,
        )
    _check_finite(arr, name, allow_inf)
    _check_magnitude(arr, name, magnitude)
    return arr


def as_matrix(
    value: Any, shape: tuple[int, int], name: str, *, magnitude: float | None = None
) -> np.ndarray:
    """Convert ``value`` to a finite float matrix of the given shape.

    A scalar is read as that scalar times the identity, a vector as a diagonal.

    Args:
        value: Array-like input.
        shape: Expected shape.
        name: Name used in error messages.
        magnitude: Largest absolute value of an entry (e.g. :data:`LARGEST`); default no
            bound.

    Raises:
        InvalidInputError: None, non-numeric, wrong shape, non-finite entries, or an entry
            beyond ``magnitude``.
    """
    arr = _real_array(value, name, f"a real matrix of shape {shape}")
    if arr.ndim == 0 and shape[0] == shape[1]:
        arr = arr * np.eye(shape[0])
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape == (shape[0],):
        arr = np.diag(arr)
    if arr.shape != shape:
        raise InvalidInputError(
            f"{name} must have shape {shape} (or be a scalar or diagonal for a square matrix), "
            f"got shape {arr.shape}",
            name=name,
            expected=shape,
            received=arr.shape,
        )
    _check_finite(arr, name, False)
    _check_magnitude(arr, name, magnitude)
    return arr


def as_spd(
    value: Any, size: int, name: str, *, semi: bool = False, magnitude: float | None = None
) -> np.ndarray:
    """A symmetric positive definite (or semi-definite) matrix, checked.

    A scalar is read as that scalar times the identity, a vector as a diagonal.
    Asymmetry up to 1e-10 (relative) is rounding: the matrix is symmetrised.

    Args:
        value: Array-like input.
        size: Its size (size, size).
        name: Name used in error messages.
        semi: Accept positive semi-definite matrices.
        magnitude: Largest absolute value of an entry (e.g. :data:`LARGEST`); default no
            bound.

    Raises:
        InvalidInputError: Wrong shape, non-finite, an entry beyond ``magnitude``, not
            symmetric, or not positive (semi-)definite; the error carries ``name``,
            ``expected`` and ``received``.
    """
    mat = as_matrix(value, (size, size), name, magnitude=magnitude)
    asym = float(np.abs(mat - mat.T).max(initial=0.0))
    if asym > 1e-10 * max(1.0, float(np.abs(mat).max(initial=0.0))):
        raise InvalidInputError(
            f"{name} must be symmetric, max |M - M^T| = {asym:.3g}",
            name=name,
            expected="symmetric",
            received=mat,
        )
    if asym:
        mat = 0.5 * (mat + mat.T)
    eig = np.linalg.eigvalsh(mat) if size else np.zeros(0)
    if (semi and eig.min(initial=0.0) < 0) or (not semi and size and eig.min() <= 0):
        kind = "positive semi-definite" if semi else "positive definite"
        raise InvalidInputError(
            f"{name} must be {kind}; its smallest eigenvalue is {eig.min():.3g}",
            name=name,
            expected=kind,
            received=eig,
        )
    return mat


def _check_finite(arr: np.ndarray, name: str, allow_inf: bool) -> None:
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if bad.any():
        where = np.argwhere(bad)[:5].tolist()
        raise InvalidInputError(
            f"{name} contains {'NaN' if allow_inf else 'NaN or inf'} at index {where}",
            name=name,
            expected="finite values",
            received=arr,
        )


def _check_magnitude(arr: np.ndarray, name: str, magnitude: float | None) -> None:
    """The ``magnitude=`` bound of :func:`as_vector` and :func:`as_matrix` (None: none).

    Infinities were allowed or refused before, so only finite entries are compared.
    """
    if magnitude is not None:
        check_magnitude(np.where(np.isfinite(arr), arr, 0.0), name, magnitude)


def check_magnitude(
    arr: np.ndarray, name: str, bound: float = MAX_MAGNITUDE, unit: str = ""
) -> np.ndarray:
    """``arr`` (already a float array, e.g. from :func:`as_vector`) if ``max |arr| <= bound``.

    Args:
        arr: The values.
        name: The argument's name (for the error).
        bound: Largest magnitude accepted (default :data:`MAX_MAGNITUDE`).
        unit: The values' unit, for the message (e.g. ``"rad or m"``).

    Raises:
        InvalidInputError: An entry of magnitude above ``bound`` (``expected`` the bound,
            ``received`` the largest magnitude).
    """
    if arr.size:
        big = float(np.abs(arr).max())
        if big > bound:
            where = np.argwhere(np.abs(arr) > bound)[:5].tolist()
            units = f" [{unit}]" if unit else ""
            raise InvalidInputError(
                f"{name} must have entries of magnitude <= {bound:g}{units}, got {big:.3g} at "
                f"index {where}",
                name=name,
                expected=f"|{name}| <= {bound:g}",
                received=big,
            )
    return arr


def as_instance(value: Any, cls: type | tuple[type, ...], name: str, expected: str = "") -> Any:
    """``value`` if it is an instance of ``cls`` (a class or a tuple of classes).

    Args:
        value: The input.
        cls: The accepted class(es).
        name: The argument's name (for the error).
        expected: How to say what is expected (default the class names).

    Raises:
        InvalidInputError: Anything else (None included).
    """
    if isinstance(value, cls):
        return value
    if not expected:
        classes = cls if isinstance(cls, tuple) else (cls,)
        first = classes[0].__name__
        expected = ("an " if first[:1].lower() in "aeiou" else "a ") + " or ".join(
            c.__name__ for c in classes
        )
    raise InvalidInputError(
        f"{name} must be {expected}, got {type(value).__name__} {_describe(value)}",
        name=name,
        expected=expected,
        received=_describe(value),
    )


def as_names(
    value: Any, name: str, *, minimum: int = 1, unique: bool = True, split: bool = False
) -> tuple[str, ...]:
    """A sequence (list, tuple...) of non-empty strings, as a tuple.

    Args:
        value: The input.
        name: The argument's name (for the error).
        minimum: Fewest names accepted.
        unique: Refuse repeated names.
        split: Accept one string of names separated by white space; otherwise a bare
            string is refused (it would be read letter by letter).

    Raises:
        InvalidInputError: Not a sequence of non-empty strings, too few, or repeated.
    """
    expected = f"a list of at least {minimum} name{'s' if minimum != 1 else ''} (strings)"
    if isinstance(value, str) and split:
        value = value.split()
    ok = isinstance(value, Iterable) and not isinstance(value, (str, bytes, Mapping))
    if isinstance(value, np.ndarray) and value.ndim == 0:  # iterable in type only
        ok = False
    names = tuple(value) if ok else ()
    if not ok or not all(isinstance(n, str) and n for n in names):
        raise InvalidInputError(
            f"{name} must be {expected}, got {type(value).__name__} {_describe(value)}",
            name=name,
            expected=expected,
            received=_describe(value),
        )
    if len(names) < minimum:
        raise InvalidInputError(
            f"{name} must be {expected}, got {len(names)}: {_describe(names)}",
            name=name,
            expected=expected,
            received=len(names),
        )
    if unique and len(set(names)) != len(names):
        repeated = sorted({n for n in names if names.count(n) > 1})
        raise InvalidInputError(
            f"{name} repeats {', '.join(map(repr, repeated))}; give each name once",
            name=name,
            expected="distinct names",
            received=names,
        )
    return names


def as_mapping(value: Any, name: str) -> Mapping[str, Any]:
    """A mapping (a dict...) whose keys are strings.

    Raises:
        InvalidInputError: Anything else (None included), or a key that is not a string.
    """
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise InvalidInputError(
            f"{name} must be a mapping of names (strings) to values, got "
            f"{type(value).__name__} {_describe(value)}",
            name=name,
            expected="a mapping with string keys",
            received=_describe(value),
        )
    return value


def as_real_array(
    value: Any, name: str, ndim: int | tuple[int, ...] = 1, *, allow_inf: bool = False
) -> np.ndarray:
    """A float array of any sizes with ``ndim`` dimensions (or one of several), checked.

    For inputs whose sizes are not known in advance (a trajectory's coordinates, sample
    times, points); a scalar counts as one entry of a vector when ``ndim`` allows 1 but
    not 0. The caller checks the sizes.

    Raises:
        InvalidInputError: None, non-numeric (text, booleans, complex), ragged, another
            number of dimensions, NaN, or inf when not allowed.
    """
    dims = (ndim,) if isinstance(ndim, int) else tuple(ndim)
    expected = f"a real array with {' or '.join(map(str, dims))} dimension(s)"
    arr = _real_array(value, name, expected)
    if arr.ndim == 0 and 0 not in dims and 1 in dims:
        arr = arr.reshape(1)
    if arr.ndim not in dims:
        raise InvalidInputError(
            f"{name} must be {expected}, got shape {arr.shape}",
            name=name,
            expected=expected,
            received=arr.shape,
        )
    _check_finite(arr, name, allow_inf)
    return arr


def brief(value: Any, limit: int = 6) -> str:
    """Short text of an array for reprs and messages: its values when few, else a summary.

    Up to ``limit`` entries: ``[1, 2.5]`` (4 significant digits); more: ``(3, 4) in
    [-1.2, 3]`` (the shape and the range of the finite entries, plus how many are not).
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged
        return _describe(value)
    if arr.dtype.kind not in _REAL_KINDS | {"b"}:
        return _describe(value)
    arr = arr.astype(float)
    if arr.size <= limit:
        return "[" + ", ".join(f"{x:.4g}" for x in arr.ravel()) + "]"
    good = arr[np.isfinite(arr)]
    text = f"{arr.shape} in [{good.min():.4g}, {good.max():.4g}]" if good.size else f"{arr.shape}"
    bad = arr.size - good.size
    return text + (f", {bad} not finite" if bad else "")
