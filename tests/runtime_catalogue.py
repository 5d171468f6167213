"""The machinery of the bad-runtime-input catalogues (tests/*/test_runtime_inputs_*.py).

A catalogue is generated: for each entry point (an :class:`Entry`: one argument of one
public function), the argument is replaced by each value of :func:`bad_values` (wrong
types, wrong shapes, NaN, inf, complex, huge and negative magnitudes, None), the others kept
valid. Every case must end in one of two ways:

* a :class:`pcontrol.PControlError` whose ``name`` attribute (or message) names the
  argument;
* a documented acceptance (the catalogue's ``ACCEPTED``: the value is valid for that
  argument, e.g. ``None`` where the docstring says what it means), whose outputs are
  finite.

Any other exception, a NaN or inf in an output, or an undocumented acceptance fails.
``GAPS`` lists the cases known to fail today: they are strict expected failures, so that
fixing one without removing it from the list fails too (a ratchet: the list only shrinks).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest

from pcontrol import PControlError

NAN, INF = float("nan"), float("inf")


def bad_values(size: int | None = None) -> dict[str, Any]:
    """Values that are wrong for most arguments (``size``: the valid vector length)."""
    values: dict[str, Any] = {
        "None": None,
        "text": "abc",
        "nan": NAN,
        "inf": INF,
        "-inf": -INF,
        "negative": -1.0,
        "zero": 0.0,
        "complex": 1.0 + 2.0j,
        "bool": True,
        "dict": {"a": 1.0},
        "huge": 1e200,
        "empty": [],
        "object": object(),
    }
    if size is not None:
        values.update(
            {
                "nan-vector": [NAN] * size,
                "inf-vector": [INF] * size,
                "complex-vector": [1.0 + 1.0j] * size,
                "short": [0.1] * max(size - 1, 0),
                "long": [0.1] * (size + 1),
                "matrix": np.full((size, size), 0.1),
                "huge-vector": [1e200] * size,
                "text-vector": ["a"] * size,
            }
        )
    return values


@dataclass(frozen=True)
class Entry:
    """One argument of one public entry point.

    Attributes:
        name: ``"function:argument"``, e.g. ``"Robot.state:v"``.
        call: Calls the entry point with the argument set to a given value.
        size: The argument's valid vector length (None for scalars and objects).
        argument: The argument's name as the errors report it (default: after the colon).
    """

    name: str
    call: Callable[[Any], Any]
    size: int | None = None
    argument: str = ""

    @property
    def arg(self) -> str:
        return self.argument or self.name.split(":")[1]


def finite(value: Any) -> bool:
    """No NaN or inf anywhere in a returned value (arrays, tuples, numbers)."""
    if isinstance(value, (np.ndarray, float, int, np.floating)) and not isinstance(value, bool):
        arr = np.asarray(value)
        return not np.issubdtype(arr.dtype, np.number) or bool(np.isfinite(arr).all())
    if isinstance(value, tuple):
        return all(finite(v) for v in value)
    return True


def cases(entries: Iterable[Entry], gaps: set[tuple[str, str]]) -> list[Any]:
    """pytest parameters (entry, label, value), the known gaps marked strict xfail."""
    out = []
    for entry in entries:
        for label, value in bad_values(entry.size).items():
            marks = (
                [pytest.mark.xfail(strict=True, reason="known gap")]
                if (entry.name, label) in gaps
                else []
            )
            out.append(pytest.param(entry, label, value, id=f"{entry.name}={label}", marks=marks))
    return out


def check_case(entry: Entry, label: str, value: Any, accepted: dict[tuple[str, str], str]):
    """Run one case: a clear error naming the argument, or a documented finite acceptance."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # a documented acceptance may warn
            result = entry.call(value)
    except PControlError as exc:
        named = getattr(exc, "name", None)
        text = str(exc)
        assert named == entry.arg or entry.arg in text, (
            f"{entry.name}={label}: the error does not name {entry.arg!r}: {text}"
        )
        return
    except Exception as exc:
        pytest.fail(f"{entry.name}={label}: {type(exc).__name__} leaked: {exc}")
    assert (entry.name, label) in accepted, f"{entry.name}={label} was silently accepted"
    assert finite(result), f"{entry.name}={label} returned non-finite values"
