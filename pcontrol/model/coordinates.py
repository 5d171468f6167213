"""Coordinates of a closed chain: names to indices, and the choice of independent coordinates.

The independent coordinates theta~ (m of them) parametrise the closed chain; the k others
are dependent, found by assembly. A good choice keeps A_d, the closure Jacobian's columns
of the dependent coordinates, well conditioned over the workspace
(``docs/formulation.md``, "Closure kinematics").

Names to indices (what :meth:`pcontrol.Robot.q_index`, :meth:`~pcontrol.Robot.v_index` and
:meth:`~pcontrol.Robot.frame_id` return): :func:`q_index` and :func:`v_index` give a
joint's entries of q (nq,) and v (n,), an ``int`` for a joint with one coordinate
(revolute, prismatic) and a ``slice`` for a joint with several (a URDF ``continuous``
joint has nq = 2, cos and sin, and nv = 1; a spherical joint nq = 4, nv = 3), so that
``q[robot.q_index(name)]`` is always that joint's part of q; :func:`frame_id` gives a
Pinocchio frame id. Each raises :class:`~pcontrol.errors.UnknownNameError` with the valid
names.

Imports: pinocchio, numpy, scipy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence
from math import comb
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import RobotDescriptionError, UnknownNameError
from ..validation import as_names, as_scalar, as_text, as_vector, check_magnitude

__all__ = [
    "choose_independent",
    "frame_id",
    "joint_id",
    "one_dof_indices",
    "one_dof_joints",
    "q_index",
    "resolve_configuration",
    "resolve_independent",
    "v_index",
]

_MAX_COMBINATIONS = 5000


def joint_id(model: pin.Model, joint: str, where: str = "") -> int:
    """Pinocchio id of a joint of the open tree (1 .. njoints - 1; 0 is the universe).

    Raises:
        UnknownNameError: No such joint (lists the valid ones, the universe excluded).
        InvalidInputError: A name that is not a non-empty string.
    """
    as_text(joint, "joint")
    if joint == "universe" or not model.existJointName(joint):
        raise UnknownNameError("joint", joint, list(model.names)[1:], where=where)
    return int(model.getJointId(joint))


def _entries(start: int, size: int) -> int | slice:
    return start if size == 1 else slice(start, start + size)


def q_index(model: pin.Model, joint: str, where: str = "") -> int | slice:
    """A joint's entries of the configuration q (nq,): an int (one coordinate) or a slice.

    Raises:
        UnknownNameError: No such joint (lists the valid ones).
    """
    jid = joint_id(model, joint, where)
    return _entries(int(model.idx_qs[jid]), int(model.nqs[jid]))


def v_index(model: pin.Model, joint: str, where: str = "") -> int | slice:
    """A joint's entries of the velocity v (n,): an int (one DoF) or a slice.

    Raises:
        UnknownNameError: No such joint (lists the valid ones).
    """
    jid = joint_id(model, joint, where)
    return _entries(int(model.idx_vs[jid]), int(model.nvs[jid]))


def frame_id(model: pin.Model, frame: str, where: str = "") -> int:
    """Pinocchio id of a frame (a URDF link or joint, an MJCF body or site, ...).

    Raises:
        UnknownNameError: No such frame (lists the valid ones).
        InvalidInputError: A name that is not a non-empty string.
    """
    as_text(frame, "frame")
    if not model.existFrame(frame):
        raise UnknownNameError("frame", frame, [f.name for f in model.frames], where=where)
    return int(model.getFrameId(frame))


def one_dof_indices(model: pin.Model, joint: str, where: str) -> tuple[int, int]:
    """(velocity index, position index) of a one-DoF joint.

    Raises:
        UnknownNameError: No such joint (lists the valid ones).
        RobotDescriptionError: The joint is not one-DoF (e.g. a URDF ``continuous`` joint).
    """
    jid = joint_id(model, joint, where)
    if model.nvs[jid] != 1 or model.nqs[jid] != 1:
        raise RobotDescriptionError(
            f"{where}: joint {joint!r} has nq={model.nqs[jid]}, nv={model.nvs[jid]}; "
            "actuated and independent joints must be one-DoF revolute or prismatic joints "
            "(URDF 'continuous' joints have nq=2: use 'revolute' with wide limits)",
            joint=joint,
        )
    return int(model.idx_vs[jid]), int(model.idx_qs[jid])


def one_dof_joints(
    model: pin.Model, names: Sequence[str], argument: str, where: str
) -> list[tuple[int, int]]:
    """:func:`one_dof_indices` of each name, an unknown one named with ``argument``.

    Raises:
        UnknownNameError: No such joint (the message says which argument gave it).
        RobotDescriptionError: A joint that is not one-DoF.
    """
    try:
        return [one_dof_indices(model, j, where) for j in names]
    except UnknownNameError as exc:
        raise exc.relocate(suffix=f" (in {argument})") from None


def resolve_independent(
    model: pin.Model,
    a_home: np.ndarray,
    independent: Sequence[str] | None,
    idx_a: np.ndarray,
    actuated: Sequence[str],
    k: int,
    singularity: Any,
    where: str,
) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """The independent coordinates of a robot: names, velocity and position indices, idx_d.

    ``independent`` given (m one-DoF joint names) or ``None`` (:func:`choose_independent`),
    checked to parametrise the loops at the home pose (cond(A_d) below
    ``singularity.error``).

    Raises:
        InvalidInputError: Not a list of names.
        RobotDescriptionError: Not m distinct one-DoF joints, or A_d singular at home.
    """
    n = model.nv
    m = n - k
    if independent is None:
        independent = choose_independent(model, a_home, idx_a, actuated, m, singularity.warn)
    names = as_names(independent, "independent_joints", minimum=0, unique=False)
    if len(names) != m or len(set(names)) != m:
        raise RobotDescriptionError(
            f"{where}: independent_joints gives {len(names)} coordinates ({names}); the "
            f"mechanism has m = n - k = {n} - {k} = {m} degrees of freedom and needs m "
            "distinct ones",
            m=m,
            received=names,
        )
    indices = one_dof_joints(model, names, "independent_joints", where)
    idx_i = np.array([v for v, _ in indices])
    qidx_i = np.array([q for _, q in indices])
    independent_set = set(idx_i.tolist())
    idx_d = np.array([i for i in range(n) if i not in independent_set])
    cond = float(np.linalg.cond(a_home[:, idx_d]))
    if not np.isfinite(cond) or cond > singularity.error:
        raise RobotDescriptionError(
            f"{where}: the independent coordinates {names} do not parametrise the loops at "
            f"the home pose (condition number of A_d {cond:.3g}); choose joints whose motion "
            "is not fixed by the others",
            independent=names,
            condition=cond,
        )
    return names, idx_i, qidx_i, idx_d


def choose_independent(
    model: pin.Model,
    a_home: np.ndarray,
    idx_a: np.ndarray,
    actuated: Sequence[str],
    m: int,
    warn: float,
) -> tuple[str, ...]:
    """The independent coordinates with the best-conditioned A_d at the home pose.

    Among the actuated joints: every combination of m of them when there are at most
    5000, the one with the smallest cond(A_d) if it is below ``warn``. Otherwise the k
    best-conditioned columns of A (column-pivoted QR) become the dependent coordinates and
    the others, actuated or not, the independent ones.

    Args:
        model: The open tree's model.
        a_home: Closure Jacobian at the home pose (k, n).
        idx_a: Velocity indices of the actuated joints (n_a,).
        actuated: Their names.
        m: Degrees of freedom.
        warn: Condition number above which a choice among the actuated joints is refused.
    """
    n_a = len(actuated)
    k, n = a_home.shape
    best, best_cond = None, np.inf
    if comb(n_a, m) <= _MAX_COMBINATIONS:
        for combo in itertools.combinations(range(n_a), m):
            idx_i = set(idx_a[list(combo)].tolist())
            idx_d = [i for i in range(n) if i not in idx_i]
            cond = np.linalg.cond(a_home[:, idx_d])
            if cond < best_cond:
                best, best_cond = combo, cond
    if best is not None and best_cond < warn:
        return tuple(actuated[i] for i in best)
    # fall back: the k best-conditioned columns of A (pivoted QR) are dependent
    import scipy.linalg

    _, _, piv = scipy.linalg.qr(a_home, pivoting=True, mode="economic")
    dependent = set(piv[:k].tolist())
    names = []
    for i in range(n):
        if i not in dependent:
            jid = int(np.flatnonzero(np.asarray(model.idx_vs) == i)[-1])
            names.append(model.names[jid])
    return tuple(names)


def resolve_configuration(model: pin.Model, value: Any, name: str, where: str) -> np.ndarray:
    """A configuration (nq,) from an array or a mapping of one-DoF joint names to positions.

    Joints not named in a mapping are at their neutral position; ``None`` is the neutral
    configuration. Positions are finite, of magnitude <= 1e6 [rad or m].

    Raises:
        UnknownNameError: A joint name that does not exist.
        RobotDescriptionError: A position for a multi-DoF joint in a mapping.
        InvalidInputError: An array of the wrong shape, non-numeric or non-finite values.
    """
    if value is None:
        return pin.neutral(model)
    if isinstance(value, Mapping):
        q = pin.neutral(model)
        for jname, position in value.items():
            try:
                jid = joint_id(model, jname, where)
            except UnknownNameError as exc:
                raise exc.relocate(suffix=f" (in {name})") from None
            if model.nqs[jid] != 1:
                raise RobotDescriptionError(
                    f"{where}: {name} position given for multi-DoF joint {jname!r}; give the "
                    "full (nq,) configuration instead",
                    joint=jname,
                )
            q[model.idx_qs[jid]] = as_scalar(position, f"{name}[{jname!r}]")
        return check_magnitude(q, name, unit="rad or m")
    return check_magnitude(as_vector(value, model.nq, name), name, unit="rad or m")
