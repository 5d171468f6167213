"""A home pose when none is given: pcontrol chooses an assembly mode, and says which.

A closed chain assembles in several modes (elbow up or down per leg); the home pose fixes
the one a robot works in. A description without one (a plain URDF with closures in code,
a ``pcontrol:closed_chain`` without ``home``) gets one here: Gauss-Newton on every
coordinate (:func:`pcontrol.model.assembly.solve_closure`) from the neutral configuration,
then from seeded random configurations, until an assembly is found whose closure Jacobian
A (or A_d, when the independent coordinates are given) is well conditioned. The loader
then warns (:class:`pcontrol.errors.AssemblyModeWarning`) with the pose it found, its
closure residual and the signs of the dependent joints' angles (the elbow signs).

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.model.closures`,
:mod:`pcontrol.model.assembly` (and :class:`pcontrol.Robot` for type hints only).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import LoopClosureError
from .assembly import solve_closure
from .closures import ClosureKinematics, LoopClosure

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["DefaultHome", "assembly_mode_text", "default_home"]

_GUESSES = 40
_GOOD_CONDITION = 100.0


class DefaultHome(NamedTuple):
    """The assembly pcontrol chose.

    Attributes:
        q: The assembled configuration (nq,).
        residual: Its max closure residual [m or rad].
        condition: Condition number of A (or A_d) there.
        guesses: How many starting configurations were tried.
    """

    q: np.ndarray
    residual: float
    condition: float
    guesses: int


def _starts(model: pin.Model, count: int) -> list[np.ndarray]:
    """The neutral configuration, then seeded random ones within the limits (internal)."""
    rng = np.random.default_rng(0)
    lower = np.maximum(np.asarray(model.lowerPositionLimit, dtype=float), -np.pi)
    upper = np.minimum(np.asarray(model.upperPositionLimit, dtype=float), np.pi)
    starts = [pin.neutral(model)]
    for _ in range(count - 1):
        q = pin.neutral(model)
        for j in range(1, model.njoints):
            if model.nqs[j] == 1 and model.nvs[j] == 1:
                i = model.idx_qs[j]
                lo, hi = (lower[i], upper[i]) if lower[i] < upper[i] else (-np.pi, np.pi)
                q[i] = rng.uniform(lo, hi)
        starts.append(q)
    return starts


def default_home(
    model: pin.Model,
    closures: Sequence[LoopClosure],
    independent: Sequence[str] | None,
    where: str,
) -> DefaultHome:
    """An assembled configuration of the closed chain, chosen by pcontrol.

    Args:
        model: The open tree's model.
        closures: Its loop closures.
        independent: The independent joints, if known (their A_d must be well conditioned).
        where: The robot's description, for messages.

    Raises:
        LoopClosureError: No starting configuration closes the loops.
    """
    kinematics = ClosureKinematics(model, closures, where)
    data = model.createData()
    columns = None
    if independent and all(model.existJointName(j) for j in independent):
        idx_i = {int(model.idx_vs[model.getJointId(j)]) for j in independent}
        columns = np.array([i for i in range(model.nv) if i not in idx_i], dtype=int)
    best: DefaultHome | None = None
    best_residual = np.inf
    for count, start in enumerate(_starts(model, _GUESSES), start=1):
        try:
            q, err, _ = solve_closure(
                model,
                kinematics,
                start,
                np.arange(model.nv),
                tolerance=1e-13,
                max_iterations=100,
                max_step=0.5,
                data=data,
            )
        except np.linalg.LinAlgError:
            continue
        best_residual = min(best_residual, err)
        if not err <= 1e-10:
            continue
        a = kinematics.jacobian(data)
        block = a if columns is None or columns.size != a.shape[0] else a[:, columns]
        condition = float(np.linalg.cond(block))
        if not np.isfinite(condition):
            continue
        if best is None or condition < best.condition:
            best = DefaultHome(q, float(err), condition, count)
        if condition < _GOOD_CONDITION:
            break
    if best is None:
        raise LoopClosureError(
            f"{where}: no home pose given and the loops close from none of {_GUESSES} "
            f"starting configurations (best least-squares closure residual "
            f"{best_residual:.3g}); give home= (a configuration near the assembly you want) "
            "or check the closure frames and link lengths",
            residual=float(best_residual),
            q=pin.neutral(model),
        )
    return best._replace(guesses=count)


def assembly_mode_text(robot: Robot, chosen: DefaultHome, where: str) -> str:
    """The warning that says which assembly mode pcontrol chose."""
    residual = float(np.abs(robot.residual(robot.home)).max())
    names = robot.joint_names
    model = robot.model
    pose = ", ".join(
        f"{j}={robot.home[model.idx_qs[model.getJointId(j)]]:.4f}"
        for j in names
        if model.nqs[model.getJointId(j)] == 1
    )
    signs = []
    for i in robot.idx_d:
        jid = int(np.flatnonzero(np.asarray(model.idx_vs) == i)[-1])
        if model.nqs[jid] != 1:
            continue
        angle = float(robot.home[model.idx_qs[jid]])
        wrapped = (angle + np.pi) % (2 * np.pi) - np.pi
        signs.append(f"{model.names[jid]} {'+' if wrapped >= 0 else '-'}")
    return (
        f"{where}: no home pose given; pcontrol chose an assembly mode: home {pose} "
        f"(closure residual {residual:.2g}, cond {chosen.condition:.3g}); signs of the "
        f"dependent joints (elbows): {', '.join(signs) or 'none'}. Give home= (or a "
        "<pcontrol:home> element) to choose another assembly mode."
    )
