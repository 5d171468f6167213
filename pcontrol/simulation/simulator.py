r"""Closed-loop simulation: the true plant, a sampled controller, structured results.

The plant is integrated with the classical fourth-order Runge-Kutta method at a fixed step
(``plant_step``, 1 ms by default; its local error is O(h^5), checked by step halving in the
tests) in one of two ways:

* ``plant_model="reduced"`` (default): the state is (theta~, theta~dot) (m + m); at every
  Runge-Kutta stage the dependent coordinates are re-assembled (Newton, warm-started) and
  the closed-chain dynamics are solved in reduced coordinates
  (:func:`pcontrol.forward_dynamics`): the loops stay closed to the assembly tolerance
  (~1e-15) for the whole run;
* ``plant_model="constraint_dynamics"``: the state is (q, v) (n + n) and the accelerations
  come from ``pin.constraintDynamics`` with Baumgarte stabilisation (an independent path;
  the loop gap then stays small but nonzero).

The controller is sampled every ``controller.period`` seconds (zero-order hold: the torques
stay constant over the period) and measures (q, v) and the plant's closure forces lambda at
the sampling instant. With ``continuous=True`` the controller is instead evaluated at every
Runge-Kutta stage and its internal states (estimates, force filter) are integrated with the
plant: continuous-time control, to separate the effect of the sampling from the law itself
(the force measurement used in a stage is the one of the previous stage).

Imports: numpy, pinocchio, tqdm, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`, :mod:`pcontrol.model`, :mod:`pcontrol.control` and the
modules of :mod:`pcontrol.simulation` below it (faults, integrators, result).
"""

from __future__ import annotations

import math

import numpy as np

from ..control import AdaptiveHybridController, HybridControllerBase
from ..errors import AssemblyError, InvalidInputError
from ..kernels import JIT_ENABLED
from ..model import PinocchioConstraintSolver, Robot, forward_dynamics
from ..trajectory import Trajectory
from ..validation import as_vector
from .faults import Faults, Sensor
from .integrators import rk4
from .plants import ConstraintPlant, ReducedPlant, compiled_plant_supported
from .result import RunLog, SimulationResult

__all__ = ["Simulator", "check_reference"]


def check_reference(robot: Robot, trajectory: Trajectory, duration: float, dt: float) -> None:
    """Raise if the reference leaves the workspace (cannot be assembled) within the run.

    The reference is sampled every ``dt`` [s] over [0, duration] and assembled by
    continuation from the home pose (compiled Newton steps when available, the reference
    iteration otherwise and whenever Newton does not converge).

    Raises:
        InvalidInputError: With ``t`` [s], the first time it cannot be assembled, and
            ``residual``.
    """
    plant = ReducedPlant(robot, dt) if compiled_plant_supported(robot) else None
    if plant is not None:
        plant.start(robot.home, np.zeros(robot.m))
    q = robot.home
    for t in np.arange(0.0, duration + 0.5 * dt, dt):
        position = as_vector(trajectory(float(t)).position, robot.m, "reference position")
        try:
            if plant is None:
                q = robot.assemble(position, guess=q).q
            else:
                plant.assemble_at(position)
        except AssemblyError as exc:
            raise InvalidInputError(
                f"the reference leaves the workspace at t = {t:.4g} s (theta~_d = "
                f"{np.array2string(position, precision=4)}: closure residual {exc.residual:.3g})",
                name="trajectory",
                t=float(t),
                residual=exc.residual,
                expected="a reference inside the workspace",
                received=position,
            ) from None


