"""A robot's compiled closure kinematics, bound to one Pinocchio data.

:func:`kinematics_record` builds the :class:`~pcontrol.kernels.kinematics.Kinematics`
record the kernels of :mod:`pcontrol.kernels.kinematics` work on: the robot's closure
frames and rows (constant), views of the data's joint Jacobians and placements (filled by
every Pinocchio kinematics call on that data) and the buffers of the results. The
controllers' fused step and the fast plant own one each.

Imports: numpy, pinocchio, :mod:`pcontrol.kernels` (and :class:`pcontrol.Robot` for type
hints only).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from ..kernels.kinematics import new_kinematics

if TYPE_CHECKING:
    from .robot import Robot

__all__ = [
    "FusedKinematics",
    "joint_axes",
    "kinematics_record",
    "motions_view",
    "placements_view",
]


def _address(arr: np.ndarray) -> int:
    return int(arr.__array_interface__["data"][0])


def _contiguous_view(items, parts, width: int) -> np.ndarray:
    """One (len(items), width) array over a std::vector of Pinocchio objects (internal).

    ``parts(item)`` gives the item's arrays in memory order; the layout (each item
    ``width`` doubles, its parts back to back, each contiguous) is checked on every item,
    so that a different memory layout is an error here, never wrong numbers later.
    """
    import ctypes

    first = parts(items[0])[0]
    base = _address(first)
    for j in range(len(items)):
        offset = base + 8 * width * j
        for arr in parts(items[j]):
            if _address(arr) != offset or not (arr.flags.f_contiguous or arr.flags.c_contiguous):
                raise RuntimeError(
                    "unexpected memory layout of Pinocchio's data: the compiled kernels "
                    "cannot read it (set PCONTROL_NO_JIT=1 to use the numpy path)"
                )
            offset += 8 * arr.size
        if offset != base + 8 * width * (j + 1):
            raise RuntimeError("unexpected memory layout of Pinocchio's data")
    pointer = ctypes.cast(base, ctypes.POINTER(ctypes.c_double))
    return np.ctypeslib.as_array(pointer, shape=(len(items), width))


def placements_view(data: pin.Data) -> np.ndarray:
    """``data.oMi`` as one (n_joints, 12) array: rotation (column-major), translation.

    A view: Pinocchio's kinematics calls on ``data`` update it. The data must outlive it.
    """
    return _contiguous_view(data.oMi, lambda m: (m.rotation, m.translation), 12)


def motions_view(motions) -> np.ndarray:
    """A vector of Pinocchio motions (``data.v``, ``data.a``) as one (n_joints, 6) array.

    Linear then angular part, local axes. A view, like :func:`placements_view`.
    """
    return _contiguous_view(motions, lambda m: (m.linear, m.angular), 6)


class FusedKinematics:
    """The compiled kinematics of a robot on one data: the record and its numpy arrays.

    Attributes:
        record: The :class:`~pcontrol.kernels.kinematics.Kinematics` record (pass it to
            the kernels).
        data: The Pinocchio data it reads.
        residual, A, A_dot, J, J_dot: The results' buffers (the record's own arrays),
            valid after the kernels ran.
        p, R, Jf, dJf: The closure frames' positions (F, 3), rotations (F, 3, 3), LWA
            Jacobians (F, 6, n) and their time derivatives.
        mask, rows: The columns each closure frame's Jacobian has (F, n) 1.0 / 0.0 and
            the frames of each row of A (k, 3): A's structural pattern.
    """

    def __init__(self, robot: Robot, data: pin.Data) -> None:
        model = robot.model
        kin = robot.kinematics
        frames = kin.frame_ids
        n, k, m = robot.n, robot.k, robot.m
        rows, row_weld, weld_frames = kin.row_layout()
        frame_t = np.array([model.frames[f].placement.translation for f in frames])
        frame_R = np.array([model.frames[f].placement.rotation for f in frames])
        mask = np.zeros((len(frames), n))
        frame_joint = np.array([model.frames[f].parentJoint for f in frames], dtype=np.int64)
        for i, joint in enumerate(frame_joint):
            for s in model.supports[int(joint)]:
                if s > 0:
                    mask[i, model.idx_vs[s] : model.idx_vs[s] + model.nvs[s]] = 1.0
        self.data = data
        self.mask, self.rows = mask, rows  # A's structure: row i has mask[rows[i, :2]]
        self.oMi = placements_view(data)
        self.residual = np.zeros(k)
        self.A = np.zeros((k, n))
        self.A_dot = np.zeros((k, n))
        self.J = np.zeros((n, m))
        self.J_dot = np.zeros((n, m))
        self.p = np.zeros((len(frames), 3))
        self.R = np.zeros((len(frames), 3, 3))
        self.Jf = np.zeros((len(frames), 6, n))
        self.dJf = np.zeros((len(frames), 6, n))
        self.lu = np.zeros((k, k))
        self.piv = np.zeros(k, dtype=np.int64)
        self.record = new_kinematics(
            (
                data.J,
                data.dJ,
                self.oMi,
                frame_joint,
                frame_t,
                frame_R,
                mask,
                rows,
                row_weld,
                weld_frames,
                np.asarray(robot.idx_i, dtype=np.int64),
                np.asarray(robot.idx_d, dtype=np.int64),
                self.p,
                self.R,
                self.Jf,
                self.dJf,
                self.residual,
                self.A,
                self.A_dot,
                self.lu,
                self.piv,
                self.J,
                self.J_dot,
                np.zeros((k, m)),
            )
        )


_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def joint_axes(model: pin.Model) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Each velocity's joint kind, axis and index, for the compiled joint Jacobians.

    Returns:
        (kind (n,): 0 revolute / 1 prismatic, axis (n, 3) local, joint (n,)) for
        :func:`pcontrol.kernels.kinematics.world_jacobians`; None when a joint is not a
        one-DoF revolute or prismatic joint.
    """
    kind, axis, joint = [], [], []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        name = jm.shortname().removeprefix("JointModel")
        if name[:1] in "RP" and name[1:] in _AXES:
            kind.append(0 if name[0] == "R" else 1)
            axis.append(_AXES[name[1:]])
        elif name in ("RevoluteUnaligned", "PrismaticUnaligned"):
            kind.append(0 if name.startswith("R") else 1)
            axis.append(tuple(np.asarray(jm.extract().axis, dtype=float)))
        else:
            return None
        joint.append(j)
    return (
        np.array(kind, dtype=np.int64),
        np.array(axis, dtype=float).reshape(-1, 3),
        np.array(joint, dtype=np.int64),
    )


def kinematics_record(robot: Robot, data: pin.Data | None = None) -> FusedKinematics:
    """The compiled kinematics of ``robot`` on ``data`` (default a new one)."""
    return FusedKinematics(robot, robot.model.createData() if data is None else data)
