r"""Loop closures and their kinematics: residual H, Jacobian A, its time variation.

A :class:`LoopClosure` names two frames of the open tree that the closed chain holds
together. :class:`ClosureKinematics` resolves the closures of one robot on its Pinocchio
model (frame ids, the selected rows, signed row selectors) and evaluates, from a
``pin.Data`` holding the kinematics of a configuration:

* the selected closure residual :math:`H` (k,) in world axes, for frames 1 and 2 of a
  closure

  * ``point``: :math:`H = p_2 - p_1` [m];
  * ``weld``: :math:`H = [p_2 - p_1;\ R_1\log_3(R_1^TR_2)]` [m, rad];

* its Jacobian :math:`A = \partial H/\partial q` (k, n), exact everywhere. For ``point``
  and the position rows of ``weld`` it is the LOCAL_WORLD_ALIGNED frame-Jacobian
  difference :math:`J_2 - J_1`. The rotation rows of a ``weld`` are, with
  :math:`r = \log_3(R_1^TR_2)`, the world-axes angular Jacobians :math:`J_{\omega 1},
  J_{\omega 2}` and ``pin.Jlog3`` the right Jacobian of :math:`\log_3`,

  .. math::

      R_1\,\mathrm{Jlog3}(R_1^TR_2)\,R_2^T(J_{\omega 2} - J_{\omega 1})
      - [R_1r]_\times J_{\omega 1},

  which on the closure manifold (:math:`R_1 = R_2`, :math:`r = 0`) is
  :math:`J_{\omega 2} - J_{\omega 1}` again: there A is the LOCAL_WORLD_ALIGNED difference,
  the Jacobian of Pinocchio's ``CONTACT_6D`` constraint in LOCAL_WORLD_ALIGNED with the
  opposite sign;
* :math:`\dot A`, the time variation of :math:`J_2 - J_1`
  (``pin.getFrameJacobianTimeVariation``): :math:`dA/dt` for point rows everywhere, and for
  weld rotation rows on the manifold along tangent velocities (:math:`Av = 0`), which is
  where :class:`pcontrol.State` needs it.

The multipliers of a row are the force [N] (position rows) or moment [N m] (rotation rows)
that the closure applies to body 2 (the body of frame 2), world axes, at the origin of
frame 2; body 1 receives the opposite wrench.

Only selected rows are kept: a planar loop modelled by a 3D point has an identically zero
row, which would make A rank deficient (``docs/formulation.md``, "Closure kinematics").
Given explicitly (:attr:`LoopClosure.rows`) or chosen automatically: rows that are zero at
every one of several seeded random configurations of the open tree are dropped.

Imports: pinocchio, numpy, :mod:`pcontrol.errors`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, LoopClosureError, RobotDescriptionError, UnknownNameError
from ..validation import as_instance, as_names, as_text

__all__ = ["ROW_NAMES", "ClosureKinematics", "LoopClosure", "as_closures"]

ROW_NAMES: dict[str, tuple[str, ...]] = {
    "point": ("x", "y", "z"),
    "weld": ("x", "y", "z", "rx", "ry", "rz"),
}
"""Names of the residual rows of each closure kind (world axes)."""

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
            ``("x", "y", "z", "rx", "ry", "rz")`` for a weld (world axes), or one string of
            them separated by spaces (``"x y"``). ``None`` selects automatically: rows
            that are zero at every one of several seeded random configurations of the
            open tree are dropped (e.g. ``z`` for a loop in the xy plane); the stacked
            remaining rows must have full row rank at the home pose.

    Raises:
        InvalidInputError: A name or frame that is not a non-empty string, an unknown
            ``kind`` (the error lists the valid ones), rows that are not names.
        LoopClosureError: Rows that are not rows of that kind, repeated or none.
    """

    name: str
    frame1: str
    frame2: str
    kind: Literal["point", "weld"] = "point"
    rows: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        for attribute in ("name", "frame1", "frame2"):
            as_text(getattr(self, attribute), attribute)
        if not isinstance(self.kind, str) or self.kind not in ROW_NAMES:
            raise InvalidInputError(
                f"closure {self.name!r}: unknown closure type {self.kind!r} (kind); "
                f"valid types: {', '.join(map(repr, ROW_NAMES))}",
                name="kind",
                expected=tuple(ROW_NAMES),
                received=repr(self.kind),
                closure=self.name,
            )
        if self.rows is not None:
            rows = as_names(self.rows, "rows", minimum=0, unique=False, split=True)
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


