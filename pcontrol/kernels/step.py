r"""The record of one control step's buffers, its codes, and what is read out of it.

:class:`Step` holds everything the fused step works on (:data:`STEP_FIELDS`: the
closure kinematics, the law's gains, every intermediate and output buffer), owned by one
:class:`pcontrol.control.fused.FusedStep`. :func:`write_torques` and :func:`accept_qp` put
torques found elsewhere (a fallback, the QP) into the step's output vector.

Imports: numpy, :mod:`pcontrol.kernels` (_jit, distribution).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit, structure
from .distribution import check_solution, clip_into, motion_residual

__all__ = [
    "ADAPTIVE",
    "COMPUTED_TORQUE",
    "EXACT_BOUNDED",
    "LAYOUT",
    "MIN_NORM",
    "NEEDS_PYTHON",
    "NEEDS_QP",
    "NONFINITE",
    "ONE_CALL",
    "OTHER",
    "OVERFLOW",
    "QP_IN_PLACE",
    "RANK_J_A",
    "SINGULAR_A_D",
    "STEP_FIELDS",
    "Step",
    "accept_qp",
    "clip_box",
    "new_step",
    "write_outputs",
    "write_torques",
]

ADAPTIVE = 0
COMPUTED_TORQUE = 1
MIN_NORM = 0
EXACT_BOUNDED = 1
QP_IN_PLACE = 2
OTHER = 3  # a distributor called from Python with a DistributionProblem
# prepare's flags
NONFINITE = 1  # + the index of the input: q, v, position, velocity, acceleration, force
LAYOUT = 8  # an input of the wrong size, or not contiguous
SINGULAR_A_D = 16
RANK_J_A = 32
ONE_CALL = 64  # one regressor call suffices (w = v)
# finish's results beyond the distribution statuses
NEEDS_QP = 10
NEEDS_PYTHON = 11
OVERFLOW = 12  # the law's u or next internal state is not finite (or beyond 1e150)

STEP_FIELDS = (
    "kin",
    # the reference when it is a pcontrol.Sinusoid: offset, amplitude, frequency, phase
    # (m,) each (sinusoid False: the caller passes the sample); its sample (m,) x 3
    "sinusoid",
    "sin_offset",
    "sin_amplitude",
    "sin_frequency",
    "sin_phase",
    "position",
    "velocity",
    "acceleration",
    # the robot and the law (constant)
    "qidx_i",
    "idx_a",
    "law",
    "gain1",  # adaptive: Lambda1 (m, m); computed torque: K_v
    "gain2",  # adaptive: K_d (m, m); computed torque: K_p
    "Lambda2",  # (m, k)
    "adapting",
    "gamma_diag",  # (n_p,) Gamma^-1 when diagonal
    "gamma_full",  # (n_p, n_p) otherwise ((0, 0) when diagonal)
    "A_f",
    "K_f",
    "n_body",  # 10 x bodies: the armature columns follow
    "body_rows",  # (bodies, depth) int: the velocities of the joints supporting each body
    "body_count",  # (bodies,) int: their count (the regressor's nonzero rows)
    "period",
    "lower",
    "upper",
    "has_limits",
    "W",  # (n_a, n_a)
    "plain",  # W = I and no force term: gamma* = 0
    "rho",  # force weight
    "method",  # MIN_NORM, EXACT_BOUNDED, QP_IN_PLACE, OTHER
    "conditioning",  # compute cond(A_d), cond(J_a)
    "p_rows",
    "p_cols",
    # per step
    "theta",
    "theta_dot",
    "e_m",
    "e_m_dot",
    "v_r",
    "a_r",
    "r",
    "w",
    "acc",
    "x1",
    "x2",
    "a_half",
    "qdd_ref",
    "one_call",
    "e_f_dot",
    "lam_err",
    "J_a",
    "qr_work",
    "taus",
    "Q",
    "R",
    "N",
    "sv_a",
    "svd_work_a",
    "A_d",
    "sv_d",
    "svd_work_d",
    # A_d's block structure (pcontrol.kernels.structured), when it has one: its rows, its
    # columns as columns of A, the blocks' starts, the border column of A (-1: none)
    "d_structured",
    "d_rows",
    "d_cols",
    "d_starts",
    "d_border",
    "d_dw",
    "d_iw",
    "cond",  # (5,) cond(A_d), cond(J_a), max |H(q)|, max |A v|, max |v|
    "AAT",
    "La",  # (AA^T)^-1 A_a (k, n_a)
    "idx_ps",  # the passive velocities (n - n_a,), the sparsest columns of A first
    "A_ps",  # A's passive columns (k, n - n_a), then their QR (R and the reflectors)
    "p_taus",  # (n - n_a,) the reflectors' tau
    "p_piv",  # (n - n_a,) int: their pivot rows (-1: none)
    "p_used",  # (k,) int: rows taken as pivots
    "p_sup",  # (n - n_a, k) int: each reflector's rows, its pivot first
    "p_count",  # (n - n_a,) int: their count
    "proj",  # scratch (k,)
    "row_cols",  # scratch (n,): the nonzero columns of a row of A
    "Ah",  # (k,)
    "Y_bar",
    "u",
    "p_dot",
    "y",
    "tau_p",
    "scale",  # (1,)
    "H",
    "c",
    "Hr",
    "gamma_opt",
    "work_a",
    "tau",
    "gamma",
    "residual",  # (1,) max |J_a^T tau - u|
    "P_x",
    "A_x",
    "q_qp",
    "l_qp",
    "u_qp",
)

Step = structure("Step", STEP_FIELDS, __name__)
"""The record of :data:`STEP_FIELDS` (built by :class:`pcontrol.control.fused.FusedStep`)."""


@jit
def new_step(values):
    """A :class:`Step` record from the tuple of its fields (compiled once, cached)."""
    return Step(*values)


@jit
def write_outputs(st, x: np.ndarray, out: np.ndarray) -> None:
    """u, e_m, r, e_f, p_hat into out (after tau_a and gamma)."""
    m = st.u.shape[0]
    n_a, r = st.N.shape
    k = st.e_f_dot.shape[0]
    n_p = x.shape[0] - k
    at = n_a
    for j in range(m):
        out[at + j] = st.u[j]
    at += m + r
    for j in range(m):
        out[at + j] = st.e_m[j]
    at += m
    if st.law == ADAPTIVE:
        for j in range(m):
            out[at + j] = st.r[j]
        at += m
    for i in range(k):
        out[at + i] = x[n_p + i]
    at += k
    for c in range(n_p):
        out[at + c] = x[c]
    if st.sinusoid:
        at += n_p
        for j in range(m):
            out[at + j] = st.position[j]
            out[at + m + j] = st.velocity[j]
            out[at + 2 * m + j] = st.acceleration[j]


@jit
def write_torques(st, tau: np.ndarray, out: np.ndarray) -> None:
    """tau_a (n_a,) and gamma = N_a^T tau_a into out; max |J_a^T tau_a - u| into residual."""
    n_a, r = st.N.shape
    m = st.u.shape[0]
    st.residual[0] = motion_residual(st.J_a, st.u, st.N, tau, st.gamma)
    for a in range(n_a):
        out[a] = tau[a]
    for i in range(r):
        out[n_a + m + i] = st.gamma[i]


@jit
def accept_qp(st, x: np.ndarray, tolerance: float, out: np.ndarray) -> bool:
    """A QP solution x checked (as ``QuadraticProgram._checked``) and written into out."""
    if x.shape[0] != st.tau.shape[0]:
        return False
    if not check_solution(x, st.J_a, st.u, st.lower, st.upper, tolerance * st.scale[0], st.tau):
        return False
    write_torques(st, st.tau, out)
    return True


@jit
def clip_box(x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """Clip x into [lower, upper] in place (the parameter bounds' projection)."""
    clip_into(x, lower, upper)
