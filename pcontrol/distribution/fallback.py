r"""What every limit-aware method returns when u cannot be realised within the limits.

* :func:`least_motion_error`: the torques within the limits that minimise the (weighted)
  motion error :math:`|L(J_a^T\tau - u)|`, and among those the problem's objective; on a
  feasible problem it is the QP's own solution (so it is also the bounded solution when a
  QP solver fails);
* :func:`damped_distribution`: damped least squares near an actuation singularity (the
  controllers' ``"damped"`` singularity policy);
* :func:`finite_result`: what every method returns through, so that torques that are not
  finite (arithmetic that overflowed, e.g. on a force term G of entries near 1e155) become
  a finite bounded solution reported ``SOLVER_FAILED``, never ``OK``.

Imports: numpy, scipy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.distribution.problem`.
"""

from __future__ import annotations

import numpy as np
import scipy.optimize

from ..errors import InvalidInputError
from ..validation import as_instance, as_matrix, as_real_array, as_scalar, as_vector
from .problem import ROUNDING, Distribution, DistributionProblem, DistributionStatus

__all__ = [
    "bounded_fallback",
    "damped_distribution",
    "finite_result",
    "infeasible",
    "least_motion_error",
]


def least_motion_error(problem: DistributionProblem) -> np.ndarray:
    r"""The fallback: torques within the limits that best realise u.

    Two stages, both exact (to rounding):

    1. :math:`z^* = J_a^T\tau_1` with :math:`\tau_1` minimising
       :math:`|L(J_a^T\tau - u)|_2` over :math:`lower \le \tau \le upper`
       (``scipy.optimize.lsq_linear``, BVLS; actuators with lower = upper are fixed;
       :math:`L` = :attr:`DistributionProblem.motion_weight`, default I).
       :math:`z^*` (the best realisable force) is unique, the minimiser is not when r > 0;
    2. among the minimisers, :math:`\{\tau : J_a^T\tau = z^*,\ lower \le \tau \le
       upper\}`, the one minimising the problem's own objective
       :math:`\tfrac12\tau^TH\tau + c^T\tau`: a strictly convex QP in
       :math:`\gamma` (:math:`\tau = \tau_1 + N_a\gamma`), solved by a primal active-set
       method started at the feasible :math:`\gamma = 0` (no QP solver needed).

    On a feasible problem :math:`z^* = u` and the result is the QP's solution; so it is
    also the bounded solution returned when a QP solver fails.

    Args:
        problem: The problem.

    Returns:
        tau (n_a,), within the limits (not finite only when the problem's own arithmetic
        overflows: :func:`finite_result` catches that).

    Raises:
        InvalidInputError: Not a :class:`~pcontrol.DistributionProblem`.
    """
    problem = as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
    lower, upper = problem.lower, problem.upper
    A = problem.J_a.T
    u = problem.u
    L = problem.motion_weight() if callable(problem.motion_weight) else problem.motion_weight
    if L is not None:
        A, u = L @ A, L @ u
    fixed = lower == upper
    tau1 = np.where(fixed, lower, 0.0)
    free = ~fixed
    if free.any():
        b = u - A[:, fixed] @ lower[fixed] if fixed.any() else u
        result = scipy.optimize.lsq_linear(
            A[:, free],
            b,
            bounds=(lower[free], upper[free]),
            method="bvls",
            tol=1e-14,
            max_iter=50 * (problem.n_a + 1),
        )
        tau1[free] = result.x
    np.minimum(np.maximum(tau1, lower, out=tau1), upper, out=tau1)
    if problem.r == 0:
        return tau1
    N = problem.null_space
    f = N.T @ (problem.hessian @ tau1 + problem.gradient)
    gamma = _active_set(problem.reduced_hessian, f, N, lower - tau1, upper - tau1)
    tau = tau1 + N @ gamma
    return np.minimum(np.maximum(tau, lower, out=tau), upper, out=tau)