def as_closures(value: Any, name: str = "closures") -> list[LoopClosure]:
    """Loop closures given in code: :class:`LoopClosure` objects or mappings of their fields.

    One closure (or one mapping) counts as a list of one.

    Raises:
        InvalidInputError: Not a non-empty sequence of closures (naming ``name``), or a
            mapping that does not give a closure's fields.
    """
    if isinstance(value, (LoopClosure, Mapping)):
        value = [value]
    items = list(value) if isinstance(value, (list, tuple)) else None
    if not items:
        raise InvalidInputError(
            f"{name} must be a non-empty list of pcontrol.LoopClosure, got "
            f"{type(value).__name__} {value!r:.60}",
            name=name,
            expected="a list of LoopClosure",
            received=type(value).__name__,
        )
    out = []
    for item in items:
        if isinstance(item, Mapping):
            try:
                item = LoopClosure(**item)
            except TypeError as exc:
                raise InvalidInputError(
                    f"{name}: cannot build a LoopClosure from {dict(item)!r}: {exc}",
                    name=name,
                    expected="name, frame1, frame2, kind, rows",
                    received=dict(item),
                ) from None
        out.append(as_instance(item, LoopClosure, name, "a list of pcontrol.LoopClosure"))
    return out


@dataclass(frozen=True)
class _Resolved:
    """One closure resolved on a model (internal)."""

    closure: LoopClosure
    frame1: int
    frame2: int
    rows: np.ndarray = field(repr=False)


