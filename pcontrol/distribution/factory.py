"""Distributors by name: :func:`make_distributor`.

Imports: :mod:`pcontrol.errors` and the methods of :mod:`pcontrol.distribution`.
"""

from __future__ import annotations

from typing import Any

from ..errors import InvalidInputError
from ..validation import as_flag, check_options
from .exact_bounded import ExactBounded
from .min_norm import MinimumNorm
from .osqp_in_place import InPlaceOSQP
from .qp import QuadraticProgram

__all__ = ["DISTRIBUTORS", "QP_OPTIONS", "make_distributor"]

DISTRIBUTORS = ("min_norm", "exact_bounded", "qp")
"""Names accepted by :func:`make_distributor`."""
QP_OPTIONS = ("solver", "settings", "warm_start", "tolerance", "in_place")
"""Options of :func:`make_distributor` for ``"qp"``."""


def make_distributor(name: str, **options: Any) -> MinimumNorm | ExactBounded | QuadraticProgram:
    """A distributor by name.

    Args:
        name: ``"min_norm"``, ``"exact_bounded"`` or ``"qp"`` (:data:`DISTRIBUTORS`).
        **options: Passed to :class:`QuadraticProgram` (``solver``, ``settings``,
            ``warm_start``, ``tolerance``); ``in_place=True`` gives :class:`InPlaceOSQP`
            (OSQP set up once and updated in place: the QP for control loops); the
            closed forms take none.

    Raises:
        InvalidInputError: Unknown name (listing :data:`DISTRIBUTORS`), an unknown option
            (listing :data:`QP_OPTIONS`), options for a closed form, a bad option value.
        SolverNotInstalledError: The QP solver asked for is not installed.
    """
    if not isinstance(name, str) or name not in DISTRIBUTORS:
        raise InvalidInputError(
            f"unknown distributor {name!r:.60} (name); valid names: {', '.join(DISTRIBUTORS)}",
            name="name",
            expected=DISTRIBUTORS,
            received=repr(name)[:60],
        )
    if name == "qp":
        check_options(options, QP_OPTIONS, "make_distributor('qp')")
        if as_flag(options.pop("in_place", False), "in_place"):
            if options.get("solver", "osqp") != "osqp" or "warm_start" in options:
                raise InvalidInputError(
                    "in_place=True is OSQP's own interface: give no other solver and no "
                    "warm_start (it always warm-starts)",
                    name="in_place",
                    expected="solver='osqp'",
                    received=options,
                )
            options.pop("solver", None)
            return InPlaceOSQP(**options)
        return QuadraticProgram(**options)
    if name in ("min_norm", "exact_bounded"):
        if options:
            raise InvalidInputError(
                f"distributor {name!r} takes no options, got {sorted(options)}",
                name="options",
                expected="no options",
                received=sorted(options),
            )
        return MinimumNorm() if name == "min_norm" else ExactBounded()
    raise AssertionError(name)  # pragma: no cover - as_choice refused the others