def _active_set(
    H: np.ndarray, f: np.ndarray, C: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """min 1/2 x^T H x + f^T x s.t. lo <= C x <= hi, from the feasible x = 0.

    Primal active-set method (Nocedal & Wright, algorithm 16.3) for a positive definite
    H (r, r) and C (k, r); lo may hold -inf and hi +inf. Each step keeps x feasible; the
    working set stays linearly independent (a constraint is added only when the step
    moves towards it, i.e. when it is not in the span of the working set). Ties go to
    the lowest index (Bland's rule, against cycling). After the iteration limit (never
    reached in the tests) the current feasible point is returned.
    """
    r = H.shape[0]
    finite_lo, finite_hi = np.isfinite(lo), np.isfinite(hi)
    # every constraint as a_j x >= b_j
    A = np.vstack([C[finite_lo], -C[finite_hi]])
    b = np.concatenate([lo[finite_lo], -hi[finite_hi]])
    x = np.zeros(r)
    work: list[int] = []
    scale = max(1.0, float(np.max(np.abs(f))), float(np.max(np.abs(H))))
    for _ in range(10 * (A.shape[0] + r) + 20):
        g = H @ x + f
        if work:
            Aw = A[work]
            k = len(work)
            K = np.zeros((r + k, r + k))
            K[:r, :r] = H
            K[:r, r:] = -Aw.T
            K[r:, :r] = Aw
            sol = np.linalg.solve(K, np.concatenate([-g, np.zeros(k)]))
            p, lam = sol[:r], sol[r:]
        else:
            p, lam = np.linalg.solve(H, -g), np.zeros(0)
        if np.max(np.abs(p)) <= 1e-13 * max(1.0, float(np.max(np.abs(x)))):
            if lam.size == 0 or lam.min() >= -1e-12 * scale:
                return x
            work.pop(int(np.argmin(lam)))
            continue
        Ap = A @ p
        alpha, block = 1.0, -1
        for j in range(A.shape[0]):
            if j in work or Ap[j] >= -1e-15 * np.max(np.abs(p)):
                continue
            step = max(0.0, (b[j] - A[j] @ x) / Ap[j])
            if step < alpha:
                alpha, block = step, j
        x = x + alpha * p
        if block >= 0:
            work.append(block)
    return x  # pragma: no cover - iteration limit


def infeasible(problem: DistributionProblem, method: str, solver: str | None) -> Distribution:
    """The least-motion-error torques, reported ``INFEASIBLE``."""
    return finite_result(
        problem,
        problem._result(
            _least_motion_error(problem), DistributionStatus.INFEASIBLE, method, solver
        ),
    )


def _least_motion_error(problem: DistributionProblem) -> np.ndarray:
    """:func:`least_motion_error`, NaN instead of an error when its arithmetic fails."""
    try:
        with np.errstate(all="ignore"):
            return least_motion_error(problem)
    except (ValueError, np.linalg.LinAlgError):  # scipy refuses non-finite inputs
        return np.full(problem.n_a, np.nan)


def bounded_fallback(problem: DistributionProblem) -> np.ndarray:
    """Finite torques within the limits, whatever the problem's magnitudes.

    The least-motion-error torques of the problem without its weight and force term (W = I,
    no G: the plain 2-norm, whose arithmetic involves only J_a, u and the limits); if even
    those are not finite (u beyond what J_a's pseudo-inverse can represent), the
    minimum-norm torques clipped into the limits, and at last zero clipped into them.

    Returns:
        tau (n_a,), finite and within the limits.
    """
    plain = DistributionProblem._trusted(
        problem.J_a,
        problem.u,
        problem.lower,
        problem.upper,
        None,
        None,
        None,
        problem._svd,
        problem.motion_weight,
    )
    tau = _least_motion_error(plain)
    if not np.isfinite(tau).all():
        with np.errstate(all="ignore"):
            tau = np.array(plain.particular)
        if not np.isfinite(tau).all():
            tau = np.zeros(problem.n_a)
    return np.minimum(np.maximum(tau, problem.lower), problem.upper)


def finite_result(problem: DistributionProblem, result: Distribution) -> Distribution:
    """``result`` if its torques and diagnostics are finite, else the bounded fallback.

    The fallback (:func:`bounded_fallback`) is reported ``SOLVER_FAILED`` when it realises u
    (to the rounding tolerance) and ``INFEASIBLE`` when it does not: a method whose output
    is not finite never reports ``OK``.
    """
    if (
        np.isfinite(result.tau_a).all()
        and np.isfinite(result.gamma).all()
        and np.isfinite(result.motion_residual)
    ):
        return result
    tau = bounded_fallback(problem)
    fallback = problem._result(tau, DistributionStatus.SOLVER_FAILED, result.method, result.solver)
    scale = max(1.0, float(np.abs(tau).max(initial=0.0)))
    if not fallback.motion_residual <= 1e3 * ROUNDING * max(problem.scale, scale):
        fallback = fallback._replace(status=DistributionStatus.INFEASIBLE)
    return fallback


def damped_distribution(
    J_a: np.ndarray,
    u: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    damping: float,
    motion_weight: np.ndarray | None = None,
) -> Distribution:
    r"""Damped least-squares torques for a (near) rank-deficient J_a, within the limits.

    :math:`\min_\tau |L(J_a^T\tau - u)|^2 + \mu^2|\tau|^2` subject to the limits
    (``scipy.optimize.lsq_linear`` on the stacked system): bounded torques even at an
    exact actuation singularity, where no torque realises u in the lost direction.

    Args:
        J_a: Actuated rows of J (n_a, m), any rank.
        u: Reduced generalised force (m,).
        lower: Lower limits (n_a,).
        upper: Upper limits (n_a,).
        damping: mu > 0 [same units as J_a's entries].
        motion_weight: L (m, m), default I.

    Returns:
        The torques, status ``DAMPED``, their motion residual.

    Raises:
        InvalidInputError: Malformed arguments (``damping`` must be a finite number > 0).
    """
    J_a = as_real_array(J_a, "J_a", 2)
    n_a, m = J_a.shape
    u = as_vector(u, m, "u")
    lower = as_vector(lower, n_a, "lower", allow_inf=True)
    upper = as_vector(upper, n_a, "upper", allow_inf=True)
    if (lower > upper).any():
        raise InvalidInputError(
            "damped_distribution: lower > upper",
            name="lower",
            expected="lower <= upper",
            received=(lower, upper),
        )
    damping = as_scalar(damping, "damping", minimum=0.0, strict=True)
    if motion_weight is not None:
        motion_weight = as_matrix(motion_weight, (m, m), "motion_weight")
    A, b = J_a.T, u
    if motion_weight is not None:
        A, b = motion_weight @ A, motion_weight @ b
    stacked = np.vstack([A, damping * np.eye(n_a)])
    rhs = np.concatenate([b, np.zeros(n_a)])
    fixed = lower == upper  # lsq_linear refuses equal bounds: those actuators are given
    tau = np.where(fixed, lower, 0.0)
    if not fixed.all():
        result = scipy.optimize.lsq_linear(
            stacked[:, ~fixed],
            rhs - stacked[:, fixed] @ lower[fixed],
            bounds=(lower[~fixed], upper[~fixed]),
            method="bvls",
            tol=1e-14,
        )
        tau[~fixed] = result.x
    tau = np.minimum(np.maximum(tau, lower), upper)
    null = np.linalg.svd(J_a, full_matrices=True)[0][:, m:]
    return Distribution(
        tau,
        null.T @ tau,
        DistributionStatus.DAMPED,
        float(np.abs(J_a.T @ tau - u).max()),
        0.0,
        "damped",
        None,
    )