class Simulator:
    """A closed-loop simulation of a plant under a controller.

    Args:
        plant: The true robot (true parameters).
        controller: An :class:`~pcontrol.AdaptiveHybridController` or
            :class:`~pcontrol.ComputedTorqueController` on the same kinematics.
        plant_step: Runge-Kutta step [s]; the controller period must be a whole multiple.
        plant_model: ``"reduced"`` or ``"constraint_dynamics"`` (see the module docstring).
        baumgarte: ``(Kp, Kd)`` [1/s^2, 1/s] for the constraint-dynamics plant.
        continuous: Evaluate the controller at every Runge-Kutta stage (no hold).
        measure_force: Give the controller the plant's closure forces (else ``None``).
        faults: Measurement noise, dropped and delayed samples (:class:`Faults`); not with
            ``continuous``.
        jit: Integrate with the compiled plants (:mod:`pcontrol.simulation.plants`;
            default: yes unless ``PCONTROL_NO_JIT=1``, for robots with nq = nv and sampled
            control); False takes the reference path (a :class:`pcontrol.State` per
            stage). Both give the same trajectories to rounding.
    """

    def __init__(
        self,
        plant: Robot,
        controller: HybridControllerBase,
        *,
        plant_step: float = 1e-3,
        plant_model: str = "reduced",
        baumgarte: tuple[float, float] = (400.0, 40.0),
        continuous: bool = False,
        measure_force: bool = True,
        faults: Faults | None = None,
        jit: bool | None = None,
    ) -> None:
        if plant_model not in ("reduced", "constraint_dynamics"):
            raise InvalidInputError(
                f"unknown plant model {plant_model!r}; valid: 'reduced', 'constraint_dynamics'",
                name="plant_model",
                expected=("reduced", "constraint_dynamics"),
                received=plant_model,
            )
        if plant.joint_names != controller.robot.joint_names or plant.m != controller.robot.m:
            raise InvalidInputError(
                "the controller's robot and the plant must have the same kinematics",
                name="controller",
                expected=plant.joint_names,
                received=controller.robot.joint_names,
            )
        plant_step = float(plant_step)
        if not (np.isfinite(plant_step) and plant_step > 0):
            raise InvalidInputError(
                f"plant_step must be > 0, got {plant_step}",
                name="plant_step",
                expected="> 0",
                received=plant_step,
            )
        ratio = controller.period / plant_step
        if continuous:
            ratio = 1.0
        elif abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
            raise InvalidInputError(
                f"the controller period {controller.period} s must be a whole multiple of the "
                f"plant step {plant_step} s",
                name="plant_step",
                expected="period / k for an integer k >= 1",
                received=plant_step,
            )
        if continuous and faults is not None:
            raise InvalidInputError(
                "faults are injected at the sampling instants: not with continuous control",
                name="faults",
                expected="continuous=False",
                received=faults,
            )
        if continuous and plant_model != "reduced":
            raise InvalidInputError(
                "continuous control is available with the reduced plant only",
                name="continuous",
                expected="plant_model='reduced'",
                received=plant_model,
            )
        self.plant = plant
        self.controller = controller
        self.plant_step = plant_step
        self.substeps = round(ratio)
        self.plant_model = plant_model
        self.baumgarte = baumgarte
        self.continuous = continuous
        self.measure_force = measure_force
        self.faults = faults
        self.jit = JIT_ENABLED if jit is None else bool(jit)
        self._p_true = plant.parameters

    # ------------------------------------------------------------------ plant
    def _plant_state(self, theta, theta_dot):
        """The plant's state at reduced coordinates: assembled (warm start), loop gap tracked."""
        state = self.plant.reduced_state(theta, theta_dot, guess=self._guess)
        self._guess = state.q
        self._closure_max = max(self._closure_max, float(np.abs(state.residual).max()))
        return state

    def _controller_state(self, state):
        if self.controller.robot is self.plant:
            return state
        return self.controller.robot.state(state.q, state.v)

    def run(
        self,
        duration: float,
        *,
        theta0: np.ndarray | None = None,
        theta_dot0: np.ndarray | None = None,
        progress: bool = False,
        check: bool = True,
    ) -> SimulationResult:
        """Simulate ``duration`` seconds from rest at the reference (or a given start).

        Args:
            duration: Length of the run [s].
            theta0: Initial independent coordinates (m,); default the reference at t = 0.
            theta_dot0: Initial velocities (m,); default the reference's.
            progress: Show a progress bar (tqdm).
            check: Check first that the reference stays inside the workspace.

        Returns:
            The run's time series and metrics.
        """
        duration = float(duration)
        if not (np.isfinite(duration) and duration > 0):
            raise InvalidInputError(
                f"duration must be > 0 [s], got {duration}",
                name="duration",
                expected="> 0",
                received=duration,
            )
        plant, ctrl = self.plant, self.controller
        traj = ctrl.cfg.trajectory
        period = self.plant_step if self.continuous else ctrl.period
        if check:
            check_reference(plant, traj, duration, period)
        ref0 = traj(0.0)
        theta = as_vector(ref0.position if theta0 is None else theta0, plant.m, "theta0")
        theta_dot = as_vector(
            ref0.velocity if theta_dot0 is None else theta_dot0, plant.m, "theta_dot0"
        )
        ctrl.reset()
        self._sensor = Sensor(self.faults)
        self._guess = plant.assemble(theta).q
        self._closure_max = 0.0
        n_steps = math.floor(duration / period + 1e-9)
        log = RunLog()
        compiled = self.jit and not self.continuous and compiled_plant_supported(plant)
        compiled_continuous = self.jit and self.continuous and compiled_plant_supported(plant)
        if self.plant_model == "constraint_dynamics":
            run = self._run_constraint_compiled if compiled else self._run_pinocchio
            run(theta, theta_dot, n_steps, period, log, progress)
        elif self.continuous:
            run = self._run_continuous_compiled if compiled_continuous else self._run_continuous
            run(theta, theta_dot, n_steps, log, progress)
        elif compiled:
            self._run_reduced_compiled(theta, theta_dot, n_steps, period, log, progress)
        else:
            self._run_sampled(theta, theta_dot, n_steps, period, log, progress)
        settings = {
            "plant_step_s": self.plant_step,
            "control_period_s": None if self.continuous else ctrl.period,
            "continuous": self.continuous,
            "plant_model": self.plant_model,
            "integrator": "rk4",
            "duration_s": duration,
            "measure_force": self.measure_force,
        }
        if self.plant_model == "constraint_dynamics":
            settings["baumgarte"] = list(self.baumgarte)
        if self.faults is not None:
            settings["faults"] = {**self.faults.__dict__, "dropped_samples": self._sensor.dropped}
        return log.result(self, settings)

    def _log(self, log, t, state, out, fd):
        self._log_values(
            log,
            t,
            state.theta,
            state.theta_dot,
            state.q,
            float(np.abs(state.residual).max()),
            out,
            fd.multipliers,
            lambda: state.M_bar,
        )

    def _log_values(self, log, t, theta, theta_dot, q, residual, out, multipliers, M_bar):
        """Log an instant; ``M_bar()`` gives the plant's reduced inertia (for V)."""
        ctrl = self.controller
        if isinstance(ctrl, AdaptiveHybridController):
            lyap = ctrl.lyapunov(out, M_bar(), self._p_true)
            v_total, v_motion = lyap.total, lyap.motion
        else:
            v_total = v_motion = float("nan")
        log.add(t, theta, theta_dot, q, residual, out, multipliers, v_total, v_motion)

    def _progress(self, n_steps, progress):
        from tqdm.auto import tqdm

        return tqdm(
            total=n_steps, disable=not progress, desc=self.controller.name, unit="step", leave=False
        )

    def _run_sampled(self, theta, theta_dot, n_steps, period, log, progress):
        ctrl, h, m = self.controller, self.plant_step, self.plant.m
        tau_prev = np.zeros(self.plant.n_a)
        y = np.concatenate([theta, theta_dot])
        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                state = self._plant_state(y[:m], y[m:])
                force = (
                    forward_dynamics(state, tau_prev).multipliers if self.measure_force else None
                )
                out = ctrl.step(t, *self._sensor(state.q, state.v, force))
                tau = out.tau_a
                fd = forward_dynamics(state, tau)
                self._log(log, t, state, out, fd)
                if k == n_steps:
                    break

                def deriv(_, z, tau=tau):
                    s = self._plant_state(z[:m], z[m:])
                    return np.concatenate([z[m:], forward_dynamics(s, tau).theta_ddot])

                k1 = np.concatenate([y[m:], fd.theta_ddot])  # the first stage is known
                for _ in range(self.substeps):
                    y = rk4(deriv, 0.0, y, h, k1=k1)
                    k1 = None
                tau_prev = tau
                bar.update()

    def _run_reduced_compiled(self, theta, theta_dot, n_steps, period, log, progress):
        """``_run_sampled`` on the compiled reduced plant (same sequence of evaluations)."""
        ctrl = self.controller
        plant = ReducedPlant(self.plant, self.plant_step)
        plant.start(self._guess, theta_dot)
        tau_prev = np.zeros(self.plant.n_a)
        sensor = self._sensor if self.faults is not None else None  # None: exact
        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                now = plant.sample()
                force = plant.multipliers(tau_prev) if self.measure_force else None
                if sensor is None:
                    out = ctrl.step(t, now.q, now.v, force)
                else:
                    out = ctrl.step(t, *sensor(now.q, now.v, force))
                tau = out.tau_a
                lam = plant.multipliers(tau)
                M_bar = plant.M_bar.copy()
                self._log_values(
                    log, t, now.theta, now.theta_dot, now.q, now.closure_residual, out, lam,
                    lambda M_bar=M_bar: M_bar,
                )  # fmt: skip
                if k == n_steps:
                    break
                plant.advance(tau, self.substeps)
                tau_prev = tau
                bar.update()
        self._closure_max = max(self._closure_max, plant.closure_max)

    def _run_constraint_compiled(self, theta, theta_dot, n_steps, period, log, progress):
        """``_run_pinocchio`` with the compiled RK4 stages (same sequence of evaluations)."""
        robot, ctrl = self.plant, self.controller
        start = robot.reduced_state(theta, theta_dot, guess=self._guess)
        plant = ConstraintPlant(robot, self.plant_step, self.baumgarte)
        plant.start(start.q, start.v)
        tau_prev = np.zeros(robot.n_a)
        idx_i, qidx_i = robot.idx_i, robot.qidx_i
        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                q, v = plant.q.copy(), plant.v.copy()
                force = plant.dynamics(tau_prev)[1] if self.measure_force else None
                if self.faults is None:
                    out = ctrl.step(t, q, v, force)
                else:
                    out = ctrl.step(t, *self._sensor(q, v, force))
                tau = out.tau_a
                residual = plant.residual()
                self._closure_max = max(self._closure_max, residual)
                a0, lam = plant.dynamics(tau)
                self._log_values(
                    log, t, q[qidx_i], v[idx_i], q, residual, out, lam,
                    lambda q=q: plant.reduced_inertia(q),
                )  # fmt: skip
                if k == n_steps:
                    break
                plant.advance(tau, self.substeps, a0)
                self._closure_max = max(self._closure_max, plant.closure_max)
                tau_prev = tau
                bar.update()

    def _run_continuous_compiled(self, theta, theta_dot, n_steps, log, progress):
        """``_run_continuous`` on the compiled plant and the fused law (the same stages).

        An evaluation the fused law hands back (``damped`` near a singularity) takes the
        reference code at the plant's state.
        """
        ctrl, h, m = self.controller, self.plant_step, self.plant.m
        plant = ReducedPlant(self.plant, h)
        plant.start(self._guess, theta_dot)
        n_x = ctrl.internal_state.size
        y = np.concatenate([theta, theta_dot, ctrl.internal_state])
        last_force = [None]

        def closed_loop(t, z):
            """The plant and the law at (t, z): output, x_dot, theta_ddot, lambda."""
            plant.set_state(z[:m], z[m : 2 * m])
            x = z[2 * m :]
            ev = ctrl.evaluate_compiled(t, plant.q, plant.v, last_force[0], x)
            if ev is None:
                reference = ctrl.evaluate(
                    t, ctrl.robot.state(plant.q.copy(), plant.v.copy()), last_force[0], x
                )
                ev = (reference.output, reference.x_dot)
            lam = plant.multipliers(ev[0].tau_a)
            if self.measure_force:
                last_force[0] = lam
            return ev[0], ev[1], plant.theta_ddot.copy(), lam

        def deriv(t, z):
            _, x_dot, theta_ddot, _ = closed_loop(t, z)
            return np.concatenate([z[m : 2 * m], theta_ddot, x_dot])

        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * h
                out, x_dot, theta_ddot, lam = closed_loop(t, y)
                now = plant.sample()
                M_bar = plant.M_bar.copy()
                self._log_values(
                    log, t, now.theta, now.theta_dot, now.q, now.closure_residual, out, lam,
                    lambda M_bar=M_bar: M_bar,
                )  # fmt: skip
                if k == n_steps:
                    break
                k1 = np.concatenate([y[m : 2 * m], theta_ddot, x_dot])
                y = rk4(deriv, t, y, h, k1=k1)
                y[2 * m :] = ctrl.project(y[2 * m :])
                bar.update()
        ctrl.internal_state = y[2 * m : 2 * m + n_x]
        self._closure_max = max(self._closure_max, plant.closure_max)

    def _run_continuous(self, theta, theta_dot, n_steps, log, progress):
        ctrl, h, m = self.controller, self.plant_step, self.plant.m
        n_x = ctrl.internal_state.size
        y = np.concatenate([theta, theta_dot, ctrl.internal_state])
        last_force = [None]

        def closed_loop(t, z):
            """Plant and controller at (t, z): state, controller evaluation, dynamics."""
            state = self._plant_state(z[:m], z[m : 2 * m])
            ev = ctrl.evaluate(t, self._controller_state(state), last_force[0], z[2 * m :])
            fd = forward_dynamics(state, ev.output.tau_a)
            if self.measure_force:
                last_force[0] = fd.multipliers
            return state, ev, fd

        def deriv(t, z):
            _, ev, fd = closed_loop(t, z)
            return np.concatenate([z[m : 2 * m], fd.theta_ddot, ev.x_dot])

        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * h
                state, ev, fd = closed_loop(t, y)
                self._log(log, t, state, ev.output, fd)
                if k == n_steps:
                    break
                k1 = np.concatenate([y[m : 2 * m], fd.theta_ddot, ev.x_dot])
                y = rk4(deriv, t, y, h, k1=k1)
                y[2 * m :] = ctrl.project(y[2 * m :])
                bar.update()
        ctrl.internal_state = y[2 * m : 2 * m + n_x]

    def _run_pinocchio(self, theta, theta_dot, n_steps, period, log, progress):
        import pinocchio as pin

        plant, ctrl, h = self.plant, self.controller, self.plant_step
        solver = PinocchioConstraintSolver(plant, baumgarte=self.baumgarte)
        start = plant.reduced_state(theta, theta_dot, guess=self._guess)
        nq, n = plant.nq, plant.n
        y = np.concatenate([start.q, start.v])
        model = plant.model
        tau_prev = np.zeros(plant.n_a)
        S = plant.S

        def on_manifold(z, dz):
            """z = (q, v) moved by the tangent dz = (dq, dv): q through pin.integrate."""
            return np.concatenate([pin.integrate(model, z[:nq], dz[:n]), z[nq:] + dz[n:]])

        with self._progress(n_steps, progress) as bar:
            for k in range(n_steps + 1):
                t = k * period
                q, v = y[:nq], y[nq:]
                force = solver(q, v, S @ tau_prev).multipliers if self.measure_force else None
                out = ctrl.step(t, *self._sensor(q, v, force))
                tau = out.tau_a
                state = plant.state(q, v)
                self._closure_max = max(self._closure_max, float(np.abs(state.residual).max()))
                dyn = solver(q, v, S @ tau)
                self._log(log, t, state, out, Multipliers(dyn.multipliers))
                if k == n_steps:
                    break

                def deriv(_, z, tau=tau):
                    return np.concatenate([z[nq:], solver(z[:nq], z[nq:], S @ tau).q_ddot])

                k1 = np.concatenate([v, dyn.q_ddot])  # the first stage is known
                for _ in range(self.substeps):
                    y = rk4(deriv, 0.0, y, h, k1=k1, add=on_manifold)
                    k1 = None
                    residual = plant.residual(y[:nq])
                    self._closure_max = max(self._closure_max, float(np.abs(residual).max()))
                tau_prev = tau
                bar.update()


class Multipliers:
    """Adapter: the pieces of a forward-dynamics result the log needs (internal)."""

    def __init__(self, multipliers: np.ndarray) -> None:
        self.multipliers = multipliers
