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
solution: :math:`\tau_p = U_{:, :m}S^{-1}V^Tu` from the SVD :math:`J_a = USV^T`, and
:math:`N_a` the last r columns of Q of the Householder QR of :math:`J_a` (for r = 1 oriented
so that :math:`\det[J_a\ N_a] > 0`: :func:`pcontrol.kernels.canonical.null_space_basis`,
the basis the compiled step uses too). The null-space coordinate
:math:`\gamma = N_a^T\tau_a` changes only the internal (antagonistic) force, never the
motion.

The paper's (35)-(36) write the same constraint as :math:`\hat P_\omega\tilde\tau = \hat\tau`
with :math:`\hat P_\omega` the actuated columns of :math:`P_\omega`; since
:math:`P_\omega S = MJ\bar M^{-1}J_a^T` and :math:`MJ\bar M^{-1}` has full column rank,
:math:`\mathrm{null}(\hat P_\omega) = \mathrm{null}(J_a^T)`, and prescribing
:math:`\hat\tau` is prescribing :math:`u` (``docs/formulation.md``). Its (37)-(38) give, for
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

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidInputError
from ..kernels import distribution as _kernels
from ..kernels.canonical import null_space_basis
from ..validation import (
    as_flag,
    as_matrix,
    as_real_array,
    as_scalar,
    as_spd,
    as_vector,
    brief,
)

__all__ = ["ROUNDING", "ZERO_ENTRY", "Distribution", "DistributionProblem", "DistributionStatus"]

ROUNDING = _kernels.ROUNDING  # one value for both paths (the compiled kernels')
"""Violations of the limits (and empty intervals of gamma) below this, relative to
:attr:`DistributionProblem.scale`, are rounding: they are clipped without being reported."""
ZERO_ENTRY = _kernels.ZERO_ENTRY
"""Entries of the unit null vector below this are zero (r = 1 interval)."""
_EPS = float(np.finfo(float).eps)


