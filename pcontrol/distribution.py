r"""Redistribution of the reduced generalised force onto redundant actuators (section 4).

The motion law gives the generalised force :math:`u \in R^m` the actuators must apply to
the independent coordinates; with :math:`n_a > m` actuators (redundancy
:math:`r = n_a - m`) infinitely many actuator torques realise it:

.. math::

    J_a^T\tau_a = u, \qquad
    \tau_a = \tau_p + N_a\gamma, \quad \gamma \in R^r,

with :math:`J_a` (n_a, m) the actuated rows of the embedding Jacobian (full column rank
away from actuation singularities), :math:`N_a` (n_a, r) an orthonormal basis of
:math:`\mathrm{null}(J_a^T)` and :math:`\tau_p = (J_a^T)^+u` the minimum-norm particular
solution. Both come from one SVD :math:`J_a = USV^T` (``full_matrices=True``):
:math:`N_a = U_{:, m:}` and :math:`\tau_p = U_{:, :m}S^{-1}V^Tu`. The null-space coordinate
:math:`\gamma = N_a^T\tau_a` changes only the internal (antagonistic) force, never the
motion.

The paper's (35)-(36) write the same constraint as :math:`\hat P_\omega\tilde\tau = \hat\tau`
with :math:`\hat P_\omega` the actuated columns of :math:`P_\omega`; since
:math:`P_\omega S = MJ\bar M^{-1}J_a^T` and :math:`MJ\bar M^{-1}` has full column rank,
:math:`\mathrm{null}(\hat P_\omega) = \mathrm{null}(J_a^T)`, and prescribing
:math:`\hat\tau` is prescribing :math:`u` (``formulation.md``). Its (37)-(38) give, for
:math:`r = 1` and any particular solution :math:`\tilde\tau_1` and null vector
:math:`\tilde\tau_0`, the minimum 2-norm torques at
:math:`\gamma = -\langle\tilde\tau_0, \tilde\tau_1\rangle / \langle\tilde\tau_0,
\tilde\tau_0\rangle` (:func:`paper_gamma`).

This module generalises the paper to any :math:`r`, to a weighted norm, to an
internal-force term and to actuator limits. Every method solves (exactly, approximately,
or ignoring the limits) one problem class, :class:`DistributionProblem`:

.. math::

    \min_\tau\ \tfrac12\tau^TW\tau + \tfrac12|G\tau - g|^2
    \quad\text{s.t.}\quad J_a^T\tau = u, \quad \tau_{lower} \le \tau \le \tau_{upper},

:math:`W` symmetric positive definite (default :math:`I`: the paper's 2-norm), the
optional term :math:`G` (p, n_a), :math:`g` (p,) (e.g. the constraint-force error of the
force law, default none), limits that may be infinite. With :math:`H = W + G^TG` and
:math:`c = -G^Tg` the objective is :math:`\tfrac12\tau^TH\tau + c^T\tau` (+ const).

Methods (:data:`DISTRIBUTORS`, :func:`make_distributor`):

* :class:`MinimumNorm` (``"min_norm"``): the closed form of the equality-constrained
  problem for any :math:`r`,
  :math:`\gamma^* = -(N_a^THN_a)^{-1}N_a^T(H\tau_p + c)` (the paper's (37)-(38) for
  :math:`W = I`, no :math:`G`, :math:`r = 1`). It ignores the limits; a result outside them
  is clipped into the box and reported ``SATURATED`` (then :math:`u` is no longer exactly
  realised: see ``motion_residual``).
* :class:`ExactBounded` (``"exact_bounded"``): for :math:`r = 1` the feasible
  :math:`\gamma` form an interval; the reduced objective is a convex parabola in
  :math:`\gamma`, so clamping :math:`\gamma^*` into the interval is the exact QP solution.
  :math:`r = 0`: the unique solution, checked against the limits. :math:`r \ge 2`: use
  the QP.
* :class:`QuadraticProgram` (``"qp"``): the full problem through ``qpsolvers`` (OSQP by
  default), with high-accuracy default settings, warm start, and a check of what the
  solver returns.

Statuses (:class:`DistributionStatus`): ``OK`` (u realised, limits respected),
``SATURATED`` (a limit-unaware result was clipped), ``INFEASIBLE`` (no torque within the
limits realises u), ``SOLVER_FAILED`` (the QP solver failed on a feasible problem; a
bounded solution was returned instead).

Fallback rule: when no torque within the limits realises u, every limit-aware method
returns :func:`least_motion_error`: the torques within the limits that minimise
:math:`|J_a^T\tau - u|_2`, and among those the problem's objective (on a feasible
problem this is the QP's solution, which is why it is also the bounded solution returned
when a QP solver fails for r >= 2). No method ever returns NaN or torques outside the
limits: ``limit_violation`` is always 0. Violations at rounding level (:math:`10^{-12}`
relative to :attr:`DistributionProblem.scale`) are clipped without being reported.
"""

from __future__ import annotations

import enum
import importlib.metadata
import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
import qpsolvers
import scipy.optimize
import scipy.sparse

from .errors import InvalidInputError, SolverError, SolverNotInstalledError
from .validation import as_matrix, as_spd, as_vector

