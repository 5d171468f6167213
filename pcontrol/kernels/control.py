r"""The numeric glue of one control step, in two kernels around Pinocchio's regressor.

The compiled twin of ``HybridControllerBase.evaluate`` and the controllers' ``_motion``
(``docs/formulation.md``, sections 4-7), on the buffers of a :class:`Step` record:

* :func:`prepare` (after ``pin.computeJointJacobiansTimeVariation`` at the measured
  (q, v)): the closure kinematics (:func:`~pcontrol.kernels.kinematics.
  closure_kinematics`), :math:`J_a`, its QR (:math:`\tau_p`, :math:`N_a`) and condition
  numbers, the force filter :math:`\dot e_f = A_fe_f + P_c(\lambda - \lambda_d)`, and the
  motion law up to the regressor's arguments;
* :func:`finish` (after one or two ``pin.computeJointTorqueRegressor``): the reduced
  regressor :math:`\bar Y`, u, the adaptation :math:`\dot{\hat p}`, the closed-form
  redistribution (or the arrays of the in-place QP) and the next internal state.

The Slotine-Li regressor :math:`Y(q, v, w, a)p = M a + C(q, v)w + N` takes two calls of
Pinocchio's :math:`Y(q, x, a)p = Ma + C(q, x)x + N`: with :math:`c(x, y) = C(q, x)y`
symmetric (Christoffel form),

.. math::

    Y(q, v, w, a) = 2\,Y\!\left(q, \tfrac{v + w}{2\sqrt2}, \tfrac a2\right)
    - Y\!\left(q, \tfrac{v - w}{2}, 0\right),

since :math:`2c(\tfrac{v+w}{2\sqrt2}) - c(\tfrac{v-w}2) = c(v, w)` and the gravity
terms enter with 2 - 1 = 1. With w = v (computed torque) one call, Y(q, v, a).

The record and its codes are in :mod:`pcontrol.kernels.step`, the force law's parts in
:mod:`pcontrol.kernels.force`.

Imports: numpy, :mod:`pcontrol.kernels` (linalg, structured, kinematics, distribution, force,
step).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .distribution import (
    INFEASIBLE,
    OK,
    SATURATED,
    exact_bounded,
    minimum_norm,
    optimal_gamma,
    particular,
    qp_arrays,
)
from .force import commandable, force_map, force_term
from .kinematics import closure_kinematics
from .linalg import EPS, condition_number, householder_qr
from .step import (
    ADAPTIVE,
    COMPUTED_TORQUE,
    EXACT_BOUNDED,
    LAYOUT,
    MIN_NORM,
    NEEDS_PYTHON,
    NEEDS_QP,
    NONFINITE,
    ONE_CALL,
    OTHER,
    OVERFLOW,
    QP_IN_PLACE,
    RANK_J_A,
    SINGULAR_A_D,
    STEP_FIELDS,
    Step,
    accept_qp,
    clip_box,
    new_step,
    write_outputs,
    write_torques,
)
from .structured import structured_condition

__all__ = [  # the step's kernels, and (from .step) its record and codes
    "ADAPTIVE",
    "COMPUTED_TORQUE",
    "EXACT_BOUNDED",
    "INFEASIBLE",
    "LAYOUT",
    "MIN_NORM",
    "NEEDS_PYTHON",
    "NEEDS_QP",
    "NONFINITE",
    "OK",
    "ONE_CALL",
    "OTHER",
    "OVERFLOW",
    "QP_IN_PLACE",
    "RANK_J_A",
    "SATURATED",
    "SINGULAR_A_D",
    "STEP_FIELDS",
    "Step",
    "accept_qp",
    "clip_box",
    "finish",
    "new_step",
    "prepare",
    "write_torques",
]


LARGEST = 1e150  # pcontrol.validation.LARGEST: inputs and results beyond it are refused


@jit
def _usable(x: np.ndarray) -> bool:
    """Every entry finite and at most LARGEST in magnitude (NaN fails the comparison)."""
    for i in range(x.shape[0]):  # noqa: SIM110 - a plain loop compiles to the tightest code
        if not abs(x[i]) <= LARGEST:
            return False
    return True


@jit(inline=True)
def _contiguous(x: np.ndarray, size: int) -> bool:
    """Size ``size`` and unit stride (the compiled code indexes as if contiguous)."""
    return x.shape[0] == size and (size <= 1 or x.strides[0] == 8)


@jit
def _matvec(M: np.ndarray, x: np.ndarray, out: np.ndarray, sign: float) -> None:
    """out += sign * M x."""
    for i in range(M.shape[0]):
        s = 0.0
        for j in range(M.shape[1]):
            s += M[i, j] * x[j]
        out[i] += sign * s


@jit
def prepare(
    st,
    t: float,
    q: np.ndarray,
    v: np.ndarray,
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    x: np.ndarray,
    force: np.ndarray,
    lam_d: np.ndarray,
) -> int:
    """The step up to the regressor (see the module docstring).

    Args:
        st: The record.
        t: The time [s] (the sinusoid's argument).
        q: The configuration (nq,).
        v: The velocities (n,).
        position: The reference position (m,), or (0,) when the record evaluates its
            sinusoid (the sample then goes to the record's ``position``, ``velocity``,
            ``acceleration``).
        velocity: The reference velocity (m,) (or (0,)).
        acceleration: The reference acceleration (m,) (or (0,)).
        x: The internal state [p_hat; e_f] (n_p + k,).
        force: The measured closure forces (k,), or (0,): none.
        lam_d: The desired closure forces (k,).

    Returns:
        0, or flags: LAYOUT + index of an input of the wrong size or layout, NONFINITE +
        index of one not finite or beyond LARGEST (q, v, position, velocity,
        acceleration, force), SINGULAR_A_D, RANK_J_A, ONE_CALL. ``cond`` holds cond(A_d),
        cond(J_a), max |H(q)|, max |A v| and max |v|.
    """
    kin = st.kin
    m = kin.J.shape[1]
    k = kin.A.shape[0]
    if st.sinusoid:
        offset, amplitude, frequency, phase = (
            st.sin_offset, st.sin_amplitude, st.sin_frequency, st.sin_phase
        )  # fmt: skip
        position, velocity, acceleration = st.position, st.velocity, st.acceleration
        for j in range(m):  # pcontrol.Sinusoid.__call__
            w = frequency[j]
            arg = w * t + phase[j]
            sn, cs = math.sin(arg), math.cos(arg)
            position[j] = offset[j] + amplitude[j] * sn
            velocity[j] = amplitude[j] * w * cs
            acceleration[j] = -amplitude[j] * w * w * sn
    if not _contiguous(q, q.shape[0]):
        return LAYOUT
    if not _contiguous(v, v.shape[0]):
        return LAYOUT + 1
    if not _contiguous(position, m):
        return LAYOUT + 2
    if not _contiguous(velocity, m):
        return LAYOUT + 3
    if not _contiguous(acceleration, m):
        return LAYOUT + 4
    if not (_contiguous(force, k) or force.shape[0] == 0):
        return LAYOUT + 5
    if not _usable(q):
        return NONFINITE
    if not _usable(v):
        return NONFINITE + 1
    if not _usable(position):
        return NONFINITE + 2
    if not _usable(velocity):
        return NONFINITE + 3
    if not _usable(acceleration):
        return NONFINITE + 4
    if not _usable(force):
        return NONFINITE + 5
    if closure_kinematics(kin, v):
        return SINGULAR_A_D
    J, J_dot, idx_i, idx_a = kin.J, kin.J_dot, kin.idx_i, st.idx_a
    n = J.shape[0]
    # the measurement against the loops: max |H(q)|, max |A v|, max |v| (closure policy)
    worst_h = 0.0
    worst_av = 0.0
    speed = 0.0
    for i in range(k):
        worst_h = max(worst_h, abs(kin.residual[i]))
        s = 0.0
        for c in range(n):
            s += kin.A[i, c] * v[c]
        worst_av = max(worst_av, abs(s))
    for c in range(n):
        speed = max(speed, abs(v[c]))
    st.cond[2] = worst_h
    st.cond[3] = worst_av
    st.cond[4] = speed
    n_a = idx_a.shape[0]
    r = n_a - m
    theta, theta_dot, J_a = st.theta, st.theta_dot, st.J_a
    for j in range(m):
        theta[j] = q[st.qidx_i[j]]
        theta_dot[j] = v[idx_i[j]]
    for a in range(n_a):
        for j in range(m):
            J_a[a, j] = J[idx_a[a], j]
    # J_a = Q [R; 0]: tau_p, N_a (oriented for r = 1); its singular values (rank, cond)
    orientation = householder_qr(J_a, st.qr_work, st.taus, st.Q, st.R)
    sign = -1.0 if (r == 1 and orientation < 0.0) else 1.0
    for a in range(n_a):
        for j in range(r):
            st.N[a, j] = sign * st.Q[a, m + j]
    flags = 0
    cond_a = condition_number(J_a, st.svd_work_a, st.sv_a)
    if not st.sv_a[m - 1] > st.sv_a[0] * max(n_a, m) * EPS:
        flags |= RANK_J_A
    st.cond[1] = cond_a
    if st.conditioning:
        cond_d = -1.0
        if st.d_structured:  # exact, O(k): pcontrol.kernels.structured
            cond_d = structured_condition(
                kin.A, st.d_rows, st.d_cols, st.d_starts, st.d_border, st.d_dw, st.d_iw
            )
        if cond_d < 0.0:  # dense (or LAPACK failed on the structured one)
            A_d = st.A_d
            for i in range(k):
                for j in range(k):
                    A_d[i, j] = kin.A[i, kin.idx_d[j]]
            cond_d = condition_number(A_d, st.svd_work_d, st.sv_d)
        st.cond[0] = cond_d
    # the force filter
    n_p = x.shape[0] - k
    e_f = x[n_p:]
    has_force = force.shape[0] == k
    if st.rho > 0.0:  # (A A^T)^-1 A S, for the force term
        force_map(st)
    if has_force:
        commandable(st, force, lam_d, e_f)
    else:
        e_f_dot = st.e_f_dot
        for i in range(k):
            e_f_dot[i] = 0.0
    # the motion law, up to the regressor's arguments
    e_m, e_m_dot, v_r, a_r = st.e_m, st.e_m_dot, st.v_r, st.a_r
    for j in range(m):
        e_m[j] = theta[j] - position[j]
        e_m_dot[j] = theta_dot[j] - velocity[j]
        a_r[j] = acceleration[j]
    if st.law == ADAPTIVE:
        for j in range(m):
            v_r[j] = velocity[j]
        _matvec(st.gain1, e_m, v_r, -1.0)
        _matvec(st.Lambda2, e_f, v_r, 1.0)
        _matvec(st.gain1, e_m_dot, a_r, -1.0)
        _matvec(st.Lambda2, st.e_f_dot, a_r, 1.0)
        for j in range(m):
            st.r[j] = theta_dot[j] - v_r[j]
    else:
        for j in range(m):
            v_r[j] = theta_dot[j]
        _matvec(st.gain1, e_m_dot, a_r, -1.0)
        _matvec(st.gain2, e_m, a_r, -1.0)
    # w = J v_r, acc = J a_r + Jdot v_r, qdd_ref = J a_r + Jdot theta_dot
    w, acc, qdd_ref = st.w, st.acc, st.qdd_ref
    gap = 0.0
    vmax = 1.0
    for i in range(n):
        s = 0.0
        t = 0.0
        dv = 0.0
        dt = 0.0
        for j in range(m):
            s += J[i, j] * v_r[j]
            t += J[i, j] * a_r[j]
            dv += J_dot[i, j] * v_r[j]
            dt += J_dot[i, j] * theta_dot[j]
        w[i] = s
        acc[i] = t + dv
        qdd_ref[i] = t + dt
        gap = max(gap, abs(s - v[i]))
        vmax = max(vmax, abs(v[i]))
    # one regressor call when w = v (computed torque on a tangent velocity), else two
    st.one_call = st.law == COMPUTED_TORQUE and gap <= 1e-13 * vmax
    if st.one_call:
        flags |= ONE_CALL
    inv = 1.0 / (2.0 * math.sqrt(2.0))
    for i in range(n):
        st.x1[i] = (v[i] + w[i]) * inv
        st.x2[i] = 0.5 * (v[i] - w[i])
        st.a_half[i] = 0.5 * acc[i]
    return flags


@jit
def finish(
    st,
    Y1: np.ndarray,
    Y2: np.ndarray,
    Y3: np.ndarray,
    x: np.ndarray,
    lam_d: np.ndarray,
    x_next: np.ndarray,
    out: np.ndarray,
) -> int:
    """The step after the regressor: u, the adaptation, the redistribution, x_next.

    Args:
        st: The record, after :func:`prepare`.
        Y1: The first regressor call (n, n_body): Y(q, x1, a/2), or Y(q, v, a) alone
            (``one_call``).
        Y2: The second, Y(q, x2, 0) (unused with ``one_call``).
        Y3: Y(q, v, qdd_ref) for the force term (when rho > 0).
        x: The internal state [p_hat; e_f].
        lam_d: The desired closure forces lambda_d (k,) (used when rho > 0).
        x_next: Output: x + T x_dot, before the projection.
        out: Output: [tau_a, u, gamma, e_m, r, e_f, p_hat] and with the sinusoid
            [position, velocity, acceleration] (tau_a and gamma when the status is OK or
            SATURATED; see :func:`write_torques`).

    Returns:
        A distribution status (OK, SATURATED, INFEASIBLE: the fallback is needed),
        NEEDS_QP (the QP arrays are ready), NEEDS_PYTHON (another distributor) or OVERFLOW
        (u or the next internal state not finite, or beyond LARGEST: nothing written).
    """
    kin = st.kin
    J = kin.J
    n, m = J.shape
    k = kin.A.shape[0]
    n_body = st.n_body
    n_p = x.shape[0] - k
    Y_bar, acc, u, r = st.Y_bar, st.acc, st.u, st.r
    # Y_bar = J^T [Y_body, diag(acc)], Y_body = Y1 (one call) or 2 Y1 - Y2
    for j in range(m):
        for c in range(n_body):
            Y_bar[j, c] = 0.0
        for i in range(n):
            Y_bar[j, n_body + i] = J[i, j] * acc[i]
    # a body's 10 columns of Y are nonzero in the rows of the joints that support it
    one_call = st.one_call
    body_rows, body_count = st.body_rows, st.body_count
    for b in range(body_count.shape[0]):
        c0 = 10 * b
        for t in range(body_count[b]):
            i = body_rows[b, t]
            for j in range(m):
                Jij = J[i, j]
                if Jij == 0.0:
                    continue
                if one_call:
                    for c in range(c0, c0 + 10):
                        Y_bar[j, c] += Jij * Y1[i, c]
                else:
                    for c in range(c0, c0 + 10):
                        Y_bar[j, c] += Jij * (2.0 * Y1[i, c] - Y2[i, c])
    for j in range(m):
        s = 0.0
        for c in range(n_p):
            s += Y_bar[j, c] * x[c]
        u[j] = s
    p_dot = st.p_dot
    for c in range(n_p):
        p_dot[c] = 0.0
    if st.law == ADAPTIVE:
        _matvec(st.gain2, r, u, -1.0)
        if st.adapting:
            for c in range(n_p):
                s = 0.0
                for j in range(m):
                    s += Y_bar[j, c] * r[j]
                p_dot[c] = s
            if st.gamma_full.shape[0] == 0:
                for c in range(n_p):
                    p_dot[c] *= -st.gamma_diag[c]
            else:
                g = p_dot.copy()
                for c in range(n_p):
                    s = 0.0
                    for d in range(n_p):
                        s += st.gamma_full[c, d] * g[d]
                    p_dot[c] = -s
    for c in range(n_p):
        x_next[c] = x[c] + st.period * p_dot[c]
    for i in range(k):
        x_next[n_p + i] = x[n_p + i] + st.period * st.e_f_dot[i]
    if not (_usable(u) and _usable(x_next)):
        return OVERFLOW  # the law overflows at this measurement: no torques, no update
    # the redistribution: H, c (with the force term), tau_p, gamma*
    J_a, N, H, c = st.J_a, st.N, st.H, st.c
    n_a, r_ = N.shape
    scale = particular(st.Q, st.R, u, st.y, st.tau_p)
    st.scale[0] = scale
    for a in range(n_a):
        c[a] = 0.0
        for b in range(n_a):
            H[a, b] = st.W[a, b]
    if st.rho > 0.0:
        force_term(st, Y3, x, lam_d)
    if r_ and not st.plain:
        optimal_gamma(N, H, c, st.tau_p, st.Hr, st.gamma_opt, st.work_a)
    else:
        gamma_opt = st.gamma_opt
        for i in range(r_):
            gamma_opt[i] = 0.0
    if st.method == MIN_NORM:
        status = minimum_norm(
            st.tau_p, N, st.gamma_opt, st.plain, st.lower, st.upper, scale, st.tau
        )
    elif st.method == EXACT_BOUNDED and r_ <= 1:
        status = exact_bounded(
            st.tau_p, N, st.gamma_opt, st.has_limits, st.lower, st.upper, scale, st.tau
        )
    elif st.method == QP_IN_PLACE:
        qp_arrays(
            H, c, J_a, u, st.lower, st.upper, st.p_rows, st.p_cols,
            st.P_x, st.A_x, st.q_qp, st.l_qp, st.u_qp,
        )  # fmt: skip
        write_outputs(st, x, out)
        return NEEDS_QP
    else:
        write_outputs(st, x, out)
        return NEEDS_PYTHON
    write_outputs(st, x, out)
    if status == INFEASIBLE:
        return INFEASIBLE
    write_torques(st, st.tau, out)
    return status
