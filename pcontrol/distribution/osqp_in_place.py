r"""The redistribution QP through OSQP's own interface, set up once and updated in place.

Imports: numpy, scipy, osqp (on first use), :mod:`pcontrol.distribution.qp` and
:mod:`pcontrol.distribution.problem`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse

from ..validation import as_instance
from .problem import Distribution, DistributionProblem, DistributionStatus
from .qp import QuadraticProgram

__all__ = ["OSQP_INFINITY", "InPlaceOSQP"]

OSQP_INFINITY = 1e30
"""OSQP's infinity (``OSQP_INFTY``): bounds beyond it are clipped to it (checked at setup)."""


class InPlaceOSQP(QuadraticProgram):
    r"""The redistribution QP through OSQP's own interface, set up once, updated in place.

    The same problem, checks, statuses and fallbacks as :class:`QuadraticProgram` with
    ``solver="osqp"``, without rebuilding anything per call: OSQP is set up on the first
    call with a fixed sparsity pattern (the upper triangle of H dense; constraints
    :math:`[J_a^T; I]` with bounds :math:`[u; lower] \le \cdot \le [u; upper]`) and later
    calls only update the numbers (``update(Px=, Ax=, q=, l=, u=)``), so OSQP keeps its
    factorisation structure and warm-starts from the previous solution. This is the QP
    path for control loops: a qpsolvers call converts to sparse matrices and sets OSQP up
    every time.

    Args:
        settings: OSQP settings overriding :class:`QuadraticProgram`'s OSQP defaults.
        tolerance: Acceptance tolerance (relative), default as for OSQP.
    """

    def __init__(
        self, settings: dict[str, Any] | None = None, tolerance: float | None = None
    ) -> None:
        super().__init__("osqp", settings=settings, warm_start=True, tolerance=tolerance)
        self._osqp: Any = None
        self._shape: tuple[int, int] | None = None

    def reset(self) -> None:
        """Forget the solver (set up again, cold, at the next call)."""
        super().reset()
        self._osqp = None
        self._shape = None

    def _setup(self, problem: DistributionProblem) -> None:
        import osqp

        n_a, m = problem.n_a, problem.m
        rows, cols = np.triu_indices(n_a)
        order = np.lexsort((rows, cols))  # CSC order: by column, then row
        self._p_rows, self._p_cols = rows[order], cols[order]
        P = scipy.sparse.csc_matrix(
            (problem.hessian[self._p_rows, self._p_cols], (self._p_rows, self._p_cols)),
            shape=(n_a, n_a),
        )
        # A = [J_a^T; I]: column j holds J_a[j, :] then a 1 in row m + j
        a_rows = np.concatenate([np.arange(m), [0]])[None, :].repeat(n_a, axis=0)
        a_rows[:, m] = m + np.arange(n_a)
        indptr = np.arange(0, (m + 1) * (n_a + 1), m + 1)
        A = scipy.sparse.csc_matrix(
            (self._a_data(problem), a_rows.ravel(), indptr), shape=(m + n_a, n_a)
        )
        low, high = self._bounds(problem)
        solver = osqp.OSQP()
        if solver.constant("OSQP_INFTY") != OSQP_INFINITY:  # pragma: no cover
            raise RuntimeError("this OSQP has another infinity than pcontrol assumes")
        settings = {k: v for k, v in self.settings.items() if k != "raise_error"}
        solver.setup(
            P, problem.gradient.copy(), A, low, high, verbose=False, warm_starting=True, **settings
        )
        self._osqp = solver
        self._shape = (n_a, m)

    @staticmethod
    def _a_data(problem: DistributionProblem) -> np.ndarray:
        return np.hstack([problem.J_a, np.ones((problem.n_a, 1))]).ravel()

    @staticmethod
    def _bounds(problem: DistributionProblem) -> tuple[np.ndarray, np.ndarray]:
        return (
            np.concatenate([problem.u, problem.lower]),
            np.concatenate([problem.u, problem.upper]),
        )

    def solve_in_place(
        self,
        P_x: np.ndarray | None,
        A_x: np.ndarray,
        q: np.ndarray | None,
        low: np.ndarray,
        high: np.ndarray,
        shape: tuple[int, int],
        problem: Callable[[], DistributionProblem],
        clipped: bool = False,
    ) -> np.ndarray | None:
        """Update OSQP with these numbers and solve; the solution x, or None on failure.

        The numbers are the class's sparsity pattern (the upper triangle of H in CSC
        order, the columns of [J_a^T; I]), q = c and the bounds; ``P_x`` or ``q`` None:
        unchanged since the last call. ``problem()`` gives the problem when OSQP must be
        set up (first call, or another size). ``clipped``: the bounds are already within
        +-OSQP_INFTY (what OSQP's ``update`` clips them to). The compiled step fills them
        in place (:func:`pcontrol.kernels.distribution.qp_arrays`).
        """
        if self._osqp is None or self._shape != shape:
            self._setup(problem())
        else:
            solver = self._osqp
            if not clipped:
                low = np.maximum(low, -OSQP_INFINITY)
                high = np.minimum(high, OSQP_INFINITY)
            raw = getattr(solver, "_solver", None)
            if raw is not None:
                # OSQP's own update, without the Python wrapper's per-call work (about
                # 7 us: constant lookups, copies, its derivative cache, which is unused)
                raw.update_data_vec(q=q, l=low, u=high)
                raw.update_data_mat(P_x=P_x, P_i=None, A_x=A_x, A_i=None)
            else:  # pragma: no cover - another OSQP interface
                solver.update(Ax=A_x, l=low, u=high, **({} if q is None else {"q": q}))
                if P_x is not None:
                    solver.update(Px=P_x)
        try:
            res = self._osqp.solve(raise_error=False)
            solved = res.info.status_val in (1, 2)  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
            x = res.x if solved else None
        except Exception:  # any solver error: handled as a failure by the caller
            x, res = None, None
        self.last_solution = res
        return x

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Solve the redistribution QP, updating the solver in place (see the class).

        Raises:
            InvalidInputError: ``problem`` is not a :class:`~pcontrol.DistributionProblem`.
        """
        problem = as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
        if not (np.isfinite(problem.hessian).all() and np.isfinite(problem.gradient).all()):
            return self._fallback(problem)  # OSQP would be set up with inf: no solve
        low, high = self._bounds(problem)
        shape = (problem.n_a, problem.m)
        ready = self._osqp is not None and self._shape == shape
        x = self.solve_in_place(
            problem.hessian[self._p_rows, self._p_cols] if ready else None,
            self._a_data(problem),
            problem.gradient,
            low,
            high,
            shape,
            lambda: problem,
        )
        tau = None
        if x is not None:
            tau = self._checked(problem, _Found(x))
        if tau is not None:
            result = problem._result(tau, DistributionStatus.OK, self.name, self.solver)
        else:
            result = self._fallback(problem)
        return result


class _Found:
    """Adapter: a solved x in the shape of a qpsolvers Solution (internal)."""

    found = True

    def __init__(self, x: np.ndarray) -> None:
        self.x = x