__all__ = [
    "DISTRIBUTORS",
    "Distribution",
    "DistributionProblem",
    "DistributionStatus",
    "ExactBounded",
    "InPlaceOSQP",
    "MinimumNorm",
    "QuadraticProgram",
    "damped_distribution",
    "least_motion_error",
    "make_distributor",
    "paper_gamma",
]

DISTRIBUTORS = ("min_norm", "exact_bounded", "qp")
"""Names accepted by :func:`make_distributor`."""

# Violations of the limits (and empty intervals of gamma) below this, relative to
# DistributionProblem.scale, are rounding: they are clipped without being reported.
_ROUNDING = 1e-12
# Entries of the unit null vector below this are zero (r = 1 interval).
_ZERO_ENTRY = 1e-14
_EPS = float(np.finfo(float).eps)

# pip commands for every solver qpsolvers knows (its optional extras); "" when the solver
# has no wheel on PyPI (build it from source, see the qpsolvers documentation).
_INSTALL = {
    "clarabel": "pip install clarabel",
    "copt": "pip install coptpy",
    "cvxopt": "pip install cvxopt",
    "daqp": "pip install daqp",
    "ecos": "pip install ecos",
    "gurobi": "pip install gurobipy",
    "highs": "pip install highspy",
    "hpipm": "",
    "jaxopt_osqp": "pip install jaxopt",
    "kvxopt": "pip install kvxopt",
    "mosek": "pip install mosek cvxopt",
    "nppro": "",
    "osqp": "pip install osqp",
    "pdhcg": "pip install pdhcg",
    "piqp": "pip install piqp",
    "proxqp": "pip install proxsuite",
    "pyqpmad": "pip install pyqpmad",
    "qpalm": "pip install qpalm",
    "qpax": "pip install qpax",
    "qpoases": "",
    "qpswift": "",
    "qtqp": "pip install qtqp",
    "quadprog": "pip install quadprog",
    "scs": "pip install scs",
    "sip": "pip install sip-qp-python",
}


def _osqp_settings() -> dict[str, Any]:
    try:
        major = int(importlib.metadata.version("osqp").split(".")[0])
    except (importlib.metadata.PackageNotFoundError, ValueError):  # pragma: no cover
        major = 1
    if major >= 1:
        # raise_error=False: failures are detected and handled here (and OSQP 1.x warns
        # when it is left unset)
        return {"polishing": True, "polish_refine_iter": 10, "raise_error": False}
    return {"polish": True, "polish_refine_iter": 10}  # pragma: no cover - OSQP 0.6


# High-accuracy defaults (the problems are tiny: accuracy is cheap). Active-set solvers
# (quadprog, daqp) are exact on their final active set and need nothing.
_DEFAULT_SETTINGS: dict[str, dict[str, Any]] = {
    # ADMM: 1e-10 tolerances, then polishing (an equality-constrained solve on the
    # guessed active set) gives solutions at rounding level; max_iter bounds the time
    # of a stall (the hardest random problems measured needed ~6000)
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "max_iter": 20_000, **_osqp_settings()},
    # interior point: 1e-12 gaps and feasibility (default 1e-8; at 1e-10, errors of 1e-8
    # in tau remained near active bounds, at 1e-12 they are below 1e-10)
    "clarabel": {
        "tol_gap_abs": 1e-12,
        "tol_gap_rel": 1e-12,
        "tol_feas": 1e-12,
        "tol_ktratio": 1e-10,
    },
    # proximal augmented Lagrangian: the default eps_abs is 1e-3 (!); 1e-12 with the
    # duality gap checked too (without it, errors of 1e-10 remain), dense backend;
    # max_iter 100 outer iterations (default 10000: an infeasible problem whose
    # infeasibility it did not detect took 20 s; feasible ones needed at most 17)
    "proxqp": {
        "max_iter": 100,
        "eps_abs": 1e-12,
        "eps_rel": 0.0,
        "check_duality_gap": True,
        "eps_duality_gap_abs": 1e-12,
        "eps_duality_gap_rel": 0.0,
        "backend": "dense",
    },
    # active set: a primal tolerance of 1e-10 on the inactive bounds (default 1e-6)
    "daqp": {"primal_tol": 1e-10},
    "quadprog": {},
    # solvers not installed (not measured) here: the documented accuracy settings
    "piqp": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "qpalm": {"eps_abs": 1e-10, "eps_rel": 1e-10},
    "scs": {"eps_abs": 1e-9, "eps_rel": 1e-9},
    "cvxopt": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "ecos": {"abstol": 1e-10, "reltol": 1e-10, "feastol": 1e-10},
    "highs": {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
}

# Acceptance tolerance of a QP solution (equality residual and bound violation, relative
# to DistributionProblem.scale): 100-1000 x the worst raw residual measured on 400
# random problems with these settings (osqp 7e-15 when polishing succeeds, bounded by
# its 1e-10 tolerances otherwise; quadprog 4e-15; clarabel 5e-14; daqp 4e-13; proxqp
# 1e-12): a converged solution is never refused, garbage is.
_DEFAULT_TOLERANCE = {
    "osqp": 1e-8,
    "clarabel": 1e-9,
    "proxqp": 1e-9,
    "daqp": 1e-10,
    "quadprog": 1e-10,
}
_FALLBACK_TOLERANCE = 1e-6

# Solvers measured to accept +-inf in lb/ub (tests/test_distribution.py); for any other
# one the finite bounds are passed as inequality rows G tau <= h instead.
_ACCEPTS_INFINITE_BOUNDS = frozenset({"osqp", "clarabel", "proxqp", "daqp", "quadprog"})


