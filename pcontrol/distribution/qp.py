r"""The redistribution QP through ``qpsolvers``: build a ``qpsolvers.Problem``, solve, check.

Imports: numpy, scipy, qpsolvers, :mod:`pcontrol.errors`, the problem, the exact bounded
solution and the fallback of :mod:`pcontrol.distribution`.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib.metadata
import io
import math
import numbers
import os
import re
import sys
import tempfile
import warnings
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import qpsolvers
import scipy.sparse

from ..errors import InvalidInputError, SolverError, SolverNotInstalledError
from ..validation import as_flag, as_instance, as_mapping, as_scalar, as_text
from .exact_bounded import exact_bounded_solution
from .fallback import finite_result, infeasible, least_motion_error
from .problem import Distribution, DistributionProblem, DistributionStatus

__all__ = ["QuadraticProgram", "known_settings"]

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

# Solvers measured to accept +-inf in lb/ub (tests/distribution/test_qp.py); for any other
# one the finite bounds are passed as inequality rows G tau <= h instead.
_ACCEPTS_INFINITE_BOUNDS = frozenset({"osqp", "clarabel", "proxqp", "daqp", "quadprog"})


def _flush_c_streams() -> None:
    """Flush Python's and C's standard streams (C buffers printf when not on a terminal)."""
    sys.stdout.flush()
    sys.stderr.flush()
    with contextlib.suppress(OSError, AttributeError):  # no C library to ask
        ctypes.CDLL(None).fflush(None)


@contextlib.contextmanager
def _silenced(output: list[str]) -> Iterator[None]:
    """What C code prints on file descriptors 1 and 2 inside the block, appended to output.

    OSQP prints why it refuses a setting ("max_iter must be positive"), through Python's
    ``sys.stdout`` or from C: captured, it becomes the error's message instead of being left
    on the terminal.
    """
    _flush_c_streams()
    saved = [os.dup(1), os.dup(2)]
    text = io.StringIO()
    try:
        with (
            tempfile.TemporaryFile() as buffer,
            contextlib.redirect_stdout(text),
            contextlib.redirect_stderr(text),
        ):
            os.dup2(buffer.fileno(), 1)
            os.dup2(buffer.fileno(), 2)
            try:
                yield
            finally:
                _flush_c_streams()
                os.dup2(saved[0], 1)
                os.dup2(saved[1], 2)
                buffer.seek(0)
                output.append(text.getvalue())
                output.append(buffer.read().decode("utf-8", errors="replace"))
    finally:
        for fd in saved:
            os.close(fd)


# keywords of qpsolvers.solve_problem that pcontrol passes itself
_RESERVED_SETTINGS = ("solver", "initvals")


def known_settings(solver: str) -> tuple[str, ...] | None:
    """The settings a QP solver accepts, read from the solver itself when it can say.

    OSQP: its settings structure (and the keys its interface renames or handles); Clarabel:
    its ``DefaultSettings``; ProxQP: the keywords of ``proxqp.dense.solve`` (and qpsolvers'
    ``backend``); DAQP: the settings its documentation lists; quadprog: none. ``None`` for
    another solver (its settings are checked by solving a test problem only).
    """
    try:
        if solver == "osqp":
            import osqp

            fields = [k for k in osqp.OSQP().ext.OSQPSettings.__dict__ if not k.startswith("_")]
            extra = ["rho", "solver_type", "cg_preconditioner", "polish", "warm_start"]
            return tuple(sorted({*fields, *extra, "raise_error", "verbose"}))
        if solver == "clarabel":
            import clarabel

            names = [k for k in dir(clarabel.DefaultSettings()) if not k.startswith("_")]
            return tuple(sorted(set(names) - {"default"}))
        if solver == "proxqp":
            import proxsuite

            head = proxsuite.proxqp.dense.solve.__doc__.split("\n", 1)[0]
            names = re.findall(r"(\w+): ", head)
            skip = {"H", "g", "A", "b", "C", "l", "u", "x", "y", "z"}
            return tuple(sorted({n for n in names if n not in skip} | {"backend"}))
        if solver == "daqp":
            import daqp

            doc = (daqp.solve.__doc__ or "").split("Available settings include:", 1)[-1]
            names = re.findall(r"\* (\w+)\s*:", doc.split("See <", 1)[0])
            return tuple(sorted(set(names))) or None
        if solver == "quadprog":
            return ()
    except Exception:  # a solver version that does not say: the test problem decides
        return None
    return None


def _check_settings(solver: str, settings: Any) -> dict[str, Any]:
    """Settings as a dict of names to values: no reserved keys, no NaN or complex values."""
    settings = dict(as_mapping(settings, "settings"))
    reserved = [k for k in settings if k in _RESERVED_SETTINGS]
    if reserved:
        raise InvalidInputError(
            f"QuadraticProgram settings: {', '.join(map(repr, reserved))} cannot be a setting "
            "(pcontrol passes the solver and the warm start itself: use solver= and "
            "warm_start=)",
            name="settings",
            expected="solver settings",
            received=tuple(reserved),
        )
    for key, value in settings.items():
        bad = isinstance(value, complex) or (
            isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isnan(value)
        )
        if bad or value is None:
            raise InvalidInputError(
                f"QuadraticProgram settings: {key!r} = {value!r} is not a valid setting value "
                "(a number, a boolean or a string)",
                name="settings",
                expected="a real number, a boolean or a string",
                received={key: repr(value)},
            )
    return settings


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
    (clarabel, daqp, osqp, proxqp, quadprog: tests/distribution/test_qp.py); for any other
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
            overriding the defaults; ``None`` for the defaults. A setting the solver does
            not take is refused, listing the ones it does (:func:`known_settings`).
        warm_start: Pass the previous solution as ``initvals`` (True or False).
        tolerance: Acceptance tolerance (relative), a finite number > 0, of the equality
            residual and bound violation; default per solver (osqp 1e-8; clarabel, proxqp
            1e-9; daqp, quadprog 1e-10; 1e-6 for the others).

    Attributes:
        solver: The solver's name.
        settings: The settings used.
        tolerance: The acceptance tolerance.
        last_solution: The last ``qpsolvers.Solution`` (None before the first solve or
            when the solver raised).

    Raises:
        SolverNotInstalledError: Unknown or uninstalled solver (carries ``solver``,
            ``installed`` and ``install``).
        InvalidInputError: A solver name that is not a string, settings that are not a
            mapping, a setting the solver refuses (unknown, or a value it does not take:
            the error lists the valid settings), a non-positive or infinite tolerance.
        SolverError: The solver raised on a tiny test problem solved once here with all
            the settings, although each alone is accepted (carries ``solver``, ``status``,
            ``settings``): without this check every call would fall back.
    """

    name = "qp"

    def __init__(
        self,
        solver: str = "osqp",
        settings: dict[str, Any] | None = None,
        warm_start: bool = True,
        tolerance: float | None = None,
    ) -> None:
        solver = as_text(solver, "solver")
        settings = {} if settings is None else _check_settings(solver, settings)
        warm_start = as_flag(warm_start, "warm_start")
        if tolerance is not None:
            tolerance = as_scalar(tolerance, "tolerance", minimum=0.0, strict=True)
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
        self.solver = solver
        self.settings = {**_DEFAULT_SETTINGS.get(solver, {}), **settings}
        self.warm_start = warm_start
        self.tolerance = (
            _DEFAULT_TOLERANCE.get(solver, _FALLBACK_TOLERANCE)
            if tolerance is None
            else float(tolerance)
        )
        self.last_solution: qpsolvers.Solution | None = None
        self._dense = solver in qpsolvers.dense_solvers
        self._inf_ok = solver in _ACCEPTS_INFINITE_BOUNDS
        self._last: np.ndarray | None = None
        self._probe(settings)

    def _solve_probe(self, settings: Mapping[str, Any]) -> str | None:
        """Solve a tiny problem with these settings; why the solver refused them, if it did.

        The reason is the solver's exception, or what it printed (captured).
        """
        probe = DistributionProblem.build(
            np.array([[1.0], [1.0]]), np.array([1.0]), np.array([-1.0, -np.inf]), 1.0
        )
        printed: list[str] = []
        try:
            with warnings.catch_warnings(), _silenced(printed):
                warnings.simplefilter("ignore")
                qpsolvers.solve_problem(self.build(probe), solver=self.solver, **settings)
        except Exception as exc:
            said = " ".join(line.strip() for line in "".join(printed).splitlines()[:2])
            first = (str(exc).strip().splitlines() or [""])[0]
            return f"{type(exc).__name__}: {said or first}"[:200]
        return None

    def _probe(self, given: Mapping[str, Any]) -> None:
        """Solve a tiny problem once, so that refused settings fail here, not every step.

        When it fails, each setting the caller gave is tried alone (with the defaults) to
        name the ones the solver refuses.
        """
        reason = self._solve_probe(self.settings)
        if reason is None:
            return
        defaults = _DEFAULT_SETTINGS.get(self.solver, {})
        refused = {}
        for key, value in given.items():
            alone = self._solve_probe({**defaults, key: value})
            if alone is not None:
                refused[key] = alone
        if refused:
            valid = known_settings(self.solver)
            listing = (
                f"valid settings of {self.solver}: {', '.join(valid)}"
                if valid
                else f"{self.solver} takes no settings"
                if valid == ()
                else f"see the documentation of {self.solver} for its settings"
            )
            key = next(iter(refused))
            raise InvalidInputError(
                f"QuadraticProgram settings: the QP solver {self.solver!r} refuses "
                f"{', '.join(map(repr, refused))} ({refused[key]}); {listing}",
                name="settings",
                expected=valid,
                received=tuple(refused),
                solver=self.solver,
            )
        raise SolverError(
            f"QP solver {self.solver!r} refused a test problem with the settings "
            f"{self.settings}: {reason}",
            solver=self.solver,
            status=reason,
            settings=dict(self.settings),
        )

    def reset(self) -> None:
        """Forget the previous solution (no warm start at the next call)."""
        self._last = None
        self.last_solution = None

    def build(self, problem: DistributionProblem) -> qpsolvers.Problem:
        """The ``qpsolvers.Problem`` of a redistribution problem (see the class).

        Raises:
            InvalidInputError: ``problem`` is not a :class:`~pcontrol.DistributionProblem`.
        """
        as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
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
        """Solve the redistribution QP (see the class).

        Raises:
            InvalidInputError: ``problem`` is not a :class:`~pcontrol.DistributionProblem`.
        """
        problem = as_instance(problem, DistributionProblem, "problem", "a DistributionProblem")
        if not (np.isfinite(problem.hessian).all() and np.isfinite(problem.gradient).all()):
            self.last_solution = None  # an objective that overflowed: no solver can help
            result = self._fallback(problem)
            self._last = result.tau_a.copy()
            return result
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
        """The bounded solution without a QP solver (finite: :func:`finite_result`)."""
        with np.errstate(all="ignore"):  # overflow is caught by finite_result
            if problem.r <= 1:
                result = exact_bounded_solution(
                    problem, self.name, self.solver, DistributionStatus.SOLVER_FAILED
                )
                if result is None:
                    return infeasible(problem, self.name, self.solver)
                return finite_result(problem, result)
            try:
                tau = least_motion_error(problem)
            except (ValueError, np.linalg.LinAlgError):  # scipy refuses non-finite inputs
                tau = np.full(problem.n_a, np.nan)
            status = DistributionStatus.SOLVER_FAILED
            result = problem._result(tau, status, self.name, self.solver)
        if result.motion_residual > self.tolerance * problem.scale:
            result = result._replace(status=DistributionStatus.INFEASIBLE)
        return finite_result(problem, result)

    def __repr__(self) -> str:
        solver = "" if type(self) is not QuadraticProgram else f"solver={self.solver!r}, "
        return (
            f"{type(self).__name__}({solver}warm_start={self.warm_start}, "
            f"tolerance={self.tolerance:g})"
        )
