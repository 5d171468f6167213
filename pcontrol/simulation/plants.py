r"""The compiled plants: the reduced closed chain and ``pin.constraintDynamics``, RK4.

:class:`ReducedPlant` is the simulator's default plant in compiled form: the same
equations as ``Robot.reduced_state`` + :func:`pcontrol.forward_dynamics` at every
Runge-Kutta stage (the loops re-assembled to 1e-13, the reduced dynamics of Lemma 2),
three Pinocchio calls and three kernels a stage (:mod:`pcontrol.kernels.dynamics`), no
:class:`pcontrol.State` built. :class:`ConstraintPlant` integrates ``pin.constraintDynamics``
with Baumgarte terms like a bare loop would, its vector arithmetic in one kernel a stage.

Both need a configuration space where q and v add (``nq == nv``: revolute and prismatic
joints, every bundled robot); :func:`compiled_plant_supported` says so, and the simulator
takes the reference path otherwise.

Imports: numpy, pinocchio, :mod:`pcontrol.kernels`, :mod:`pcontrol.model`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pinocchio as pin

from ..kernels import JIT_ENABLED, compiled
from ..kernels import dynamics as kd
from ..kernels.rk4 import constraint_stage, new_integrator, parametrisation, residual_max
from ..model import PinocchioConstraintSolver, Robot
from ..model.assembly import assemble
from ..model.fused import FusedKinematics, joint_axes, motions_view
from .wrenches import WrenchField

__all__ = ["ConstraintPlant", "PlantSample", "ReducedPlant", "compiled_plant_supported"]

_WORLD = pin.Convention.WORLD
_OFFSETS = (0.0, 0.5, 0.5, 1.0)  # the RK4 stages' times in a step [h]


def compiled_plant_supported(robot: Robot) -> bool:
    """Whether the compiled plants can simulate ``robot`` (numba on, nq = nv)."""
    return JIT_ENABLED and robot.nq == robot.n


class PlantSample(NamedTuple):
    """The plant at a sampling instant (copies).

    Attributes:
        q: Configuration (nq,).
        v: Joint velocities (n,).
        theta: Independent coordinates (m,).
        theta_dot: Their velocities (m,).
        closure_residual: max |H(q)| [m or rad].
    """

    q: np.ndarray
    v: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    closure_residual: float


class ReducedPlant:
    """The closed chain in reduced coordinates (theta, theta_dot), RK4 at a fixed step.

    Args:
        robot: The true robot.
        h: The Runge-Kutta step [s].
        tolerance: Loops closed to this max |H| at every stage [m or rad] (up to 10 x
            when rounding stops the Newton iteration, as :meth:`Robot.assemble`).
        wrenches: External wrenches (:class:`~pcontrol.simulation.wrenches.WrenchField`),
            evaluated at every stage; default none.

    Attributes:
        time: The time [s] of the current state (set by the simulator at each sample;
            the stages' times follow from it).
    """

    def __init__(
        self,
        robot: Robot,
        h: float,
        tolerance: float = 1e-13,
        wrenches: WrenchField | None = None,
    ) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = data = robot.model.createData()
        self.kin = FusedKinematics(robot, data)
        n, m, k, nq = robot.n, robot.m, robot.k, robot.nq
        self.tolerance = float(tolerance)
        self.h = float(h)
        self.wrenches = wrenches if wrenches else None
        self.time = 0.0
        self.tau_ext = np.zeros(n)
        f = np.zeros
        self.q, self.v, self.ys = f(nq), f(n), f(2 * m)
        self.theta_ddot, self.M_bar, self.errors = f(m), f((m, m)), f(3)
        self.lam = f(k)
        self._zero = f(n)
        model = robot.model
        axes = joint_axes(model)
        self._placements_only = axes is not None  # forwardKinematics, J in the kernel
        if axes is None:
            axes = (np.zeros(n, dtype=np.int64), f((n, 3)), np.zeros(n, dtype=np.int64))
        # joint j moving velocity j - 1: the placements too can be computed in the kernel
        self._own_placements = axes[2].tolist() == list(range(1, model.njoints))
        tree = (
            np.array(list(model.parents), dtype=np.int64),
            np.array([model.jointPlacements[j].rotation for j in range(model.njoints)]),
            np.array([model.jointPlacements[j].translation for j in range(model.njoints)]),
        )
        self.fallbacks = 0  # stages assembled by the reference code
        self.record = kd.new_plant(
            (
                self.kin.record,
                data.M,
                data.tau,
                motions_view(data.v),
                motions_view(data.a_gf),
                np.asarray(robot.qidx_i, dtype=np.int64),
                np.asarray(robot.idx_a, dtype=np.int64),
                self.tau_ext,
                self.tolerance,
                float(h),
                *axes,
                *tree,
                f(2 * m),  # y
                f((4, 2 * m)),  # k
                0,  # stage
                self.ys,
                0.0,  # ts
                self.q,
                self.v,
                f(nq),  # q_b
                f((n, m)),  # J_b
                f(n),  # jdtd_b
                f(m),  # theta_b
                0,  # iterations
                np.inf,  # last_error
                f(k),  # step
                self.errors,
                self.theta_ddot,
                f(n),  # q_ddot
                f(n),  # jdtd
                self.M_bar,
                f(k),  # drift
                f(n),  # bias
                f(m),  # rhs
                f(k),  # lam
                f((k, k)),  # AAT
                f((m, m)),  # chol
                f((len(robot.kinematics.frame_ids), 3)),  # acc
                f((len(robot.kinematics.frame_ids), 3)),  # alpha
            )
        )

        tau = np.zeros(robot.n_a)
        self._newton = compiled(kd.newton, self.record, 1.0, True)
        self._stage = compiled(kd.stage, self.record, tau)
        self._dynamics = compiled(kd.dynamics, self.record, tau)
        self._multipliers = compiled(kd.multipliers, self.record, tau, self.lam)
        self._first_stage = compiled(kd.stage_done, self.record)
        self._stage_and_predict = compiled(kd.stage_and_predict, self.record, tau)
        self._first_stage_and_predict = compiled(kd.first_stage_and_predict, self.record)

    # ------------------------------------------------------------------ stages
    def external(self, t: float) -> None:
        """The wrenches' generalised force at the assembled state, at time t [s]."""
        if self.wrenches is not None:
            self.tau_ext[:] = self.wrenches.at(t, self.q, self.v, self.data)

    def _kinematics(self) -> None:
        """Pinocchio's kinematics at q for the first Newton check (see ``placements``)."""
        if self._placements_only:
            pin.forwardKinematics(self.model, self.data, self.q)
        else:
            pin.computeJointJacobians(self.model, self.data, self.q)

    def _assemble(self, dynamics: bool = True) -> None:
        """Close the loops at the current stage input, then (``dynamics``) M, C v + N."""
        model, data, q, rec = self.model, self.data, self.q, self.record
        newton, tol = self._newton, self.tolerance
        self._kinematics()
        code = newton(rec, tol, self._placements_only)
        fresh = False
        while code == kd.MOVED:
            pin.crba(model, data, q, _WORLD)  # the kinematics (and M) at the new q
            fresh = True
            code = newton(rec, tol, False)
        if code == kd.FAILED:
            self._fallback()
            fresh = True
        if not dynamics:
            return
        if not fresh:
            pin.crba(model, data, q, _WORLD)
        pin.rnea(model, data, q, self.v, self._zero)

    def _fallback(self) -> None:
        """Newton did not converge: accept at 10 tol, or the reference iteration."""
        model, data, q = self.model, self.data, self.q
        limit = 10 * self.tolerance
        if not self.errors[0] <= limit:
            # the reference assembly (step control, line search) from the best iterate;
            # it raises AssemblyError for an unreachable pose
            m = self.robot.m
            result = assemble(
                self.robot, self.ys[:m].copy(), q.copy(), tolerance=self.tolerance, data=data
            )
            q[:] = result.q
            limit = max(limit, result.residual)
            self.fallbacks += 1
        pin.crba(model, data, q, _WORLD)
        if self._newton(self.record, limit, False) != kd.ACCEPTED:  # pragma: no cover
            raise RuntimeError("assembly accepted by the reference but not here")

    def assemble_at(self, theta: np.ndarray) -> np.ndarray:
        """The configuration (nq,) at independent coordinates theta (m,), by continuation.

        From the last configuration: Newton, the reference iteration when it does not
        converge.

        Raises:
            AssemblyError: theta cannot be assembled from there.
        """
        kd.set_input(self.record, theta, self._zero[: self.robot.m])
        self._assemble(dynamics=False)
        return self.q

    def set_state(self, theta: np.ndarray, theta_dot: np.ndarray, t: float | None = None) -> None:
        """Assemble at (theta, theta_dot) (m,), (m,), from the last configuration.

        Then :meth:`multipliers` gives the dynamics there: for continuous-time control
        (``t``: the time [s], for the wrenches).
        """
        kd.set_input(self.record, theta, theta_dot)
        self._assemble()
        if t is not None:
            self.time = float(t)
            self.external(self.time)

    def start(self, q0: np.ndarray, theta_dot: np.ndarray, t: float = 0.0) -> None:
        """Start at an assembled configuration q0 (nq,) with independent velocities (m,)."""
        self.errors[2] = 0.0
        kd.start(self.record, np.ascontiguousarray(q0, dtype=float), theta_dot)
        self._assemble()
        self.time = float(t)
        self.external(self.time)

    def sample(self) -> PlantSample:
        """The plant now (assembled at the current state)."""
        m = self.robot.m
        return PlantSample(
            self.q.copy(),
            self.v.copy(),
            self.ys[:m].copy(),
            self.ys[m:].copy(),
            float(self.errors[1]),
        )

    def multipliers(self, tau_a: np.ndarray) -> np.ndarray:
        """The closure forces lambda (k,) now under tau_a (and theta_ddot, M_bar)."""
        tau_a = np.ascontiguousarray(tau_a, dtype=float)
        self._dynamics(self.record, tau_a)
        self._multipliers(self.record, tau_a, self.lam)
        return self.lam.copy()

    def advance(self, tau_a: np.ndarray, substeps: int) -> None:
        """Integrate ``substeps`` RK4 steps with tau_a held, from the current state.

        The first stage is the dynamics last computed (:meth:`multipliers` with the same
        tau_a); on return the plant is assembled at the new state. Each further stage:
        the predicted q with its placements, joint Jacobians and one Newton step (in the
        previous stage's kernel for one-DoF joints, else after ``pin.forwardKinematics``),
        the step checked where crba gives the kinematics again, C v + N by rnea
        (``pin.nonLinearEffects`` leaves other accelerations in the data, measured: not
        usable for Adot v), the wrenches' generalised force at the stage's time and state
        (when there are wrenches), then the kernel's dynamics, RK4 bookkeeping and the
        next prediction. :attr:`time` advances by ``substeps`` steps.
        """
        tau_a = np.ascontiguousarray(tau_a, dtype=float)
        wrenches, t0, h = self.wrenches, self.time, self.h
        rec, stage_kernel = self.record, self._stage
        model, data, q, v = self.model, self.data, self.q, self.v
        newton, tol, moved, accepted = self._newton, self.tolerance, kd.MOVED, kd.ACCEPTED
        crba, rnea, zero = pin.crba, pin.rnea, self._zero
        placements = self._placements_only
        kinematics = pin.forwardKinematics if placements else pin.computeJointJacobians
        own = self._own_placements  # the prediction's placements and Newton step in the kernel
        predict = self._stage_and_predict
        if own:
            code = self._first_stage_and_predict(rec)  # the dynamics already computed
        else:
            self._first_stage(rec)
        for stage in range(4 * substeps):
            if not own:  # the prediction's kinematics by Pinocchio, then Newton's step
                kinematics(model, data, q)
                code = newton(rec, tol, placements)
            if code == moved:
                crba(model, data, q, _WORLD)  # M, and the kinematics to check the step
                code = newton(rec, tol, False)
                while code == moved:  # rare: a second Newton step
                    crba(model, data, q, _WORLD)
                    code = newton(rec, tol, False)
                if code != accepted:
                    self._fallback()
            elif code == accepted:
                crba(model, data, q, _WORLD)
            else:
                self._fallback()
            rnea(model, data, q, v, zero)  # C v + N, and a - g for Adot v
            if wrenches is not None:  # stage g = stage + 1 of the run: its time
                sub, within = divmod(stage + 1, 4)
                self.tau_ext[:] = wrenches.at(t0 + h * (sub + _OFFSETS[within]), q, v, data)
            if stage == 4 * substeps - 1:
                break  # assembled at the new state, ready for the next sample
            if own:
                code = predict(rec, tau_a)
            else:
                stage_kernel(rec, tau_a)
        self.time = t0 + substeps * h

    @property
    def closure_max(self) -> float:
        """The largest max |H| at any accepted stage since :meth:`start`."""
        return float(self.errors[2])


class ConstraintPlant:
    """``pin.constraintDynamics`` with Baumgarte terms, state (q, v), RK4 at a fixed step.

    Args:
        robot: The true robot.
        h: The Runge-Kutta step [s].
        baumgarte: ``(Kp, Kd)`` [1/s^2, 1/s], or None (no stabilisation).
        wrenches: External wrenches (:class:`~pcontrol.simulation.wrenches.WrenchField`),
            evaluated at every stage; default none.

    Attributes:
        time: The time [s] of the current state.
    """

    def __init__(
        self,
        robot: Robot,
        h: float,
        baumgarte: tuple[float, float] | None,
        wrenches: WrenchField | None = None,
    ) -> None:
        self.robot = robot
        self.solver = PinocchioConstraintSolver(robot, baumgarte=baumgarte)
        self.model = robot.model
        self.kin = FusedKinematics(robot, robot.model.createData())
        n, nq = robot.n, robot.nq
        self.q, self.v = np.zeros(nq), np.zeros(n)
        self.tau = np.zeros(n)
        self.h = float(h)
        self.time = 0.0
        self.wrenches = wrenches if wrenches else None
        self.integrator = new_integrator((np.zeros((4, 2 * n)), np.zeros(2 * n), float(h), 0))
        self._stage = compiled(constraint_stage, self.integrator, self.q, self.v, self.v)
        self._residual = compiled(residual_max, self.kin.record)
        self._check = np.zeros(2)
        self._parametrisation = compiled(parametrisation, self.kin.record, self._check)

    def closure(self) -> tuple[float, float]:
        """(max |H(q)| [m or rad], det(A_d)) at the current q.

        A_d: the closure Jacobian's columns of the dependent coordinates; its determinant
        changes sign where the plant crosses a parametrisation singularity.
        """
        pin.computeJointJacobians(self.model, self.kin.data, self.q)
        self._parametrisation(self.kin.record, self._check)
        return float(self._check[0]), float(self._check[1])

    def start(self, q0: np.ndarray, v0: np.ndarray, t: float = 0.0) -> None:
        """Start at (q0, v0) at time t [s]."""
        self.q[:] = q0
        self.v[:] = v0
        self.time = float(t)
        self.closure_max = 0.0

    def _tau(self, tau_a: np.ndarray, t: float) -> np.ndarray:
        """S tau_a + the wrenches' generalised force at (t, q, v)."""
        tau = self.robot.S @ tau_a
        if self.wrenches is not None:
            tau += self.wrenches.at(t, self.q, self.v)
        return tau

    def dynamics(self, tau_a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_ddot (n,), lambda (k,)) at the current (q, v) for actuator torques tau_a."""
        return self.solver.solve(self.q, self.v, self._tau(tau_a, self.time))

    def residual(self) -> float:
        """max |H(q)| at the current q."""
        pin.forwardKinematics(self.model, self.kin.data, self.q)
        return float(self._residual(self.kin.record))

    def reduced_inertia(self, q: np.ndarray) -> np.ndarray:
        """The plant's M_bar = J^T M J (m, m) at an assembled q (nq,)."""
        data = self.kin.data
        pin.crba(self.model, data, q, _WORLD)  # M, the joint Jacobians, the placements
        out = np.empty((self.robot.m, self.robot.m))
        kd.reduced_inertia(self.kin.record, data.M, out)
        return out

    def advance(self, tau_a: np.ndarray, substeps: int, a0: np.ndarray) -> None:
        """Integrate ``substeps`` RK4 steps with tau_a held; a0: q_ddot now (first stage).

        With wrenches, their generalised force is added at every stage (at its time and
        state). :attr:`time` advances by ``substeps`` steps.
        """
        solver = self.solver
        model, data, models, datas, settings = (
            self.model,
            solver.data,
            solver.models,
            solver.datas,
            solver.settings,
        )
        q, v, tau, rec = self.q, self.v, self.tau, self.integrator
        tau[:] = self.robot.S @ tau_a
        stage_kernel, residual = self._stage, self._residual
        kin, kin_data = self.kin.record, self.kin.data
        dynamics, kinematics = pin.constraintDynamics, pin.forwardKinematics
        wrenches, t0, h = self.wrenches, self.time, self.h
        a = np.ascontiguousarray(a0, dtype=float)
        for sub in range(substeps):
            if sub:
                held = tau if wrenches is None else tau + wrenches.at(t0 + sub * h, q, v)
                a = dynamics(model, data, q, v, held, models, datas, settings)
            stage_kernel(rec, q, v, a)  # the first stage, then the three others
            for stage in range(1, 4):
                held = tau
                if wrenches is not None:
                    held = tau + wrenches.at(t0 + h * (sub + _OFFSETS[stage]), q, v)
                stage_kernel(rec, q, v, dynamics(model, data, q, v, held, models, datas, settings))
            kinematics(model, kin_data, q)
            self.closure_max = max(self.closure_max, residual(kin))
        self.time = t0 + substeps * h