class DistributionStatus(str, enum.Enum):
    """Outcome of a redistribution.

    Attributes:
        OK: u is realised and the limits are respected.
        SATURATED: A limit-unaware method's solution violated the limits and was clipped
            into them: u is no longer exactly realised (see ``motion_residual``).
        INFEASIBLE: No torque within the limits realises u: the least-motion-error
            fallback (:func:`least_motion_error`) was returned.
        SOLVER_FAILED: The QP solver failed (or returned nonsense) on a feasible problem:
            a bounded solution was returned instead.
        DAMPED: Near an actuation singularity (J_a near rank deficient) the controller asked
            for a damped least-squares solution (:func:`damped_distribution`): u is
            realised only where the actuators can, with bounded torques.
    """

    OK = "ok"
    SATURATED = "saturated"
    INFEASIBLE = "infeasible"
    SOLVER_FAILED = "solver_failed"
    DAMPED = "damped"

    def __str__(self) -> str:
        return self.value


class Distribution(NamedTuple):
    """Actuator torques realising a reduced generalised force, and how they were found.

    Attributes:
        tau_a: Actuator torques (n_a,) [N m or N], always within the limits.
        gamma: Null-space coordinate N_a^T tau_a (r,) [N m or N] (the internal force).
        status: What happened (:class:`DistributionStatus`).
        motion_residual: max |J_a^T tau_a - u| [N m or N]: rounding unless the status is
            SATURATED or INFEASIBLE.
        limit_violation: max(0, tau_a - upper, lower - tau_a): always 0.
        method: The distributor's name (``"min_norm"``, ``"exact_bounded"``, ``"qp"``).
        solver: The QP solver's qpsolvers name (None for the closed forms).
    """

    tau_a: np.ndarray
    gamma: np.ndarray
    status: DistributionStatus
    motion_residual: float
    limit_violation: float
    method: str
    solver: str | None


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.flags.writeable = False
    return arr


