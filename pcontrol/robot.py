"""The robot description: an open kinematic tree, its loop closures and its actuation.

A :class:`Robot` is immutable: a Pinocchio model of the open tree (the URDF), the loop
closures that make it a closed chain, the actuated joints with their torque limits, the
choice of independent coordinates and an assembled home pose. Everything that depends on
a configuration lives in :class:`pcontrol.State` instead.

Conventions (see ``../shared/notes/formulation.md`` and the paper's section 2):

* ``n`` = ``model.nv`` joint velocities (the paper's theta in R^n), ``nq`` positions;
* ``k`` independent closure rows, ``m = n - k`` degrees of freedom;
* ``n_a`` actuated joints, degree of redundancy ``r = n_a - m``;
* indices ``idx_i`` (independent), ``idx_d`` (dependent), ``idx_a`` (actuated) are
  velocity indices; independent and actuated joints are one-DoF joints (``nq = nv = 1``).

Closure residuals (world axes), for frames 1 and 2 of a closure:

* ``point``: H = p2 - p1 [m];
* ``weld``: H = [p2 - p1; R1 log3(R1^T R2)] [m, rad].

Their Jacobians A = dH/dq are exact everywhere. For ``point`` and the position rows of
``weld`` they are the LOCAL_WORLD_ALIGNED frame Jacobian differences J2 - J1. The rotation
rows of a ``weld`` are, with r = log3(R1^T R2) and the world-axes angular Jacobians
Jw1, Jw2 (``pin.Jlog3`` the right Jacobian of log3)::

    R1 Jlog3(R1^T R2) R2^T (Jw2 - Jw1) - [R1 r]x Jw1

which on the constraint manifold (R1 = R2, r = 0) is Jw2 - Jw1 again: there A is the
LOCAL_WORLD_ALIGNED difference J2 - J1, the Jacobian of Pinocchio's ``CONTACT_6D``
constraint in LOCAL_WORLD_ALIGNED (with the opposite sign). ``Adot`` is the time
variation of J2 - J1 (``pin.getFrameJacobianTimeVariation``), which is dA/dt for point
rows everywhere and for weld rotation rows on the manifold along tangent velocities
(A v = 0), which is where :class:`pcontrol.State` needs it. The multipliers of a row
are the force [N] (position rows) or moment [N m] (rotation rows) that the closure applies
to body 2 (the body of frame 2), world axes, at the origin of frame 2; body 1 receives
the opposite wrench.

Only selected rows are kept (``rows``): a planar loop modelled by a 3D point has an
identically zero row, which must go (formulation.md, "A full row rank after selecting
independent rows").
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal, NamedTuple

import numpy as np
import pinocchio as pin

from .errors import (
    AssemblyError,
    InvalidInputError,
    LoopClosureError,
    RobotDescriptionError,
    SingularConfigurationError,
    SingularityWarning,
    UnknownNameError,
)
from .parameters import model_parameters, parameter_names, set_model_parameters
from .trajectory import Sinusoid
from .validation import as_vector

if TYPE_CHECKING:
    from .state import State

__all__ = [
    "AssemblyResult",
    "CompatibilityResult",
    "LoopClosure",
    "Robot",
    "SingularityThresholds",
]

ROW_NAMES: dict[str, tuple[str, ...]] = {
    "point": ("x", "y", "z"),
    "weld": ("x", "y", "z", "rx", "ry", "rz"),
}
_ZERO_ROW_TOLERANCE = 1e-12
_AUTO_ROW_SAMPLES = 8


@dataclass(frozen=True)
class LoopClosure:
    """A loop closure between two frames of the open tree.

    Attributes:
        name: Name of the closure (unique within a robot).
        frame1: Name of the first frame (its residual is expressed in world axes).
        frame2: Name of the second frame; it must be attached to another body.
        kind: ``"point"`` (3D point coincidence, a spherical or, in a plane, revolute
            joint) or ``"weld"`` (6D rigid attachment).
        rows: Selected residual rows, names from ``("x", "y", "z")`` for a point and
            ``("x", "y", "z", "rx", "ry", "rz")`` for a weld (world axes). ``None``
            selects automatically: rows that are zero at every one of several seeded
            random configurations of the open tree are dropped (e.g. ``z`` for a loop
            in the xy plane); the stacked remaining rows must have full row rank at the
            home pose.
    """

    name: str
    frame1: str
    frame2: str
    kind: Literal["point", "weld"] = "point"
    rows: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        if self.kind not in ROW_NAMES:
            raise LoopClosureError(
                f"closure {self.name!r}: unknown closure type {self.kind!r}; "
                f"valid types: {', '.join(ROW_NAMES)}",
                closure=self.name,
                kind=self.kind,
                valid=tuple(ROW_NAMES),
            )
        if self.rows is not None:
            rows = tuple(self.rows)
            valid = ROW_NAMES[self.kind]
            bad = [r for r in rows if r not in valid]
            if bad or not rows or len(set(rows)) != len(rows):
                raise LoopClosureError(
                    f"closure {self.name!r}: invalid rows {rows!r} for a {self.kind} closure; "
                    f"choose distinct rows among {valid}",
                    closure=self.name,
                    rows=rows,
                    valid=valid,
                )
            object.__setattr__(self, "rows", rows)


@dataclass(frozen=True)
class SingularityThresholds:
    """Thresholds on 2-norm condition numbers that define a singularity.

    Attributes:
        warn: Above this, a :class:`~pcontrol.errors.SingularityWarning` is issued.
        error: Above this (or for an exactly singular matrix), a
            :class:`~pcontrol.errors.SingularConfigurationError` is raised.
    """

    warn: float = 1e3
    error: float = 1e8

    def __post_init__(self) -> None:
        if not (1.0 <= self.warn <= self.error):
            raise InvalidInputError(
                f"singularity thresholds need 1 <= warn <= error, got warn={self.warn}, "
                f"error={self.error}",
                name="thresholds",
                expected="1 <= warn <= error",
                received=(self.warn, self.error),
            )

    def check(self, kind: str, condition: float) -> None:
        """Warn or raise for a condition number of the given kind."""
        if not np.isfinite(condition) or condition > self.error:
            raise SingularConfigurationError(
                f"{kind} singularity: condition number {condition:.3g} exceeds {self.error:.3g}"
                + (
                    " (the dependent-coordinate Jacobian A_d is singular: choose other "
                    "independent coordinates or avoid this pose)"
                    if kind == "parametrisation"
                    else " (the actuators cannot produce every generalised force here)"
                ),
                kind=kind,
                condition=condition,
                threshold=self.error,
            )
        if condition > self.warn:
            warnings.warn(
                f"close to a {kind} singularity: condition number {condition:.3g} > "
                f"{self.warn:.3g}",
                SingularityWarning,
                stacklevel=3,
            )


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


@dataclass(frozen=True)
class _ClosureIndex:
    """Resolved ids of one closure (internal)."""

    closure: LoopClosure
    frame1: int
    frame2: int
    rows: np.ndarray = field(repr=False)


class Robot:
    """An immutable closed-chain robot: open tree + loop closures + actuation.

    Args:
        model: Pinocchio model of the open tree. It is copied.
        closures: The loop closures.
        actuated_joints: Names of the actuated one-DoF joints (their order is the order of
            ``tau_a``).
        independent_joints: Names of the m independent coordinates (one-DoF joints). If
            ``None``, chosen among the actuated joints: the combination with the smallest
            condition number of A_d at the home pose (all combinations are tried when there
            are at most 5000, otherwise a column-pivoted QR of A picks the dependent ones).
        torque_limits: ``(lower, upper)`` arrays of shape (n_a,) [N m or N], or one
            scalar/array ``effort`` meaning ``(-effort, effort)``. ``None`` takes
            ``model.effortLimit`` of the actuated joints.
        armature: Rotor inertia per actuated joint (n_a,) [kg m^2], added to the model's
            armature. ``None`` keeps the model's.
        home: Guess of the home configuration, as an (nq,) array or a mapping from joint
            names to positions (joints not given are 0). It selects the assembly mode and
            is assembled (Newton on the dependent coordinates) at construction.
        gravity: Gravity vector (3,) [m/s^2]; ``None`` keeps the model's.
        name: Name of the robot.
        singularity: Thresholds for singularity warnings and errors.
        source: Where the robot was loaded from (for messages).
        variants: Names of the variants its description offers (for ``pcontrol info``).
        reference: ``(amplitude, frequency)`` (m,) each [rad or m, rad/s] of the robot's
            demonstration trajectory, sinusoids about the home pose
            (:meth:`reference_trajectory`); default 0.05 and 2, 3, 5, 7, ... rad/s.

    Raises:
        RobotDescriptionError: On unknown names, closures between frames of one body,
            dependent closure rows, fewer actuators than degrees of freedom, independent
            coordinates that do not parametrise the loops, or a loop that cannot close near
            the home guess (:class:`~pcontrol.errors.LoopClosureError`).
    """

    def __init__(
        self,
        model: pin.Model,
        closures: Sequence[LoopClosure],
        actuated_joints: Sequence[str],
        *,
        independent_joints: Sequence[str] | None = None,
        torque_limits: float
        | Sequence[float]
        | tuple[Sequence[float], Sequence[float]]
        | None = None,
        armature: Sequence[float] | None = None,
        home: np.ndarray | Sequence[float] | Mapping[str, float] | None = None,
        gravity: Sequence[float] | None = None,
        name: str | None = None,
        singularity: SingularityThresholds | None = None,
        source: str | None = None,
        variants: Sequence[str] = (),
        reference: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> None:
        self._model = pin.Model(model)
        self._name = name or model.name or "robot"
        self._source = source
        self._variants = tuple(variants)
        self._singularity = singularity or SingularityThresholds()
        where = f"robot {self._name!r}" + (f" ({source})" if source else "")
        if gravity is not None:
            self._model.gravity.linear = as_vector(gravity, 3, "gravity")

        # --- actuation --------------------------------------------------------------
        self._actuated = tuple(actuated_joints)
        if not self._actuated:
            raise RobotDescriptionError(f"{where}: no actuated joints given", robot=self._name)
        if len(set(self._actuated)) != len(self._actuated):
            raise RobotDescriptionError(
                f"{where}: actuated joints repeated: {self._actuated}", robot=self._name
            )
        self._idx_a = np.array([self._one_dof_v_index(j, where) for j in self._actuated])
        self._qidx_a = np.array([self._one_dof_q_index(j) for j in self._actuated])
        if armature is not None:
            arm = as_vector(armature, len(self._actuated), "armature")
            if np.any(arm < 0):
                raise InvalidInputError(
                    f"{where}: armature must be >= 0, got {arm}",
                    name="armature",
                    expected=">= 0",
                    received=arm,
                )
            self._model.armature[self._idx_a] += arm
        self._tau_lower, self._tau_upper = self._resolve_limits(torque_limits, where)

        # --- closures ---------------------------------------------------------------
        if len({c.name for c in closures}) != len(closures):
            raise RobotDescriptionError(f"{where}: closure names must be unique", robot=self._name)
        if not closures:
            raise RobotDescriptionError(
                f"{where}: no loop closures; pcontrol is for closed chains "
                "(an open tree needs no closure solver)",
                robot=self._name,
            )
        frame_names = [f.name for f in self._model.frames]
        resolved = []
        for c in closures:
            ids = []
            for fname in (c.frame1, c.frame2):
                if not self._model.existFrame(fname):
                    raise UnknownNameError("frame", fname, frame_names, where=f"closure {c.name!r}")
                ids.append(self._model.getFrameId(fname))
            j1 = self._model.frames[ids[0]].parentJoint
            j2 = self._model.frames[ids[1]].parentJoint
            if j1 == j2:
                raise LoopClosureError(
                    f"{where}: closure {c.name!r} joins frames {c.frame1!r} and {c.frame2!r} "
                    f"of the same body (both move with joint {self._model.names[j1]!r}); "
                    "a loop closure must join two different bodies",
                    closure=c.name,
                    frames=(c.frame1, c.frame2),
                    joint=self._model.names[j1],
                )
            resolved.append((c, ids[0], ids[1]))
        self._data = self._model.createData()
        self._closures = tuple(
            _ClosureIndex(c, f1, f2, self._select_rows(c, f1, f2)) for c, f1, f2 in resolved
        )
        self._k = int(sum(ci.rows.size for ci in self._closures))
        self._build_selectors()
        n = self._model.nv
        self._m = n - self._k
        if self._m < 1:
            raise LoopClosureError(
                f"{where}: the closures have {self._k} independent rows for {n} joints: "
                "no degree of freedom is left (over-constrained mechanism)",
                k=self._k,
                n=n,
            )
        if len(self._actuated) < self._m:
            raise RobotDescriptionError(
                f"{where}: {len(self._actuated)} actuators for {self._m} degrees of freedom; "
                "a parallel manipulator needs at least as many actuators as DOF",
                n_a=len(self._actuated),
                m=self._m,
            )

        # --- home: onto the manifold, rank, independent coordinates, assembly ---------
        q_guess = self._resolve_home(home, where)
        try:
            q0, err0, _ = self._gauss_newton(q_guess, np.arange(n), 1e-13, 100, 0.5, self._data)
        except np.linalg.LinAlgError:
            err0 = np.inf
        if not err0 <= 1e-10:
            raise LoopClosureError(
                f"{where}: the loops cannot close near the home guess (least-squares closure "
                f"residual {err0:.3g}); check the closure frames, the link lengths and the "
                "home pose",
                residual=float(err0),
                q=q_guess,
            )
        a_home = self._closure_jacobian_at(q0)
        rank = int(np.linalg.matrix_rank(a_home, tol=1e-9 * max(1.0, np.abs(a_home).max())))
        if rank < self._k:
            raise LoopClosureError(
                f"{where}: the selected closure rows are dependent at the home pose "
                f"(rank {rank} of {self._k}); select fewer rows (LoopClosure.rows) or check "
                "the loop geometry",
                rank=rank,
                k=self._k,
            )
        if independent_joints is None:
            independent_joints = self._choose_independent(a_home)
        self._independent = tuple(independent_joints)
        if len(self._independent) != self._m or len(set(self._independent)) != self._m:
            raise RobotDescriptionError(
                f"{where}: {len(self._independent)} independent coordinates given "
                f"({self._independent}); the mechanism has m = n - k = {n} - {self._k} = "
                f"{self._m} degrees of freedom and needs m distinct ones",
                m=self._m,
                received=self._independent,
            )
        self._idx_i = np.array([self._one_dof_v_index(j, where) for j in self._independent])
        self._qidx_i = np.array([self._one_dof_q_index(j) for j in self._independent])
        independent_set = set(self._idx_i.tolist())
        self._idx_d = np.array([i for i in range(n) if i not in independent_set])
        cond = float(np.linalg.cond(a_home[:, self._idx_d]))
        if not np.isfinite(cond) or cond > self._singularity.error:
            raise RobotDescriptionError(
                f"{where}: the independent coordinates {self._independent} do not parametrise "
                f"the loops at the home pose (condition number of A_d {cond:.3g}); choose "
                "joints whose motion is not fixed by the others",
                independent=self._independent,
                condition=cond,
            )
        # the actuation selection matrix S (n, n_a): tau = S tau_a
        self._S = np.zeros((n, len(self._actuated)))
        self._S[self._idx_a, np.arange(len(self._actuated))] = 1.0
        self._S.setflags(write=False)
        # keep the guess's independent values exactly
        q0[self._qidx_i] = q_guess[self._qidx_i]
        self._home = self.assemble(q_guess[self._qidx_i], guess=q0).q
        self._home.setflags(write=False)
        if reference is None:
            primes = (2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0)
            reference = (np.full(self._m, 0.05), np.resize(np.array(primes), self._m))
        self._reference = (
            as_vector(reference[0], self._m, "reference amplitude"),
            as_vector(reference[1], self._m, "reference frequency"),
        )
        self._pin_constraints = self._build_pinocchio_constraints()

    # ------------------------------------------------------------------ construction
    def _one_dof_v_index(self, joint: str, where: str) -> int:
        if not self._model.existJointName(joint):
            raise UnknownNameError("joint", joint, list(self._model.names)[1:], where=where)
        jid = self._model.getJointId(joint)
        if self._model.nvs[jid] != 1 or self._model.nqs[jid] != 1:
            raise RobotDescriptionError(
                f"{where}: joint {joint!r} has nq={self._model.nqs[jid]}, nv="
                f"{self._model.nvs[jid]}; actuated and independent joints must be one-DoF "
                "revolute or prismatic joints (URDF 'continuous' joints have nq=2: use "
                "'revolute' with wide limits)",
                joint=joint,
            )
        return int(self._model.idx_vs[jid])

    def _one_dof_q_index(self, joint: str) -> int:
        return int(self._model.idx_qs[self._model.getJointId(joint)])

    def _resolve_limits(self, limits, where: str) -> tuple[np.ndarray, np.ndarray]:
        n_a = len(self._actuated)
        if limits is None:
            effort = np.asarray(self._model.effortLimit)[self._idx_a]
            lower, upper = -effort, effort.copy()
        elif isinstance(limits, tuple) and len(limits) == 2 and np.ndim(limits[0]) >= 1:
            lower = as_vector(limits[0], n_a, "torque lower limits", allow_inf=True)
            upper = as_vector(limits[1], n_a, "torque upper limits", allow_inf=True)
        else:
            effort = np.broadcast_to(np.asarray(limits, dtype=float), (n_a,)).copy()
            lower, upper = -effort, effort
        if np.any(np.isnan(lower)) or np.any(np.isnan(upper)):
            raise InvalidInputError(
                f"{where}: torque limits contain NaN", name="torque_limits", received=(lower, upper)
            )
        bad = np.flatnonzero(lower > upper)
        if bad.size:
            names = [self._actuated[i] for i in bad]
            raise InvalidInputError(
                f"{where}: lower torque limit above the upper one for {names}: "
                f"lower={lower[bad]}, upper={upper[bad]}",
                name="torque_limits",
                expected="lower <= upper",
                received=(lower, upper),
                joints=tuple(names),
            )
        lower.setflags(write=False)
        upper.setflags(write=False)
        return lower, upper

    def _resolve_home(self, home, where: str) -> np.ndarray:
        model = self._model
        if home is None:
            q = pin.neutral(model)
        elif isinstance(home, Mapping):
            q = pin.neutral(model)
            for jname, value in home.items():
                if not model.existJointName(jname):
                    raise UnknownNameError("joint", jname, list(model.names)[1:], where=where)
                jid = model.getJointId(jname)
                if model.nqs[jid] != 1:
                    raise RobotDescriptionError(
                        f"{where}: home position given for multi-DoF joint {jname!r}; give the "
                        "full (nq,) configuration instead",
                        joint=jname,
                    )
                q[model.idx_qs[jid]] = float(value)
        else:
            q = as_vector(home, model.nq, "home")
        return q

    def _select_rows(self, c: LoopClosure, f1: int, f2: int) -> np.ndarray:
        names = ROW_NAMES[c.kind]
        if c.rows is not None:
            return np.array([names.index(r) for r in c.rows])
        # automatic: drop rows that vanish at every seeded random configuration
        rng = np.random.default_rng(12345)
        model, data = self._model, self._data
        lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
        hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
        peak = np.zeros(len(names))
        for _ in range(_AUTO_ROW_SAMPLES):
            q = pin.randomConfiguration(model, np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
            q = np.where(np.isfinite(q), q, rng.uniform(-1, 1, model.nq))
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            jac = self._frame_pair_jacobian(data, f1, f2)
            peak = np.maximum(peak, np.abs(jac[: len(names)]).max(axis=1))
        keep = np.flatnonzero(peak > _ZERO_ROW_TOLERANCE)
        if keep.size == 0:
            raise LoopClosureError(
                f"closure {c.name!r}: every row of its Jacobian is zero; the two frames never "
                "move relative to each other",
                closure=c.name,
            )
        return keep

    def _build_selectors(self) -> None:
        """Signed row selectors: A = selector @ [J_f for each closure frame f] (internal).

        One matrix product replaces per-closure differences and row picks: row i of A is
        J_{f2}[row] - J_{f1}[row] of its closure, taken from the stacked LOCAL_WORLD_ALIGNED
        frame Jacobians of the distinct closure frames.
        """
        frames: list[int] = []
        for ci in self._closures:
            for f in (ci.frame1, ci.frame2):
                if f not in frames:
                    frames.append(f)
        selector = np.zeros((self._k, 6 * len(frames)))
        positions = np.zeros((self._k, 3 * len(frames)))
        row = 0
        for ci in self._closures:
            i1, i2 = frames.index(ci.frame1), frames.index(ci.frame2)
            for r in ci.rows:
                selector[row, 6 * i2 + r] += 1.0
                selector[row, 6 * i1 + r] -= 1.0
                if r < 3:
                    positions[row, 3 * i2 + r] += 1.0
                    positions[row, 3 * i1 + r] -= 1.0
                row += 1
        self._frame_ids = tuple(frames)
        self._selector = selector
        # selected rotation rows of welds: replaced by their exact Jacobian off the manifold
        weld_rows, row = [], 0
        for ci in self._closures:
            rotation = np.flatnonzero(ci.rows >= 3)
            if ci.closure.kind == "weld" and rotation.size:
                i1, i2 = frames.index(ci.frame1), frames.index(ci.frame2)
                weld_rows.append((row + rotation, i1, i2, ci))
            row += ci.rows.size
        self._weld_rotation_rows = tuple(weld_rows)
        self._position_selector = positions
        self._points_only = all(ci.closure.kind == "point" for ci in self._closures)

    def _frame_pair_jacobian(self, data: pin.Data, f1: int, f2: int) -> np.ndarray:
        lwa = pin.LOCAL_WORLD_ALIGNED
        return pin.getFrameJacobian(self._model, data, f2, lwa) - pin.getFrameJacobian(
            self._model, data, f1, lwa
        )

    def _closure_jacobian_at(self, q: np.ndarray) -> np.ndarray:
        pin.computeJointJacobians(self._model, self._data, q)
        pin.updateFramePlacements(self._model, self._data)
        return self.closure_jacobian(self._data)

    def _choose_independent(self, a_home: np.ndarray) -> tuple[str, ...]:
        n_a, m = len(self._actuated), self._m
        n = self._model.nv
        combos = itertools.combinations(range(n_a), m)
        best, best_cond = None, np.inf
        if _n_choose_k(n_a, m) <= 5000:
            for combo in combos:
                idx_i = set(self._idx_a[list(combo)].tolist())
                idx_d = [i for i in range(n) if i not in idx_i]
                cond = np.linalg.cond(a_home[:, idx_d])
                if cond < best_cond:
                    best, best_cond = combo, cond
        if best is not None and best_cond < self._singularity.warn:
            return tuple(self._actuated[i] for i in best)
        # fall back: the k best-conditioned columns of A (pivoted QR) are dependent
        import scipy.linalg

        _, _, piv = scipy.linalg.qr(a_home, pivoting=True, mode="economic")
        dependent = set(piv[: self._k].tolist())
        names = []
        for i in range(n):
            if i not in dependent:
                jid = int(np.flatnonzero(np.asarray(self._model.idx_vs) == i)[-1])
                names.append(self._model.names[jid])
        return tuple(names)

    def _build_pinocchio_constraints(self) -> tuple[pin.RigidConstraintModel, ...]:
        models = []
        for ci in self._closures:
            fr1, fr2 = self._model.frames[ci.frame1], self._model.frames[ci.frame2]
            ctype = (
                pin.ContactType.CONTACT_3D
                if ci.closure.kind == "point"
                else pin.ContactType.CONTACT_6D
            )
            # LOCAL_WORLD_ALIGNED for both kinds: the Jacobian is then -A on the manifold and
            # lambda_c is minus pcontrol's multipliers, world axes (measured for CONTACT_6D
            # with Pinocchio 4.1, tests/test_spatial.py; in LOCAL its rows would be in frame
            # 1's axes)
            cm = pin.RigidConstraintModel(
                ctype,
                self._model,
                fr1.parentJoint,
                fr1.placement,
                fr2.parentJoint,
                fr2.placement,
                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
            )
            cm.name = ci.closure.name
            models.append(cm)
        return tuple(models)

    # ------------------------------------------------------------------ description
    @property
    def name(self) -> str:
        """Name of the robot."""
        return self._name

    @property
    def source(self) -> str | None:
        """Path (or description) the robot was loaded from."""
        return self._source

    @property
    def variants(self) -> tuple[str, ...]:
        """Variants offered by the robot's description file."""
        return self._variants

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model of the open tree (treat as read-only)."""
        return self._model

    @property
    def workspace(self) -> pin.Data:
        """The robot's shared Pinocchio data, used by states built without one.

        Not thread-safe: give each thread its own ``model.createData()``.
        """
        return self._data

    @property
    def closures(self) -> tuple[LoopClosure, ...]:
        """The loop closures."""
        return tuple(ci.closure for ci in self._closures)

    @property
    def closure_rows(self) -> tuple[tuple[str, ...], ...]:
        """Selected rows of each closure (names, world axes)."""
        return tuple(tuple(ROW_NAMES[ci.closure.kind][r] for r in ci.rows) for ci in self._closures)

    @property
    def closure_row_indices(self) -> tuple[np.ndarray, ...]:
        """Selected rows of each closure as indices into its 3 (point) or 6 (weld) rows."""
        return tuple(ci.rows for ci in self._closures)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of the open tree, in model order (universe excluded)."""
        return tuple(self._model.names)[1:]

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        """Names of the actuated joints, in the order of ``tau_a``."""
        return self._actuated

    @property
    def independent_joints(self) -> tuple[str, ...]:
        """Names of the independent coordinates theta~, in order."""
        return self._independent

    @property
    def n(self) -> int:
        """Number of joint velocities of the open tree."""
        return int(self._model.nv)

    @property
    def nq(self) -> int:
        """Number of joint positions of the open tree."""
        return int(self._model.nq)

    @property
    def k(self) -> int:
        """Number of independent closure rows."""
        return self._k

    @property
    def m(self) -> int:
        """Degrees of freedom of the closed chain, ``n - k``."""
        return self._m

    @property
    def n_a(self) -> int:
        """Number of actuated joints."""
        return len(self._actuated)

    @property
    def r(self) -> int:
        """Degree of redundancy, ``n_a - m``."""
        return self.n_a - self._m

    @property
    def idx_i(self) -> np.ndarray:
        """Velocity indices of the independent coordinates (m,)."""
        return self._idx_i

    @property
    def idx_d(self) -> np.ndarray:
        """Velocity indices of the dependent coordinates (k,)."""
        return self._idx_d

    @property
    def idx_a(self) -> np.ndarray:
        """Velocity indices of the actuated joints (n_a,)."""
        return self._idx_a

    @property
    def qidx_i(self) -> np.ndarray:
        """Position indices of the independent coordinates (m,)."""
        return self._qidx_i

    @property
    def qidx_a(self) -> np.ndarray:
        """Position indices of the actuated joints (n_a,)."""
        return self._qidx_a

    @property
    def S(self) -> np.ndarray:
        """Actuation selection matrix (n, n_a): ``tau = S tau_a``."""
        return self._S

    @property
    def torque_lower(self) -> np.ndarray:
        """Lower actuator limits (n_a,) [N m or N]."""
        return self._tau_lower

    @property
    def torque_upper(self) -> np.ndarray:
        """Upper actuator limits (n_a,) [N m or N]."""
        return self._tau_upper

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector (3,) [m/s^2]."""
        return np.array(self._model.gravity.linear)

    @property
    def home(self) -> np.ndarray:
        """The assembled home configuration (nq,) (read-only)."""
        return self._home

    def reference_trajectory(self) -> Sinusoid:
        """The robot's demonstration trajectory, inside its workspace.

        Sinusoids of the independent coordinates about the home pose, amplitudes and
        frequencies from the description (the seed robot's is the paper's section 5
        trajectory).
        """
        amplitude, frequency = self._reference
        return Sinusoid(self._home[self._qidx_i], amplitude, frequency)

    @property
    def singularity(self) -> SingularityThresholds:
        """Thresholds used for singularity warnings and errors."""
        return self._singularity

    @property
    def parameters(self) -> np.ndarray:
        """Dynamic parameters p of the open tree (see :mod:`pcontrol.parameters`)."""
        return model_parameters(self._model)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the entries of :attr:`parameters`."""
        return parameter_names(self._model)

    @property
    def pinocchio_constraints(self) -> tuple[pin.RigidConstraintModel, ...]:
        """The closures as Pinocchio (legacy) rigid constraint models, one per closure.

        ``CONTACT_3D`` for points, ``CONTACT_6D`` for welds, both in LOCAL_WORLD_ALIGNED,
        between the closure frames' parent joints at the frames' placements. These carry all
        rows (their residual is p1 - p2: the opposite sign of :meth:`closure_residual`; on
        the closure manifold their Jacobian is -A and their multipliers ``lambda_c`` are
        minus pcontrol's, world axes, for both kinds); they are what
        ``pin.constraintDynamics`` takes.
        """
        return self._pin_constraints

    def __repr__(self) -> str:
        return (
            f"Robot({self._name!r}, n={self.n}, k={self.k}, m={self.m}, n_a={self.n_a}, r={self.r})"
        )

    # ------------------------------------------------------------------ variants
    def _replace(self, **changes) -> Robot:
        kwargs = dict(
            model=self._model,
            closures=[
                LoopClosure(
                    ci.closure.name,
                    ci.closure.frame1,
                    ci.closure.frame2,
                    ci.closure.kind,
                    tuple(ROW_NAMES[ci.closure.kind][r] for r in ci.rows),
                )
                for ci in self._closures
            ],
            actuated_joints=self._actuated,
            independent_joints=self._independent,
            torque_limits=(self._tau_lower, self._tau_upper),
            home=self._home,
            gravity=None,
            name=self._name,
            singularity=self._singularity,
            source=self._source,
            variants=self._variants,
            reference=self._reference,
        )
        kwargs.update(changes)
        model = kwargs.pop("model")
        closures = kwargs.pop("closures")
        actuated = kwargs.pop("actuated_joints")
        return Robot(model, closures, actuated, **kwargs)

    def with_parameters(self, p: np.ndarray | Sequence[float]) -> Robot:
        """A copy whose bodies and armatures carry the dynamic parameters ``p``.

        Args:
            p: Parameter vector (n_p,) as returned by :attr:`parameters`.
        """
        model = pin.Model(self._model)
        set_model_parameters(model, p)
        return self._replace(model=model)

    def with_gravity(self, gravity: Sequence[float]) -> Robot:
        """A copy with another gravity vector (3,) [m/s^2]."""
        return self._replace(gravity=gravity)

    def with_torque_limits(self, limits) -> Robot:
        """A copy with other actuator limits (same forms as the constructor's)."""
        return self._replace(torque_limits=limits)

    def with_independent_joints(self, joints: Sequence[str]) -> Robot:
        """A copy parametrised by other independent coordinates."""
        return self._replace(independent_joints=tuple(joints))

    # ------------------------------------------------------------------ kinematics
    def closure_residual(self, data: pin.Data) -> np.ndarray:
        """Selected closure residual H (k,) from ``data`` after forward kinematics.

        ``data`` must hold frame placements for the configuration of interest
        (``pin.forwardKinematics`` + ``pin.updateFramePlacements``).
        """
        if self._points_only:
            oMf = data.oMf
            return self._position_selector @ np.concatenate(
                [oMf[f].translation for f in self._frame_ids]
            )
        parts = []
        for ci in self._closures:
            m1, m2 = data.oMf[ci.frame1], data.oMf[ci.frame2]
            if ci.closure.kind == "point":
                full = m2.translation - m1.translation
            else:
                rot = m1.rotation @ pin.log3(m1.rotation.T @ m2.rotation)
                full = np.concatenate([m2.translation - m1.translation, rot])
            parts.append(full[ci.rows])
        return np.concatenate(parts)

    def closure_jacobian(self, data: pin.Data) -> np.ndarray:
        """Selected closure Jacobian A = dH/dq (k, n) from ``data`` after joint Jacobians.

        ``data`` must hold joint Jacobians and frame placements (``pin.computeJointJacobians``
        + ``pin.updateFramePlacements``). Exact at every configuration, on the closure
        manifold or off it (weld rotation rows: see the module docstring).
        """
        model, lwa = self._model, pin.LOCAL_WORLD_ALIGNED
        stacked = np.vstack([pin.getFrameJacobian(model, data, f, lwa) for f in self._frame_ids])
        a = self._selector @ stacked
        for rows, i1, i2, ci in self._weld_rotation_rows:
            a[rows] = self._weld_rotation_jacobian(data, ci, stacked, i1, i2)
        return a

    def _weld_rotation_jacobian(
        self, data: pin.Data, ci: _ClosureIndex, stacked: np.ndarray, i1: int, i2: int
    ) -> np.ndarray:
        """Exact Jacobian of the selected rotation rows of a weld (internal).

        d/dt [R1 log3(R1^T R2)] = R1 Jlog3(R1^T R2) R2^T (w2 - w1) - [R1 r]x w1 (world
        angular velocities w, r = log3(R1^T R2)); on the manifold it is w2 - w1.
        """
        r1, r2 = data.oMf[ci.frame1].rotation, data.oMf[ci.frame2].rotation
        relative = r1.T @ r2
        jw1 = stacked[6 * i1 + 3 : 6 * i1 + 6]
        jw2 = stacked[6 * i2 + 3 : 6 * i2 + 6]
        full = (
            r1 @ pin.Jlog3(relative) @ r2.T @ (jw2 - jw1) - pin.skew(r1 @ pin.log3(relative)) @ jw1
        )
        return full[ci.rows[ci.rows >= 3] - 3]

    def closure_jacobian_time_variation(self, data: pin.Data) -> np.ndarray:
        """Selected dA/dt (k, n) from ``data`` after ``pin.computeJointJacobiansTimeVariation``.

        The time variation of the LOCAL_WORLD_ALIGNED differences J2 - J1: exact for point
        rows, and for weld rotation rows on the closure manifold along a tangent velocity
        (A v = 0), where the correction terms of their Jacobian and its derivative vanish.
        """
        model, lwa = self._model, pin.LOCAL_WORLD_ALIGNED
        return self._selector @ np.vstack(
            [pin.getFrameJacobianTimeVariation(model, data, f, lwa) for f in self._frame_ids]
        )

    def residual(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """Selected closure residual H(q) (k,) [m or rad] at a configuration (nq,)."""
        q = as_vector(q, self.nq, "q")
        pin.framesForwardKinematics(self._model, self._data, q)
        return self.closure_residual(self._data)

    def frame_placement(self, q: np.ndarray | Sequence[float], frame: str) -> pin.SE3:
        """World placement of a frame at configuration ``q`` (nq,)."""
        q = as_vector(q, self.nq, "q")
        if not self._model.existFrame(frame):
            raise UnknownNameError("frame", frame, [f.name for f in self._model.frames])
        pin.framesForwardKinematics(self._model, self._data, q)
        return pin.SE3(self._data.oMf[self._model.getFrameId(frame)])

    def _gauss_newton(
        self,
        q: np.ndarray,
        free: np.ndarray,
        tolerance: float,
        max_iterations: int,
        max_step: float,
        data: pin.Data,
    ) -> tuple[np.ndarray, float, int]:
        """Solve H(q) = 0 over the velocity coordinates ``free`` (internal).

        Newton (square A_free) or Gauss-Newton (least squares, minimum-norm steps)
        with steps clipped to ``max_step`` and halved until |H|_2 decreases. Stops at the
        tolerance on max |H|, when no step decreases |H|_2 (a least-squares minimum or the
        rounding floor), or after ``max_iterations``. Returns (q, max |H|, iterations).
        """
        model = self._model
        square = free.size == self._k
        dv = np.zeros(model.nv)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        h = self.closure_residual(data)
        err, norm = float(np.abs(h).max()), float(np.linalg.norm(h))
        it = 0
        while err > tolerance and it < max_iterations and free.size:
            it += 1
            a_free = self.closure_jacobian(data)[:, free]
            if square:
                step = np.linalg.solve(a_free, h)
            else:
                step = np.linalg.lstsq(a_free, h, rcond=None)[0]
            biggest = float(np.abs(step).max())
            if biggest > max_step:
                step *= max_step / biggest
            scale, improved = 1.0, False
            for _ in range(20):
                dv[free] = -scale * step
                q_new = pin.integrate(model, q, dv)
                pin.computeJointJacobians(model, data, q_new)
                pin.updateFramePlacements(model, data)
                h_new = self.closure_residual(data)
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

    def assemble(
        self,
        independent: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-13,
        max_iterations: int = 50,
        max_step: float = 0.5,
        data: pin.Data | None = None,
    ) -> AssemblyResult:
        r"""Solve the closure equations H(q) = 0 for the dependent coordinates.

        Newton's method on the dependent coordinates, :math:`A_d\,\delta q_d = -H`, the
        independent ones held at ``independent``. Steps are limited to ``max_step`` and
        halved while they do not reduce :math:`|H|`, so that the solution stays in the
        assembly mode of the guess: warm-start from the last solution along a motion.
        On return, ``data`` holds the joint Jacobians and frame placements at ``q``.

        Args:
            independent: Values of the independent coordinates theta~ (m,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Convergence threshold on max |H| [m or rad]; the solution is accepted
                at up to 10 x ``tolerance`` when rounding prevents further progress.
            max_iterations: Newton iterations before giving up.
            max_step: Largest change of one dependent coordinate per iteration [rad or m].
            data: Pinocchio data to work in (default :attr:`workspace`).

        Returns:
            The assembled configuration (nq,), its residual and the iterations used.

        Raises:
            AssemblyError: No solution found, e.g. an unreachable pose; it carries the final
                residual, the iterations and the last iterate.
            SingularConfigurationError: A_d is exactly singular on the way.
            InvalidInputError: Wrong shapes or non-finite values.
        """
        theta = as_vector(independent, self._m, "independent coordinates")
        q = np.array(self._home if guess is None else as_vector(guess, self.nq, "guess"))
        q[self._qidx_i] = theta
        data = self._data if data is None else data
        try:
            q, err, it = self._gauss_newton(
                q, self._idx_d, tolerance, max_iterations, max_step, data
            )
        except np.linalg.LinAlgError as exc:
            raise SingularConfigurationError(
                f"{self._name}: A_d is singular during assembly at independent coordinates "
                f"{np.array2string(theta, precision=6)}",
                kind="parametrisation",
                condition=np.inf,
                threshold=self._singularity.error,
            ) from exc
        if not err <= 10 * tolerance:
            raise AssemblyError(
                f"{self._name}: closure equations not solved for independent coordinates "
                f"{np.array2string(theta, precision=6)} after {it} Newton iterations "
                f"(residual {err:.3g} > {tolerance:.1g}); the pose is probably unreachable",
                residual=err,
                iterations=it,
                q=q,
            )
        return AssemblyResult(q, err, it)

    def actuator_compatibility(
        self,
        actuated: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-9,
        max_iterations: int = 50,
    ) -> CompatibilityResult:
        """Whether all actuated joint positions can hold at once on the closed chain.

        With redundant actuation (r > 0) the n_a actuated positions over-determine the
        m-DOF mechanism; they are compatible only on an r-codimensional subset. Gauss-Newton
        fits the passive coordinates in the least-squares sense.

        Args:
            actuated: Positions of the actuated joints (n_a,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Max closure residual [m or rad] below which they are compatible.
            max_iterations: Gauss-Newton iterations.

        Returns:
            Compatibility flag, max closure residual at the fit, and the fitted configuration.
        """
        theta_a = as_vector(actuated, self.n_a, "actuated positions")
        q = np.array(self._home if guess is None else as_vector(guess, self.nq, "guess"))
        q[self._qidx_a] = theta_a
        actuated_set = set(self._idx_a.tolist())
        passive = np.array([i for i in range(self.n) if i not in actuated_set], dtype=int)
        q, err, _ = self._gauss_newton(q, passive, 1e-14, max_iterations, 0.5, self._data)
        return CompatibilityResult(err <= tolerance, err, q)

    def assemble_actuated(
        self,
        actuated: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-9,
    ) -> AssemblyResult:
        """The configuration at given positions of ALL actuated joints.

        With redundant actuation the n_a positions over-determine the mechanism: they must
        be mutually consistent (:meth:`actuator_compatibility`), which is checked here.

        Args:
            actuated: Positions of the actuated joints (n_a,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Largest closure residual accepted [m or rad].

        Raises:
            AssemblyError: The positions are mutually inconsistent (or unreachable): it
                carries the least-squares closure residual and configuration.
        """
        fit = self.actuator_compatibility(actuated, guess, tolerance=tolerance)
        if not fit.compatible:
            raise AssemblyError(
                f"{self._name}: the actuated positions "
                f"{np.array2string(np.asarray(actuated, dtype=float), precision=6)} are "
                f"mutually inconsistent: no configuration closes the loops with them (best "
                f"closure residual {fit.residual:.3g} > {tolerance:.1g})",
                residual=fit.residual,
                iterations=0,
                q=fit.q,
            )
        # polish with the independent coordinates fixed at the fitted values
        result = self.assemble(fit.q[self._qidx_i], guess=fit.q)
        return result

    # ------------------------------------------------------------------ states
    def state(
        self,
        q: np.ndarray | Sequence[float],
        v: np.ndarray | Sequence[float] | None = None,
        *,
        data: pin.Data | None = None,
    ) -> State:
        """The configuration-dependent quantities at (q, v) (see :class:`pcontrol.State`).

        Args:
            q: Configuration (nq,), on the closure manifold.
            v: Joint velocities (n,) with A v = 0; default zero.
            data: Pinocchio data to work in (default :attr:`workspace`).
        """
        from .state import State

        return State(self, q, v, data=data)

    def reduced_state(
        self,
        independent: np.ndarray | Sequence[float],
        independent_velocity: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        data: pin.Data | None = None,
    ) -> State:
        """The state at reduced coordinates (theta~, theta~dot): assembles q, v = J theta~dot.

        Args:
            independent: Independent coordinates theta~ (m,).
            independent_velocity: Their velocities (m,).
            guess: Assembly guess (nq,) (warm start); default :attr:`home`.
            data: Pinocchio data to work in (default :attr:`workspace`).
        """
        from .state import State

        qd_i = as_vector(independent_velocity, self._m, "independent velocity")
        result = self.assemble(independent, guess, data=data)
        # assemble() leaves the joint Jacobians at the solution in the data
        a = self.closure_jacobian(self._data if data is None else data)
        v = np.zeros(self.n)
        v[self._idx_i] = qd_i
        v[self._idx_d] = -np.linalg.solve(a[:, self._idx_d], a[:, self._idx_i] @ qd_i)
        return State(self, result.q, v, data=data)

    def constraint_models(self, kind: Literal["anchor", "legacy"] = "anchor") -> list:
        """New Pinocchio constraint models of the closures, for use with Pinocchio solvers.

        Args:
            kind: ``"anchor"`` for ``PointAnchorConstraintModel`` / ``FrameAnchorConstraintModel``
                (residual expressed in frame 1), ``"legacy"`` for copies of
                :attr:`pinocchio_constraints`.
        """
        if kind == "legacy":
            return [pin.RigidConstraintModel(c) for c in self._pin_constraints]
        if kind != "anchor":
            raise InvalidInputError(
                f"unknown constraint model kind {kind!r}; valid: 'anchor', 'legacy'",
                name="kind",
                expected=("anchor", "legacy"),
                received=kind,
            )
        out = []
        for ci in self._closures:
            fr1, fr2 = self._model.frames[ci.frame1], self._model.frames[ci.frame2]
            cls = (
                pin.PointAnchorConstraintModel
                if ci.closure.kind == "point"
                else pin.FrameAnchorConstraintModel
            )
            out.append(
                cls(self._model, fr1.parentJoint, fr1.placement, fr2.parentJoint, fr2.placement)
            )
        return out


def _n_choose_k(n: int, k: int) -> int:
    from math import comb

    return comb(n, k)
