r"""A full, physically consistent parameter vector from identified base parameters.

The base parameters :math:`\beta = Tp` fix p only up to the null space of the regressor;
the physical fit chooses, by one convex program (Wensing, Kim and Slotine, RA-L 2017),

.. math::

    \min_p\ \frac{\lVert R(Tp - \hat\beta)\rVert^2}{\lVert R\hat\beta\rVert^2}
    + \delta\Big(\sum_b\lVert W_b^{-1/2}(\mathcal J_b(p) - W_b)W_b^{-1/2}\rVert_F^2
    + \sum_i\big(\tfrac{a_i - a_i^0}{a_{\text{ref}, i}}\big)^2\Big)
    \quad\text{s.t.}\quad \mathcal J_b(p) \succeq \mu_bI, \quad a_i \ge 0,

where :math:`H_B = QR` is the stacked regressor's base columns (so the first term is the
least-squares misfit of the data, normalised), :math:`W_b = \mathcal J_b(p^0)` the prior's
pseudo-inertias (the robot's own parameters by default) measured in their natural metric
(:func:`pcontrol.model.inertia.natural_metric`), :math:`\delta = 10^{-6}` a small weight
that only selects among the fits of the data, and :math:`\mu_b = 10^{-9}\lambda_{\max}(W_b)`
keeps every body strictly inside the cone for the solver's tolerance. The solution is
finally projected exactly onto :math:`\mathcal J_b \succeq 0` (eigenvalues clipped) and
checked by :func:`pcontrol.model.parameters.physical_consistency`.

Needs cvxpy with an SDP solver (Clarabel, or SCS): ``pip install "pcontrol[identification]"``.

Imports: numpy, cvxpy (lazily), :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model`.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..errors import InvalidInputError, PControlError, SolverError, SolverNotInstalledError
from ..model import Robot
from ..model.inertia import PSEUDO_INERTIA_BASIS, dynamic_parameters, natural_metric
from ..model.inertia import pseudo_inertia as _pseudo_inertia
from ..model.parameters import n_parameters, physical_consistency, require_physical
from ..validation import as_instance, as_matrix, as_real_array, as_text, as_vector, brief

__all__ = ["SDP_SOLVERS", "PhysicalFit", "physical_fit"]

SDP_SOLVERS = ("CLARABEL", "SCS")
"""The cvxpy solvers tried, in order."""

_DELTA = 1e-6
_MARGIN = 1e-9


class PhysicalFit(NamedTuple):
    """The result of the physical fit.

    Attributes:
        parameters: The full parameter vector (n_p,), physical.
        solver: The cvxpy solver that solved it.
        status: Its status (``optimal`` or ``optimal_inaccurate``).
        data_misfit: The normalised first term at the solution (0 when the identified base
            parameters are physically realisable and matched exactly).
    """

    parameters: np.ndarray
    solver: str
    status: str
    data_misfit: float


def _cvxpy():
    try:
        import cvxpy
    except ImportError:
        raise SolverNotInstalledError(
            "the physical fit needs cvxpy with an SDP solver (Clarabel or SCS): "
            'pip install "pcontrol[identification]"',
            solver="cvxpy",
            installed=(),
            install='pip install "pcontrol[identification]"',
        ) from None
    return cvxpy


def physical_fit(
    robot: Robot,
    base_map: np.ndarray,
    base: np.ndarray,
    R: np.ndarray,
    prior: np.ndarray,
    scales: np.ndarray,
    solver: str | None = None,
) -> PhysicalFit:
    r"""Solve the program of the module docstring.

    Args:
        robot: The robot (layout of p).
        base_map: T (r, n_p): the base parameters are :math:`Tp`.
        base: :math:`\hat\beta` (r,), the least-squares base parameters.
        R: The triangular factor (r, r) of the base columns of the stacked regressor.
        prior: Parameters (n_p,) the fit stays closest to in the unidentifiable
            directions (physical).
        scales: Magnitudes of the parameters (n_p,) (armatures' reference scales).
        solver: A cvxpy solver name; default the first of :data:`SDP_SOLVERS` installed.

    Returns:
        The fitted parameters and how they were found.

    Raises:
        InvalidInputError: Malformed arguments: not a robot; arrays that are not finite
            real numbers of the shapes above (r >= 1); base parameters whose misfit's
            normalisation |R beta|^2 is not a normal number (|R beta| outside
            [1e-150, 1e150]); a singular R; a prior that is not physical; scales outside
            [1e-150, 1e150]; a solver name that is not a string.
        SolverNotInstalledError: cvxpy or every SDP solver missing.
        SolverError: The solver failed (a solver that panics included).
    """
    robot, base_map, base, R, prior, scales, solver = _checked(
        robot, base_map, base, R, prior, scales, solver
    )
    cp = _cvxpy()
    installed = set(cp.installed_solvers())
    candidates = [solver] if solver else [s for s in SDP_SOLVERS if s in installed]
    if not candidates or candidates[0] not in installed:
        raise SolverNotInstalledError(
            f"solver {solver!r} is not installed for the physical fit; installed cvxpy "
            f"solvers: {sorted(installed)}"
            if solver
            else f"no SDP solver for the physical fit among {sorted(installed)}",
            solver=solver or SDP_SOLVERS[0],
            installed=tuple(sorted(installed)),
            install='pip install "pcontrol[identification]"',
        )
    model = robot.model
    nb = model.njoints - 1
    n_p = prior.size
    metric = natural_metric(prior[: 10 * nb].reshape(nb, 10))
    top = np.linalg.eigvalsh(metric.W)[:, -1]
    p = cp.Variable(n_p)
    target = R @ base
    norm = max(float(target @ target), 1e-300)
    misfit = cp.sum_squares(R @ (base_map @ p) - target) / norm
    regular = []
    constraints = []
    flat = PSEUDO_INERTIA_BASIS.reshape(10, 16).T  # vec(J) = flat @ pi
    for b in range(nb):
        Jb = cp.reshape(flat @ p[10 * b : 10 * b + 10], (4, 4), order="C")
        Jb = 0.5 * (Jb + Jb.T)
        diff = metric.W_inv_half[b] @ (Jb - metric.W[b]) @ metric.W_inv_half[b]
        regular.append(cp.sum_squares(diff))
        constraints.append(Jb >> _MARGIN * top[b] * np.eye(4))
    arm = p[10 * nb :]
    arm_ref = scales[10 * nb :]
    regular.append(cp.sum_squares(cp.multiply(1.0 / arm_ref, arm - prior[10 * nb :])))
    constraints.append(arm >= 0)
    problem = cp.Problem(cp.Minimize(misfit + _DELTA * cp.sum(regular)), constraints)
    last_error: BaseException | None = None
    for name in candidates:
        try:
            problem.solve(solver=name)
        except cp.error.SolverError as exc:  # pragma: no cover - solver specific
            last_error = exc
            continue
        except BaseException as exc:  # a Rust solver's panic (pyo3's PanicException)
            if type(exc).__name__ != "PanicException":
                raise
            last_error = exc  # pragma: no cover - the inputs are checked above
            continue
        if problem.status in ("optimal", "optimal_inaccurate") and p.value is not None:
            out = _clip(np.asarray(p.value, dtype=float), nb)
            problems = physical_consistency(model, out)
            if problems:  # pragma: no cover - the clip makes every body PSD
                raise PControlError("the physical fit is not physical: " + "; ".join(problems))
            value = float(np.sum((R @ (base_map @ out) - target) ** 2) / norm)
            return PhysicalFit(out, name, problem.status, value)
        last_error = SolverError(
            f"{name} returned {problem.status}", solver=name, status=problem.status, settings={}
        )
    raise SolverError(
        f"the physical fit failed: {last_error}",
        solver=candidates[-1],
        status=getattr(problem, "status", None),
        settings={},
    )


def _checked(
    robot: Any,
    base_map: Any,
    base: Any,
    R: Any,
    prior: Any,
    scales: Any,
    solver: Any,
) -> tuple[Robot, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, str | None]:
    """:func:`physical_fit`'s arguments checked (internal)."""
    robot = as_instance(robot, Robot, "robot", "a pcontrol.Robot")
    n_p = n_parameters(robot.model)
    T = as_real_array(base_map, "base_map", 2)
    if T.shape[0] < 1 or T.shape[1] != n_p:
        raise InvalidInputError(
            f"base_map must have shape (r, {n_p}) with r >= 1, got {T.shape}",
            name="base_map",
            expected=("r", n_p),
            received=T.shape,
        )
    r = T.shape[0]
    beta = as_vector(base, r, "base")
    R = as_matrix(R, (r, r), "R")
    sv = np.linalg.svd(R, compute_uv=False)
    if not sv[-1] > r * np.finfo(float).eps * sv[0]:  # the base columns' factor: full rank
        raise InvalidInputError(
            f"physical_fit: R must be nonsingular (the triangular factor of the base "
            f"columns), its singular values are {brief(sv)}",
            name="R",
            expected="a nonsingular (r, r) matrix",
            received=brief(sv),
        )
    with np.errstate(over="ignore", invalid="ignore"):
        target = R @ beta
    size = float(np.abs(target).max(initial=0.0))
    if not 1e-150 <= size <= 1e150:  # NaN included: the misfit is divided by |R base|^2
        raise InvalidInputError(
            f"physical_fit: |R base| = {size:.3g} must be in [1e-150, 1e150] (the misfit is "
            "normalised by its square)",
            name="base",
            expected="1e-150 <= |R base| <= 1e150",
            received=size,
        )
    prior = require_physical(robot.model, prior, "prior")
    scales = as_vector(scales, n_p, "scales")
    if not ((scales >= 1e-150).all() and (scales <= 1e150).all()):  # squares of 1 / s finite
        raise InvalidInputError(
            "physical_fit: scales must be in [1e-150, 1e150] (parameter magnitudes)",
            name="scales",
            expected="[1e-150, 1e150]",
            received=brief(scales),
        )
    solver = None if solver is None else as_text(solver, "solver")
    return robot, T, beta, R, prior, scales, solver


def _clip(p: np.ndarray, nb: int) -> np.ndarray:
    """Every body's pseudo-inertia projected onto the PSD cone, armatures onto >= 0."""
    out = p.copy()
    J = _pseudo_inertia(out[: 10 * nb].reshape(nb, 10))
    lam, U = np.linalg.eigh(0.5 * (J + np.swapaxes(J, -1, -2)))
    if np.any(lam[:, 0] < 0):
        lam = np.maximum(lam, 0.0)
        J = (U * lam[:, None, :]) @ np.swapaxes(U, -1, -2)
        out[: 10 * nb] = dynamic_parameters(J).reshape(-1)
    out[10 * nb :] = np.maximum(out[10 * nb :], 0.0)
    return out