def _limit_violation(tau: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """max(0, tau - upper, lower - tau)."""
    return max(0.0, float((tau - upper).max()), float((lower - tau).max()))


@dataclass(frozen=True, eq=False)
class DistributionProblem:
    r"""One redistribution problem (build it with :meth:`build`, which validates it).

    .. math::

        \min_\tau\ \tfrac12\tau^TW\tau + \tfrac12|G\tau - g|^2
        \quad\text{s.t.}\quad J_a^T\tau = u, \quad lower \le \tau \le upper.

    The arrays, given and derived, are read-only; derived quantities (the SVD of J_a and
    everything built on it) are computed once, on first use. Construct it directly only
    with arrays that :meth:`build` would accept (nothing is checked then).

    Attributes:
        J_a: Actuated rows of the embedding Jacobian (n_a, m), full column rank.
        u: Reduced generalised force (m,) [N m or N].
        lower: Lower torque limits (n_a,), may contain -inf.
        upper: Upper torque limits (n_a,), may contain +inf; lower <= upper.
        W: Torque weight (n_a, n_a), symmetric positive definite.
        G: Internal-force term matrix (p, n_a) (p = 0: no term).
        g: Its target (p,).
        motion_weight: L (m, m), or a function returning it, or None (identity): the
            fallback minimises :math:`|L(J_a^T\tau - u)|` when no torque within the limits
            realises u. With :math:`L = \bar M^{-1}` it minimises the ACCELERATION error
            (what the controllers pass); only evaluated when the fallback runs.
    """

    J_a: np.ndarray
    u: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    W: np.ndarray
    G: np.ndarray
    g: np.ndarray
    motion_weight: Any = None

    @classmethod
    def build(
        cls,
        J_a: Any,
        u: Any,
        lower: Any = None,
        upper: Any = None,
        W: Any = None,
        G: Any = None,
        g: Any = None,
        *,
        svd: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
        trusted: bool = False,
        motion_weight: Any = None,
    ) -> DistributionProblem:
        """Validate the inputs and build the problem.

        Args:
            J_a: Actuated rows of the embedding Jacobian (n_a, m), n_a >= m, full column
                rank.
            u: Reduced generalised force (m,) [N m or N].
            lower: Lower limits (n_a,) (or a scalar); default -inf. May contain -inf.
            upper: Upper limits (n_a,) (or a scalar); default +inf. May contain +inf.
            W: Weight (n_a, n_a), symmetric positive definite; a scalar means W I and a
                vector a diagonal. Default I (the paper's 2-norm).
            G: Internal-force term (p, n_a); default none.
            g: Its target (p,); default zero when G is given.
            motion_weight: See the attribute (an (m, m) array, a function returning one,
                or None).
            svd: ``np.linalg.svd(J_a, full_matrices=True)`` if already computed (e.g. by
                :class:`pcontrol.State` for its conditioning): it is not recomputed.
            trusted: Skip the conversions and checks of the inputs (float arrays of the
                right shapes, finite u, lower <= upper, W symmetric positive definite or
                None): for callers that produced them, like the controllers. The rank of
                J_a is still checked.

        Raises:
            InvalidInputError: Wrong shape, NaN (or inf where not allowed), lower > upper,
                a lower limit of +inf or an upper of -inf, W not symmetric positive
                definite, J_a not of full column rank. The error carries ``name``,
                ``expected`` and ``received``.
        """
        if trusted:
            return cls._trusted(J_a, u, lower, upper, W, G, g, svd, motion_weight)
        try:
            J_arr = J_a if isinstance(J_a, np.ndarray) else np.asarray(J_a, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"redistribution: J_a must be a numeric matrix (n_a, m): {exc}",
                name="J_a",
                expected="(n_a, m)",
                received=type(J_a).__name__,
            ) from None
        if J_arr.ndim != 2 or J_arr.shape[1] < 1 or J_arr.shape[0] < J_arr.shape[1]:
            raise InvalidInputError(
                "redistribution: J_a must be a matrix (n_a, m) with n_a >= m >= 1 "
                f"(at least as many actuators as degrees of freedom), got shape {J_arr.shape}",
                name="J_a",
                expected="(n_a, m) with n_a >= m >= 1",
                received=J_arr.shape,
            )
        n_a, m = J_arr.shape
        J_arr = as_matrix(J_arr, (n_a, m), "J_a")
        u_arr = as_vector(u, m, "u")
        lower_arr = _bound(lower, n_a, "lower", -np.inf)
        upper_arr = _bound(upper, n_a, "upper", np.inf)
        if lower is not None and upper is not None and (lower_arr > upper_arr).any():
            bad = np.flatnonzero(lower_arr > upper_arr)
            raise InvalidInputError(
                f"redistribution: lower > upper for actuators {bad.tolist()} "
                f"(lower {lower_arr[bad].tolist()}, upper {upper_arr[bad].tolist()})",
                name="lower",
                expected="lower <= upper",
                received=(lower_arr, upper_arr),
            )
        if W is None:
            W_arr, identity = np.eye(n_a), True
        else:
            W_arr, identity = _spd(W, n_a)
        plain = identity and G is None
        if G is None:
            if g is not None:
                raise InvalidInputError(
                    "redistribution: g given without G",
                    name="g",
                    expected="None when G is None",
                    received=np.shape(g),
                )
            G_arr, g_arr = np.zeros((0, n_a)), np.zeros(0)
        else:
            G_arr = np.asarray(G, dtype=float) if not isinstance(G, np.ndarray) else G
            if G_arr.ndim == 1 and G_arr.shape == (n_a,):
                G_arr = G_arr.reshape(1, n_a)
            if G_arr.ndim != 2 or G_arr.shape[1] != n_a:
                raise InvalidInputError(
                    f"redistribution: G must have shape (p, {n_a}), got shape {G_arr.shape}",
                    name="G",
                    expected=("p", n_a),
                    received=G_arr.shape,
                )
            G_arr = as_matrix(G_arr, G_arr.shape, "G")
            p = G_arr.shape[0]
            g_arr = np.zeros(p) if g is None else as_vector(g, p, "g")
        svd = np.linalg.svd(J_arr, full_matrices=True) if svd is None else svd
        _check_rank(svd[1], n_a, m)
        for arr in (J_arr, u_arr, lower_arr, upper_arr, W_arr, G_arr, g_arr):
            arr.flags.writeable = False
        if motion_weight is not None and not callable(motion_weight):
            motion_weight = as_matrix(motion_weight, (m, m), "motion_weight")
        problem = cls(J_arr, u_arr, lower_arr, upper_arr, W_arr, G_arr, g_arr, motion_weight)
        # seed the caches with what validation already computed
        problem.__dict__["_svd"] = svd
        problem.__dict__["_plain"] = plain
        problem.__dict__["has_limits"] = bool(
            (lower is not None and np.isfinite(lower_arr).any())
            or (upper is not None and np.isfinite(upper_arr).any())
        )
        return problem

    @classmethod
    def _trusted(cls, J_a, u, lower, upper, W, G, g, svd, motion_weight) -> DistributionProblem:
        """The problem from inputs the caller guarantees (see ``build(trusted=True)``)."""
        n_a, m = J_a.shape
        lower = np.full(n_a, -np.inf) if lower is None else lower
        upper = np.full(n_a, np.inf) if upper is None else upper
        plain = W is None and G is None
        W = np.eye(n_a) if W is None else W
        if G is None:
            G, g = _NO_TERM[n_a] if n_a in _NO_TERM else _no_term(n_a)
        svd = np.linalg.svd(J_a, full_matrices=True) if svd is None else svd
        _check_rank(svd[1], n_a, m)
        problem = cls(J_a, u, lower, upper, W, G, g, motion_weight)
        problem.__dict__["_svd"] = svd
        problem.__dict__["_plain"] = plain
        return problem

    # ------------------------------------------------------------------ sizes
    @property
    def n_a(self) -> int:
        """Number of actuators."""
        return self.J_a.shape[0]

    @property
    def m(self) -> int:
        """Degrees of freedom."""
        return self.J_a.shape[1]

    @property
    def r(self) -> int:
        """Degree of redundancy n_a - m."""
        return self.J_a.shape[0] - self.J_a.shape[1]

    # ------------------------------------------------------------------ derived
    @cached_property
    def _svd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.linalg.svd(self.J_a, full_matrices=True)

    @cached_property
    def _plain(self) -> bool:
        """W = I and no G term: the objective is the paper's 2-norm."""
        return self.G.shape[0] == 0 and np.array_equal(self.W, np.eye(self.n_a))

    @cached_property
    def null_space(self) -> np.ndarray:
        """N_a (n_a, r): orthonormal basis of null(J_a^T), U[:, m:] of the SVD."""
        return _frozen(np.ascontiguousarray(self._svd[0][:, self.m :]))

    @cached_property
    def particular(self) -> np.ndarray:
        """tau_p = pinv(J_a^T) u (n_a,): the minimum 2-norm solution of J_a^T tau = u."""
        U, S, Vt = self._svd
        return _frozen(U[:, : self.m] @ ((Vt @ self.u) / S))

    @cached_property
    def hessian(self) -> np.ndarray:
        """H = W + G^T G (n_a, n_a), symmetric positive definite."""
        if self.G.shape[0] == 0:
            return self.W
        H = self.W + self.G.T @ self.G
        return _frozen(0.5 * (H + H.T))

    @cached_property
    def gradient(self) -> np.ndarray:
        """c = -G^T g (n_a,): the objective is 1/2 tau^T H tau + c^T tau + const."""
        if self.G.shape[0] == 0:
            return _frozen(np.zeros(self.n_a))
        return _frozen(-(self.G.T @ self.g))

    @cached_property
    def reduced_hessian(self) -> np.ndarray:
        """N_a^T H N_a (r, r): the objective's curvature in gamma, positive definite."""
        N = self.null_space
        if self._plain:
            return _frozen(np.eye(self.r))
        return _frozen(N.T @ self.hessian @ N)

    @cached_property
    def optimal_gamma(self) -> np.ndarray:
        r"""The equality-constrained optimum gamma* (r,), ignoring the limits.

        :math:`\gamma^* = -(N_a^THN_a)^{-1}N_a^T(H\tau_p + c)`; zero for the plain 2-norm
        (:math:`\tau_p` is already orthogonal to :math:`N_a`).
        """
        r = self.r
        if r == 0 or self._plain:
            return _frozen(np.zeros(r))
        rhs = self.null_space.T @ (self.hessian @ self.particular + self.gradient)
        Hr = self.reduced_hessian
        return _frozen(-rhs / Hr[0, 0] if r == 1 else -np.linalg.solve(Hr, rhs))

    @cached_property
    def has_limits(self) -> bool:
        """Whether any limit is finite."""
        return bool(np.isfinite(self.lower).any() or np.isfinite(self.upper).any())

    @cached_property
    def scale(self) -> float:
        """max(1, |u|_inf, |tau_p|_inf): the torque scale that tolerances are relative to."""
        return max(1.0, float(np.abs(self.u).max()), float(np.abs(self.particular).max()))

    def objective(self, tau: np.ndarray) -> float:
        """1/2 tau^T W tau + 1/2 |G tau - g|^2."""
        tau = np.asarray(tau, dtype=float)
        value = 0.5 * float(tau @ self.W @ tau)
        if self.G.shape[0]:
            e = self.G @ tau - self.g
            value += 0.5 * float(e @ e)
        return value

    def _clip(self, tau: np.ndarray) -> float:
        """Clip tau (n_a,) into the limits in place; return its violation before."""
        if not self.has_limits:
            return 0.0
        violation = _limit_violation(tau, self.lower, self.upper)
        if violation > 0.0:
            np.maximum(tau, self.lower, out=tau)
            np.minimum(tau, self.upper, out=tau)
        return violation

    def _result(
        self,
        tau: np.ndarray,
        status: DistributionStatus,
        method: str,
        solver: str | None = None,
    ) -> Distribution:
        """Package torques (already within the limits) as a :class:`Distribution`."""
        residual = self.J_a.T @ tau
        residual -= self.u
        violation = _limit_violation(tau, self.lower, self.upper) if self.has_limits else 0.0
        return Distribution(
            tau,
            self.null_space.T @ tau,
            status,
            float(np.abs(residual).max()),
            violation,
            method,
            solver,
        )


_NO_TERM: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _no_term(n_a: int) -> tuple[np.ndarray, np.ndarray]:
    """The (read-only, shared) empty internal-force term for n_a actuators."""
    G, g = np.zeros((0, n_a)), np.zeros(0)
    G.flags.writeable = g.flags.writeable = False
    _NO_TERM[n_a] = (G, g)
    return G, g


def _check_rank(sv: np.ndarray, n_a: int, m: int) -> None:
    """Raise when J_a (singular values ``sv``) is not of full column rank."""
    rank_tol = sv[0] * max(n_a, m) * _EPS
    if not sv[-1] > rank_tol:
        raise InvalidInputError(
            f"redistribution: J_a ({n_a}, {m}) is not of full column rank "
            f"(singular values {sv.tolist()}): the actuators cannot produce every "
            "generalised force here (actuation singularity)",
            name="J_a",
            expected=f"rank {m}",
            received=int(np.sum(sv > rank_tol)),
        )


def _bound(value: Any, n_a: int, name: str, default: float) -> np.ndarray:
    if value is None:
        return np.full(n_a, default)
    if np.ndim(value) == 0 and n_a > 1:
        value = np.full(n_a, value, dtype=float)
    arr = as_vector(value, n_a, name, allow_inf=True)
    wrong = -default  # a lower limit of +inf (or an upper of -inf) admits no torque
    if (arr == wrong).any():
        raise InvalidInputError(
            f"redistribution: {name} limit of {wrong} at actuators "
            f"{np.flatnonzero(arr == wrong).tolist()} admits no torque",
            name=name,
            expected=f"finite values or {default}",
            received=arr,
        )
    return arr


def _spd(value: Any, n_a: int) -> tuple[np.ndarray, bool]:
    """W from a scalar, a diagonal (n_a,) or a matrix (n_a, n_a), checked SPD; is it I?"""
    W = as_spd(value, n_a, "W")
    return W, bool(np.array_equal(W, np.eye(n_a)))


# ---------------------------------------------------------------------- helpers
def paper_gamma(tau_1: Any, tau_0: Any) -> float:
    r"""The paper's (38): the gamma minimising :math:`|\tau_1 + \gamma\tau_0|_2` (r = 1).

    :math:`\gamma = -\langle\tau_0, \tau_1\rangle / \langle\tau_0, \tau_0\rangle` for any
    particular solution :math:`\tau_1` (:math:`J_a^T\tau_1 = u`) and any nonzero null
    vector :math:`\tau_0` (:math:`J_a^T\tau_0 = 0`).

    Args:
        tau_1: A particular solution (n_a,).
        tau_0: A null vector (n_a,), nonzero.

    Raises:
        InvalidInputError: Shapes differ, non-finite entries, or tau_0 = 0.
    """
    t1 = as_vector(tau_1, np.size(tau_1), "tau_1")
    t0 = as_vector(tau_0, t1.size, "tau_0")
    norm2 = float(t0 @ t0)
    if norm2 == 0.0:
        raise InvalidInputError(
            "paper_gamma: the null vector tau_0 is zero",
            name="tau_0",
            expected="a nonzero null vector",
            received=t0,
        )
    return -float(t0 @ t1) / norm2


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
        tau (n_a,), within the limits.
    """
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


def _infeasible(problem: DistributionProblem, method: str, solver: str | None) -> Distribution:
    return problem._result(
        least_motion_error(problem), DistributionStatus.INFEASIBLE, method, solver
    )


# ---------------------------------------------------------------------- methods
class MinimumNorm:
    r"""Closed-form minimum-(weighted-)norm redistribution, any r; ignores the limits.

    :math:`\tau = \tau_p + N_a\gamma^*`,
    :math:`\gamma^* = -(N_a^THN_a)^{-1}N_a^T(H\tau_p + c)` (:attr:`DistributionProblem.
    optimal_gamma`): the paper's (37)-(38) generalised to any r, a weight W and the G
    term; r = 0 gives the unique solution. A result outside the limits is clipped into
    them and reported ``SATURATED`` (never a silent violation).
    """

    name = "min_norm"

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Distribute u (see the class)."""
        tau = problem.particular.copy()
        if problem.r and not problem._plain:
            tau += problem.null_space @ problem.optimal_gamma
        violation = problem._clip(tau)
        status = DistributionStatus.OK
        if violation and violation > _ROUNDING * problem.scale:
            status = DistributionStatus.SATURATED
        return problem._result(tau, status, self.name)

    def __repr__(self) -> str:
        return "MinimumNorm()"


def _interval(problem: DistributionProblem) -> tuple[float, float] | None:
    """The feasible gamma interval [lo, hi] for r = 1 (None if empty beyond rounding)."""
    tp = problem.particular
    n = problem.null_space[:, 0]
    lower, upper = problem.lower, problem.upper
    zero = np.abs(n) <= _ZERO_ENTRY
    any_zero = bool(zero.any())
    if any_zero:  # these rows do not involve gamma: tau_p must satisfy them
        tol = _ROUNDING * problem.scale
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
        if lo - hi > _ROUNDING * problem.scale:
            return None
        lo = hi = 0.5 * (lo + hi)
    return lo, hi


def _exact_bounded(
    problem: DistributionProblem, method: str, solver: str | None, status: DistributionStatus
) -> Distribution | None:
    """The exact solution for r <= 1, with ``status``; None if infeasible."""
    if problem.r == 0:
        tau = problem.particular.copy()
        violation = problem._clip(tau)
        if violation and violation > _ROUNDING * problem.scale:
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
        """Distribute u (see the class)."""
        if problem.r >= 2:
            raise InvalidInputError(
                f"exact_bounded handles redundancy r <= 1, this problem has r = {problem.r} "
                f"(n_a = {problem.n_a}, m = {problem.m}): use the QP "
                "(make_distributor('qp') / QuadraticProgram)",
                name="r",
                expected="r <= 1",
                received=problem.r,
            )
        result = _exact_bounded(problem, self.name, None, DistributionStatus.OK)
        return _infeasible(problem, self.name, None) if result is None else result

    def __repr__(self) -> str:
        return "ExactBounded()"


class QuadraticProgram:
    r"""The full redistribution QP through ``qpsolvers``.

    Builds ``qpsolvers.Problem(P=H, q=c, A=J_a^T, b=u, lb=lower, ub=upper)`` (:meth:`build`;
    sparse CSC matrices for the solvers that want them), solves it with
    ``qpsolvers.solve_problem`` and checks the answer: ``solution.found``, a finite x of
    the right shape, the equality residual and the bound violation within ``tolerance``
    (relative to :attr:`DistributionProblem.scale`). A checked solution is clipped into
    the limits and reported ``OK``. Otherwise (the solver failed, raised, or returned
    nonsense): on a feasible problem, the exact bounded solution computed without a QP
    solver (:class:`ExactBounded`'s for r <= 1, :func:`least_motion_error` for r >= 2,
    which on a feasible problem is the QP's solution) with ``SOLVER_FAILED``; on an
    infeasible one, :func:`least_motion_error` with ``INFEASIBLE``. Never NaN. The
    solver's warnings are silenced (the status says what happened, and
    :attr:`last_solution` keeps the solver's answer).

    Warm start: the last returned torques are passed as ``initvals`` (used by osqp, proxqp
    and daqp; ignored by clarabel and quadprog); :meth:`reset` forgets them.

    Infinite limits: a side that is infinite everywhere is omitted (``lb``/``ub = None``);
    otherwise +-inf entries are passed as they are to the solvers measured to accept them
    (clarabel, daqp, osqp, proxqp, quadprog: tests/test_distribution.py); for any other
    solver the finite limits become inequality rows ``G tau <= h`` instead.

    Default settings (``settings`` overrides them), chosen for accuracy since the
    problems are tiny: OSQP ``eps_abs = eps_rel = 1e-10``, ``max_iter = 20000``,
    polishing with 10 refinement iterations; Clarabel gap and feasibility tolerances
    1e-12, ``tol_ktratio = 1e-10``; ProxQP ``eps_abs = 1e-12``, ``eps_rel = 0``, duality
    gap checked at 1e-12, ``max_iter = 100``, dense backend; DAQP ``primal_tol = 1e-10``;
    quadprog none (exact active set); the documented accuracy settings for piqp, qpalm,
    scs, cvxopt, ecos and highs (not measured here); solver defaults for the others.

    Args:
        solver: A name in ``qpsolvers.available_solvers`` (default ``"osqp"``).
        settings: Solver settings (keyword arguments of ``qpsolvers.solve_problem``),
            overriding the defaults.
        warm_start: Pass the previous solution as ``initvals``.
        tolerance: Acceptance tolerance (relative) of the equality residual and bound
            violation; default per solver (osqp 1e-8; clarabel, proxqp 1e-9; daqp,
            quadprog 1e-10; 1e-6 for the others).

    Attributes:
        solver: The solver's name.
        settings: The settings used.
        tolerance: The acceptance tolerance.
        last_solution: The last ``qpsolvers.Solution`` (None before the first solve or
            when the solver raised).

    Raises:
        SolverNotInstalledError: Unknown or uninstalled solver (carries ``solver``,
            ``installed`` and ``install``).
        SolverError: The solver raised on a tiny test problem solved once here, e.g. for
            a setting it does not know (carries ``solver``, ``status``, ``settings``):
            without this check such a setting would make every call fall back.
        InvalidInputError: Non-positive tolerance.
    """

    name = "qp"

    def __init__(
        self,
        solver: str = "osqp",
        settings: dict[str, Any] | None = None,
        warm_start: bool = True,
        tolerance: float | None = None,
    ) -> None:
        installed = tuple(qpsolvers.available_solvers)
        if solver not in installed:
            install = _INSTALL.get(solver, "")
            if install:
                how = f"install it with `{install}`"
            elif solver in _INSTALL:
                how = "it has no wheel on PyPI: build it from source (see the qpsolvers docs)"
            else:
                how = f"qpsolvers does not know it (known solvers: {', '.join(sorted(_INSTALL))})"
            raise SolverNotInstalledError(
                f"QP solver {solver!r} is not installed: {how}; installed solvers: "
                f"{', '.join(installed) if installed else 'none'}",
                solver=solver,
                installed=installed,
                install=install,
                status="not installed",
            )
        if tolerance is not None and not tolerance > 0:
            raise InvalidInputError(
                f"QuadraticProgram: tolerance must be > 0, got {tolerance}",
                name="tolerance",
                expected="> 0",
                received=tolerance,
            )
        self.solver = solver
        self.settings = {**_DEFAULT_SETTINGS.get(solver, {}), **(settings or {})}
        self.warm_start = bool(warm_start)
        self.tolerance = (
            _DEFAULT_TOLERANCE.get(solver, _FALLBACK_TOLERANCE)
            if tolerance is None
            else float(tolerance)
        )
        self.last_solution: qpsolvers.Solution | None = None
        self._dense = solver in qpsolvers.dense_solvers
        self._inf_ok = solver in _ACCEPTS_INFINITE_BOUNDS
        self._last: np.ndarray | None = None
        self._probe()

    def _probe(self) -> None:
        """Solve a tiny problem once, so that refused settings fail here, not every step."""
        probe = DistributionProblem.build(
            np.array([[1.0], [1.0]]), np.array([1.0]), np.array([-1.0, -np.inf]), 1.0
        )
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                qpsolvers.solve_problem(self.build(probe), solver=self.solver, **self.settings)
        except Exception as exc:
            raise SolverError(
                f"QP solver {self.solver!r} refused a test problem with the settings "
                f"{self.settings}: {type(exc).__name__}: {exc}",
                solver=self.solver,
                status=str(exc),
                settings=dict(self.settings),
            ) from exc

    def reset(self) -> None:
        """Forget the previous solution (no warm start at the next call)."""
        self._last = None
        self.last_solution = None

    def build(self, problem: DistributionProblem) -> qpsolvers.Problem:
        """The ``qpsolvers.Problem`` of a redistribution problem (see the class)."""
        # copies: the problem's arrays are read-only, which some solvers' bindings
        # (quadprog, daqp: Cython buffers) refuse
        P, q, A = problem.hessian.copy(), problem.gradient.copy(), problem.J_a.T.copy()
        b, lower, upper = problem.u.copy(), problem.lower, problem.upper
        lb = None if np.isneginf(lower).all() else lower.copy()
        ub = None if np.isposinf(upper).all() else upper.copy()
        G = h = None
        if not self._inf_ok and (
            (lb is not None and not np.isfinite(lb).all())
            or (ub is not None and not np.isfinite(ub).all())
        ):
            eye = np.eye(problem.n_a)
            lo, up = np.isfinite(lower), np.isfinite(upper)
            G = np.vstack([-eye[lo], eye[up]])
            h = np.concatenate([-lower[lo], upper[up]])
            lb = ub = None
        if not self._dense:
            P = scipy.sparse.csc_matrix(P)
            A = scipy.sparse.csc_matrix(A)
            G = None if G is None else scipy.sparse.csc_matrix(G)
        return qpsolvers.Problem(P, q, G, h, A, b, lb, ub)

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Solve the redistribution QP (see the class)."""
        qp = self.build(problem)
        initvals = None
        if self.warm_start and self._last is not None and self._last.shape == (problem.n_a,):
            initvals = self._last
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                solution = qpsolvers.solve_problem(
                    qp, solver=self.solver, initvals=initvals, **self.settings
                )
        except Exception:  # any solver error: handled as a failure below
            solution = None
        self.last_solution = solution
        tau = self._checked(problem, solution)
        if tau is not None:
            result = problem._result(tau, DistributionStatus.OK, self.name, self.solver)
        else:
            result = self._fallback(problem)
        self._last = result.tau_a.copy()
        return result

    def _checked(self, problem: DistributionProblem, solution: Any) -> np.ndarray | None:
        """The solver's x (a copy, clipped into the limits) if it passes the checks."""
        if solution is None or not solution.found or solution.x is None:
            return None
        try:
            x = np.array(solution.x, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            return None
        if x.shape != (problem.n_a,) or not np.isfinite(x).all():
            return None
        tol = self.tolerance * problem.scale
        if np.abs(problem.J_a.T @ x - problem.u).max() > tol:
            return None
        if problem._clip(x) > tol:  # within tolerance: clipped into the limits
            return None
        return x

    def _fallback(self, problem: DistributionProblem) -> Distribution:
        if problem.r <= 1:
            result = _exact_bounded(
                problem, self.name, self.solver, DistributionStatus.SOLVER_FAILED
            )
            return _infeasible(problem, self.name, self.solver) if result is None else result
        tau = least_motion_error(problem)
        result = problem._result(tau, DistributionStatus.SOLVER_FAILED, self.name, self.solver)
        if result.motion_residual > self.tolerance * problem.scale:
            return result._replace(status=DistributionStatus.INFEASIBLE)
        return result

    def __repr__(self) -> str:
        return (
            f"QuadraticProgram(solver={self.solver!r}, warm_start={self.warm_start}, "
            f"tolerance={self.tolerance:g})"
        )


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

    def __call__(self, problem: DistributionProblem) -> Distribution:
        """Solve the redistribution QP, updating the solver in place (see the class)."""
        if self._osqp is None or self._shape != (problem.n_a, problem.m):
            self._setup(problem)
        else:
            low, high = self._bounds(problem)
            self._osqp.update(
                Px=problem.hessian[self._p_rows, self._p_cols],
                Ax=self._a_data(problem),
                q=problem.gradient,
                l=low,
                u=high,
            )
        try:
            res = self._osqp.solve(raise_error=False)
            solved = res.info.status_val in (1, 2)  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
            x = res.x if solved else None
        except Exception:  # any solver error: handled as a failure below
            x, res = None, None
        self.last_solution = res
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
    """
    n_a, m = J_a.shape
    A, b = J_a.T, u
    if motion_weight is not None:
        A, b = motion_weight @ A, motion_weight @ b
    stacked = np.vstack([A, damping * np.eye(n_a)])
    rhs = np.concatenate([b, np.zeros(n_a)])
    result = scipy.optimize.lsq_linear(
        stacked, rhs, bounds=(lower, upper), method="bvls", tol=1e-14
    )
    tau = np.minimum(np.maximum(result.x, lower), upper)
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


def make_distributor(name: str, **options: Any) -> MinimumNorm | ExactBounded | QuadraticProgram:
    """A distributor by name.

    Args:
        name: ``"min_norm"``, ``"exact_bounded"`` or ``"qp"`` (:data:`DISTRIBUTORS`).
        **options: Passed to :class:`QuadraticProgram` (``solver``, ``settings``,
            ``warm_start``, ``tolerance``); ``in_place=True`` gives :class:`InPlaceOSQP`
            (OSQP set up once and updated in place: the QP for control loops); the
            closed forms take none.

    Raises:
        InvalidInputError: Unknown name, or options for a closed form.
        SolverNotInstalledError: The QP solver asked for is not installed.
    """
    if name == "qp":
        if options.pop("in_place", False):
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
    raise InvalidInputError(
        f"unknown distributor {name!r}; valid names: {', '.join(DISTRIBUTORS)}",
        name="name",
        expected=DISTRIBUTORS,
        received=name,
    )
