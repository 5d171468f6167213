r"""The fused control step: the same law as ``HybridControllerBase.evaluate``, compiled.

A :class:`FusedStep` belongs to one controller and owns every buffer its step needs
(:class:`~pcontrol.kernels.control.Step` record). One step, top to bottom:

1. the public boundary: t is checked here, q, v, the force and the reference sample to be
   float arrays of the right shapes, and finite and at most 1e150 in magnitude in the
   first kernel (when they are not, the reference path's validation runs and raises its
   error); the kernel measures the closure errors of (q, v), which the controller's
   closure tolerance judges when they exceed its tolerance;
2. ``pin.computeJointJacobiansTimeVariation`` at (q, v), then
   :func:`~pcontrol.kernels.control.prepare`: kinematics, conditioning, force filter,
   the motion law up to the regressor;
3. the singularity policy (a warning or an error above the thresholds; ``damped`` hands
   the step to the reference path above ``warn``);
4. one or two ``pin.computeJointTorqueRegressor`` (and one more for the force term),
   then :func:`~pcontrol.kernels.control.finish`: u, the adaptation, the closed-form
   redistribution or the in-place QP's arrays, the next internal state (when u or the
   next state overflow, the step raises and changes nothing);
5. the QP (OSQP updated in place) or any other distributor, and the fallbacks, through the
   reference code of :mod:`pcontrol.distribution`;
6. the controller's :meth:`~HybridControllerBase.project` on the next internal state.

Its results equal the reference path's to rounding (``tests/control/test_fused.py``
checks 1e-12 on every bundled robot).

Imports: numpy, pinocchio, :mod:`pcontrol.errors`, :mod:`pcontrol.kernels`,
:mod:`pcontrol.model`, :mod:`pcontrol.distribution`, :mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING, Any, Literal, cast

import numpy as np
import pinocchio as pin

from ..distribution import (
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    InPlaceOSQP,
    MinimumNorm,
)
from ..distribution.fallback import infeasible
from ..distribution.problem import _check_rank
from ..errors import InvalidInputError, SingularConfigurationError
from ..kernels import compiled as kc_compiled
from ..kernels import control as kc
from ..kernels.structured import arrow_buffers, arrow_structure
from ..model import Conditioning, SingularityThresholds
from ..model.fused import FusedKinematics
from ..model.state import reduced_inertia
from ..trajectory import ReferenceSample, Sinusoid
from ..validation import LARGEST, as_scalar, as_vector
from .output import ControlOutput

if TYPE_CHECKING:
    from .adaptive import AdaptiveHybridController
    from .base import HybridControllerBase
    from .computed_torque import ComputedTorqueController

__all__ = ["FusedStep"]

_NDARRAY = np.ndarray
_F64 = np.dtype(np.float64)
_STATUSES = (
    DistributionStatus.OK,
    DistributionStatus.SATURATED,
    DistributionStatus.INFEASIBLE,
)


class FusedStep:
    """The compiled step of one controller (see the module docstring).

    Args:
        controller: The controller (an adaptive hybrid or computed-torque law).
        law: :data:`~pcontrol.kernels.control.ADAPTIVE` or ``COMPUTED_TORQUE``.
    """

    def __init__(self, controller: HybridControllerBase, law: int) -> None:
        cfg = controller.cfg
        robot = cfg.robot
        self.controller = controller
        self.robot = robot
        self.model = robot.model
        self.data = cfg.data
        self.kin = FusedKinematics(robot, self.data)
        n, k, m, n_a, r = robot.n, robot.k, robot.m, robot.n_a, robot.r
        n_p = controller._p0.size
        self.sizes = (n, k, m, n_a, r, n_p)
        distributor = cfg.distributor
        if type(distributor) is MinimumNorm:
            method = kc.MIN_NORM
        elif type(distributor) is ExactBounded and r <= 1:
            method = kc.EXACT_BOUNDED
        elif type(distributor) is InPlaceOSQP:
            method = kc.QP_IN_PLACE
        else:
            method = kc.OTHER
        self.method = method
        if law == kc.ADAPTIVE:
            adaptive = cast("AdaptiveHybridController", controller)
            gain1, gain2, lambda2 = adaptive.Lambda1, adaptive.K_d, adaptive.Lambda2
            gamma_inv = adaptive._gamma_inv
            adapting = adaptive.adapting
            n_r = m
        else:
            baseline = cast("ComputedTorqueController", controller)
            gain1, gain2, lambda2 = baseline.K_v, baseline.K_p, np.zeros((m, k))
            gamma_inv = np.zeros(n_p)
            adapting = False
            n_r = 0
        self.law = law
        gamma_diag = gamma_inv if gamma_inv.ndim == 1 else np.zeros(n_p)
        gamma_full = gamma_inv if gamma_inv.ndim == 2 else np.zeros((0, 0))
        lower, upper = robot.torque_lower, robot.torque_upper
        rho = cfg.force_law.rho
        plain = cfg.W is None and rho == 0.0
        # the passive velocities, sparsest columns of A first (the commandable forces)
        passive = np.setdiff1d(np.arange(n), np.asarray(robot.idx_a))
        nonzero = self._pattern().sum(axis=0)[passive]
        idx_ps = np.ascontiguousarray(passive[np.argsort(nonzero, kind="stable")], dtype=np.int64)
        n_ps = idx_ps.size
        rows, cols = np.triu_indices(n_a)
        order = np.lexsort((rows, cols))
        f = np.zeros
        self.cond = f(5)  # cond(A_d), cond(J_a), max |H(q)|, max |A v|, max |v|
        self.J_a, self.u, self.La, self.Ah = f((n_a, m)), f(m), f((k, n_a)), f(k)
        self.N, self.tau_p = f((n_a, r)), f(n_a)
        self.qdd_ref, self.acc, self.x1, self.x2, self.a_half = f(n), f(n), f(n), f(n), f(n)
        self.P_x, self.A_x = f(n_a * (n_a + 1) // 2), f(n_a * (m + 1))
        self.q_qp, self.l_qp, self.u_qp = f(n_a), f(m + n_a), f(m + n_a)
        self.residual = f(1)
        self.p_dot, self.e_f_dot = f(n_p), f(k)
        traj = cfg.trajectory
        sinusoid = type(traj) is Sinusoid
        self.sinusoid = sinusoid
        self.record = kc.new_step(
            (
                self.kin.record,
                sinusoid,
                *(
                    np.ascontiguousarray(getattr(traj, name), dtype=float) if sinusoid else f(m)
                    for name in ("offset", "amplitude", "frequency", "phase")
                ),
                f(m),  # position
                f(m),  # velocity
                f(m),  # acceleration
                np.asarray(robot.qidx_i, dtype=np.int64),
                np.asarray(robot.idx_a, dtype=np.int64),
                law,
                np.ascontiguousarray(gain1, dtype=float),
                np.ascontiguousarray(gain2, dtype=float),
                np.ascontiguousarray(lambda2, dtype=float),
                bool(adapting),
                np.ascontiguousarray(gamma_diag, dtype=float),
                np.ascontiguousarray(gamma_full, dtype=float),
                np.ascontiguousarray(cfg.A_f, dtype=float),
                np.ascontiguousarray(cfg.K_f, dtype=float),
                10 * (self.model.njoints - 1),
                *self._body_rows(),
                float(cfg.period),
                np.ascontiguousarray(lower, dtype=float),
                np.ascontiguousarray(upper, dtype=float),
                bool(np.isfinite(lower).any() or np.isfinite(upper).any()),
                np.eye(n_a) if cfg.W is None else np.ascontiguousarray(cfg.W, dtype=float),
                bool(plain),
                rho,
                method,
                controller.singularity_policy != "ignore",
                np.ascontiguousarray(rows[order], dtype=np.int64),
                np.ascontiguousarray(cols[order], dtype=np.int64),
                f(m),  # theta
                f(m),  # theta_dot
                f(m),  # e_m
                f(m),  # e_m_dot
                f(m),  # v_r
                f(m),  # a_r
                f(m),  # r
                f(n),  # w
                self.acc,
                self.x1,
                self.x2,
                self.a_half,
                self.qdd_ref,
                False,  # one_call
                self.e_f_dot,
                f(k),  # lam_err
                self.J_a,
                f((n_a, m)),  # qr_work
                f(m),  # taus
                f((n_a, n_a)),  # Q
                f((m, m)),  # R
                self.N,
                f(m),  # sv_a
                f((m, n_a)),  # svd_work_a
                f((k, k)),  # A_d
                f(k),  # sv_d
                f((k, k)),  # svd_work_d
                *self._dependent_structure(),
                self.cond,
                f((k, k)),  # AAT
                self.La,
                idx_ps,
                f((k, n_ps)),  # A_ps
                f(n_ps),  # p_taus
                np.zeros(n_ps, dtype=np.int64),  # p_piv
                np.zeros(k, dtype=np.int64),  # p_used
                np.zeros((n_ps, k), dtype=np.int64),  # p_sup
                np.zeros(n_ps, dtype=np.int64),  # p_count
                f(k),  # proj
                np.zeros(n, dtype=np.int64),  # row_cols
                self.Ah,
                f((m, n_p)),  # Y_bar
                self.u,
                self.p_dot,
                f(m),  # y
                self.tau_p,
                f(1),  # scale
                f((n_a, n_a)),  # H
                f(n_a),  # c
                f((r, r)),  # Hr
                f(r),  # gamma_opt
                f(n_a),  # work_a
                f(n_a),  # tau
                f(r),  # gamma
                self.residual,
                self.P_x,
                self.A_x,
                self.q_qp,
                self.l_qp,
                self.u_qp,
            )
        )
        self._zero_n = np.zeros(n)
        self._zero_k = np.zeros(k)
        self._no_force = np.zeros(0)
        self._q_shape, self._v_shape = (robot.nq,), (n,)
        self._x_size = controller._x.size
        self._force_term = rho > 0.0
        self._plain = plain
        # the output vector: tau_a, u, gamma, e_m, r, e_f, p_hat (, the reference sample)
        bounds = np.cumsum([0, n_a, m, r, m, n_r, k, n_p] + ([m, m, m] if sinusoid else []))
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(bounds)]
        self._size = int(bounds[-1])
        # the compiled entry points (no dispatch per call: the argument types are fixed)
        q0, x0 = np.zeros(robot.nq), controller._x
        Y = np.zeros((n, 10 * (self.model.njoints - 1)))
        self._prepare = kc_compiled(
            kc.prepare,
            self.record,
            0.0,
            q0,
            self._zero_n,
            self.u,
            self.u,
            self.u,
            x0,
            self._zero_k,
            self._zero_k,
        )
        self._finish = kc_compiled(
            kc.finish, self.record, Y, Y, Y, x0, self._zero_k, x0, np.zeros(self._size)
        )
        self._accept_qp = (
            kc_compiled(kc.accept_qp, self.record, self.u, 1.0, np.zeros(self._size))
            if method == kc.QP_IN_PLACE
            else kc.accept_qp
        )
        thresholds = cfg.thresholds
        self._warn = float(thresholds.warn)
        # the closure tolerance: the kernel's measures are compared here (cheap), the
        # controller decides when a state is off the loops
        self._closure_warn = float(controller.closure.warn)
        self._velocity_warn = float(controller.closure.velocity_warn)
        self._strict = SingularityThresholds(warn=thresholds.warn, error=thresholds.warn)

    def _body_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """Each body's supporting velocities (bodies, depth), their counts (bodies,).

        Body b's 10 columns of the joint torque regressor are zero outside these rows.
        """
        model = self.model
        rows = [
            [
                v
                for j in model.supports[b]
                if j > 0
                for v in range(model.idx_vs[j], model.idx_vs[j] + model.nvs[j])
            ]
            for b in range(1, model.njoints)
        ]
        depth = max((len(r) for r in rows), default=0)
        table = np.zeros((len(rows), depth), dtype=np.int64)
        for b, r in enumerate(rows):
            table[b, : len(r)] = r
        return table, np.array([len(r) for r in rows], dtype=np.int64)

    def _pattern(self) -> np.ndarray:
        """A's structural pattern (k, n) bool: each row has the columns of its two frames."""
        kin = self.kin
        frames = kin.rows[:, :2]
        return (kin.mask[frames[:, 0]] + kin.mask[frames[:, 1]]) > 0.0

    def _dependent_structure(self) -> tuple:
        """A_d's block structure for the record (d_structured ... d_iw), from A's pattern."""
        robot = self.robot
        k = robot.k
        pattern = self._pattern()
        idx_d = np.asarray(robot.idx_d, dtype=np.int64)
        found = arrow_structure(pattern[:, idx_d])
        dw, iw = arrow_buffers(k)
        if found is None:
            empty = np.zeros(0, dtype=np.int64)
            return False, empty, empty, np.zeros((1, 2), dtype=np.int64), -1, dw, iw
        border = int(idx_d[found.border]) if found.border >= 0 else -1
        return True, found.rows, idx_d[found.cols], found.starts, border, dw, iw

    # ------------------------------------------------------------------ the step
    def step(self, t: float, q: Any, v: Any, force: Any, x: np.ndarray | None = None) -> Any:
        """One step (``controller.step``); None when the reference path must take it.

        With ``x`` (the internal state, float64 (n_p + k,)): the law evaluated there
        without side effect, ``(ControlOutput, x_dot)`` (``controller.evaluate``).
        """
        ctrl = self.controller
        cfg = ctrl.cfg
        # the public boundary: float64 arrays here (Pinocchio's inputs of their shape),
        # sizes, layouts and finite values in the kernel; anything else is converted
        # (or rejected) by the reference path's validation
        if not (q.__class__ is _NDARRAY and q.dtype is _F64 and q.shape == self._q_shape):
            q = as_vector(q, self.robot.nq, "q", magnitude=LARGEST)
        if not (v.__class__ is _NDARRAY and v.dtype is _F64 and v.shape == self._v_shape):
            v = as_vector(v, self.robot.n, "v", magnitude=LARGEST)
        if force is None:
            force_arr = self._no_force
        elif force.__class__ is _NDARRAY and force.dtype is _F64:
            force_arr = force
        else:
            force_arr = as_vector(force, self.robot.k, "force", magnitude=LARGEST)
        if t.__class__ is not float or not -LARGEST <= t <= LARGEST:  # NaN too
            t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        if self.sinusoid:
            ref = None
            position = velocity = acceleration = self._no_force
        else:
            ref = cfg.trajectory(t)
            position, velocity, acceleration = ref[0], ref[1], ref[2]
            if not (
                position.__class__ is _NDARRAY
                and velocity.__class__ is _NDARRAY
                and acceleration.__class__ is _NDARRAY
                and position.dtype is _F64
                and velocity.dtype is _F64
                and acceleration.dtype is _F64
            ):
                ref = ctrl._reference(t)
                position, velocity, acceleration = ref
        return self._step(t, q, v, force_arr, ref, position, velocity, acceleration, x)

    def _step(self, t, q, v, force_arr, ref, position, velocity, acceleration, x_given=None):
        """The step after the first checks (see :meth:`step`)."""
        ctrl = self.controller
        cfg = ctrl.cfg
        desired = cfg.force_law.desired
        lam_d = self._zero_k if desired is None else cfg.force_law.desired_at(t, self.sizes[1])
        model, data, rec = self.model, self.data, self.record
        x = ctrl._x if x_given is None else x_given
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        flags = self._prepare(rec, t, q, v, position, velocity, acceleration, x, force_arr, lam_d)
        if flags & ~(kc.RANK_J_A | kc.ONE_CALL):
            return self._invalid(
                flags, t, q, v, force_arr, ref, (position, velocity, acceleration), x_given
            )
        cond = self.cond
        if not (cond[2] <= self._closure_warn and cond[3] <= self._velocity_warn):
            ctrl._check_closure(t, float(cond[2]), float(cond[3]), stacklevel=6)
        conditioning = self._policy()
        if conditioning is False:
            return None  # damped near a singularity: the reference path
        if flags & kc.RANK_J_A:
            _check_rank(np.linalg.svd(self.J_a, compute_uv=False), self.sizes[3], self.sizes[2])
        regressor = pin.computeJointTorqueRegressor
        if flags & kc.ONE_CALL:
            Y1 = Y2 = regressor(model, data, q, v, self.acc)
        else:
            Y1 = regressor(model, data, q, self.x1, self.a_half)
            Y2 = regressor(model, data, q, self.x2, self._zero_n)
        Y3 = Y1
        if self._force_term:
            Y3 = regressor(model, data, q, v, self.qdd_ref)
        x_next = np.empty(self._x_size)
        out = np.empty(self._size)
        status = self._finish(rec, Y1, Y2, Y3, x, lam_d, x_next, out)
        if status == kc.OVERFLOW:
            raise ctrl._overflow(q, v, force_arr if force_arr.size else None)
        if status <= kc.SATURATED:
            status_value, residual = _STATUSES[status], float(self.residual[0])
        else:
            status_value, residual = self._distribute(status, q, x, out)
        if x_given is None:
            ctrl._x = ctrl.project(x_next)
        s = self._slices
        if ref is None:
            ref = ReferenceSample(out[s[7]], out[s[8]], out[s[9]])
        elif type(ref) is not ReferenceSample:
            ref = ReferenceSample(*ref)
        output = ControlOutput(
            out[s[0]],
            out[s[1]],
            out[s[2]],
            status_value,
            residual,
            ref,
            out[s[3]],
            out[s[4]],
            out[s[5]],
            out[s[6]],
            conditioning,
        )
        if x_given is None:
            return output
        return output, np.concatenate([self.p_dot, self.e_f_dot])

    def _policy(self) -> Conditioning | Literal[False] | None:
        """The singularity policy on the computed condition numbers (False: damped step)."""
        policy = self.controller.singularity_policy
        if policy == "ignore":
            return None
        cd, ca = float(self.cond[0]), float(self.cond[1])
        warn = self._warn
        if not (cd <= warn and ca <= warn):  # above warn, or not finite
            if policy == "warn":
                thresholds = self.controller.cfg.thresholds
                thresholds.check("parametrisation", cd)
                thresholds.check("actuation", ca)
            elif policy == "raise":
                self._strict.check("parametrisation", cd)
                self._strict.check("actuation", ca)
            else:
                return False
        return Conditioning(cd, ca)

    def _invalid(self, flags: int, t: float, q, v, force, ref, sample, x_given) -> Any:
        """A singular A_d, or inputs the kernel refused.

        Raise what the reference path raises, or convert them (sizes are checked, other
        layouts copied) and step.
        """
        ctrl = self.controller
        robot = self.robot
        if flags & kc.SINGULAR_A_D:
            raise SingularConfigurationError(
                f"{robot.name}: A_d is exactly singular at this configuration: the "
                f"independent coordinates {robot.independent_joints} do not determine the "
                "others here (parametrisation singularity)",
                kind="parametrisation",
                condition=np.inf,
                threshold=robot.singularity.error,
            )
        if flags >= kc.LAYOUT:  # a size is checked here, another layout is copied
            which = flags - kc.LAYOUT
            if which == 0:
                q = np.ascontiguousarray(q)
            elif which == 1:
                v = np.ascontiguousarray(v)
            elif which == 5:
                force = np.ascontiguousarray(as_vector(force, robot.k, "force"))
            else:
                ref = ReferenceSample(*(np.ascontiguousarray(p) for p in ctrl._reference(t)))
                sample = ref
            position, velocity, acceleration = sample
            return self._step(t, q, v, force, ref, position, velocity, acceleration, x_given)
        which = flags - kc.NONFINITE
        if which == 0:
            as_vector(q, robot.nq, "q", magnitude=LARGEST)
        elif which == 1:
            as_vector(v, robot.n, "v", magnitude=LARGEST)
        elif which in (2, 3, 4):
            ctrl._reference(t)
        else:
            as_vector(force, robot.k, "force", magnitude=LARGEST)
        raise AssertionError("unreachable: a flagged input passed validation")  # pragma: no cover

    # ------------------------------------------------------------------ redistribution
    def problem(self, q: np.ndarray, p_hat: np.ndarray) -> DistributionProblem:
        """The step's redistribution problem (copies), for the QP and the fallbacks."""
        cfg = self.controller.cfg
        robot = self.robot
        G = g = None
        rho = cfg.force_law.rho
        if rho > 0:
            scale = np.sqrt(rho)
            G = scale * self.La
            g = scale * self.Ah
        J_a = self.J_a.copy()
        J = self.kin.J.copy()
        problem = DistributionProblem.build(
            J_a,
            self.u.copy(),
            robot.torque_lower,
            robot.torque_upper,
            cfg.W,
            G,
            g,
            trusted=True,
            motion_weight=lambda: np.linalg.inv(reduced_inertia(robot, self.data, q, J, p_hat)),
        )
        problem.__dict__["null_space"] = self.N.copy()
        return problem

    def _distribute(self, status: int, q, x, out) -> tuple[DistributionStatus, float]:
        """The QP in place, another distributor, or the fallback (reference code)."""
        distributor = self.controller.cfg.distributor
        p_hat = x[: self.sizes[5]].copy()
        n_a, m = self.sizes[3], self.sizes[2]
        if status == kc.NEEDS_QP:
            plain = self._plain  # H = I and c = 0 stay what OSQP was set up with
            solution = distributor.solve_in_place(
                None if plain else self.P_x,
                self.A_x,
                None if plain else self.q_qp,
                self.l_qp,
                self.u_qp,
                (n_a, m),
                lambda: self.problem(q, p_hat),
                clipped=True,
            )
            if solution is not None and self._accept_qp(
                self.record, solution, distributor.tolerance, out
            ):
                return DistributionStatus.OK, float(self.residual[0])
            result = distributor._fallback(self.problem(q, p_hat))
        elif status == kc.INFEASIBLE:
            result = infeasible(self.problem(q, p_hat), distributor.name, None)
        else:
            result = distributor(self.problem(q, p_hat))
        if not np.all(np.isfinite(result.tau_a)):  # a user's distributor
            raise InvalidInputError(
                f"the distributor {distributor.name!r} returned non-finite torques "
                f"{result.tau_a}: refusing to output them",
                name="distribution",
                expected="finite torques",
                received=result.tau_a,
            )
        s = self._slices
        out[s[0]] = result.tau_a
        out[s[2]] = result.gamma
        return result.status, result.motion_residual
