r"""Assembly: solving the closure equations H(q) = 0.

A closed chain's configuration is determined by its m independent coordinates, but only
implicitly: the dependent ones solve the k closure equations :math:`H(q) = 0`. This module
solves them by Newton's method (square systems) or Gauss-Newton (least squares), with
clipped and halved steps so that the solution stays in the assembly mode of its starting
guess (``docs/formulation.md``, "Closure kinematics").

* :func:`solve_closure`: the iteration on any subset of the velocity coordinates;
* :func:`assemble`: the dependent coordinates at given independent ones (what
  :meth:`pcontrol.Robot.assemble` and every simulation stage call);
* :func:`actuator_compatibility`: whether redundant actuated positions can all hold;
* :func:`assemble_actuated`: the configuration at given positions of all actuators.

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model.closures` (and :class:`pcontrol.Robot` for type hints only).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import AssemblyError, LoopClosureError, SingularConfigurationError
from ..validation import (
    MAX_MAGNITUDE,
    as_instance,
    as_integer,
    as_scalar,
    as_vector,
    check_magnitude,
)
from .closures import ClosureKinematics

if TYPE_CHECKING:
    from .robot import Robot

__all__ = [
    "AssemblyResult",
    "CompatibilityResult",
    "actuator_compatibility",
    "assemble",
    "assemble_actuated",
    "close_loops",
    "configuration",
    "solve_closure",
    "tangent_velocity",
]


class AssemblyResult(NamedTuple):
    """Outcome of solving the closure equations for the dependent coordinates.

    Attributes:
        q: Assembled configuration (nq,).
        residual: Max-norm of the selected closure residual at ``q`` [m or rad].
        iterations: Newton iterations used.
    """

    q: np.ndarray
    residual: float
    iterations: int


class CompatibilityResult(NamedTuple):
    """Whether a set of actuated joint positions can all hold on the closed chain.

    Attributes:
        compatible: True when the closure residual at the best fit is below the tolerance.
        residual: Max-norm closure residual at the least-squares fit [m or rad].
        q: The least-squares configuration with the actuated joints at the given values.
    """

    compatible: bool
    residual: float
    q: np.ndarray


def solve_closure(
    model: pin.Model,
    kinematics: ClosureKinematics,
    q: np.ndarray,
    free: np.ndarray,
    *,
    tolerance: float,
    max_iterations: int,
    max_step: float,
    data: pin.Data,
) -> tuple[np.ndarray, float, int]:
    """Solve H(q) = 0 over the velocity coordinates ``free``.

    Newton (square A_free) or Gauss-Newton (least squares, minimum-norm steps) with steps
    clipped to ``max_step`` and halved until |H|_2 decreases. Stops at the tolerance on
    max |H|, when no step decreases |H|_2 (a least-squares minimum or the rounding floor),
    or after ``max_iterations``. On return ``data`` holds the joint Jacobians and frame
    placements at the returned q.

    Args:
        model: The open tree's model.
        kinematics: Its closures.
        q: Starting configuration (nq,).
        free: Velocity indices that may move.
        tolerance: Target max |H| [m or rad].
        max_iterations: Iterations before giving up.
        max_step: Largest change of one free coordinate per iteration.
        data: Pinocchio data to work in.

    Returns:
        (q, max |H|, iterations).

    Raises:
        numpy.linalg.LinAlgError: A square A_free is exactly singular.
    """
    square = free.size == kinematics.k
    dv = np.zeros(model.nv)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    h = kinematics.residual(data)
    err, norm = float(np.abs(h).max()), float(np.linalg.norm(h))
    it = 0
    while err > tolerance and it < max_iterations and free.size:
        it += 1
        a_free = kinematics.jacobian(data)[:, free]
        step = np.linalg.solve(a_free, h) if square else np.linalg.lstsq(a_free, h, rcond=None)[0]
        biggest = float(np.abs(step).max())
        if biggest > max_step:
            step *= max_step / biggest
        scale, improved = 1.0, False
        for _ in range(20):
            dv[free] = -scale * step
            q_new = pin.integrate(model, q, dv)
            pin.computeJointJacobians(model, data, q_new)
            pin.updateFramePlacements(model, data)
            h_new = kinematics.residual(data)
            norm_new = float(np.linalg.norm(h_new))
            if norm_new < norm:
                improved = True
                break
            if norm < 1e-10:
                break  # at the rounding floor a full step that does not help ends it
            scale *= 0.5
        if not improved:
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            break
        q, h, norm = q_new, h_new, norm_new
        err = float(np.abs(h).max())
    return q, err, it


def close_loops(
    model: pin.Model,
    kinematics: ClosureKinematics,
    q_guess: np.ndarray,
    data: pin.Data,
    where: str,
) -> tuple[np.ndarray, np.ndarray]:
    """A configuration on the closure manifold near a guess, and A there (k, n).

    Gauss-Newton over every coordinate (the least-squares step stays near the guess): how
    a robot's home guess is put onto its loops before the independent coordinates exist.

    Raises:
        LoopClosureError: The loops cannot close near the guess, or the selected rows are
            dependent there.
    """
    try:
        q, err, _ = solve_closure(
            model,
            kinematics,
            q_guess,
            np.arange(model.nv),
            tolerance=1e-13,
            max_iterations=100,
            max_step=0.5,
            data=data,
        )
    except np.linalg.LinAlgError:
        err = np.inf
    if not err <= 1e-10:
        raise LoopClosureError(
            f"{where}: the loops cannot close near the home guess (least-squares closure "
            f"residual {err:.3g}); check the closure frames, the link lengths and the "
            "home pose",
            residual=float(err),
            q=q_guess,
        )
    # solve_closure leaves the joint Jacobians at q in the data
    a = kinematics.jacobian(data)
    rank = int(np.linalg.matrix_rank(a, tol=1e-9 * max(1.0, np.abs(a).max())))
    if rank < kinematics.k:
        raise LoopClosureError(
            f"{where}: the selected closure rows are dependent at the home pose "
            f"(rank {rank} of {kinematics.k}); select fewer rows (LoopClosure.rows) or check "
            "the loop geometry",
            rank=rank,
            k=kinematics.k,
        )
    return q, a


def configuration(robot: Robot, q: Any, name: str = "q") -> np.ndarray:
    """A configuration (nq,) checked: real, finite, magnitudes <= 1e6 [rad or m].

    Raises:
        InvalidInputError: Otherwise, naming ``name``.
    """
    return check_magnitude(as_vector(q, robot.nq, name), name, unit="rad or m")


def _guess(robot: Robot, guess: np.ndarray | Sequence[float] | None) -> np.ndarray:
    return np.array(robot.home if guess is None else configuration(robot, guess, "guess"))


MAX_ITERATIONS = 10_000
"""Most iterations an assembly may be given (``max_iterations``)."""


def _settings(tolerance: Any, max_iterations: Any, max_step: Any = 0.5) -> tuple[float, int, float]:
    """An iteration's settings checked (tolerance, max_iterations, max_step).

    tolerance in (0, 1] [m or rad], max_iterations in 1 .. 10000, max_step in (0, 1e6]
    [rad or m].
    """
    return (
        as_scalar(tolerance, "tolerance", minimum=0.0, strict=True, maximum=1.0),
        as_integer(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS),
        as_scalar(max_step, "max_step", minimum=0.0, strict=True, maximum=MAX_MAGNITUDE),
    )


def tangent_velocity(robot: Robot, data: pin.Data, theta_dot: np.ndarray) -> np.ndarray:
    """v (n,) with v[idx_i] = theta_dot and A v = 0, from data holding the joint Jacobians."""
    a = robot.kinematics.jacobian(data)
    v = np.zeros(robot.n)
    v[robot.idx_i] = theta_dot
    v[robot.idx_d] = -np.linalg.solve(a[:, robot.idx_d], a[:, robot.idx_i] @ theta_dot)
    return v


def assemble(
    robot: Robot,
    independent: np.ndarray | Sequence[float],
    guess: np.ndarray | Sequence[float] | None = None,
    *,
    tolerance: float = 1e-13,
    max_iterations: int = 50,
    max_step: float = 0.5,
    data: pin.Data | None = None,
) -> AssemblyResult:
    """The dependent coordinates at given independent ones (see :meth:`Robot.assemble`).

    Every argument is checked (:meth:`Robot.assemble` says how).
    """
    theta = check_magnitude(as_vector(independent, robot.m, "independent"), "independent")
    q = _guess(robot, guess)
    tolerance, max_iterations, max_step = _settings(tolerance, max_iterations, max_step)
    data = robot.workspace if data is None else as_instance(data, pin.Data, "data")
    return solve_dependent(robot, theta, q, tolerance, max_iterations, max_step, data)


def solve_dependent(
    robot: Robot,
    theta: np.ndarray,
    q: np.ndarray,
    tolerance: float,
    max_iterations: int,
    max_step: float,
    data: pin.Data,
) -> AssemblyResult:
    """:func:`assemble` without input checks (``q`` is overwritten at the independent ones)."""
    q[robot.qidx_i] = theta
    try:
        q, err, it = solve_closure(
            robot.model,
            robot.kinematics,
            q,
            robot.idx_d,
            tolerance=tolerance,
            max_iterations=max_iterations,
            max_step=max_step,
            data=data,
        )
    except np.linalg.LinAlgError as exc:
        raise SingularConfigurationError(
            f"{robot.name}: A_d is singular during assembly at independent coordinates "
            f"{np.array2string(theta, precision=6)}",
            kind="parametrisation",
            condition=np.inf,
            threshold=robot.singularity.error,
        ) from exc
    if not err <= 10 * tolerance:
        raise AssemblyError(
            f"{robot.name}: closure equations not solved for independent coordinates "
            f"{np.array2string(theta, precision=6)} after {it} Newton iterations "
            f"(residual {err:.3g} > {tolerance:.1g}); the pose is probably unreachable",
            residual=err,
            iterations=it,
            q=q,
        )
    return AssemblyResult(q, err, it)


def actuator_compatibility(
    robot: Robot,
    actuated: np.ndarray | Sequence[float],
    guess: np.ndarray | Sequence[float] | None = None,
    *,
    tolerance: float = 1e-9,
    max_iterations: int = 50,
) -> CompatibilityResult:
    """Least-squares fit of the passive coordinates (see :meth:`Robot.actuator_compatibility`)."""
    theta_a = check_magnitude(as_vector(actuated, robot.n_a, "actuated"), "actuated")
    tolerance, max_iterations, _ = _settings(tolerance, max_iterations)
    q = _guess(robot, guess)
    q[robot.qidx_a] = theta_a
    actuated_set = set(robot.idx_a.tolist())
    passive = np.array([i for i in range(robot.n) if i not in actuated_set], dtype=int)
    q, err, _ = solve_closure(
        robot.model,
        robot.kinematics,
        q,
        passive,
        tolerance=1e-14,
        max_iterations=max_iterations,
        max_step=0.5,
        data=robot.workspace,
    )
    return CompatibilityResult(err <= tolerance, err, q)


def assemble_actuated(
    robot: Robot,
    actuated: np.ndarray | Sequence[float],
    guess: np.ndarray | Sequence[float] | None = None,
    *,
    tolerance: float = 1e-9,
) -> AssemblyResult:
    """The configuration at all actuated positions (see :meth:`Robot.assemble_actuated`)."""
    fit = actuator_compatibility(robot, actuated, guess, tolerance=tolerance)
    if not fit.compatible:
        raise AssemblyError(
            f"{robot.name}: the actuated positions "
            f"{np.array2string(np.asarray(actuated, dtype=float), precision=6)} are "
            f"mutually inconsistent: no configuration closes the loops with them (best "
            f"closure residual {fit.residual:.3g} > {tolerance:.1g})",
            residual=fit.residual,
            iterations=0,
            q=fit.q,
        )
    # polish with the independent coordinates fixed at the fitted values
    return assemble(robot, fit.q[robot.qidx_i], guess=fit.q)
