r"""Closure kinematics from Pinocchio's joint Jacobians: H, A, Adot, J, Jdot.

The compiled twin of :class:`pcontrol.model.closures.ClosureKinematics` and of the
kinematics in :class:`pcontrol.State` (``docs/formulation.md``, "Closure kinematics"),
reading Pinocchio's data directly after one ``pin.computeJointJacobians`` (or
``...TimeVariation``) pass: ``data.J`` and ``data.dJ`` (the joint Jacobians in world
axes at the world origin, and their time derivative) and the joint placements
``data.oMi``, held as views in a :class:`Kinematics` record.

For a closure frame f on joint j at placement (R_f, t_f), with :math:`p_f` its world
position and :math:`J^w = [J^w_v; J^w_\omega]` the columns of ``data.J`` that support j
(the others are zero), its LOCAL_WORLD_ALIGNED Jacobian and that Jacobian's time
derivative are

.. math::

    J_f = [J^w_v - p_f\times J^w_\omega;\ J^w_\omega], \qquad
    \dot J_f = [\dot J^w_v - p_f\times\dot J^w_\omega - \dot p_f\times J^w_\omega;\
    \dot J^w_\omega], \qquad \dot p_f = (J_fv)_{1:3},

what ``pin.getFrameJacobian`` / ``pin.getFrameJacobianTimeVariation`` return in
LOCAL_WORLD_ALIGNED (checked to rounding in the tests). Rows of A are differences
:math:`J_{f_2} - J_{f_1}`; the rotation rows of a weld get their exact Jacobian off the
manifold, :math:`R_1\,\mathrm{Jlog3}(R_1^TR_2)R_2^T(J_{\omega 2} - J_{\omega 1}) -
[R_1r]_\times J_{\omega 1}` with :math:`r = \log_3(R_1^TR_2)` (:func:`log3`,
:func:`jlog3`). Then :math:`J_d = -A_d^{-1}A_i`, :math:`\dot J_d = -A_d^{-1}\dot AJ`
through one LU factorisation of :math:`A_d`.

Imports: numpy, :mod:`pcontrol.kernels._jit`, :mod:`pcontrol.kernels.linalg`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit, structure
from .linalg import lu_factor, lu_solve_matrix

__all__ = [
    "KINEMATICS_FIELDS",
    "Kinematics",
    "closure_jacobian",
    "closure_kinematics",
    "closure_residual",
    "embedding",
    "factor_dependent",
    "forward_kinematics",
    "frame_jacobians",
    "frame_placements",
    "jlog3",
    "log3",
    "new_kinematics",
    "time_variation",
    "world_jacobians",
]

KINEMATICS_FIELDS = (
    # Pinocchio's data, as views: data.J, data.dJ (6, n) and data.oMi (n_joints, 12),
    # each joint's rotation (column-major) then translation
    "J0",
    "dJ0",
    "oMi",
    # the robot (constant): per closure frame its parent joint (F,), its placement
    # (F, 3), (F, 3, 3) and the columns its Jacobian has (F, n) 1.0 / 0.0; per selected
    # row (k, 3) [frame of body 2, frame of body 1, axis 0..5], its weld (k,) (-1:
    # none); weld frames (w, 2); independent and dependent velocity indices (m,), (k,)
    "frame_joint",
    "frame_t",
    "frame_R",
    "mask",
    "rows",
    "row_weld",
    "weld_frames",
    "idx_i",
    "idx_d",
    # results: frame positions (F, 3), rotations (F, 3, 3), LWA Jacobians (F, 6, n) and
    # their derivatives; H (k,), A (k, n), Adot (k, n); the LU of A_d (k, k) with its
    # pivots (k,); J (n, m), Jdot (n, m)
    "p",
    "R",
    "Jf",
    "dJf",
    "residual",
    "A",
    "A_dot",
    "lu",
    "piv",
    "J",
    "J_dot",
    # scratch (k, m)
    "rhs",
)

Kinematics = structure("Kinematics", KINEMATICS_FIELDS, __name__)
"""The record of :data:`KINEMATICS_FIELDS` the kernels of this module work on (built by
:class:`pcontrol.model.fused.FusedKinematics`)."""


@jit
def new_kinematics(values):
    """A :class:`Kinematics` record from the tuple of its fields (compiled once, cached)."""
    return Kinematics(*values)


@jit
def log3(R: np.ndarray, out: np.ndarray) -> float:
    r"""The rotation vector r (3,) of a rotation matrix, :math:`R = \exp[r]_\times`, into out.

    Returns:
        Its angle :math:`\theta = |r|` in [0, pi].
    """
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    c = min(1.0, max(-1.0, 0.5 * (tr - 1.0)))
    wx = 0.5 * (R[2, 1] - R[1, 2])
    wy = 0.5 * (R[0, 2] - R[2, 0])
    wz = 0.5 * (R[1, 0] - R[0, 1])
    s = math.sqrt(wx * wx + wy * wy + wz * wz)  # sin(theta)
    theta = math.atan2(s, c)
    if theta < 1e-4:
        # theta / sin(theta) = 1 + theta^2/6 + 7 theta^4/360
        f = 1.0 + theta * theta / 6.0
        out[0], out[1], out[2] = f * wx, f * wy, f * wz
    elif theta < math.pi - 1e-3:
        f = theta / s
        out[0], out[1], out[2] = f * wx, f * wy, f * wz
    else:
        # near pi: the axis from the symmetric part, R + R^T = 2 cos I + 2 (1 - cos) u u^T
        d = 1.0 - c
        ux = math.sqrt(max(0.0, (R[0, 0] - c) / d))
        uy = math.sqrt(max(0.0, (R[1, 1] - c) / d))
        uz = math.sqrt(max(0.0, (R[2, 2] - c) / d))
        if ux >= uy and ux >= uz:
            uy = math.copysign(uy, R[0, 1] + R[1, 0])
            uz = math.copysign(uz, R[0, 2] + R[2, 0])
            sine = wx
            ref = ux
        elif uy >= uz:
            ux = math.copysign(ux, R[0, 1] + R[1, 0])
            uz = math.copysign(uz, R[1, 2] + R[2, 1])
            sine = wy
            ref = uy
        else:
            ux = math.copysign(ux, R[0, 2] + R[2, 0])
            uy = math.copysign(uy, R[1, 2] + R[2, 1])
            sine = wz
            ref = uz
        if sine * ref < 0.0:  # the sine part (R - R^T)/2 = sin(theta) [u]x fixes the sign
            ux, uy, uz = -ux, -uy, -uz
        norm = math.sqrt(ux * ux + uy * uy + uz * uz)
        out[0], out[1], out[2] = theta * ux / norm, theta * uy / norm, theta * uz / norm
    return theta


@jit
def jlog3(theta: float, r: np.ndarray, out: np.ndarray) -> None:
    r"""The right Jacobian of log3 (3, 3) at the rotation of vector r (angle theta), into out.

    :math:`I + \tfrac12[r]_\times + \left(\tfrac{1}{\theta^2} - \tfrac{1 + \cos\theta}
    {2\theta\sin\theta}\right)[r]_\times^2` (``pin.Jlog3``); the coefficient tends to
    :math:`\tfrac1{12} + \tfrac{\theta^2}{720}` at small angles.
    """
    if theta < 1e-4:
        beta = 1.0 / 12.0 + theta * theta / 720.0
    else:
        beta = 1.0 / (theta * theta) - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
    x, y, z = r[0], r[1], r[2]
    # [r]x and [r]x^2 = r r^T - theta^2 I
    out[0, 0] = 1.0 + beta * (x * x - theta * theta)
    out[0, 1] = -0.5 * z + beta * x * y
    out[0, 2] = 0.5 * y + beta * x * z
    out[1, 0] = 0.5 * z + beta * y * x
    out[1, 1] = 1.0 + beta * (y * y - theta * theta)
    out[1, 2] = -0.5 * x + beta * y * z
    out[2, 0] = -0.5 * y + beta * z * x
    out[2, 1] = 0.5 * x + beta * z * y
    out[2, 2] = 1.0 + beta * (z * z - theta * theta)


@jit
def frame_placements(kin) -> None:
    """Positions p (F, 3) and rotations R (F, 3, 3) of the closure frames, from ``data.oMi``."""
    p, R = kin.p, kin.R
    oMi, frame_t, frame_R = kin.oMi, kin.frame_t, kin.frame_R
    for f in range(frame_t.shape[0]):
        g = oMi[kin.frame_joint[f]]  # R_j[a, b] = g[a + 3 b], t_j = g[9:12]
        for a in range(3):
            p[f, a] = (
                g[9 + a]
                + g[a] * frame_t[f, 0]
                + g[a + 3] * frame_t[f, 1]
                + (g[a + 6] * frame_t[f, 2])
            )
            for b in range(3):
                R[f, a, b] = (
                    g[a] * frame_R[f, 0, b]
                    + g[a + 3] * frame_R[f, 1, b]
                    + g[a + 6] * frame_R[f, 2, b]
                )


@jit
def world_jacobians(kin, kind: np.ndarray, axis: np.ndarray, joint: np.ndarray) -> None:
    """``data.J`` from the placements ``data.oMi`` alone (one-DoF joints).

    The joint Jacobians in world axes at the world origin, for revolute (kind 0) and
    prismatic (kind 1) joints: column c of joint j with local axis a is [p_j x w; w],
    w = R_j a, or [R_j a; 0] (what ``pin.computeJointJacobians`` gives, after
    ``pin.forwardKinematics``).

    Args:
        kin: The record (``J0``, Pinocchio's data.J, is written).
        kind: (n,) 0 revolute, 1 prismatic.
        axis: (n, 3) each column's joint axis, local.
        joint: (n,) each column's joint.
    """
    J0, oMi = kin.J0, kin.oMi
    for c in range(kind.shape[0]):
        g = oMi[joint[c]]
        ax, ay, az = axis[c, 0], axis[c, 1], axis[c, 2]
        wx = g[0] * ax + g[3] * ay + g[6] * az
        wy = g[1] * ax + g[4] * ay + g[7] * az
        wz = g[2] * ax + g[5] * ay + g[8] * az
        if kind[c] == 0:
            px, py, pz = g[9], g[10], g[11]
            J0[0, c] = py * wz - pz * wy
            J0[1, c] = pz * wx - px * wz
            J0[2, c] = px * wy - py * wx
            J0[3, c] = wx
            J0[4, c] = wy
            J0[5, c] = wz
        else:
            J0[0, c] = wx
            J0[1, c] = wy
            J0[2, c] = wz
            J0[3, c] = 0.0
            J0[4, c] = 0.0
            J0[5, c] = 0.0


@jit
def forward_kinematics(
    kin,
    q: np.ndarray,
    parents: np.ndarray,
    placement_R: np.ndarray,
    placement_t: np.ndarray,
    kind: np.ndarray,
    axis: np.ndarray,
) -> None:
    """``data.oMi`` at q for one-DoF joints (what ``pin.forwardKinematics`` gives).

    oMi[j] = oMi[parent] placement_j exp(joint j at q): a rotation of q[j - 1] about the
    local axis (kind 0, Rodrigues) or a translation by q[j - 1] along it (kind 1); joint
    j moves velocity (and configuration) j - 1, as for every model of one-DoF joints.

    Args:
        kin: The record (``oMi``, Pinocchio's data.oMi, is written).
        q: The configuration (n,).
        parents: (n_joints,) each joint's parent.
        placement_R: (n_joints, 3, 3) each joint's placement in its parent.
        placement_t: (n_joints, 3).
        kind: (n,) 0 revolute, 1 prismatic, per velocity.
        axis: (n, 3) local axes, per velocity.
    """
    oMi = kin.oMi
    L = np.empty((3, 3))  # placement x joint motion
    for j in range(1, parents.shape[0]):
        c = j - 1
        x, y, z = axis[c, 0], axis[c, 1], axis[c, 2]
        PR, Pt = placement_R[j], placement_t[j]
        if kind[c] == 0:
            sn, cs = math.sin(q[c]), math.cos(q[c])
            t = 1.0 - cs
            # Rodrigues: R = I + s [a]x + (1 - c) [a]x^2, |a| = 1
            M00, M01, M02 = cs + t * x * x, t * x * y - sn * z, t * x * z + sn * y
            M10, M11, M12 = t * x * y + sn * z, cs + t * y * y, t * y * z - sn * x
            M20, M21, M22 = t * x * z - sn * y, t * y * z + sn * x, cs + t * z * z
            for a in range(3):
                L[a, 0] = PR[a, 0] * M00 + PR[a, 1] * M10 + PR[a, 2] * M20
                L[a, 1] = PR[a, 0] * M01 + PR[a, 1] * M11 + PR[a, 2] * M21
                L[a, 2] = PR[a, 0] * M02 + PR[a, 1] * M12 + PR[a, 2] * M22
            lt0, lt1, lt2 = Pt[0], Pt[1], Pt[2]
        else:
            for a in range(3):
                for b in range(3):
                    L[a, b] = PR[a, b]
            d = q[c]
            lt0 = Pt[0] + d * (PR[0, 0] * x + PR[0, 1] * y + PR[0, 2] * z)
            lt1 = Pt[1] + d * (PR[1, 0] * x + PR[1, 1] * y + PR[1, 2] * z)
            lt2 = Pt[2] + d * (PR[2, 0] * x + PR[2, 1] * y + PR[2, 2] * z)
        g = oMi[parents[j]]  # R[a, b] = g[a + 3 b], t = g[9:12]
        out = oMi[j]
        for a in range(3):
            for b in range(3):
                out[a + 3 * b] = g[a] * L[0, b] + g[a + 3] * L[1, b] + g[a + 6] * L[2, b]
            out[9 + a] = g[9 + a] + g[a] * lt0 + g[a + 3] * lt1 + g[a + 6] * lt2


@jit
def frame_jacobians(kin) -> None:
    """Placements p, R and LWA Jacobians Jf of the closure frames, from ``data.J``."""
    frame_placements(kin)
    J0, mask, p, Jf = kin.J0, kin.mask, kin.p, kin.Jf
    n = J0.shape[1]
    for f in range(kin.frame_t.shape[0]):
        px, py, pz = p[f, 0], p[f, 1], p[f, 2]
        for c in range(n):
            if mask[f, c] == 0.0:
                for a in range(6):
                    Jf[f, a, c] = 0.0
                continue
            wx, wy, wz = J0[3, c], J0[4, c], J0[5, c]
            Jf[f, 0, c] = J0[0, c] - (py * wz - pz * wy)
            Jf[f, 1, c] = J0[1, c] - (pz * wx - px * wz)
            Jf[f, 2, c] = J0[2, c] - (px * wy - py * wx)
            Jf[f, 3, c] = wx
            Jf[f, 4, c] = wy
            Jf[f, 5, c] = wz


@jit
def closure_residual(kin) -> float:
    """The selected residual H (k,) from the placements alone; returns max |H|.

    After any Pinocchio call that updates ``data.oMi`` (``pin.forwardKinematics``).
    """
    frame_placements(kin)
    p, rows, residual = kin.p, kin.rows, kin.residual
    r = np.empty(3)
    s = np.empty(3)
    M = np.empty((3, 3))
    worst = 0.0
    for i in range(rows.shape[0]):
        f2, f1, axis = rows[i, 0], rows[i, 1], rows[i, 2]
        w = kin.row_weld[i]
        if w >= 0:
            _weld_rotation(kin, w, r, M, s)
            residual[i] = s[axis - 3]
        else:
            residual[i] = p[f2, axis] - p[f1, axis]
        worst = max(worst, abs(residual[i]))
    return worst


@jit
def _weld_rotation(kin, w: int, r: np.ndarray, M: np.ndarray, s: np.ndarray) -> None:
    """For weld w: r = log3(R1^T R2), M = R1 Jlog3(R1^T R2) R2^T, s = R1 r (internal)."""
    i1, i2 = kin.weld_frames[w, 0], kin.weld_frames[w, 1]
    R = kin.R
    rel = np.empty((3, 3))
    for a in range(3):
        for b in range(3):
            rel[a, b] = (
                R[i1, 0, a] * R[i2, 0, b] + R[i1, 1, a] * R[i2, 1, b] + (R[i1, 2, a] * R[i2, 2, b])
            )
    theta = log3(rel, r)
    jl = np.empty((3, 3))
    jlog3(theta, r, jl)
    for a in range(3):  # rel = R1 Jlog3, then M = rel R2^T
        for b in range(3):
            rel[a, b] = R[i1, a, 0] * jl[0, b] + R[i1, a, 1] * jl[1, b] + R[i1, a, 2] * jl[2, b]
    for a in range(3):
        s[a] = R[i1, a, 0] * r[0] + R[i1, a, 1] * r[1] + R[i1, a, 2] * r[2]
        for b in range(3):
            M[a, b] = rel[a, 0] * R[i2, b, 0] + rel[a, 1] * R[i2, b, 1] + rel[a, 2] * R[i2, b, 2]


@jit
def closure_jacobian(kin) -> None:
    """The selected residual H (k,) and its exact Jacobian A (k, n), from ``Jf`` and ``p``."""
    Jf, p, rows, A, residual = kin.Jf, kin.p, kin.rows, kin.A, kin.residual
    n = A.shape[1]
    for i in range(rows.shape[0]):
        f2, f1, axis = rows[i, 0], rows[i, 1], rows[i, 2]
        for c in range(n):
            A[i, c] = Jf[f2, axis, c] - Jf[f1, axis, c]
        if axis < 3:
            residual[i] = p[f2, axis] - p[f1, axis]
    if kin.weld_frames.shape[0] == 0:
        return
    r = np.empty(3)
    s = np.empty(3)
    M = np.empty((3, 3))
    for i in range(rows.shape[0]):
        w = kin.row_weld[i]
        if w < 0:
            continue
        _weld_rotation(kin, w, r, M, s)
        a = rows[i, 2] - 3
        f2, f1 = rows[i, 0], rows[i, 1]
        residual[i] = s[a]
        for c in range(n):
            d0 = Jf[f2, 3, c] - Jf[f1, 3, c]
            d1 = Jf[f2, 4, c] - Jf[f1, 4, c]
            d2 = Jf[f2, 5, c] - Jf[f1, 5, c]
            w0, w1, w2 = Jf[f1, 3, c], Jf[f1, 4, c], Jf[f1, 5, c]
            if a == 0:
                cross = s[1] * w2 - s[2] * w1
            elif a == 1:
                cross = s[2] * w0 - s[0] * w2
            else:
                cross = s[0] * w1 - s[1] * w0
            A[i, c] = M[a, 0] * d0 + M[a, 1] * d1 + M[a, 2] * d2 - cross


@jit
def factor_dependent(kin) -> int:
    """The LU of A_d (k, k) into ``lu``, ``piv``; nonzero when A_d is exactly singular."""
    A, lu, idx_d = kin.A, kin.lu, kin.idx_d
    k = lu.shape[0]
    for i in range(k):
        for j in range(k):
            lu[i, j] = A[i, idx_d[j]]
    return lu_factor(lu, kin.piv)


@jit
def embedding(kin) -> int:
    """J (n, m) from A: J_i = I, J_d = -A_d^{-1} A_i, through the LU of A_d (kept).

    Returns:
        0, or nonzero when A_d is exactly singular (J then undefined).
    """
    A, lu, J, rhs = kin.A, kin.lu, kin.J, kin.rhs
    idx_i, idx_d = kin.idx_i, kin.idx_d
    k, m = rhs.shape
    info = factor_dependent(kin)
    if info:
        return info
    for i in range(k):
        for j in range(m):
            rhs[i, j] = A[i, idx_i[j]]
    lu_solve_matrix(lu, kin.piv, rhs)
    for j in range(m):
        for i in range(m):
            J[idx_i[i], j] = 1.0 if i == j else 0.0
        for i in range(k):
            J[idx_d[i], j] = -rhs[i, j]
    return 0


@jit
def time_variation(kin, v: np.ndarray) -> None:
    """dJf, Adot (k, n) and Jdot (n, m) along v, from ``data.dJ`` (after :func:`embedding`)."""
    J0, dJ0, mask, p, Jf, dJf = kin.J0, kin.dJ0, kin.mask, kin.p, kin.Jf, kin.dJf
    n = J0.shape[1]
    for f in range(kin.frame_t.shape[0]):
        # velocity of the frame's origin, pdot = (Jf v)[:3]
        vx = vy = vz = 0.0
        for c in range(n):
            if mask[f, c] == 0.0:
                continue
            vx += Jf[f, 0, c] * v[c]
            vy += Jf[f, 1, c] * v[c]
            vz += Jf[f, 2, c] * v[c]
        px, py, pz = p[f, 0], p[f, 1], p[f, 2]
        for c in range(n):
            if mask[f, c] == 0.0:
                for a in range(6):
                    dJf[f, a, c] = 0.0
                continue
            wx, wy, wz = J0[3, c], J0[4, c], J0[5, c]
            ax, ay, az = dJ0[3, c], dJ0[4, c], dJ0[5, c]
            dJf[f, 0, c] = dJ0[0, c] - (py * az - pz * ay) - (vy * wz - vz * wy)
            dJf[f, 1, c] = dJ0[1, c] - (pz * ax - px * az) - (vz * wx - vx * wz)
            dJf[f, 2, c] = dJ0[2, c] - (px * ay - py * ax) - (vx * wy - vy * wx)
            dJf[f, 3, c] = ax
            dJf[f, 4, c] = ay
            dJf[f, 5, c] = az
    rows, A_dot = kin.rows, kin.A_dot
    for i in range(rows.shape[0]):
        f2, f1, axis = rows[i, 0], rows[i, 1], rows[i, 2]
        for c in range(n):
            A_dot[i, c] = dJf[f2, axis, c] - dJf[f1, axis, c]
    # Jdot_d = -A_d^{-1} (Adot J), Jdot_i = 0
    J, J_dot, rhs, idx_d = kin.J, kin.J_dot, kin.rhs, kin.idx_d
    k, m = rhs.shape
    for i in range(k):  # over each row's nonzeros (a closure row has few)
        for j in range(m):
            rhs[i, j] = 0.0
        for c in range(n):
            a = A_dot[i, c]
            if a != 0.0:
                for j in range(m):
                    rhs[i, j] += a * J[c, j]
    lu_solve_matrix(kin.lu, kin.piv, rhs)
    idx_i = kin.idx_i
    for j in range(m):
        for i in range(m):
            J_dot[idx_i[i], j] = 0.0
        for i in range(k):
            J_dot[idx_d[i], j] = -rhs[i, j]


@jit
def closure_kinematics(kin, v: np.ndarray) -> int:
    """Everything a control step needs after ``pin.computeJointJacobiansTimeVariation``.

    Frames, H, A, J and (along v) Adot, Jdot: :class:`pcontrol.State`'s eager part.

    Returns:
        0, or nonzero when A_d is exactly singular.
    """
    frame_jacobians(kin)
    closure_jacobian(kin)
    info = embedding(kin)
    if info:
        return info
    time_variation(kin, v)
    return 0