class ClosureKinematics:
    """The loop closures of a model, resolved, and their kinematics.

    Args:
        model: The Pinocchio model of the open tree (not copied: it must outlive this).
        closures: The loop closures (at least one, unique names).
        where: Where they come from, for messages (e.g. ``"robot 'five_bar'"``).

    Raises:
        RobotDescriptionError: No closure or repeated names.
        UnknownNameError: A frame that does not exist (lists the valid ones).
        LoopClosureError: Frames of one body, or a closure whose rows are all zero.
    """

    def __init__(self, model: pin.Model, closures: Sequence[LoopClosure], where: str) -> None:
        model = as_instance(model, pin.Model, "model", "a pinocchio.Model")
        where = as_text(where, "where")
        if isinstance(closures, (list, tuple)) and not closures:
            raise RobotDescriptionError(
                f"{where}: no loop closures; pcontrol is for closed chains "
                "(an open tree needs no closure solver)",
                where=where,
            )
        closures = as_closures(closures)
        if len({c.name for c in closures}) != len(closures):
            raise RobotDescriptionError(f"{where}: closure names must be unique", where=where)
        self._model = model
        data = model.createData()
        frame_names = [f.name for f in model.frames]
        resolved = []
        for c in closures:
            ids = []
            for fname in (c.frame1, c.frame2):
                if not model.existFrame(fname):
                    raise UnknownNameError("frame", fname, frame_names, where=f"closure {c.name!r}")
                ids.append(model.getFrameId(fname))
            j1 = model.frames[ids[0]].parentJoint
            j2 = model.frames[ids[1]].parentJoint
            if j1 == j2:
                raise LoopClosureError(
                    f"{where}: closure {c.name!r} joins frames {c.frame1!r} and {c.frame2!r} "
                    f"of the same body (both move with joint {model.names[j1]!r}); "
                    "a loop closure must join two different bodies",
                    closure=c.name,
                    frames=(c.frame1, c.frame2),
                    joint=model.names[j1],
                )
            rows = _select_rows(model, data, c, ids[0], ids[1])
            resolved.append(_Resolved(c, ids[0], ids[1], rows))
        self._resolved = tuple(resolved)
        self._k = int(sum(ci.rows.size for ci in resolved))
        self._build_selectors()
        self._legacy = tuple(self._legacy_model(ci) for ci in resolved)

    # ------------------------------------------------------------------ description
    @property
    def closures(self) -> tuple[LoopClosure, ...]:
        """The loop closures, in order."""
        return tuple(ci.closure for ci in self._resolved)

    @property
    def k(self) -> int:
        """Number of selected rows."""
        return self._k

    @property
    def row_names(self) -> tuple[tuple[str, ...], ...]:
        """Selected rows of each closure (names, world axes)."""
        return tuple(tuple(ROW_NAMES[ci.closure.kind][r] for r in ci.rows) for ci in self._resolved)

    @property
    def row_indices(self) -> tuple[np.ndarray, ...]:
        """Selected rows of each closure as indices into its 3 (point) or 6 (weld) rows."""
        return tuple(ci.rows for ci in self._resolved)

    @property
    def frame_ids(self) -> tuple[int, ...]:
        """Pinocchio ids of the distinct closure frames, in the order A is stacked from."""
        return self._frame_ids

    def row_layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where each selected row comes from, for the compiled kinematics.

        Returns:
            ``rows`` (k, 3) int: [index in :attr:`frame_ids` of frame 2, of frame 1, axis
            0..5 (x, y, z, rx, ry, rz)]; ``row_weld`` (k,) int: the weld (index into
            ``weld_frames``) of a weld rotation row, -1 for the others; ``weld_frames``
            (w, 2) int: [frame 1, frame 2] indices of each weld.
        """
        frames = list(self._frame_ids)
        rows: list[tuple[int, int, int]] = []
        row_weld: list[int] = []
        welds: list[tuple[int, int]] = []
        for ci in self._resolved:
            i1, i2 = frames.index(ci.frame1), frames.index(ci.frame2)
            weld = -1
            if ci.closure.kind == "weld":
                weld = len(welds)
                welds.append((i1, i2))
            for r in ci.rows:
                rows.append((i2, i1, int(r)))
                row_weld.append(weld if r >= 3 else -1)
        return (
            np.array(rows, dtype=np.int64).reshape(-1, 3),
            np.array(row_weld, dtype=np.int64),
            np.array(welds, dtype=np.int64).reshape(-1, 2),
        )

    def selected(self) -> list[LoopClosure]:
        """The closures with their selected rows spelled out (to rebuild them exactly)."""
        return [
            LoopClosure(c.name, c.frame1, c.frame2, c.kind, rows)
            for c, rows in zip(self.closures, self.row_names, strict=True)
        ]

    # ------------------------------------------------------------------ kinematics
    def residual(self, data: pin.Data) -> np.ndarray:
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
        for ci in self._resolved:
            m1, m2 = data.oMf[ci.frame1], data.oMf[ci.frame2]
            if ci.closure.kind == "point":
                full = m2.translation - m1.translation
            else:
                rot = m1.rotation @ pin.log3(m1.rotation.T @ m2.rotation)
                full = np.concatenate([m2.translation - m1.translation, rot])
            parts.append(full[ci.rows])
        return np.concatenate(parts)

    def jacobian(self, data: pin.Data) -> np.ndarray:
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

    def jacobian_time_variation(self, data: pin.Data) -> np.ndarray:
        """Selected dA/dt (k, n) from ``data`` after ``pin.computeJointJacobiansTimeVariation``.

        The time variation of the LOCAL_WORLD_ALIGNED differences J2 - J1: exact for point
        rows, and for weld rotation rows on the closure manifold along a tangent velocity
        (A v = 0), where the correction terms of their Jacobian and its derivative vanish.
        """
        model, lwa = self._model, pin.LOCAL_WORLD_ALIGNED
        return self._selector @ np.vstack(
            [pin.getFrameJacobianTimeVariation(model, data, f, lwa) for f in self._frame_ids]
        )

    def _weld_rotation_jacobian(
        self, data: pin.Data, ci: _Resolved, stacked: np.ndarray, i1: int, i2: int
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

    def _build_selectors(self) -> None:
        """Signed row selectors: A = selector @ [J_f for each closure frame f] (internal).

        One matrix product replaces per-closure differences and row picks: row i of A is
        J_{f2}[row] - J_{f1}[row] of its closure, taken from the stacked LOCAL_WORLD_ALIGNED
        frame Jacobians of the distinct closure frames.
        """
        frames: list[int] = []
        for ci in self._resolved:
            for f in (ci.frame1, ci.frame2):
                if f not in frames:
                    frames.append(f)
        selector = np.zeros((self._k, 6 * len(frames)))
        positions = np.zeros((self._k, 3 * len(frames)))
        row = 0
        for ci in self._resolved:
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
        for ci in self._resolved:
            rotation = np.flatnonzero(ci.rows >= 3)
            if ci.closure.kind == "weld" and rotation.size:
                i1, i2 = frames.index(ci.frame1), frames.index(ci.frame2)
                weld_rows.append((row + rotation, i1, i2, ci))
            row += ci.rows.size
        self._weld_rotation_rows = tuple(weld_rows)
        self._position_selector = positions
        self._points_only = all(ci.closure.kind == "point" for ci in self._resolved)

    # ------------------------------------------------------------------ Pinocchio models
    def _legacy_model(self, ci: _Resolved) -> pin.RigidConstraintModel:
        fr1, fr2 = self._model.frames[ci.frame1], self._model.frames[ci.frame2]
        ctype = (
            pin.ContactType.CONTACT_3D if ci.closure.kind == "point" else pin.ContactType.CONTACT_6D
        )
        # LOCAL_WORLD_ALIGNED for both kinds: the Jacobian is then -A on the manifold and
        # lambda_c is minus pcontrol's multipliers, world axes (measured for CONTACT_6D with
        # Pinocchio 4.1, tests/robots/test_stewart.py; in LOCAL its rows would be in frame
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
        return cm

    @property
    def pinocchio_constraints(self) -> tuple[pin.RigidConstraintModel, ...]:
        """The closures as Pinocchio (legacy) rigid constraint models, one per closure.

        ``CONTACT_3D`` for points, ``CONTACT_6D`` for welds, both in LOCAL_WORLD_ALIGNED,
        between the closure frames' parent joints at the frames' placements. These carry all
        rows (their residual is p1 - p2: the opposite sign of :meth:`residual`; on the
        closure manifold their Jacobian is -A and their multipliers ``lambda_c`` are minus
        pcontrol's, world axes, for both kinds); they are what ``pin.constraintDynamics``
        takes.
        """
        return self._legacy

    def constraint_models(self, kind: Literal["anchor", "legacy"] = "anchor") -> list:
        """New copies of Pinocchio constraint models of the closures.

        Args:
            kind: ``"anchor"`` for ``PointAnchorConstraintModel`` / ``FrameAnchorConstraintModel``
                (residual expressed in frame 1), ``"legacy"`` for copies of
                :attr:`pinocchio_constraints`.

        Raises:
            InvalidInputError: Another kind.
        """
        if kind == "legacy":
            return [pin.RigidConstraintModel(c) for c in self._legacy]
        if kind != "anchor":
            raise InvalidInputError(
                f"unknown constraint model kind {kind!r}; valid: 'anchor', 'legacy'",
                name="kind",
                expected=("anchor", "legacy"),
                received=kind,
            )
        out = []
        for ci in self._resolved:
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


def _select_rows(model: pin.Model, data: pin.Data, c: LoopClosure, f1: int, f2: int) -> np.ndarray:
    """The selected rows of one closure: given, or those not identically zero (internal)."""
    names = ROW_NAMES[c.kind]
    if c.rows is not None:
        return np.array([names.index(r) for r in c.rows])
    # automatic: drop rows that vanish at every seeded random configuration
    rng = np.random.default_rng(12345)
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    lwa = pin.LOCAL_WORLD_ALIGNED
    peak = np.zeros(len(names))
    for _ in range(_AUTO_ROW_SAMPLES):
        q = pin.randomConfiguration(model, np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        q = np.where(np.isfinite(q), q, rng.uniform(-1, 1, model.nq))
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, f2, lwa) - pin.getFrameJacobian(
            model, data, f1, lwa
        )
        peak = np.maximum(peak, np.abs(jac[: len(names)]).max(axis=1))
    keep = np.flatnonzero(peak > _ZERO_ROW_TOLERANCE)
    if keep.size == 0:
        raise LoopClosureError(
            f"closure {c.name!r}: every row of its Jacobian is zero; the two frames never "
            "move relative to each other",
            closure=c.name,
        )
    return keep
