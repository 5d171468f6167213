"""The controllers' options, checked at their constructors (the public boundary).

Each function coerces one option through :mod:`pcontrol.validation` and raises an
:class:`~pcontrol.InvalidInputError` naming it, saying what was expected and what came
(unknown names list the valid ones). Gains, weights and estimates are bounded by
:data:`pcontrol.validation.LARGEST` (1e150: beyond it their products overflow).

Imports: inspect, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model`, :mod:`pcontrol.distribution`, :mod:`pcontrol.control.force_law`.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..distribution import InPlaceOSQP, QuadraticProgram, make_distributor
from ..distribution.factory import DISTRIBUTORS
from ..errors import InvalidInputError
from ..model import Robot
from ..validation import LARGEST, as_choice, as_flag, as_matrix, as_scalar, as_spd, as_text
from ..validation import check_options as _check_options
from .force_law import ForceLaw

__all__ = [
    "as_gain",
    "as_period",
    "check_robot",
    "distribution_option_names",
    "optional_flag",
    "optional_name",
    "resolve_distributor",
    "resolve_force_law",
]


def _parameters(cls: type) -> tuple[str, ...]:
    return tuple(inspect.signature(cls).parameters)


def distribution_option_names(name: str, in_place: bool = False) -> tuple[str, ...]:
    """The options ``distribution_options`` may hold for a named distributor."""
    if name != "qp":
        return ()
    if in_place:
        return ("in_place", *_parameters(InPlaceOSQP))
    return (*_parameters(QuadraticProgram), "in_place")


def check_robot(robot: Any, who: str, *, full_actuation: bool = True) -> Robot:
    """A :class:`~pcontrol.Robot`, with at least m actuators when ``full_actuation``.

    Raises:
        InvalidInputError: Not a robot, or an under-actuated one (``n_a < m``: the law
            needs every generalised force; simulate such a robot with
            :class:`pcontrol.OpenLoop` or a controller of one's own).
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError(
            f"{who}: robot must be a pcontrol.Robot, got {type(robot).__name__}",
            name="robot",
            expected="Robot",
            received=type(robot).__name__,
        )
    if full_actuation and robot.n_a < robot.m:
        raise InvalidInputError(
            f"{who} needs at least as many actuators as degrees of freedom (it sets every "
            f"generalised force), and {robot.name} has n_a = {robot.n_a} for m = {robot.m}: "
            "simulate an under-actuated or passive mechanism with pcontrol.OpenLoop or a "
            "controller of your own (pcontrol.Controller)",
            name="robot",
            expected=f"n_a >= m = {robot.m}",
            received=robot.n_a,
            n_a=robot.n_a,
            m=robot.m,
        )
    return robot


def as_period(period: Any, name: str = "period") -> float:
    """A sampling period [s]: a finite real number > 0 (at most LARGEST)."""
    return as_scalar(period, name, minimum=0.0, strict=True, maximum=LARGEST)


def as_gain(value: Any, size: int, name: str, *, semi: bool = False) -> np.ndarray:
    """A gain (size, size) symmetric positive (semi-)definite, or a scalar or diagonal."""
    return as_spd(value, size, name, semi=semi, magnitude=LARGEST)


def optional_name(name: Any) -> str | None:
    """None, or a non-empty string (a controller's name in results)."""
    return None if name is None else as_text(name, "name")


def optional_flag(value: Any, name: str) -> bool | None:
    """None (the default), True or False."""
    return None if value is None else as_flag(value, name)


def resolve_distributor(distribution: Any, options: Any, robot: Robot) -> tuple[str, Any]:
    """(name, distributor) from ``distribution=`` and ``distribution_options=``.

    Raises:
        InvalidInputError: An unknown name, options that are not a mapping or unknown to
            the distributor (the valid ones listed), options with a distributor object,
            ``exact_bounded`` for r > 1, an object that is not a distributor.
        SolverNotInstalledError: A QP solver that is not installed.
    """
    if options is not None and not isinstance(options, Mapping):
        raise InvalidInputError(
            "distribution_options must be a mapping of option names to values (or None), got "
            f"{type(options).__name__}",
            name="distribution_options",
            expected="a dict or None",
            received=type(options).__name__,
        )
    options = dict(options or {})
    if isinstance(distribution, str):
        name = as_choice(distribution, "distribution", DISTRIBUTORS)
        valid = distribution_option_names(name, bool(options.get("in_place", False)))
        _check_options(options, valid, f"distribution_options of {name!r}")
        if name == "exact_bounded" and robot.r > 1:
            raise InvalidInputError(
                f"exact_bounded handles r <= 1, and {robot.name} has r = {robot.r}: use "
                "'min_norm' or 'qp'",
                name="distribution",
                expected=("min_norm", "qp"),
                received=name,
            )
        return name, make_distributor(name, **options)
    if options:
        raise InvalidInputError(
            "distribution_options go with a distribution name, not a distributor object",
            name="distribution_options",
            expected=None,
            received=options,
        )
    if not callable(distribution) or not isinstance(getattr(distribution, "name", None), str):
        raise InvalidInputError(
            f"distribution must be a name ({', '.join(map(repr, DISTRIBUTORS))}) or an object "
            "with a str attribute 'name', called with a DistributionProblem and returning a "
            f"Distribution; got {type(distribution).__name__} {distribution!r:.60}",
            name="distribution",
            expected=(*DISTRIBUTORS, "a distributor"),
            received=repr(distribution)[:60],
        )
    return distribution.name, distribution


def resolve_force_law(force_law: Any, k: int) -> tuple[ForceLaw, np.ndarray, np.ndarray]:
    """(force law, A_f (k, k), K_f (k, k)) for a robot with k closure rows.

    Raises:
        InvalidInputError: Not a :class:`~pcontrol.ForceLaw`, wrong shapes, A_f not
            Hurwitz.
    """
    if force_law is None:
        force_law = ForceLaw()
    if not isinstance(force_law, ForceLaw):
        raise InvalidInputError(
            f"force_law must be a pcontrol.ForceLaw (or None: the default), got "
            f"{type(force_law).__name__}",
            name="force_law",
            expected="ForceLaw or None",
            received=repr(force_law)[:60],
        )
    A_f = as_matrix(force_law.A_f, (k, k), "A_f", magnitude=LARGEST)
    eig = np.linalg.eigvals(A_f) if k else np.zeros(0)
    if np.any(eig.real >= 0):
        raise InvalidInputError(
            f"A_f must be Hurwitz (every eigenvalue with negative real part); its "
            f"eigenvalues are {np.array2string(eig, precision=3)}",
            name="A_f",
            expected="Hurwitz",
            received=eig,
        )
    K_f = as_matrix(force_law.gain, (k, k), "gain", magnitude=LARGEST)
    force_law.check_desired(k)
    return force_law, A_f, K_f
