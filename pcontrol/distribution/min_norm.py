r"""Closed-form minimum-norm redistribution (the paper's (37)-(38), any r).

Imports: numpy, :mod:`pcontrol.validation`, :mod:`pcontrol.errors`,
:mod:`pcontrol.distribution.problem`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..validation import as_instance, as_real_array, as_vector
from .fallback import finite_result
from .problem import ROUNDING, Distribution, DistributionProblem, DistributionStatus

__all__ = ["MinimumNorm", "paper_gamma"]


class MinimumNorm:
    r"""Closed-form minimum-(weighted-)norm redistribution, any r; ignores the limits.

    :math:`\tau = \tau_p + N_a\gamma^*`,
    :math:`\gamma^* = -(N_a^THN_a)^{-1}N_a^T(H\tau_p + c)` (:attr:`DistributionProblem.
    optimal_gamma`): the paper's (37)-(38) generalised to any r, a weight W and the G
    term; r = 0 gives the unique solution. A result outside the limits is clipped into
    them and reported ``SATURATED`` (never a silent violation); torques that overflow
    (not finite) are replaced by finite bounded ones reported ``SOLVER_FAILED``
    (:func:`~pcontrol.distribution.fallback.finite_result`).
    """

    name = "min_norm"

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Distribute u (see the class).

        Raises:
            InvalidInputError: ``problem`` is not a :class:`~pcontrol.DistributionProblem`.
        """
        problem = as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
        with np.errstate(all="ignore"):  # overflow is caught by finite_result
            tau = problem.particular.copy()
            if problem.r and not problem._plain:
                tau += problem.null_space @ problem.optimal_gamma
            violation = problem._clip(tau)
            status = DistributionStatus.OK
            if violation and violation > ROUNDING * problem.scale:
                status = DistributionStatus.SATURATED
            result = problem._result(tau, status, self.name)
        return finite_result(problem, result)

    def __repr__(self) -> str:
        return "MinimumNorm()"


def paper_gamma(tau_1: Any, tau_0: Any) -> float:
    r"""The paper's (38): the gamma minimising :math:`|\tau_1 + \gamma\tau_0|_2` (r = 1).

    :math:`\gamma = -\langle\tau_0, \tau_1\rangle / \langle\tau_0, \tau_0\rangle` for any
    particular solution :math:`\tau_1` (:math:`J_a^T\tau_1 = u`) and any nonzero null
    vector :math:`\tau_0` (:math:`J_a^T\tau_0 = 0`).

    Args:
        tau_1: A particular solution (n_a,).
        tau_0: A null vector (n_a,), nonzero.

    Raises:
        InvalidInputError: Not real vectors, shapes differ, non-finite entries, tau_0 = 0,
            or a gamma that overflows.
    """
    t1 = as_real_array(tau_1, "tau_1", 1)
    try:
        t0 = as_vector(tau_0, t1.size, "tau_0")
    except InvalidInputError as exc:
        if exc.context.get("expected") == (t1.size,):  # a size mismatch: say with what
            exc.relocate(suffix=" (the size of tau_1)")
        raise
    scale = float(np.abs(t0).max(initial=0.0))
    if scale == 0.0:
        raise InvalidInputError(
            "paper_gamma: the null vector tau_0 is zero",
            name="tau_0",
            expected="a nonzero null vector",
            received=t0,
        )
    unit = t0 / scale  # |tau_0|^2 would overflow (or underflow) for large (small) entries
    with np.errstate(all="ignore"):
        gamma = -float(unit @ t1) / float(unit @ unit) / scale
    if not np.isfinite(gamma):
        raise InvalidInputError(
            "paper_gamma: gamma overflows (tau_1 and tau_0 too large or too small)",
            name="tau_1",
            expected="a finite gamma",
            received=gamma,
        )
    return gamma
