r"""Closed-loop simulation: the true plant, a sampled controller, structured results.

The plant is integrated with the classical fourth-order Runge-Kutta method at a fixed step
(``plant_step``, 1 ms by default; its local error is O(h^5), checked by step halving in the
tests) in one of three ways:

* ``plant_model="reduced"`` (default): the state is (theta~, theta~dot) (m + m); at every
  Runge-Kutta stage the dependent coordinates are re-assembled (Newton, warm-started) and
  the closed-chain dynamics are solved in reduced coordinates
  (:func:`pcontrol.forward_dynamics`): the loops stay closed to the assembly tolerance
  (~1e-15) for the whole run;
* ``plant_model="constraint_dynamics"``: the state is (q, v) (n + n) and the accelerations
  come from ``pin.constraintDynamics`` with Baumgarte stabilisation (an independent path;
  the loop gap then stays small but nonzero);
* ``plant_model="mujoco"``: MuJoCo (:class:`~pcontrol.MujocoPlant`, ``pip install
  "pcontrol[mujoco]"``) with its time step = ``plant_step``, its soft loops and its RK4.

The controller is anything that implements :class:`pcontrol.Controller` (pcontrol's
controllers, :class:`~pcontrol.OpenLoop`, one's own). It is sampled every
``controller.period`` seconds (zero-order hold: the torques stay constant over the period)
and measures (q, v) and the plant's closure forces lambda at the sampling instant. With
``continuous=True`` (a :class:`pcontrol.ContinuousController`) it is instead evaluated at
every Runge-Kutta stage and its internal states (estimates, force filter) are integrated
with the plant: continuous-time control, to separate the effect of the sampling from the
law itself (the force measurement used in a stage is the one of the previous stage).

External wrenches (:class:`~pcontrol.ExternalWrench`: disturbances, payloads, contacts)
act on the plant at every stage, unseen by the controller. A run is never lost: when the
plant leaves its workspace, its state goes non-finite or the controller fails, the run
stops and returns the samples so far, with its :class:`~pcontrol.Termination`.

Imports: numpy, pinocchio, tqdm, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`, :mod:`pcontrol.model`, :mod:`pcontrol.control` and the
modules of :mod:`pcontrol.simulation` below it (faults, integrators, plants, loops,
wrenches, termination, result).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..control import ContinuousController, Controller, HybridControllerBase
from ..control.measurement import reference_sample
from ..control.options import as_period, optional_flag
from ..errors import AssemblyError, InvalidInputError, SingularConfigurationError
from ..kernels import JIT_ENABLED
from ..model import Robot
from ..trajectory import Trajectory
from ..validation import LARGEST, as_choice, as_flag, as_scalar, as_vector
from .faults import Faults, Sensor
from .loops import SimulationLoops
from .plants import ReducedPlant, compiled_plant_supported
from .result import RunLog, SimulationResult
from .termination import RunStopped, Termination
from .wrenches import ExternalWrench, WrenchField, as_wrenches

__all__ = ["MAX_SAMPLES", "PLANT_MODELS", "Simulator", "check_reference"]

PLANT_MODELS = ("reduced", "constraint_dynamics", "mujoco")
"""The plants of :class:`Simulator` (``plant_model=``); see the module docstring."""

MAX_SAMPLES = 10**8
"""The most control instants one run logs (its arrays are held in memory)."""


def check_reference(robot: Robot, trajectory: Trajectory, duration: float, dt: float) -> None:
    """Raise if the reference leaves the workspace (cannot be assembled) within the run.

    The reference is sampled every ``dt`` [s] over [0, duration] and assembled by
    continuation from the home pose (compiled Newton steps when available, the reference
    iteration otherwise and whenever Newton does not converge).

    Raises:
        InvalidInputError: With ``t`` [s], the first time it cannot be assembled, and
            ``residual``; or arguments of the wrong type or range.
    """
    if not isinstance(robot, Robot):
        raise InvalidInputError(
            f"robot must be a pcontrol.Robot, got {type(robot).__name__}",
            name="robot",
            expected="Robot",
            received=type(robot).__name__,
        )
    if not callable(trajectory) or getattr(trajectory, "size", None) != robot.m:
        raise InvalidInputError(
            f"trajectory must be a reference of the {robot.m} independent coordinates, got "
            f"{type(trajectory).__name__}",
            name="trajectory",
            expected=robot.m,
            received=getattr(trajectory, "size", None),
        )
    duration = as_scalar(duration, "duration", minimum=0.0, maximum=LARGEST)
    dt = as_period(dt, "dt")
    if duration / dt > MAX_SAMPLES:
        raise InvalidInputError(
            f"duration / dt = {duration / dt:.3g} samples; at most {MAX_SAMPLES:g}",
            name="duration",
            expected=f"<= {MAX_SAMPLES:g} samples",
            received=duration,
        )
    plant = ReducedPlant(robot, dt) if compiled_plant_supported(robot) else None
    if plant is not None:
        plant.start(robot.home, np.zeros(robot.m))
    q = robot.home
    for t in np.arange(0.0, duration + 0.5 * dt, dt):
        position = as_vector(
            trajectory(float(t)).position, robot.m, "reference position", magnitude=LARGEST
        )
        try:
            if plant is None:
                q = robot.assemble(position, guess=q).q
            else:
                plant.assemble_at(position)
        except (AssemblyError, SingularConfigurationError) as exc:
            residual = getattr(exc, "residual", math.inf)
            raise InvalidInputError(
                f"the reference leaves the workspace at t = {t:.4g} s (theta~_d = "
                f"{np.array2string(position, precision=4)}: closure residual {residual:.3g})",
                name="trajectory",
                t=float(t),
                residual=residual,
                expected="a reference inside the workspace",
                received=position,
            ) from None


class Simulator(SimulationLoops):
    """A closed-loop simulation of a plant under a controller.

    Args:
        plant: The true robot (true parameters).
        controller: A :class:`pcontrol.Controller` on the same kinematics (pcontrol's
            controllers, :class:`~pcontrol.OpenLoop`, or one's own); with ``continuous``
            a :class:`pcontrol.ContinuousController`.
        plant_step: Runge-Kutta step [s] (MuJoCo's time step); the controller period must
            be a whole multiple.
        plant_model: ``"reduced"``, ``"constraint_dynamics"`` or ``"mujoco"``
            (:data:`PLANT_MODELS`, see the module docstring).
        baumgarte: ``(Kp, Kd)`` >= 0 [1/s^2, 1/s] for the constraint-dynamics plant; None:
            no stabilisation.
        continuous: Evaluate the controller at every Runge-Kutta stage (no hold; the
            reduced plant only).
        measure_force: Give the controller the plant's closure forces (else ``None``).
        faults: Measurement noise, dropped and delayed samples (:class:`Faults`); not with
            ``continuous``.
        wrenches: External wrenches on the plant (an :class:`~pcontrol.ExternalWrench` or
            a list of them); the controller does not see them.
        jit: Integrate with the compiled plants (:mod:`pcontrol.simulation.plants`;
            default: yes unless ``PCONTROL_NO_JIT=1``, for robots with nq = nv); False
            takes the reference path (a :class:`pcontrol.State` per stage). Both give the
            same trajectories to rounding.

    Raises:
        InvalidInputError: An argument of the wrong type or value (the error names it),
            a controller of other kinematics, a period that is not a multiple of the step.
        SolverNotInstalledError: ``plant_model="mujoco"`` without MuJoCo.
    """

    def __init__(
        self,
        plant: Robot,
        controller: Controller,
        *,
        plant_step: float = 1e-3,
        plant_model: str = "reduced",
        baumgarte: tuple[float, float] | None = (400.0, 40.0),
        continuous: bool = False,
        measure_force: bool = True,
        faults: Faults | None = None,
        wrenches: ExternalWrench | list[ExternalWrench] | None = None,
        jit: bool | None = None,
    ) -> None:
        if not isinstance(plant, Robot):
            raise InvalidInputError(
                f"plant must be a pcontrol.Robot (the true robot), got {type(plant).__name__}",
                name="plant",
                expected="Robot",
                received=type(plant).__name__,
            )
        plant_model = as_choice(plant_model, "plant_model", PLANT_MODELS)
        continuous = as_flag(continuous, "continuous")
        protocol = ContinuousController if continuous else Controller
        if not isinstance(controller, protocol):
            needs = "robot, period, reset(), step(t, q, v, force)" + (
                ", internal_state, evaluate(t, state, force, x), project(x)" if continuous else ""
            )
            raise InvalidInputError(
                f"controller must implement pcontrol.{protocol.__name__} ({needs}), got "
                f"{type(controller).__name__}",
                name="controller",
                expected=protocol.__name__,
                received=type(controller).__name__,
            )
        robot = controller.robot
        if (
            not isinstance(robot, Robot)
            or plant.joint_names != robot.joint_names
            or plant.m != robot.m
            or plant.n_a != robot.n_a
        ):
            raise InvalidInputError(
                "the controller's robot and the plant must have the same kinematics (joints, "
                "degrees of freedom, actuators)",
                name="controller",
                expected=plant.joint_names,
                received=getattr(robot, "joint_names", type(robot).__name__),
            )
        period = as_period(controller.period, "controller.period")
        plant_step = as_period(plant_step, "plant_step")
        ratio = 1.0 if continuous else period / plant_step
        if not continuous and (abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1):
            raise InvalidInputError(
                f"the controller period {period} s must be a whole multiple of the plant step "
                f"{plant_step} s",
                name="plant_step",
                expected="period / k for an integer k >= 1",
                received=plant_step,
            )
        if baumgarte is not None:
            gains = as_vector(baumgarte, 2, "baumgarte", magnitude=LARGEST)
            if np.any(gains < 0):
                raise InvalidInputError(
                    f"baumgarte gains (Kp, Kd) must be >= 0, got {gains.tolist()}",
                    name="baumgarte",
                    expected=">= 0",
                    received=gains,
                )
            baumgarte = (float(gains[0]), float(gains[1]))
        if faults is not None and not isinstance(faults, Faults):
            raise InvalidInputError(
                f"faults must be a pcontrol.Faults or None, got {type(faults).__name__}",
                name="faults",
                expected="Faults or None",
                received=repr(faults)[:60],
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
        if plant_model == "mujoco":
            from .mujoco_plant import import_mujoco

            import_mujoco()  # raises SolverNotInstalledError with the pip command
        self.plant = plant
        self.controller = controller
        self.plant_step = plant_step
        self.substeps = round(ratio)
        self.plant_model = plant_model
        self.baumgarte = baumgarte
        self.continuous = continuous
        self.measure_force = as_flag(measure_force, "measure_force")
        self.faults = faults
        self.wrenches = as_wrenches(wrenches)
        field = WrenchField(plant, self.wrenches)  # resolves the frames (UnknownNameError)
        self._wrenches = field if field else None
        jit = optional_flag(jit, "jit")
        self.jit = JIT_ENABLED if jit is None else jit
        self._p_true = plant.parameters
        self._trusted = isinstance(controller, HybridControllerBase)
        self._name = str(getattr(controller, "name", type(controller).__name__))
        trajectory = getattr(controller, "trajectory", None)
        self._reference = None  # logged when a controller's output gives no reference
        if trajectory is not None:
            m = plant.m
            self._reference = lambda t: reference_sample(trajectory, t, m)
        self._now = 0.0

    def __repr__(self) -> str:
        period = "continuous" if self.continuous else f"period={self.controller.period:g}"
        extra = f", wrenches={len(self.wrenches)}" if self.wrenches else ""
        extra += ", faults" if self.faults is not None else ""
        return (
            f"Simulator(plant={self.plant.name!r}, controller={self._name!r}, "
            f"plant_model={self.plant_model!r}, plant_step={self.plant_step:g}, {period}"
            f"{extra}, jit={self.jit})"
        )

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

        A run that cannot go on (the plant left its workspace, a state went non-finite,
        the controller failed) stops there: the result holds the samples up to that
        point and its ``termination`` says why and when (never raised).

        Args:
            duration: Length of the run [s], > 0.
            theta0: Initial independent coordinates (m,); default the controller's
                reference at t = 0 (needed when the controller has no ``trajectory``).
            theta_dot0: Initial velocities (m,); default the reference's (zero without).
            progress: Show a progress bar (tqdm).
            check: Check first that the reference stays inside the workspace.

        Returns:
            The run's time series, metrics and termination.

        Raises:
            InvalidInputError: Arguments of the wrong type, shape or value; a start that
                cannot be assembled; a reference that leaves the workspace (``check``).
        """
        plant, ctrl = self.plant, self.controller
        duration = as_scalar(duration, "duration", minimum=0.0, strict=True, maximum=LARGEST)
        progress = as_flag(progress, "progress")
        check = as_flag(check, "check")
        traj = getattr(ctrl, "trajectory", None)
        period = self.plant_step if self.continuous else float(ctrl.period)
        n_steps = math.floor(duration / period + 1e-9)
        if n_steps + 1 > MAX_SAMPLES:
            raise InvalidInputError(
                f"duration {duration:g} s is {duration / period:.3g} control periods; a run "
                f"logs at most {MAX_SAMPLES:g} samples",
                name="duration",
                expected=f"<= {MAX_SAMPLES * period:g} s",
                received=duration,
            )
        if traj is None and theta0 is None:
            raise InvalidInputError(
                f"controller {self._name!r} has no reference trajectory: give theta0 (the "
                f"{plant.m} independent coordinates to start at)",
                name="theta0",
                expected=(plant.m,),
                received=None,
            )
        if check and traj is not None:
            check_reference(plant, traj, duration, period)
        ref0 = traj(0.0) if traj is not None else None
        start = theta0 if theta0 is not None or ref0 is None else ref0.position
        theta = as_vector(start, plant.m, "theta0", magnitude=LARGEST)
        if theta_dot0 is None:
            theta_dot0 = np.zeros(plant.m) if ref0 is None else ref0.velocity
        theta_dot = as_vector(theta_dot0, plant.m, "theta_dot0", magnitude=LARGEST)
        try:
            self._guess = plant.assemble(theta).q
        except (AssemblyError, SingularConfigurationError) as exc:
            raise InvalidInputError(
                f"the start theta0 = {np.array2string(theta, precision=4)} cannot be assembled "
                f"from the home pose ({exc})",
                name="theta0",
                expected="a start inside the workspace",
                received=theta,
            ) from None
        ctrl.reset()
        self._sensor = Sensor(self.faults)
        self._closure_max = 0.0
        self._now = 0.0
        log = RunLog(plant, getattr(ctrl, "parameters", None))
        termination = Termination("completed", "", n_steps * period)
        try:
            self._loop(theta, theta_dot, n_steps, period, log, progress)
        except RunStopped as stop:
            termination = stop.termination
        settings: dict[str, Any] = {
            "plant_step_s": self.plant_step,
            "control_period_s": None if self.continuous else float(ctrl.period),
            "continuous": self.continuous,
            "plant_model": self.plant_model,
            "integrator": "rk4",
            "duration_s": duration,
            "measure_force": self.measure_force,
        }
        if self.plant_model == "constraint_dynamics":
            settings["baumgarte"] = None if self.baumgarte is None else list(self.baumgarte)
        if self.faults is not None:
            settings["faults"] = {**self.faults.__dict__, "dropped_samples": self._sensor.dropped}
        if self.wrenches:
            settings["wrenches"] = [repr(w) for w in self.wrenches]
        return log.result(self, settings, termination)

    def _loop(self, theta, theta_dot, n_steps, period, log, progress) -> None:
        """The loop of this plant and control mode (:mod:`pcontrol.simulation.loops`)."""
        supported = self.jit and compiled_plant_supported(self.plant)
        if self.plant_model == "mujoco":
            self._run_mujoco(theta, theta_dot, n_steps, period, log, progress)
        elif self.plant_model == "constraint_dynamics":
            run = self._run_constraint_compiled if supported else self._run_pinocchio
            run(theta, theta_dot, n_steps, period, log, progress)
        elif self.continuous:
            continuous = self._run_continuous_compiled if supported else self._run_continuous
            continuous(theta, theta_dot, n_steps, log, progress)
        elif supported:
            self._run_reduced_compiled(theta, theta_dot, n_steps, period, log, progress)
        else:
            self._run_sampled(theta, theta_dot, n_steps, period, log, progress)
