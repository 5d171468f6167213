r"""Identification of a closed chain's dynamic parameters from logged runs.

``identify(runs, robot)`` stacks the closed chain's equations over every run
(:mod:`pcontrol.identification.runs`: the power balance by default, or the reduced
equations of motion with filtered accelerations), finds the identifiable (base) parameter
combinations by a QR decomposition with column pivoting of the stacked regressor, solves
for them by least squares, and fits a full physical parameter vector to them by a convex
program with the pseudo-inertia LMIs (:mod:`pcontrol.identification.physical_fit`).

**Base parameters.** With the columns scaled by the prior's parameter magnitudes s
(:func:`~pcontrol.model.parameters.parameter_scales`), :math:`H\,\mathrm{diag}(s)\,\Pi =
Q[R_{11}\ R_{12}]` with :math:`|R_{ii}| > \text{rcond}\,|R_{00}|` for the first r pivots:
the pivoted columns B are independent, the others are
:math:`H_D = H_BK`, :math:`K = \mathrm{diag}(s_B)R_{11}^{-1}R_{12}\mathrm{diag}(s_D)^{-1}`,
so :math:`Hp = H_B(p_B + Kp_D)` and the base parameters are
:math:`\beta = Tp = p_B + Kp_D` (in the units of :math:`p_B`). Their conditioning is
:math:`\mathrm{cond}(R_{11})` (scaled columns). ``docs/formulation.md``, section 9.

Imports: numpy, scipy, :mod:`pcontrol.errors`, :mod:`pcontrol.model`,
:mod:`pcontrol.identification`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg

from ..errors import InvalidInputError
from ..model import Robot
from ..model.parameters import parameter_scales, physical_consistency, require_physical
from ..validation import as_choice, as_flag, as_instance, as_integer, as_scalar, as_text, as_vector
from .physical_fit import PhysicalFit, physical_fit
from .runs import METHODS, as_run, dynamic_rows, energy_rows

__all__ = ["DEFAULT_RCOND", "MAX_SAMPLES", "IdentificationResult", "identify"]

DEFAULT_RCOND = 1e-7
"""Relative threshold on |R_ii| / |R_00| of the pivoted QR that decides the rank."""
MAX_SAMPLES = 10**9
"""Largest ``window`` and ``interval`` accepted [samples] (both count samples of a run)."""


@dataclass(frozen=True)
class IdentificationResult:
    r"""What :func:`identify` found.

    Attributes:
        base_parameters: The identified base parameters :math:`\hat\beta` (r,).
        base_map: T (r, n_p): the base parameters of any p are ``T @ p``.
        base_names: A readable name per base parameter: the leading parameter and the
            others it absorbs, e.g. ``"distal1.Izz + 0.09 proximal1.m"``.
        independent: Indices (r,) of the parameters kept as base columns (the pivots).
        condition_number: cond(R_11) of the scaled base columns.
        singular_values: Singular values of the scaled stacked regressor (n_p,), descending.
        residual_rms: Root mean square of the least-squares residual (in the equations'
            units: J for the energy form, N m for the dynamic form).
        n_equations: Rows of the stacked regressor.
        method: ``"energy"`` or ``"dynamic"``.
        parameters: The full physical parameter vector (n_p,) of the physical fit (None
            when ``physical=False``); load it with ``robot.with_parameters``.
        fit: How the physical fit was solved (None when not run).
        physical_problems: :func:`~pcontrol.model.parameters.physical_consistency` of
            ``parameters`` (empty: physical).
    """

    base_parameters: np.ndarray
    base_map: np.ndarray
    base_names: tuple[str, ...]
    independent: np.ndarray
    condition_number: float
    singular_values: np.ndarray
    residual_rms: float
    n_equations: int
    method: str
    parameters: np.ndarray | None = None
    fit: PhysicalFit | None = None
    physical_problems: list[str] = field(default_factory=list)

    @property
    def rank(self) -> int:
        """Number of base parameters r."""
        return int(self.base_parameters.size)

    def base_of(self, p: np.ndarray | Sequence[float]) -> np.ndarray:
        """The base parameters T p (r,) of a full parameter vector (n_p,).

        Raises:
            InvalidInputError: p not (n_p,) finite real numbers, or T p not finite.
        """
        return _finite_base(self.base_map, as_vector(p, self.base_map.shape[1], "p"), "p")

    def base_error(self, p_true: np.ndarray | Sequence[float]) -> float:
        r"""Relative error :math:`\lVert\hat\beta - Tp\rVert / \lVert Tp\rVert` against a truth.

        Raises:
            InvalidInputError: p_true not (n_p,) finite real numbers, T p_true zero or not
                finite, or a relative error that overflows (T p_true near zero).
        """
        truth = _finite_base(
            self.base_map, as_vector(p_true, self.base_map.shape[1], "p_true"), "p_true"
        )
        scale = float(np.abs(truth).max(initial=0.0))  # the norms' squares may overflow
        if not scale > 0:
            raise InvalidInputError(
                "base_error: the truth's base parameters T p_true are zero",
                name="p_true",
                expected="T p_true != 0",
                received=scale,
            )
        with np.errstate(over="ignore", invalid="ignore"):
            error = float(
                np.linalg.norm((self.base_parameters - truth) / scale)
                / np.linalg.norm(truth / scale)
            )
        if not np.isfinite(error):
            raise InvalidInputError(
                f"base_error: the relative error overflows (T p_true of magnitude {scale:.3g} "
                "is too small)",
                name="p_true",
                expected="a finite relative error",
                received=scale,
            )
        return error

    def __repr__(self) -> str:
        fitted = "" if self.parameters is None else ", physical fit"
        return (
            f"IdentificationResult(method={self.method!r}, rank={self.rank}, "
            f"condition_number={self.condition_number:.3g}, equations={self.n_equations}, "
            f"residual_rms={self.residual_rms:.3g}{fitted})"
        )


def _finite_base(T: np.ndarray, p: np.ndarray, name: str) -> np.ndarray:
    """T p, or an InvalidInputError naming ``name`` if it overflows (internal)."""
    with np.errstate(over="ignore", invalid="ignore"):
        beta = T @ p
    if not np.isfinite(beta).all():
        raise InvalidInputError(
            f"the base parameters T {name} overflow ({name} too large)",
            name=name,
            expected=f"a finite T {name}",
            received=float(np.abs(p).max()),
        )
    return beta


def _runs(results: Any) -> list:
    if results is None:
        raise InvalidInputError(
            "identify needs a run or a list of runs, got None",
            name="results",
            expected="SimulationResult(s) or mappings of arrays",
            received=None,
        )
    if isinstance(results, (list, tuple)):
        if not results:
            raise InvalidInputError(
                "identify needs at least one run", name="results", expected=">= 1", received=0
            )
        return list(results)
    return [results]


def identify(
    results: Any,
    robot: Robot,
    *,
    method: str = "energy",
    window: int = 11,
    hold: bool = True,
    interval: int = 10,
    rcond: float = DEFAULT_RCOND,
    prior: np.ndarray | Sequence[float] | None = None,
    physical: bool = True,
    solver: str | None = None,
) -> IdentificationResult:
    r"""Identify the dynamic parameters of ``robot`` from one or more logged runs.

    Args:
        results: A run or a list of runs: :class:`~pcontrol.SimulationResult` s, or
            mappings / objects with ``t`` (N,), ``q`` (N, nq), ``tau_a`` (N, n_a) and
            ``theta_dot`` (N, m) or ``v`` (N, n); ``tau_a[k]`` held until ``t[k + 1]``.
        robot: The robot (kinematics, and the prior's parameters by default).
        method: ``"energy"`` (the power balance; exact under a zero-order hold, no
            accelerations) or ``"dynamic"`` (the reduced equations of motion, accelerations
            by a Savitzky-Golay filter); see :mod:`pcontrol.identification.runs`.
        window: Savitzky-Golay window [samples] of the dynamic form (odd, 5 .. the run's
            length).
        hold: The torques were held constant between samples (a sampled controller, the
            default); ``False`` for torques continuous in time (trapezoid).
        interval: Periods per row of the energy form (default 10; exact without noise
            for any window, and longer windows average position noise out: with 1e-4 rad
            on the seed robot the base error is 3.1 % with 1 period, 0.6 % with 10).
        rcond: Rank threshold of the pivoted QR (relative).
        prior: Parameters (n_p,) the physical fit stays closest to where the data say
            nothing; default ``robot.parameters``. Its magnitudes scale the columns.
        physical: Also fit a full physical parameter vector (needs cvxpy:
            ``pip install "pcontrol[identification]"``).
        solver: cvxpy SDP solver for the physical fit (default Clarabel, then SCS); not
            used when ``physical=False``.

    Returns:
        The base parameters with their map and conditioning, and the physical fit.

    Raises:
        InvalidInputError: Malformed runs, an unknown method, no excitation at all, an
            argument of the wrong type or out of range (window odd >= 5, interval >= 1,
            both at most the run's samples; rcond in (0, 1)). An error about a run says
            which (``results`` or ``results[i]``).
        SolverNotInstalledError: ``physical=True`` without cvxpy, or a ``solver`` that is
            not installed (the error lists the installed ones).
    """
    robot = as_instance(robot, Robot, "robot", "a pcontrol.Robot")
    method = as_choice(method, "method", METHODS)
    window = as_integer(window, "window", minimum=5, maximum=MAX_SAMPLES)
    hold = as_flag(hold, "hold")
    interval = as_integer(interval, "interval", minimum=1, maximum=MAX_SAMPLES)
    rcond = as_scalar(rcond, "rcond", minimum=0.0, strict=True, maximum=1.0)
    if rcond == 1.0:  # no pivot is above the first one: rank 0
        raise InvalidInputError(
            "rcond must be in (0, 1), got 1", name="rcond", expected="(0, 1)", received=1.0
        )
    physical = as_flag(physical, "physical")
    solver = None if solver is None else as_text(solver, "solver")
    prior = robot.parameters if prior is None else require_physical(robot.model, prior, "prior")
    rows, rhs = [], []
    runs = _runs(results)
    for i, item in enumerate(runs):
        try:
            run = as_run(item, robot)
        except InvalidInputError as exc:  # say which argument (and which run) it was
            raise exc.relocate(prefix=f"results[{i}]" if len(runs) > 1 else "results") from None
        if method == "energy":
            H, y = energy_rows(robot, run, hold, interval)
        else:
            H, y = dynamic_rows(robot, run, window, hold)
        rows.append(H)
        rhs.append(y)
    H = np.vstack(rows)
    y = np.concatenate(rhs)
    scales = parameter_scales(robot.model, prior)
    scales = np.where(scales > 0, scales, 1.0)
    Hs = H * scales
    _, R, piv = scipy.linalg.qr(Hs, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    if diag.size == 0 or diag[0] == 0:
        raise InvalidInputError(
            "the runs excite no parameter (the regressor is zero)",
            name="results",
            expected="an exciting motion",
            received=H.shape,
        )
    r = int(np.sum(diag > rcond * diag[0]))
    B, D = piv[:r], piv[r:]
    R11, R12 = R[:r, :r], R[:r, r:]
    K_s = scipy.linalg.solve_triangular(R11, R12)
    K = scales[B, None] * K_s / scales[None, D]
    n_p = H.shape[1]
    T = np.zeros((r, n_p))
    T[np.arange(r), B] = 1.0
    T[:, D] = K
    beta, *_ = np.linalg.lstsq(H[:, B], y, rcond=None)
    residual = y - H[:, B] @ beta
    names = robot.parameter_names
    result = dict(
        base_parameters=beta,
        base_map=T,
        base_names=tuple(_name(names, B[i], D, K[i], scales) for i in range(r)),
        independent=B.copy(),
        condition_number=float(np.linalg.cond(R11)),
        singular_values=np.linalg.svd(Hs, compute_uv=False),
        residual_rms=float(np.sqrt(np.mean(residual**2))),
        n_equations=int(H.shape[0]),
        method=method,
    )
    if physical:
        # the misfit ||H_B (T p - beta)|| in the physical units of p_B: H_B = Q (R11 / s_B)
        R_phys = R11 / scales[None, B]
        fit = physical_fit(robot, T, beta, R_phys, prior, scales, solver)
        result.update(
            parameters=fit.parameters,
            fit=fit,
            physical_problems=physical_consistency(robot.model, fit.parameters),
        )
    return IdentificationResult(**result)


def _name(names: Sequence[str], lead: int, dependent: np.ndarray, row: np.ndarray, scales) -> str:
    """'lead + c1 name1 + ...' for the dependent columns a base parameter absorbs."""
    parts = [names[lead]]
    for j, coef in zip(dependent, row, strict=True):
        if abs(coef) * scales[j] > 1e-9 * scales[lead]:
            parts.append(f"{coef:+.3g} {names[j]}")
    return " ".join(parts)
