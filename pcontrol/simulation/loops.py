"""The simulator's loops, one per plant and control mode (the machinery of Simulator.run).

Each loop samples the plant at the controller's instants, asks the controller for torques
(``SimulationLoops._control``: any exception there, or torques that are not finite,
of the wrong shape or outside the limits, stop the run as ``controller_error``),
logs the instant and integrates the period with the torques held and the external
wrenches evaluated at every stage. A failure of the plant stops the run too
(``SimulationLoops._stopped``: ``left_workspace``, ``non_finite`` (a state not
finite or beyond :data:`~pcontrol.validation.MAX_MAGNITUDE`), ``plant_error``): the
samples logged so far are kept (:mod:`pcontrol.simulation.termination`).

The compiled loops (``_run_reduced_compiled``, ``_run_constraint_compiled``,
``_run_continuous_compiled``) evaluate the same sequence as the reference loops
(``_run_sampled``, ``_run_pinocchio``, ``_run_continuous``), to rounding.

Imports: numpy, pinocchio, tqdm, :mod:`pcontrol.errors`, :mod:`pcontrol.control`,
:mod:`pcontrol.model` and the modules of :mod:`pcontrol.simulation` below it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..control import AdaptiveHybridController, ControlOutput, HybridControllerBase
from ..errors import PControlError
from ..model import ClosureTolerance, PinocchioConstraintSolver, forward_dynamics
from ..validation import MAX_MAGNITUDE
from .integrators import rk4
from .plants import ConstraintPlant, ReducedPlant
from .termination import RunStopped, Termination, plant_failure

__all__ = ["LEFT_WORKSPACE_RESIDUAL", "SimulationLoops"]

LEFT_WORKSPACE_RESIDUAL = 1e-3
"""Closure residual [m or rad] beyond which a plant whose loops are not solved (the
constraint-dynamics and MuJoCo plants) has left the closed chain's workspace."""

_ROUNDING = 1e-12  # torque excess over a limit, relative to max(1, |limit|), taken as rounding
UNCHECKED = ClosureTolerance.ignore()  # the plants' own states: their loop gap is logged


class Multipliers:
    """Adapter: the pieces of a forward-dynamics result the log needs (internal)."""

    def __init__(self, multipliers: np.ndarray) -> None:
        self.multipliers = multipliers


