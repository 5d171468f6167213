r"""Exact limit-aware redistribution for r <= 1, without a QP solver.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.distribution.problem`,
:mod:`pcontrol.distribution.fallback`.
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInputError
from ..validation import as_instance
from .fallback import finite_result, infeasible
from .problem import ROUNDING, ZERO_ENTRY, Distribution, DistributionProblem, DistributionStatus

__all__ = ["ExactBounded", "exact_bounded_solution"]


def _interval(problem: DistributionProblem) -> tuple[float, float] | None:
    """The feasible gamma interval [lo, hi] for r = 1 (None if empty beyond rounding)."""
    tp = problem.particular
    n = problem.null_space[:, 0]
    lower, upper = problem.lower, problem.upper
    zero = np.abs(n) <= ZERO_ENTRY
    any_zero = bool(zero.any())
    if any_zero:  # these rows do not involve gamma: tau_p must satisfy them
        tol = ROUNDING * problem.scale
        tz = tp[zero]
        if (tz < lower[zero] - tol).any() or (tz > upper[zero] + tol).any():
            return None
        n = np.where(zero, 1.0, n)
    # lower - tp <= n gamma <= upper - tp: a <= b when n > 0, b <= a when n < 0
    a = (lower - tp) / n
    b = (upper - tp) / n
    lo_i = np.minimum(a, b)
    hi_i = np.maximum(a, b)
    if any_zero:
        lo_i[zero] = -np.inf
        hi_i[zero] = np.inf
    lo, hi = float(lo_i.max()), float(hi_i.min())
    if lo > hi:
        if lo - hi > ROUNDING * problem.scale:
            return None
        lo = hi = 0.5 * (lo + hi)
    return lo, hi


def exact_bounded_solution(
    problem: DistributionProblem, method: str, solver: str | None, status: DistributionStatus
) -> Distribution | None:
    """The exact solution for r <= 1, with ``status``; None if infeasible."""
    if problem.r == 0:
        tau = problem.particular.copy()
        violation = problem._clip(tau)
        if violation and violation > ROUNDING * problem.scale:
            return None
        return problem._result(tau, status, method, solver)
    gamma = float(problem.optimal_gamma[0])
    if problem.has_limits:
        interval = _interval(problem)
        if interval is None:
            return None
        gamma = min(max(gamma, interval[0]), interval[1])
    tau = problem.particular + gamma * problem.null_space[:, 0]
    problem._clip(tau)  # rounding at an active limit
    return problem._result(tau, status, method, solver)


class ExactBounded:
    r"""Exact limit-aware redistribution for r <= 1 (no QP solver).

    For r = 1, :math:`lower \le \tau_p + N_a\gamma \le upper` is an interval of gamma;
    the objective restricted to the line is a convex parabola with vertex
    :math:`\gamma^*`, so clamping :math:`\gamma^*` into the interval is the exact solution
    of the QP. r = 0: the unique solution :math:`\tau_p`, checked against the limits. An
    empty interval (or a violating unique solution) gives ``INFEASIBLE`` and
    :func:`least_motion_error`.

    Raises:
        InvalidInputError: (on call) r >= 2: use :class:`QuadraticProgram`.
    """

    name = "exact_bounded"

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Distribute u (see the class).

        Torques that overflow (not finite) are replaced by finite bounded ones reported
        ``SOLVER_FAILED`` (:func:`~pcontrol.distribution.fallback.finite_result`).
        """
        problem = as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
        if problem.r >= 2:
            raise InvalidInputError(
                f"exact_bounded handles redundancy r <= 1, this problem has r = {problem.r} "
                f"(n_a = {problem.n_a}, m = {problem.m}): use the QP "
                "(make_distributor('qp') / QuadraticProgram)",
                name="r",
                expected="r <= 1",
                received=problem.r,
            )
        with np.errstate(all="ignore"):  # overflow is caught by finite_result
            result = exact_bounded_solution(problem, self.name, None, DistributionStatus.OK)
        if result is None:
            return infeasible(problem, self.name, None)
        return finite_result(problem, result)

    def __repr__(self) -> str:
        return "ExactBounded()"