class DistributionStatus(str, enum.Enum):
    """Outcome of a redistribution.

    Attributes:
        OK: u is realised and the limits are respected.
        SATURATED: A limit-unaware method's solution violated the limits and was clipped
            into them: u is no longer exactly realised (see ``motion_residual``).
        INFEASIBLE: No torque within the limits realises u: the least-motion-error
            fallback (:func:`least_motion_error`) was returned.
        SOLVER_FAILED: The method failed numerically: the QP solver failed (or returned
            nonsense) on a feasible problem, or a method's arithmetic overflowed (torques
            that would not be finite, e.g. a force term G of entries near 1e155): a finite
            bounded solution was returned instead.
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

    def __repr__(self) -> str:
        solver = f", solver={self.solver!r}" if self.solver else ""
        return (
            f"Distribution(status={str(self.status)!r}, method={self.method!r}{solver}, "
            f"tau_a={brief(self.tau_a)}, gamma={brief(self.gamma)}, "
            f"motion_residual={self.motion_residual:.2g}, "
            f"limit_violation={self.limit_violation:.2g})"
        )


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
            InvalidInputError: Not real numbers (text, booleans, complex, a mapping), wrong
                shape, NaN (or inf where not allowed), lower > upper, a lower limit of +inf
                or an upper of -inf, W not symmetric positive definite, J_a not of full
                column rank. The error carries ``name``, ``expected`` and ``received``.

        Magnitudes are not bounded (u, W, G, g enter linearly); a method whose arithmetic
        overflows on them reports ``SOLVER_FAILED`` with finite bounded torques.
        """
        if as_flag(trusted, "trusted"):
            return cls._trusted(J_a, u, lower, upper, W, G, g, svd, motion_weight)
        J_arr = as_real_array(J_a, "J_a", (0, 1, 2))
        if J_arr.ndim != 2 or J_arr.shape[1] < 1 or J_arr.shape[0] < J_arr.shape[1]:
            raise InvalidInputError(
                "redistribution: J_a must be a matrix (n_a, m) with n_a >= m >= 1 "
                f"(at least as many actuators as degrees of freedom), got shape {J_arr.shape}",
                name="J_a",
                expected="(n_a, m) with n_a >= m >= 1",
                received=J_arr.shape,
            )
        n_a, m = J_arr.shape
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
            G_arr: np.ndarray = np.zeros((0, n_a))
            g_arr = np.zeros(0)
        else:
            G_arr = as_real_array(G, "G", (1, 2))
            if G_arr.ndim == 1 and G_arr.shape == (n_a,):
                G_arr = G_arr.reshape(1, n_a)
            if G_arr.ndim != 2 or G_arr.shape[1] != n_a:
                raise InvalidInputError(
                    f"redistribution: G must have shape (p, {n_a}), got shape {G_arr.shape}",
                    name="G",
                    expected=("p", n_a),
                    received=G_arr.shape,
                )
            p = G_arr.shape[0]
            g_arr = np.zeros(p) if g is None else as_vector(g, p, "g")
        svd = np.linalg.svd(J_arr, full_matrices=True) if svd is None else _check_svd(svd, n_a, m)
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
        """N_a (n_a, r): orthonormal basis of null(J_a^T).

        The basis :func:`pcontrol.kernels.canonical.null_space_basis` defines (Householder
        QR; for r = 1 oriented, det[J_a N_a] > 0): the compiled step uses the same one, so
        both report the same gamma.
        """
        return _frozen(null_space_basis(self.J_a))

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
        with np.errstate(all="ignore"):  # entries near 1e155 overflow: the methods check
            H = self.W + self.G.T @ self.G
            return _frozen(0.5 * (H + H.T))

    @cached_property
    def gradient(self) -> np.ndarray:
        """c = -G^T g (n_a,): the objective is 1/2 tau^T H tau + c^T tau + const."""
        if self.G.shape[0] == 0:
            return _frozen(np.zeros(self.n_a))
        with np.errstate(all="ignore"):  # the methods check
            return _frozen(-(self.G.T @ self.g))

    @cached_property
    def reduced_hessian(self) -> np.ndarray:
        """N_a^T H N_a (r, r): the objective's curvature in gamma, positive definite."""
        N = self.null_space
        if self._plain:
            return _frozen(np.eye(self.r))
        with np.errstate(all="ignore"):  # the methods check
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
        with np.errstate(all="ignore"):  # the methods check
            rhs = self.null_space.T @ (self.hessian @ self.particular + self.gradient)
            Hr = self.reduced_hessian
            if r == 1:
                return _frozen(-rhs / Hr[0, 0])
            try:
                return _frozen(-np.linalg.solve(Hr, rhs))
            except np.linalg.LinAlgError:  # an overflowed (singular) curvature
                return _frozen(np.full(r, np.nan))

    @cached_property
    def has_limits(self) -> bool:
        """Whether any limit is finite."""
        return bool(np.isfinite(self.lower).any() or np.isfinite(self.upper).any())

    @cached_property
    def scale(self) -> float:
        """max(1, |u|_inf, |tau_p|_inf): the torque scale that tolerances are relative to."""
        return max(1.0, float(np.abs(self.u).max()), float(np.abs(self.particular).max()))

    def __repr__(self) -> str:
        limits = (
            f"lower={brief(self.lower)}, upper={brief(self.upper)}"
            if self.has_limits
            else "no limits"
        )
        weight = "W=I" if np.array_equal(self.W, np.eye(self.n_a)) else f"W={brief(self.W)}"
        term = f", G {self.G.shape}" if self.G.shape[0] else ""
        return (
            f"DistributionProblem(n_a={self.n_a}, m={self.m}, r={self.r}, u={brief(self.u)}, "
            f"{limits}, {weight}{term})"
        )

    def objective(self, tau: np.ndarray) -> float:
        """1/2 tau^T W tau + 1/2 |G tau - g|^2 for torques tau (n_a,).

        Raises:
            InvalidInputError: tau not (n_a,) finite real numbers, or an objective that
                overflows (tau, W or G too large: its squares are not finite).
        """
        tau = as_vector(tau, self.n_a, "tau")
        with np.errstate(over="ignore", invalid="ignore"):  # checked below
            value = 0.5 * float(tau @ self.W @ tau)
            if self.G.shape[0]:
                e = self.G @ tau - self.g
                value += 0.5 * float(e @ e)
        if not np.isfinite(value):
            raise InvalidInputError(
                f"the objective overflows at tau = {brief(tau)} (its squares are not finite)",
                name="tau",
                expected="torques whose objective is finite",
                received=brief(tau),
            )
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


def _check_svd(svd: Any, n_a: int, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A given SVD of J_a checked: (U (n_a, n_a), S (m,), V^T (m, m)) (internal)."""
    shapes = ((n_a, n_a), (m,), (m, m))
    if not isinstance(svd, tuple) or len(svd) != 3:
        raise InvalidInputError(
            "redistribution: svd must be np.linalg.svd(J_a, full_matrices=True): (U, S, V^T)",
            name="svd",
            expected=shapes,
            received=type(svd).__name__,
        )
    U, S, Vt = (as_real_array(a, "svd", len(shape)) for a, shape in zip(svd, shapes, strict=True))
    if (U.shape, S.shape, Vt.shape) != shapes:
        raise InvalidInputError(
            f"redistribution: svd must have the shapes {shapes}, got "
            f"{(U.shape, S.shape, Vt.shape)}",
            name="svd",
            expected=shapes,
            received=(U.shape, S.shape, Vt.shape),
        )
    return U, S, Vt


def _ndim(value: Any) -> int:
    try:
        return int(np.ndim(value))
    except (TypeError, ValueError):  # ragged
        return -1


def _bound(value: Any, n_a: int, name: str, default: float) -> np.ndarray:
    if value is None:
        return np.full(n_a, default)
    if _ndim(value) == 0:  # a scalar limit for every actuator
        value = np.full(n_a, as_scalar(value, name, allow_inf=True))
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
