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
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .controller import AdaptiveHybridController, _HybridController
from .dynamics import PinocchioConstraintSolver, forward_dynamics
from .errors import AssemblyError, InvalidInputError
from .robot import Robot
from .trajectory import Trajectory
from .validation import as_vector

__all__ = ["Faults", "SimulationResult", "Simulator", "check_reference"]


@dataclass(frozen=True)
class Faults:
    """Measurement faults the simulator injects between the plant and the controller.

    Attributes:
        position_noise: Standard deviation of white noise on every joint position
            [rad or m] (the measured q then leaves the closure manifold slightly).
        velocity_noise: Standard deviation on every joint velocity [rad/s or m/s].
        force_noise: Standard deviation on every closure force [N].
        drop_probability: Probability that a sample is lost: the controller then gets the
            last delivered (q, v) again and no force (``None``).
        delay_steps: Measurements arrive this many control periods late (stale).
        seed: Seed of the fault generator.
    """

    position_noise: float = 0.0
    velocity_noise: float = 0.0
    force_noise: float = 0.0
    drop_probability: float = 0.0
    delay_steps: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("position_noise", "velocity_noise", "force_noise"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidInputError(
                    f"{name} must be >= 0, got {value}", name=name, expected=">= 0", received=value
                )
        if not 0 <= self.drop_probability < 1:
            raise InvalidInputError(
                f"drop_probability must be in [0, 1), got {self.drop_probability}",
                name="drop_probability",
                expected="[0, 1)",
                received=self.drop_probability,
            )
        if int(self.delay_steps) != self.delay_steps or self.delay_steps < 0:
            raise InvalidInputError(
                f"delay_steps must be an integer >= 0, got {self.delay_steps}",
                name="delay_steps",
                expected="integer >= 0",
                received=self.delay_steps,
            )


class _Sensor:
    """Delivers (q, v, force) to the controller through the faults (internal)."""

    def __init__(self, faults: Faults | None) -> None:
        self.faults = faults or Faults()
        self.rng = np.random.default_rng(self.faults.seed)
        self.queue: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = []
        self.last: tuple[np.ndarray, np.ndarray, np.ndarray | None] | None = None
        self.dropped = 0

    def __call__(self, q, v, force):
        f = self.faults
        if f.position_noise:
            q = q + f.position_noise * self.rng.standard_normal(q.shape)
        if f.velocity_noise:
            v = v + f.velocity_noise * self.rng.standard_normal(v.shape)
        if f.force_noise and force is not None:
            force = force + f.force_noise * self.rng.standard_normal(force.shape)
        self.queue.append((q, v, force))
        sample = self.queue.pop(0) if len(self.queue) > f.delay_steps else self.queue[0]
        if self.last is not None and f.drop_probability and self.rng.random() < f.drop_probability:
            self.dropped += 1
            return self.last[0], self.last[1], None
        self.last = sample
        return sample


def check_reference(robot: Robot, trajectory: Trajectory, duration: float, dt: float) -> None:
    """Raise if the reference leaves the workspace (cannot be assembled) within the run.

    The reference is sampled every ``dt`` [s] over [0, duration] and assembled by
    continuation from the home pose.

    Raises:
        InvalidInputError: With ``t`` [s], the first time it cannot be assembled, and
            ``residual``.
    """
    q = robot.home
    for t in np.arange(0.0, duration + 0.5 * dt, dt):
        position = as_vector(trajectory(float(t)).position, robot.m, "reference position")
        try:
            q = robot.assemble(position, guess=q).q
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


@dataclass
class SimulationResult:
    """Time series of one closed-loop run, sampled at the controller's instants.

    Attributes:
        robot: Robot name.
        controller: Controller name.
        distribution: Redistribution method.
        settings: Run settings (steps, plant model, ...).
        t: Times (N,) [s].
        theta, theta_dot: Independent coordinates and velocities (N, m).
        theta_des, theta_dot_des: Their references (N, m).
        q: Configurations (N, nq).
        tau_a: Actuator torques applied from each instant on (N, n_a) [N m].
        u: Reduced generalised forces asked (N, m).
        gamma: Null-space coordinates (N, r).
        multipliers: Closure forces lambda under tau_a (N, k) [N].
        closure_residual: max |H(q)| at each instant (N,).
        status: Redistribution status at each instant (N,).
        motion_residual: max |J_a^T tau_a - u| (N,).
        p_hat: Parameter estimates (N, n_p).
        lyapunov: The paper's V (29) (N,) (NaN when not defined for the controller).
        lyapunov_motion: 1/2 r^T M_bar r + 1/2 p~^T Gamma p~ (N,).
        torque_lower, torque_upper: Actuator limits (n_a,).
        p_true: The plant's parameters (n_p,).
        closure_residual_max: Max closure residual over every plant evaluation.
    """

    robot: str
    controller: str
    distribution: str
    settings: dict
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_des: np.ndarray
    theta_dot_des: np.ndarray
    q: np.ndarray
    tau_a: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    multipliers: np.ndarray
    closure_residual: np.ndarray
    status: np.ndarray
    motion_residual: np.ndarray
    p_hat: np.ndarray
    lyapunov: np.ndarray
    lyapunov_motion: np.ndarray
    torque_lower: np.ndarray
    torque_upper: np.ndarray
    p_true: np.ndarray
    closure_residual_max: float
    label: str = field(default="")

    @property
    def error(self) -> np.ndarray:
        """Tracking error theta~ - theta~_d (N, m) [rad]."""
        return self.theta - self.theta_des

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the run.

        ``rms_error_rad``, ``rms_error_last_second_rad``, ``max_abs_error_rad`` per
        independent coordinate; ``peak_abs_torque_Nm`` per actuator; ``limit_violation_Nm``
        (largest excess over a limit, 0 if none); ``closure_residual_max``;
        ``constraint_force_rms_N`` (root mean square of every closure-force component over
        time); ``saturated_steps`` and ``infeasible_steps`` (steps whose redistribution was
        not ``ok``).
        """
        err = self.error
        last = self.t >= self.t[-1] - 1.0 + 1e-12
        excess = np.maximum(self.tau_a - self.torque_upper, self.torque_lower - self.tau_a)
        status = np.asarray(self.status).astype(str)
        return {
            "controller": self.controller,
            "distribution": self.distribution,
            "rms_error_rad": np.sqrt(np.mean(err**2, axis=0)).tolist(),
            "rms_error_last_second_rad": np.sqrt(np.mean(err[last] ** 2, axis=0)).tolist(),
            "max_abs_error_rad": np.abs(err).max(axis=0).tolist(),
            "peak_abs_torque_Nm": np.abs(self.tau_a).max(axis=0).tolist(),
            "limit_violation_Nm": float(max(0.0, excess.max())),
            "closure_residual_max": float(self.closure_residual_max),
            "constraint_force_rms_N": float(np.sqrt(np.mean(self.multipliers**2))),
            "saturated_steps": int(np.sum(status == "saturated")),
            "infeasible_steps": int(np.sum(status == "infeasible")),
            "solver_failed_steps": int(np.sum(status == "solver_failed")),
            "duration_s": float(self.t[-1] - self.t[0]),
        }

    def _columns(self) -> dict[str, np.ndarray]:
        cols: dict[str, np.ndarray] = {"t": self.t}
        for name in (
            "theta",
            "theta_dot",
            "theta_des",
            "theta_dot_des",
            "tau_a",
            "u",
            "gamma",
            "multipliers",
        ):
            values = getattr(self, name)
            for j in range(values.shape[1]):
                cols[f"{name}_{j + 1}"] = values[:, j]
        cols["closure_residual"] = self.closure_residual
        cols["motion_residual"] = self.motion_residual
        cols["lyapunov"] = self.lyapunov
        cols["lyapunov_motion"] = self.lyapunov_motion
        return cols

    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (every array) or ``.csv`` (the time series), plus ``.json`` metrics.

        Returns:
            The path written (the metrics go next to it with the suffix ``.json``).
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".npz":
            arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
            arrays["status"] = np.asarray(self.status).astype(str)
            np.savez_compressed(path, **arrays)
        elif path.suffix == ".csv":
            cols = self._columns()
            with path.open("w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow([*cols, "status"])
                status = np.asarray(self.status).astype(str)
                for i in range(self.t.size):
                    writer.writerow([f"{cols[c][i]:.17g}" for c in cols] + [status[i]])
        else:
            raise InvalidInputError(
                f"cannot save as {path.suffix!r}; use .npz or .csv",
                name="path",
                expected=(".npz", ".csv"),
                received=path.suffix,
            )
        meta = {"robot": self.robot, "settings": self.settings, "metrics": self.metrics()}
        path.with_suffix(".json").write_text(json.dumps(meta, indent=2))
        return path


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
    """

    def __init__(
        self,
        plant: Robot,
        controller: _HybridController,
        *,
        plant_step: float = 1e-3,
        plant_model: str = "reduced",
        baumgarte: tuple[float, float] = (400.0, 40.0),
        continuous: bool = False,
        measure_force: bool = True,
        faults: Faults | None = None,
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
        self._sensor = _Sensor(self.faults)
        self._guess = plant.assemble(theta).q
        self._closure_max = 0.0
        n_steps = math.floor(duration / period + 1e-9)
        log = _Log()
        if self.plant_model == "constraint_dynamics":
            self._run_pinocchio(theta, theta_dot, n_steps, period, log, progress)
        elif self.continuous:
            self._run_continuous(theta, theta_dot, n_steps, log, progress)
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
        ctrl = self.controller
        if isinstance(ctrl, AdaptiveHybridController):
            lyap = ctrl.lyapunov(out, state.M_bar, self._p_true)
            v_total, v_motion = lyap.total, lyap.motion
        else:
            v_total = v_motion = float("nan")
        log.add(t, state, out, fd.multipliers, v_total, v_motion)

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
                    y = _rk4(deriv, 0.0, y, h, k1=k1)
                    k1 = None
                tau_prev = tau
                bar.update()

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
                y = _rk4(deriv, t, y, h, k1=k1)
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
                self._log(log, t, state, out, _Multipliers(dyn.multipliers))
                if k == n_steps:
                    break

                def deriv(_, z, tau=tau):
                    return np.concatenate([z[nq:], solver(z[:nq], z[nq:], S @ tau).q_ddot])

                k1 = np.concatenate([v, dyn.q_ddot])  # the first stage is known
                for _ in range(self.substeps):
                    y = _rk4(deriv, 0.0, y, h, k1=k1, add=on_manifold)
                    k1 = None
                    residual = plant.residual(y[:nq])
                    self._closure_max = max(self._closure_max, float(np.abs(residual).max()))
                tau_prev = tau
                bar.update()


def _rk4(deriv, t, y, h, *, k1=None, add=None):
    """One step of the classical fourth-order Runge-Kutta method.

    Args:
        deriv: (t, y) -> dy/dt, a tangent vector.
        t: Time at the start of the step [s].
        y: State at the start.
        h: Step [s].
        k1: deriv(t, y) if already known.
        add: (y, dy) -> y moved by the tangent dy (default y + dy; a Lie-group update such
            as ``pin.integrate`` for configurations).
    """
    add = (lambda a, b: a + b) if add is None else add
    k1 = deriv(t, y) if k1 is None else k1
    k2 = deriv(t + h / 2, add(y, h / 2 * k1))
    k3 = deriv(t + h / 2, add(y, h / 2 * k2))
    k4 = deriv(t + h, add(y, h * k3))
    return add(y, h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))


class _Multipliers:
    """Adapter: the pieces of a forward-dynamics result the log needs (internal)."""

    def __init__(self, multipliers: np.ndarray) -> None:
        self.multipliers = multipliers


class _Log:
    """Rows of the time series, one per control instant (internal)."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(self, t, state, out, multipliers, v_total, v_motion) -> None:
        self.rows.append(
            (
                t,
                state.theta.copy(),
                state.theta_dot.copy(),
                out.reference.position,
                out.reference.velocity,
                state.q.copy(),
                out.tau_a,
                out.u,
                out.gamma,
                multipliers,
                float(np.abs(state.residual).max()),
                str(out.status.value if hasattr(out.status, "value") else out.status),
                out.motion_residual,
                out.p_hat,
                v_total,
                v_motion,
            )
        )

    def result(self, sim: Simulator, settings: dict) -> SimulationResult:
        cols = list(zip(*self.rows, strict=True))
        arr = [np.array(c) for c in cols]
        plant, ctrl = sim.plant, sim.controller
        return SimulationResult(
            robot=plant.name,
            controller=ctrl.name,
            distribution=ctrl.distribution,
            settings=settings,
            t=arr[0],
            theta=arr[1],
            theta_dot=arr[2],
            theta_des=arr[3],
            theta_dot_des=arr[4],
            q=arr[5],
            tau_a=arr[6],
            u=arr[7],
            gamma=arr[8].reshape(len(self.rows), -1),
            multipliers=arr[9],
            closure_residual=arr[10],
            status=arr[11],
            motion_residual=arr[12],
            p_hat=arr[13],
            lyapunov=arr[14],
            lyapunov_motion=arr[15],
            torque_lower=plant.torque_lower.copy(),
            torque_upper=plant.torque_upper.copy(),
            p_true=plant.parameters,
            closure_residual_max=max(sim._closure_max, float(arr[10].max())),
        )
