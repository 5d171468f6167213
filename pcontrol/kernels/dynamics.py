r"""The reduced plant in compiled kernels: assembly by Newton, forward dynamics, RK4 stages.

The compiled twin of ``Robot.reduced_state`` (assembly) and :func:`pcontrol.forward_dynamics`
(``docs/formulation.md``, "Forward dynamics") for one Runge-Kutta stage at a time, on the
buffers of a :class:`Plant` record, around three Pinocchio calls on one data (run by
:class:`pcontrol.simulation.plants.ReducedPlant`):

1. ``pin.forwardKinematics`` (the joint Jacobians then computed here from the
   placements) or ``pin.computeJointJacobians`` at the predicted configuration, :func:`newton`: the
   residual, A, and one Newton step on the dependent coordinates, :math:`A_d\delta q_d =
   -H`; the prediction is second order from the start of the RK4 step (q_b, J_b,
   :math:`(\dot J\dot{\tilde\theta})_b`), :math:`q = q_b + J_b\Delta\theta +
   \tfrac12t^2(\dot J\dot{\tilde\theta})_b`, so that one step reaches rounding;
2. ``pin.crba`` (WORLD convention: it also gives the joint Jacobians and placements) at
   the new configuration, :func:`newton` again: accepted when max|H| <= tol, then J and
   :math:`v = J\dot{\tilde\theta}`;
3. ``pin.rnea(q, v, 0)`` (C v + N, and the joints' velocity-product accelerations),
   :func:`dynamics`: :math:`\dot A v` from the closure frames' classical accelerations,
   :math:`\dot J\dot{\tilde\theta}`, :math:`\bar M\ddot{\tilde\theta} = J^T(S\tau_a +
   \tau_{ext} - Cv - N - M\dot J\dot{\tilde\theta})` by Cholesky, and on demand the
   multipliers :math:`\lambda = (AA^T)^{-1}A(M\ddot q + Cv + N - S\tau_a - \tau_{ext})`
   (:math:`\tau_{ext}`: the generalised force of external wrenches, zero without).

:func:`stage_done` stores the stage's derivative, combines the four stages and prepares
the next stage's input and prediction.

Imports: numpy, :mod:`pcontrol.kernels` (linalg, kinematics).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit, structure
from .kinematics import (
    closure_jacobian,
    embedding,
    factor_dependent,
    forward_kinematics,
    frame_jacobians,
    world_jacobians,
)
from .linalg import cholesky, cholesky_solve, lu_solve

__all__ = [
    "ACCEPTED",
    "FAILED",
    "MOVED",
    "PLANT_FIELDS",
    "Plant",
    "dynamics",
    "first_stage_and_predict",
    "multipliers",
    "new_plant",
    "newton",
    "predicted_newton",
    "reduced_inertia",
    "set_input",
    "stage",
    "stage_and_predict",
    "stage_done",
    "start",
]

ACCEPTED = 0
MOVED = 1
FAILED = 2
MAX_NEWTON = 8

PLANT_FIELDS = (
    "kin",
    # Pinocchio's data, as views: M (n, n), tau (n,), v and a_gf (n_joints, 6)
    "M0",
    "tau0",
    "V0",
    "G0",
    # the robot (constant)
    "qidx_i",
    "idx_a",
    # the generalised force of external wrenches (n,), set before each stage's dynamics
    "tau_ext",
    "tol",
    "h",
    # one-DoF joints: each velocity's kind (0 revolute, 1 prismatic), local axis (n, 3)
    # and joint (n,), to compute data.J from data.oMi (see world_jacobians)
    "joint_kind",
    "joint_axis",
    "joint_of",
    # each joint's parent (n_joints,) and placement (n_joints, 3, 3), (n_joints, 3), to
    # compute data.oMi at a predicted q (see predicted_newton)
    "parents",
    "placement_R",
    "placement_t",
    # the integration: y = [theta, theta_dot] (2m,), the stage derivatives (4, 2m), the
    # stage (0..3) and its input (2m,), its time offset in the step [s]
    "y",
    "k",
    "stage",
    "ys",
    "ts",
    # the configuration and velocity being assembled (nq,), (n,) (Pinocchio's inputs)
    "q",
    "v",
    # the start of the RK4 step: q_b, J_b, (Jdot theta_dot)_b, theta_b
    "q_b",
    "J_b",
    "jdtd_b",
    "theta_b",
    # the Newton iteration: count, last max |H|, its step (k,); errors (3,): max |H| at
    # the last configuration checked, at the last one accepted, the largest accepted
    "iterations",
    "last_error",
    "step",
    "errors",
    # results of dynamics(): theta_ddot (m,), q_ddot (n,), Jdot theta_dot (n,), M_bar (m, m)
    "theta_ddot",
    "q_ddot",
    "jdtd",
    "M_bar",
    # scratch
    "drift",
    "bias",
    "rhs",
    "lam",
    "AAT",
    "chol",
    "acc",
    "alpha",
)

Plant = structure("Plant", PLANT_FIELDS, __name__)
"""The record of :data:`PLANT_FIELDS` (built by
:class:`pcontrol.simulation.plants.ReducedPlant`)."""


@jit
def new_plant(values):
    """A :class:`Plant` record from the tuple of its fields (compiled once, cached)."""
    return Plant(*values)


@jit
def start(pl, q0: np.ndarray, theta_dot: np.ndarray) -> None:
    """Start at an assembled q0 (nq,) with independent velocities theta_dot (m,)."""
    m = theta_dot.shape[0]
    qidx = pl.qidx_i
    for i in range(q0.shape[0]):
        pl.q[i] = q0[i]
    for j in range(m):
        pl.y[j] = q0[qidx[j]]
        pl.y[m + j] = theta_dot[j]
        pl.ys[j] = pl.y[j]
        pl.ys[m + j] = theta_dot[j]
    pl.stage = 0
    pl.ts = 0.0
    pl.iterations = 0
    pl.last_error = np.inf


@jit
def set_input(pl, theta: np.ndarray, theta_dot: np.ndarray) -> None:
    """Set the stage input (theta, theta_dot) (m,), (m,).

    The dependent coordinates are kept: a zero-order prediction from the last configuration.
    """
    m = theta.shape[0]
    for j in range(m):
        pl.ys[j] = theta[j]
        pl.ys[m + j] = theta_dot[j]
        pl.q[pl.qidx_i[j]] = theta[j]


@jit
def newton(pl, limit: float, placements_only: bool) -> int:
    """Check the closure at ``q`` (Pinocchio's kinematics there) and step if needed.

    Args:
        pl: The record.
        limit: Accept when max |H| <= limit [m or rad].
        placements_only: Pinocchio's data has the placements at q, not the joint
            Jacobians (``pin.forwardKinematics``): compute them here.

    Returns:
        ACCEPTED (J and v are set), MOVED (one Newton step taken: recompute the
        kinematics at q and call again) or FAILED (too many steps, A_d singular, or a
        step that did not reduce max |H|: q is put back to the best iterate).
    """
    kin = pl.kin
    if placements_only:
        world_jacobians(kin, pl.joint_kind, pl.joint_axis, pl.joint_of)
    frame_jacobians(kin)
    closure_jacobian(kin)
    residual = kin.residual
    err = 0.0
    for i in range(residual.shape[0]):
        err = max(err, abs(residual[i]))
    pl.errors[0] = err
    if err <= limit:
        if embedding(kin):
            return FAILED
        m = kin.J.shape[1]
        J, v = kin.J, pl.v
        for i in range(v.shape[0]):
            s = 0.0
            for j in range(m):
                s += J[i, j] * pl.ys[m + j]
            v[i] = s
        pl.errors[1] = err
        pl.errors[2] = max(pl.errors[2], err)
        pl.iterations = 0
        pl.last_error = np.inf
        return ACCEPTED
    if pl.iterations >= MAX_NEWTON or (pl.iterations > 0 and not err < pl.last_error):
        if pl.iterations > 0 and not err < pl.last_error:
            idx_d = kin.idx_d
            for i in range(idx_d.shape[0]):  # undo the step that did not help
                pl.q[idx_d[i]] += pl.step[i]
            pl.errors[0] = pl.last_error
        pl.iterations = 0
        pl.last_error = np.inf
        return FAILED
    # Newton on the dependent coordinates: A_d dq_d = -H (LU of A_d in kin.lu)
    if factor_dependent(kin):
        return FAILED
    step = pl.step
    for i in range(residual.shape[0]):
        step[i] = residual[i]
    lu_solve(kin.lu, kin.piv, step)
    idx_d = kin.idx_d
    for i in range(idx_d.shape[0]):
        pl.q[idx_d[i]] -= step[i]  # nq = nv: the configuration is additive
    pl.iterations += 1
    pl.last_error = err
    return MOVED


@jit
def dynamics(pl, tau_a: np.ndarray) -> None:
    """theta_ddot, q_ddot and M_bar at the accepted state for actuator torques tau_a.

    After ``pin.rnea(q, v, 0)`` (C v + N in ``tau0``; velocity-product accelerations
    a - g in ``G0``: the gravity term is common to every frame and cancels in Adot v).
    """
    kin = pl.kin
    J, M0, V0, G0, oMi = kin.J, pl.M0, pl.V0, pl.G0, kin.oMi
    n, m = J.shape
    k = kin.A.shape[0]
    acc, alpha = pl.acc, pl.alpha
    # classical accelerations of the closure frames (world axes, minus g)
    for f in range(kin.frame_t.shape[0]):
        jnt = kin.frame_joint[f]
        t0, t1, t2 = kin.frame_t[f, 0], kin.frame_t[f, 1], kin.frame_t[f, 2]
        vx, vy, vz, wx, wy, wz = (
            V0[jnt, 0],
            V0[jnt, 1],
            V0[jnt, 2],
            V0[jnt, 3],
            V0[jnt, 4],
            V0[jnt, 5],
        )
        ax, ay, az, bx, by, bz = (
            G0[jnt, 0],
            G0[jnt, 1],
            G0[jnt, 2],
            G0[jnt, 3],
            G0[jnt, 4],
            G0[jnt, 5],
        )
        # v_p = v + w x t; a_p = a + alpha x t + w x v_p (local axes)
        px = vx + wy * t2 - wz * t1
        py = vy + wz * t0 - wx * t2
        pz = vz + wx * t1 - wy * t0
        lx = ax + by * t2 - bz * t1 + wy * pz - wz * py
        ly = ay + bz * t0 - bx * t2 + wz * px - wx * pz
        lz = az + bx * t1 - by * t0 + wx * py - wy * px
        g = oMi[jnt]  # R[a, b] = g[a + 3 b]
        for a in range(3):
            acc[f, a] = g[a] * lx + g[a + 3] * ly + g[a + 6] * lz
            alpha[f, a] = g[a] * bx + g[a + 3] * by + g[a + 6] * bz
    rows, drift = kin.rows, pl.drift
    for i in range(k):
        f2, f1, axis = rows[i, 0], rows[i, 1], rows[i, 2]
        if axis < 3:
            drift[i] = acc[f2, axis] - acc[f1, axis]
        else:
            drift[i] = alpha[f2, axis - 3] - alpha[f1, axis - 3]
    # Jdot theta_dot: 0 on the independent rows, -A_d^-1 (Adot v) on the dependent ones
    lu_solve(kin.lu, kin.piv, drift)
    jdtd, idx_i, idx_d = pl.jdtd, kin.idx_i, kin.idx_d
    for i in range(idx_i.shape[0]):
        jdtd[idx_i[i]] = 0.0
    for i in range(k):
        jdtd[idx_d[i]] = -drift[i]
    # bias = C v + N + M Jdot theta_dot; rhs = J^T (S tau - bias); M_bar = J^T M J
    bias, rhs, Mb = pl.bias, pl.rhs, pl.M_bar
    for i in range(n):
        s = pl.tau0[i]
        for c in range(n):
            s += M0[min(i, c), max(i, c)] * jdtd[c]
        bias[i] = -s
    for a in range(pl.idx_a.shape[0]):
        bias[pl.idx_a[a]] += tau_a[a]
    for i in range(n):
        bias[i] += pl.tau_ext[i]
    for j in range(m):
        s = 0.0
        for i in range(n):
            s += J[i, j] * bias[i]
        rhs[j] = s
    MJ = pl.q_ddot  # scratch column
    for j in range(m):
        for i in range(n):
            s = 0.0
            for c in range(n):
                s += M0[min(i, c), max(i, c)] * J[c, j]
            MJ[i] = s
        for col in range(j, m):
            s = 0.0
            for i in range(n):
                s += J[i, col] * MJ[i]
            Mb[col, j] = s
            Mb[j, col] = s
    chol = pl.chol
    for i in range(m):
        for j in range(m):
            chol[i, j] = Mb[i, j]
    cholesky(chol)
    cholesky_solve(chol, rhs)
    theta_ddot, q_ddot = pl.theta_ddot, pl.q_ddot
    for j in range(m):
        theta_ddot[j] = rhs[j]
    for i in range(n):
        s = jdtd[i]
        for j in range(m):
            s += J[i, j] * theta_ddot[j]
        q_ddot[i] = s


@jit
def multipliers(pl, tau_a: np.ndarray, lam: np.ndarray) -> None:
    """lambda (k,) = (A A^T)^-1 A (M q_ddot + C v + N - S tau_a), after :func:`dynamics`."""
    kin = pl.kin
    A, M0 = kin.A, pl.M0
    k, n = A.shape
    f = pl.bias  # scratch: the generalised constraint force A^T lambda
    for i in range(n):
        s = pl.tau0[i]
        for c in range(n):
            s += M0[min(i, c), max(i, c)] * pl.q_ddot[c]
        f[i] = s
    for a in range(pl.idx_a.shape[0]):
        f[pl.idx_a[a]] -= tau_a[a]
    for i in range(n):
        f[i] -= pl.tau_ext[i]
    AAT = pl.AAT
    for i in range(k):
        s = 0.0
        for c in range(n):
            s += A[i, c] * f[c]
        lam[i] = s
        for j in range(i + 1):
            t = 0.0
            for c in range(n):
                t += A[i, c] * A[j, c]
            AAT[i, j] = t
            AAT[j, i] = t
    cholesky(AAT)
    cholesky_solve(AAT, lam)


@jit
def stage(pl, tau_a: np.ndarray) -> bool:
    """:func:`dynamics` for tau_a, then :func:`stage_done`: one RK4 stage's kernel work."""
    dynamics(pl, tau_a)
    return stage_done(pl)


@jit
def predicted_newton(pl) -> int:
    """:func:`newton` at the predicted q, with no Pinocchio call.

    Its placements and joint Jacobians are computed here
    (:func:`~pcontrol.kernels.kinematics.forward_kinematics`).
    """
    forward_kinematics(
        pl.kin, pl.q, pl.parents, pl.placement_R, pl.placement_t, pl.joint_kind, pl.joint_axis
    )
    return newton(pl, pl.tol, True)


@jit
def stage_and_predict(pl, tau_a: np.ndarray) -> int:
    """:func:`stage`, then :func:`predicted_newton` for the next stage: its code."""
    dynamics(pl, tau_a)
    stage_done(pl)
    return predicted_newton(pl)


@jit
def first_stage_and_predict(pl) -> int:
    """:func:`stage_done` (the dynamics already computed), then :func:`predicted_newton`."""
    stage_done(pl)
    return predicted_newton(pl)


@jit
def stage_done(pl) -> bool:
    """Store this stage's derivative and prepare the next stage (input, predicted q).

    Stage 0 is the start of a step: its state becomes the base of the predictions.
    After stage 3 the step is combined, y <- y + h/6 (k0 + 2 k1 + 2 k2 + k3), and the
    next input is the new y (stage 0 of the next step).

    Returns:
        True when a step was completed.
    """
    kin = pl.kin
    J = kin.J
    n, m = J.shape
    s = pl.stage
    k, y, ys = pl.k, pl.y, pl.ys
    for j in range(m):
        k[s, j] = ys[m + j]
        k[s, m + j] = pl.theta_ddot[j]
    if s == 0:
        for i in range(pl.q.shape[0]):
            pl.q_b[i] = pl.q[i]
        for i in range(n):
            pl.jdtd_b[i] = pl.jdtd[i]
            for j in range(m):
                pl.J_b[i, j] = J[i, j]
        for j in range(m):
            pl.theta_b[j] = ys[j]
    h = pl.h
    done = s == 3
    if done:
        for j in range(2 * m):
            y[j] += h / 6.0 * (k[0, j] + 2.0 * k[1, j] + 2.0 * k[2, j] + k[3, j])
            ys[j] = y[j]
        pl.stage = 0
        pl.ts = h
    else:
        c = h if s == 2 else 0.5 * h
        for j in range(2 * m):
            ys[j] = y[j] + c * k[s, j]
        pl.stage = s + 1
        pl.ts = c
    # second-order prediction from the base: q_b + J_b dtheta + t^2/2 (Jdot theta_dot)_b
    t2 = 0.5 * pl.ts * pl.ts
    for i in range(pl.q.shape[0]):
        s_ = pl.q_b[i] + t2 * pl.jdtd_b[i]
        for j in range(m):
            s_ += pl.J_b[i, j] * (ys[j] - pl.theta_b[j])
        pl.q[i] = s_
    for j in range(m):
        pl.q[pl.qidx_i[j]] = ys[j]
    return done


@jit
def reduced_inertia(kin, M0: np.ndarray, out: np.ndarray) -> None:
    """M_bar = J^T M J (m, m) at the configuration of Pinocchio's data.

    After ``pin.crba`` in the WORLD convention (M and the joint Jacobians there).
    """
    frame_jacobians(kin)
    closure_jacobian(kin)
    embedding(kin)
    J = kin.J
    n, m = J.shape
    MJ = np.empty(n)
    for j in range(m):
        for i in range(n):
            s = 0.0
            for c in range(n):
                s += M0[min(i, c), max(i, c)] * J[c, j]
            MJ[i] = s
        for col in range(j, m):
            s = 0.0
            for i in range(n):
                s += J[i, col] * MJ[i]
            out[col, j] = s
            out[j, col] = s