class SimulationLoops:
    """The loops of :class:`pcontrol.Simulator` (a base class; internal)."""

    # set by Simulator.__init__ / run
    plant: Any
    controller: Any
    plant_step: float
    substeps: int
    measure_force: bool
    faults: Any
    baumgarte: Any
    _wrenches: Any
    _trusted: bool
    _closure_max: float
    _guess: np.ndarray
    _sensor: Any
    _now: float
    _name: str
    _p_true: np.ndarray
    _reference: Any

    # ------------------------------------------------------------------ helpers
    def _control(self, t: float, q: np.ndarray, v: np.ndarray, force: Any) -> ControlOutput:
        """controller.step, its failures and bad outputs turned into a stop."""
        self._now = t
        try:
            out = self.controller.step(t, q, v, force)
        except Warning:  # a warning made an error (a test's filter): not the run's to hide
            raise
        except Exception as exc:
            raise RunStopped(
                Termination(
                    "controller_error",
                    f"{type(exc).__name__}: {exc}",
                    t,
                    type(exc).__name__,
                )
            ) from exc
        if self._trusted:
            return out
        return self._checked_output(out, t)

    def _checked_output(self, out: Any, t: float) -> ControlOutput:
        """A controller of one's own: a ControlOutput with finite torques within limits."""
        plant = self.plant

        def stop(message: str) -> RunStopped:
            return RunStopped(Termination("controller_error", message, t, None))

        if not isinstance(out, ControlOutput):
            raise stop(
                f"controller.step must return a pcontrol.ControlOutput, got {type(out).__name__}"
            )
        try:
            tau = np.asarray(out.tau_a, dtype=float)
        except (TypeError, ValueError):
            raise stop(f"tau_a is not numeric: {out.tau_a!r:.60}") from None
        if tau.shape != (plant.n_a,) or not np.all(np.isfinite(tau)):
            raise stop(
                f"tau_a must be {plant.n_a} finite torques, got shape {tau.shape}: {tau!r:.80}"
            )
        limit = np.maximum(np.abs(plant.torque_lower), np.abs(plant.torque_upper))
        tolerance = _ROUNDING * np.maximum(1.0, np.nan_to_num(limit, posinf=1.0))
        excess = np.maximum(tau - plant.torque_upper, plant.torque_lower - tau)
        if np.any(excess > tolerance):
            bad = np.flatnonzero(excess > tolerance).tolist()
            raise stop(
                f"torques outside the limits at actuators {bad}: {tau[bad]} (a controller must "
                "keep its torques within the robot's limits, e.g. by clipping and reporting "
                "the status 'saturated')"
            )
        return out if out.tau_a is tau else out._replace(tau_a=tau)

    def _stopped(self, exc: BaseException, state: Any) -> RunStopped:
        """A plant failure as a stop: left_workspace, non_finite or plant_error."""
        return RunStopped(plant_failure(exc, state, self._now))

    def _check_finite(self, t: float, *state: np.ndarray) -> None:
        """Stop as non_finite when the plant's state (or a stage's) is not finite."""
        for x in state:
            if not np.all(np.abs(x) <= MAX_MAGNITUDE):  # NaN fails too
                raise RunStopped(
                    Termination(
                        "non_finite",
                        f"the plant's state is not finite integrating to t = {self._now:.6g} s "
                        f"(at t = {t:.6g} s)",
                        self._now,
                        None,
                    )
                )

    def _check_closed(self, t: float, residual: float, det: float, det0: float) -> None:
        """Stop as left_workspace when an unsolved plant leaves the closed chain's workspace.

        Its loops opened (residual > 1e-3), or it crossed a parametrisation singularity
        (det(A_d) changed sign since the start: the reduced plant's assembly fails there).
        """
        if not det * det0 > 0:
            raise RunStopped(
                Termination(
                    "left_workspace",
                    f"the plant crossed a parametrisation singularity before t = {t:.6g} s "
                    f"(det(A_d) went from {det0:.3g} to {det:.3g}): the independent "
                    "coordinates no longer determine its configuration in its assembly mode",
                    t,
                    None,
                )
            )
        if not residual <= LEFT_WORKSPACE_RESIDUAL:
            raise RunStopped(
                Termination(
                    "left_workspace",
                    f"the loops opened: closure residual {residual:.3g} [m or rad] > "
                    f"{LEFT_WORKSPACE_RESIDUAL:g} at t = {t:.6g} s (the plant left the closed "
                    "chain's workspace, or crossed a singularity)",
                    t,
                    None,
                )
            )

    def _log(self, log, t, state, out, fd):
        self._log_values(
            log,
            t,
            state.theta,
            state.theta_dot,
            state.q,
            float(np.abs(state.residual).max(initial=0.0)),
            out,
            fd.multipliers,
            lambda: state.M_bar,
        )

    def _log_values(self, log, t, theta, theta_dot, q, residual, out, multipliers, M_bar):
        """Log an instant; ``M_bar()`` gives the plant's reduced inertia (for V)."""
        ctrl = self.controller
        if out.reference is None and self._reference is not None:
            out = out._replace(reference=self._reference(t))
        if isinstance(ctrl, AdaptiveHybridController):
            lyap = ctrl.lyapunov(out, M_bar(), self._p_true)
            v_total, v_motion = lyap.total, lyap.motion
        else:
            v_total = v_motion = math.nan
        log.add(t, theta, theta_dot, q, residual, out, multipliers, v_total, v_motion)

    def _progress(self, n_steps, progress):
        from tqdm.auto import tqdm

        return tqdm(total=n_steps, disable=not progress, desc=self._name, unit="step", leave=False)

    def _plant_state(self, theta, theta_dot):
        """The plant's state at reduced coordinates: assembled (warm start), loop gap tracked."""
        state = self.plant.reduced_state(theta, theta_dot, guess=self._guess)
        self._guess = state.q
        self._closure_max = max(self._closure_max, float(np.abs(state.residual).max(initial=0.0)))
        return state

    def _external(self, t, q, v) -> np.ndarray | None:
        """The wrenches' generalised force (n,) at (t, q, v), or None without wrenches."""
        return None if self._wrenches is None else self._wrenches.at(t, q, v)

    def _joint_torques(self, tau_a, t, q, v) -> np.ndarray:
        """S tau_a plus the wrenches' generalised force at (t, q, v)."""
        tau = self.plant.S @ tau_a
        external = self._external(t, q, v)
        return tau if external is None else tau + external

    # ------------------------------------------------------------------ reduced, reference
    def _run_sampled(self, theta, theta_dot, n_steps, period, log, progress):
        h, m = self.plant_step, self.plant.m
        tau_prev = np.zeros(self.plant.n_a)
        y = np.concatenate([theta, theta_dot])
        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                self._now = t
                try:
                    state = self._plant_state(y[:m], y[m:])
                    force = None
                    if self.measure_force:
                        tau = self._joint_torques(tau_prev, t, state.q, state.v)
                        force = forward_dynamics(state, tau=tau).multipliers
                except (PControlError, np.linalg.LinAlgError) as exc:
                    raise self._stopped(exc, [y]) from exc
                out = self._control(t, *self._sensor(state.q, state.v, force))
                tau_a = out.tau_a
                try:
                    fd = forward_dynamics(
                        state, tau=self._joint_torques(tau_a, t, state.q, state.v)
                    )
                    self._log(log, t, state, out, fd)
                    if k == n_steps:
                        break

                    def deriv(ts, z, tau_a=tau_a):
                        self._check_finite(ts, z)
                        s = self._plant_state(z[:m], z[m:])
                        tau = self._joint_torques(tau_a, ts, s.q, s.v)
                        return np.concatenate([z[m:], forward_dynamics(s, tau=tau).theta_ddot])

                    # the first stage is known (later substeps compute theirs)
                    k1: np.ndarray | None = np.concatenate([y[m:], fd.theta_ddot])
                    self._now = t + period  # the instant the integration must reach
                    for sub in range(self.substeps):
                        y = rk4(deriv, t + sub * h, y, h, k1=k1)
                        k1 = None
                except (PControlError, np.linalg.LinAlgError) as exc:
                    raise self._stopped(exc, [y]) from exc
                self._check_finite(t + period, y)
                tau_prev = tau_a
                bar.update()

    # ------------------------------------------------------------------ reduced, compiled
    def _run_reduced_compiled(self, theta, theta_dot, n_steps, period, log, progress):
        """``_run_sampled`` on the compiled reduced plant (same sequence of evaluations)."""
        plant = ReducedPlant(self.plant, self.plant_step, wrenches=self._wrenches)
        tau_prev = np.zeros(self.plant.n_a)
        sensor = self._sensor if self.faults is not None else None  # None: exact
        try:
            plant.start(self._guess, theta_dot)  # evaluates the wrenches at t = 0
            with self._progress(n_steps, progress) as bar:
                for k in range(n_steps + 1):
                    t = k * period
                    self._now = t
                    plant.time = t
                    now = plant.sample()
                    force = plant.multipliers(tau_prev) if self.measure_force else None
                    if sensor is None:
                        out = self._control(t, now.q, now.v, force)
                    else:
                        out = self._control(t, *sensor(now.q, now.v, force))
                    tau = out.tau_a
                    lam = plant.multipliers(tau)
                    M_bar = plant.M_bar.copy()
                    self._log_values(
                        log, t, now.theta, now.theta_dot, now.q, now.closure_residual, out,
                        lam, lambda M_bar=M_bar: M_bar,
                    )  # fmt: skip
                    if k == n_steps:
                        break
                    self._now = t + period
                    plant.advance(tau, self.substeps)
                    self._check_finite(t + period, plant.ys, plant.q)
                    tau_prev = tau
                    bar.update()
        except (PControlError, np.linalg.LinAlgError) as exc:
            raise self._stopped(exc, [plant.ys, plant.q]) from exc
        finally:
            self._closure_max = max(self._closure_max, plant.closure_max)

    # ------------------------------------------------------------------ constraint dynamics
    def _run_constraint_compiled(self, theta, theta_dot, n_steps, period, log, progress):
        """``_run_pinocchio`` with the compiled RK4 stages (same sequence of evaluations)."""
        robot = self.plant
        start = robot.reduced_state(theta, theta_dot, guess=self._guess)
        plant = ConstraintPlant(robot, self.plant_step, self.baumgarte, wrenches=self._wrenches)
        plant.start(start.q, start.v)
        det0 = plant.closure()[1]
        tau_prev = np.zeros(robot.n_a)
        idx_i, qidx_i = robot.idx_i, robot.qidx_i
        try:
            with self._progress(n_steps, progress) as bar:
                for k in range(n_steps + 1):
                    t = k * period
                    self._now = t
                    plant.time = t
                    q, v = plant.q.copy(), plant.v.copy()
                    residual, det = plant.closure()
                    self._closure_max = max(self._closure_max, residual)
                    self._check_closed(t, residual, det, det0)
                    force = plant.dynamics(tau_prev)[1] if self.measure_force else None
                    if self.faults is None:
                        out = self._control(t, q, v, force)
                    else:
                        out = self._control(t, *self._sensor(q, v, force))
                    tau = out.tau_a
                    a0, lam = plant.dynamics(tau)
                    self._log_values(
                        log, t, q[qidx_i], v[idx_i], q, residual, out, lam,
                        lambda q=q: plant.reduced_inertia(q),
                    )  # fmt: skip
                    if k == n_steps:
                        break
                    self._now = t + period
                    plant.advance(tau, self.substeps, a0)
                    self._closure_max = max(self._closure_max, plant.closure_max)
                    self._check_finite(t + period, plant.q, plant.v)
                    tau_prev = tau
                    bar.update()
        except (PControlError, np.linalg.LinAlgError, RuntimeError) as exc:
            raise self._stopped(exc, [plant.q, plant.v]) from exc

    def _run_pinocchio(self, theta, theta_dot, n_steps, period, log, progress):
        import pinocchio as pin

        plant, h = self.plant, self.plant_step
        solver = PinocchioConstraintSolver(plant, baumgarte=self.baumgarte)
        start = plant.reduced_state(theta, theta_dot, guess=self._guess)
        nq, n = plant.nq, plant.n
        y = np.concatenate([start.q, start.v])
        model = plant.model
        tau_prev = np.zeros(plant.n_a)
        idx_d = plant.idx_d
        det0 = float(np.linalg.det(start.A[:, idx_d]))

        def on_manifold(z, dz):
            """z = (q, v) moved by the tangent dz = (dq, dv): q through pin.integrate."""
            return np.concatenate([pin.integrate(model, z[:nq], dz[:n]), z[nq:] + dz[n:]])

        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                self._now = t
                q, v = y[:nq], y[nq:]
                try:
                    state = plant.state(q, v, closure_tolerance=UNCHECKED)
                    residual = float(np.abs(state.residual).max(initial=0.0))
                    self._closure_max = max(self._closure_max, residual)
                    self._check_closed(t, residual, float(np.linalg.det(state.A[:, idx_d])), det0)
                    force = None
                    if self.measure_force:
                        force = solver(q, v, self._joint_torques(tau_prev, t, q, v)).multipliers
                except (PControlError, np.linalg.LinAlgError, RuntimeError) as exc:
                    raise self._stopped(exc, [y]) from exc
                out = self._control(t, *self._sensor(q, v, force))
                tau_a = out.tau_a
                try:
                    dyn = solver(q, v, self._joint_torques(tau_a, t, q, v))
                    self._log(log, t, state, out, Multipliers(dyn.multipliers))
                    if k == n_steps:
                        break

                    def deriv(ts, z, tau_a=tau_a):
                        self._check_finite(ts, z)
                        tau = self._joint_torques(tau_a, ts, z[:nq], z[nq:])
                        return np.concatenate([z[nq:], solver(z[:nq], z[nq:], tau).q_ddot])

                    # the first stage is known (later substeps compute theirs)
                    k1: np.ndarray | None = np.concatenate([v, dyn.q_ddot])
                    self._now = t + period
                    for sub in range(self.substeps):
                        y = rk4(deriv, t + sub * h, y, h, k1=k1, add=on_manifold)
                        k1 = None
                        residual = plant.residual(y[:nq])
                        self._closure_max = max(
                            self._closure_max, float(np.abs(residual).max(initial=0.0))
                        )
                except (PControlError, np.linalg.LinAlgError, RuntimeError) as exc:
                    raise self._stopped(exc, [y]) from exc
                self._check_finite(t + period, y)
                tau_prev = tau_a
                bar.update()

    # ------------------------------------------------------------------ continuous control
    def _run_continuous_compiled(self, theta, theta_dot, n_steps, log, progress):
        """``_run_continuous`` on the compiled plant and the fused law (the same stages).

        An evaluation the fused law hands back (``damped`` near a singularity) takes the
        reference code at the plant's state.
        """
        ctrl, h, m = self.controller, self.plant_step, self.plant.m
        plant = ReducedPlant(self.plant, h, wrenches=self._wrenches)
        n_x = ctrl.internal_state.size
        y = np.concatenate([theta, theta_dot, ctrl.internal_state])
        last_force: list[np.ndarray | None] = [None]

        def closed_loop(t, z):
            """The plant and the law at (t, z): output, x_dot, theta_ddot, lambda."""
            self._check_finite(t, z)
            plant.set_state(z[:m], z[m : 2 * m], t)
            x = z[2 * m :]
            ev = self._evaluate_compiled(t, plant.q, plant.v, last_force[0], x)
            lam = plant.multipliers(ev[0].tau_a)
            if self.measure_force:
                last_force[0] = lam
            return ev[0], ev[1], plant.theta_ddot.copy(), lam

        def deriv(t, z):
            _, x_dot, theta_ddot, _ = closed_loop(t, z)
            return np.concatenate([z[m : 2 * m], theta_ddot, x_dot])

        try:
            plant.start(self._guess, theta_dot)  # evaluates the wrenches at t = 0
            with self._progress(n_steps, progress) as bar:
                for k in range(n_steps + 1):
                    t = k * h
                    self._now = t
                    out, x_dot, theta_ddot, lam = closed_loop(t, y)
                    now = plant.sample()
                    M_bar = plant.M_bar.copy()
                    self._log_values(
                        log, t, now.theta, now.theta_dot, now.q, now.closure_residual, out,
                        lam, lambda M_bar=M_bar: M_bar,
                    )  # fmt: skip
                    if k == n_steps:
                        break
                    k1 = np.concatenate([y[m : 2 * m], theta_ddot, x_dot])
                    self._now = t + h
                    y = rk4(deriv, t, y, h, k1=k1)
                    y[2 * m :] = ctrl.project(y[2 * m :])
                    self._check_finite(t + h, y)
                    bar.update()
        except (PControlError, np.linalg.LinAlgError) as exc:
            raise self._stopped(exc, [y]) from exc
        finally:
            self._closure_max = max(self._closure_max, plant.closure_max)
        ctrl.internal_state = y[2 * m : 2 * m + n_x]

    def _evaluate_compiled(self, t, q, v, force, x):
        """The law at the plant's (q, v): the fused path, or the reference one."""
        ctrl = self.controller
        try:
            ev = None
            if isinstance(ctrl, HybridControllerBase):
                ev = ctrl.evaluate_compiled(t, q, v, force, x)
            if ev is None:
                measured = ctrl.robot.state(q.copy(), v.copy(), closure_tolerance=UNCHECKED)
                reference = ctrl.evaluate(t, measured, force, x)
                ev = (self._checked_output(reference.output, t), reference.x_dot)
        except (Warning, RunStopped):
            raise
        except Exception as exc:
            raise RunStopped(
                Termination(
                    "controller_error", f"{type(exc).__name__}: {exc}", t, type(exc).__name__
                )
            ) from exc
        return ev

    def _run_continuous(self, theta, theta_dot, n_steps, log, progress):
        ctrl, h, m = self.controller, self.plant_step, self.plant.m
        n_x = ctrl.internal_state.size
        y = np.concatenate([theta, theta_dot, ctrl.internal_state])
        last_force: list[np.ndarray | None] = [None]

        def closed_loop(t, z):
            """Plant and controller at (t, z): state, controller evaluation, dynamics."""
            self._check_finite(t, z)
            state = self._plant_state(z[:m], z[m : 2 * m])
            ctrl_state = state
            if ctrl.robot is not self.plant:
                ctrl_state = ctrl.robot.state(state.q, state.v)
            try:
                ev = ctrl.evaluate(t, ctrl_state, last_force[0], z[2 * m :])
            except Warning:
                raise
            except Exception as exc:
                raise RunStopped(
                    Termination(
                        "controller_error", f"{type(exc).__name__}: {exc}", t, type(exc).__name__
                    )
                ) from exc
            if not self._trusted:
                ev = ev._replace(output=self._checked_output(ev.output, t))
            fd = forward_dynamics(
                state, tau=self._joint_torques(ev.output.tau_a, t, state.q, state.v)
            )
            if self.measure_force:
                last_force[0] = fd.multipliers
            return state, ev, fd

        def deriv(t, z):
            _, ev, fd = closed_loop(t, z)
            return np.concatenate([z[m : 2 * m], fd.theta_ddot, ev.x_dot])

        try:
            with self._progress(n_steps, progress) as bar:
                for k in range(n_steps + 1):
                    t = k * h
                    self._now = t
                    state, ev, fd = closed_loop(t, y)
                    self._log(log, t, state, ev.output, fd)
                    if k == n_steps:
                        break
                    k1 = np.concatenate([y[m : 2 * m], fd.theta_ddot, ev.x_dot])
                    self._now = t + h
                    y = rk4(deriv, t, y, h, k1=k1)
                    y[2 * m :] = ctrl.project(y[2 * m :])
                    self._check_finite(t + h, y)
                    bar.update()
        except (PControlError, np.linalg.LinAlgError) as exc:
            raise self._stopped(exc, [y]) from exc
        ctrl.internal_state = y[2 * m : 2 * m + n_x]

    # ------------------------------------------------------------------ MuJoCo
    def _run_mujoco(self, theta, theta_dot, n_steps, period, log, progress):
        """The MuJoCo plant (:class:`~pcontrol.MujocoPlant`), the controller at its period."""
        from .mujoco_plant import MujocoPlant

        robot = self.plant
        plant = MujocoPlant(robot, timestep=self.plant_step)
        start = robot.reduced_state(theta, theta_dot, guess=self._guess)
        plant.reset(start.q, start.v)
        idx_i, qidx_i, idx_d = robot.idx_i, robot.qidx_i, robot.idx_d
        det0 = float(np.linalg.det(start.A[:, idx_d]))
        wrenches = self._wrenches
        try:
            with self._progress(n_steps, progress) as bar:
                for k in range(n_steps + 1):
                    t = k * period
                    self._now = t
                    q, v = plant.q, plant.v
                    measured = robot.state(q, v, closure_tolerance=UNCHECKED)
                    residual = float(np.abs(measured.residual).max(initial=0.0))
                    self._closure_max = max(self._closure_max, residual)
                    self._check_closed(
                        t, residual, float(np.linalg.det(measured.A[:, idx_d])), det0
                    )
                    if wrenches is not None:
                        plant.apply_generalized(wrenches.at(t, q, v))
                    force = plant.closure_forces() if self.measure_force else None
                    out = self._control(t, *self._sensor(q, v, force))
                    tau = out.tau_a
                    plant.apply(tau)
                    lam = plant.closure_forces()
                    self._log_values(
                        log, t, q[qidx_i], v[idx_i], q, residual, out, lam,
                        lambda measured=measured: measured.M_bar,
                    )  # fmt: skip
                    if k == n_steps:
                        break
                    self._now = t + period
                    if wrenches is None:
                        plant.step(tau, period)
                    else:  # the wrenches held over each MuJoCo step, at its start
                        for sub in range(self.substeps):
                            if sub:
                                plant.apply_generalized(
                                    wrenches.at(t + sub * self.plant_step, plant.q, plant.v)
                                )
                            plant.step(tau)
                    self._check_finite(t + period, plant.q, plant.v)
                    bar.update()
        except (PControlError, np.linalg.LinAlgError) as exc:
            raise self._stopped(exc, [plant.q, plant.v]) from exc
