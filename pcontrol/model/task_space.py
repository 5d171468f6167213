r"""Task-space references: a frame's pose, turned into the independent coordinates.

Users of parallel robots think in the pose of the platform, not in joint angles. A
:class:`TaskSpace` says which pose is prescribed: the placement of one frame, either

* **spatial** (SE(3)): the position of its origin (world axes) and its orientation, six
  coordinates, or only the position (three); or
* **planar**: its position in a plane (the x, y axes of ``plane``, a ``pin.SE3`` whose z
  axis is the plane's normal) and its angle about the normal, three coordinates, or the
  position only (two); the angle is :math:`\varphi` with :math:`R_p^TR = R_z(\varphi)`, so
  the frame's z axis must stay along the normal (a planar mechanism's links).

The task must fix the mechanism: its dimension is the number of degrees of freedom m.
:class:`TaskSpaceTrajectory` turns a target of that pose, a function of time or samples,
into a :class:`pcontrol.Trajectory` of the independent coordinates, usable wherever a
trajectory is (controllers, :class:`pcontrol.Simulator`):

1. **positions**: Newton's method on the loops and the task together,
   :math:`[H(q);\ e(q)] = 0` over all n velocity coordinates (an n x n system), with steps
   clipped and halved until the residual decreases, warm-started from the solution at the
   nearest earlier-solved time (moved along its velocity and acceleration), and walked by
   continuation in time steps of at most ``max_time_step`` from there, so that the assembly
   mode of the start is kept; :math:`e` is :math:`p - p_d` and
   :math:`R_d\log_3(R_d^TR)` (spatial) or the in-plane position and angle errors (planar);
2. **velocities**: with the frame's LOCAL_WORLD_ALIGNED Jacobian :math:`J_f` (n, 6), the
   task's rows :math:`T` (d, 6) and the embedding Jacobian :math:`J` (``docs/formulation.md``,
   (17)), :math:`(TJ_fJ)\,\dot{\tilde\theta} = T V_d`;
3. **accelerations**: differentiating, with :math:`\dot J_f` from
   ``pin.getFrameJacobianTimeVariation`` and :math:`\dot J` from the :class:`~pcontrol.State`,
   :math:`(TJ_fJ)\,\ddot{\tilde\theta} = T(A_d - J_f\dot J\dot{\tilde\theta} - \dot J_fv)`.

No finite differences are involved. Solutions are cached by time (a control loop and its
workspace check ask for the same instants).

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`, :mod:`pcontrol.model.coordinates`,
:mod:`pcontrol.model.pose_trajectory` (and :class:`pcontrol.Robot` for type hints only).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, cast

import numpy as np
import pinocchio as pin

from ..errors import (
    AssemblyError,
    InvalidInputError,
    SingularConfigurationError,
    UnknownNameError,
)
from ..trajectory import ReferenceSample, SampledTrajectory, check_time
from ..validation import (
    as_choice,
    as_instance,
    as_integer,
    as_scalar,
    as_text,
    as_vector,
    brief,
    check_magnitude,
    check_options,
)
from .coordinates import frame_id
from .pose_trajectory import PoseTrajectory, as_se3
from .robot_description import RobotDescription
from .state import State

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["TaskSpace", "TaskSpaceSample", "TaskSpaceTrajectory"]

# the keyword options of TaskSpaceTrajectory (from_samples passes them on)
_OPTIONS = (
    "plane",
    "components",
    "guess",
    "start_time",
    "max_time_step",
    "tolerance",
    "max_iterations",
)

_ROWS = {
    ("spatial", "pose"): (0, 1, 2, 3, 4, 5),
    ("spatial", "position"): (0, 1, 2),
    ("planar", "pose"): (0, 1, 5),
    ("planar", "position"): (0, 1),
}
_NAMES = {
    ("spatial", "pose"): ("x", "y", "z", "rx", "ry", "rz"),
    ("spatial", "position"): ("x", "y", "z"),
    ("planar", "pose"): ("x", "y", "angle"),
    ("planar", "position"): ("x", "y"),
}
_PLANE_TOLERANCE = 1e-6  # |R_p^T R e_z - e_z| above this: the frame leaves the plane
_MAX_STEPS = 100_000  # continuation steps from a solved instant to a new one (and cached)


class TaskSpace:
    """The prescribed pose of one frame: spatial or planar, pose or position only.

    Args:
        robot: The robot.
        frame: The frame's name (a URDF link, an MJCF body or site...).
        plane: ``None`` for a spatial task; for a planar one the plane's placement
            (``pin.SE3``, (4, 4) or (p, R)): its origin, its x and y axes span the plane,
            its z axis is the normal; ``"xy"`` is the world's xy plane.
        components: ``"pose"`` (spatial: x y z rx ry rz; planar: x y angle) or
            ``"position"`` (x y z; x y). Default: the one of dimension m.

    Raises:
        UnknownNameError: No such frame.
        InvalidInputError: Not a robot, a frame name that is not a string, a plane that is
            neither ``"xy"`` nor a placement, unknown components, or a task whose
            dimension is not m.
    """

    def __init__(
        self,
        robot: Robot,
        frame: str,
        *,
        plane: Any = None,
        components: str | None = None,
    ) -> None:
        robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
        self.robot = robot
        self.frame = frame
        self.frame_id = frame_id(robot.model, frame, robot.name)
        self.kind = "spatial" if plane is None else "planar"
        if isinstance(plane, str):
            if plane != "xy":
                raise InvalidInputError(
                    f"unknown plane {plane!r}; give 'xy' or the plane's placement (pin.SE3)",
                    name="plane",
                    expected="'xy' or SE3",
                    received=plane,
                )
            self.plane: pin.SE3 | None = pin.SE3.Identity()
        else:
            self.plane = None if plane is None else as_se3(plane, "plane")
        choices = [c for (kind, c) in _ROWS if kind == self.kind]
        if components is None:
            fitting = [c for c in choices if len(_ROWS[self.kind, c]) == robot.m]
            components = fitting[0] if fitting else "pose"
        as_choice(components, "components", choices)
        self.components = components
        self.names = _NAMES[self.kind, components]
        self.dimension = len(self.names)
        if self.dimension != robot.m:
            raise InvalidInputError(
                f"a {self.kind} {components} task of frame {frame!r} has {self.dimension} "
                f"coordinates {self.names}, but {robot.name} has m = {robot.m} degrees of "
                "freedom: the task must fix all of them (choose the components or the plane "
                "accordingly)",
                name="components",
                expected=robot.m,
                received=self.dimension,
            )
        rows = np.array(_ROWS[self.kind, components])
        rotate = np.eye(6)
        if self.plane is not None:
            rotate[:3, :3] = rotate[3:, 3:] = self.plane.rotation.T
        # task velocity coordinates = T @ (linear velocity, angular velocity) (world axes)
        self.T = rotate[rows]

    def __repr__(self) -> str:
        return f"TaskSpace({self.frame!r}, {self.kind}, {self.names})"

    # ------------------------------------------------------------------ poses
    def pose(self, placement: pin.SE3) -> pin.SE3 | np.ndarray:
        """The task's view of a frame placement: the SE3 (spatial) or (x, y[, angle]) (planar).

        Raises:
            InvalidInputError: Not a placement, or a planar task whose frame's z axis is not
                along the normal.
        """
        placement = as_se3(placement, "placement")
        if self.plane is None:
            return placement
        local = self.plane.actInv(placement)
        R = local.rotation
        if abs(R[2, 2] - 1.0) > _PLANE_TOLERANCE:
            raise InvalidInputError(
                f"frame {self.frame!r} is not in the task's plane: its z axis makes an angle "
                f"of {np.arccos(np.clip(R[2, 2], -1, 1)):.3g} rad with the plane's normal; a "
                "planar task needs the frame to rotate about the normal only (give the plane "
                "so that its z axis is the normal, or use a spatial task)",
                name="plane",
                expected="frame z along the plane normal",
                received=float(R[2, 2]),
            )
        values = [local.translation[0], local.translation[1], np.arctan2(R[1, 0], R[0, 0])]
        return np.array(values[: self.dimension])

    def target(self, value: Any) -> pin.SE3 | np.ndarray:
        """A target pose checked: an SE3 (spatial) or an array of d values (planar)."""
        if self.plane is None:
            return as_se3(value, "target pose")
        return check_magnitude(as_vector(value, self.dimension, "target pose"), "target pose")

    def rates(self, value: Any, name: str = "rates") -> np.ndarray:
        """Task velocity or acceleration coordinates (d,) from a target's (6,) or (d,) values.

        Args:
            value: Spatial: (6,) LOCAL_WORLD_ALIGNED values; planar: (d,) [m/s, rad/s or
                their derivatives], magnitudes <= 1e6.
            name: What they are, for the errors (e.g. ``"target velocity"``).

        Raises:
            InvalidInputError: Malformed values, or a name that is not a non-empty string.
        """
        name = as_text(name, "name")
        if self.plane is not None:
            return check_magnitude(as_vector(value, self.dimension, name), name)
        return self.T @ check_magnitude(as_vector(value, 6, name), name)

    def error(self, data: pin.Data, target: pin.SE3 | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Task error e (d,) and its Jacobian de/dq (d, n), from data holding joint Jacobians.

        Spatial: :math:`e = [p - p_d;\ R_d\log_3(R_d^TR)]`, Jacobian
        :math:`[J_v;\ R_d\,\mathrm{Jlog}_3(R_d^TR)R^TJ_\omega]`; planar: the in-plane
        position error and the angle error wrapped into (-pi, pi], Jacobian :math:`TJ_f`.
        """
        model = self.robot.model
        placement = data.oMf[self.frame_id]
        J = pin.getFrameJacobian(model, data, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        if self.plane is not None:
            e = self.pose(placement) - target
            if self.dimension == 3:
                e[2] = (e[2] + np.pi) % (2.0 * np.pi) - np.pi
            return e, self.T @ J
        pose = cast(pin.SE3, target)  # spatial: self.target gave an SE3
        R, R_d = placement.rotation, pose.rotation
        relative = R_d.T @ R
        e = np.concatenate([placement.translation - pose.translation, R_d @ pin.log3(relative)])
        de = np.vstack([J[:3], R_d @ pin.Jlog3(relative) @ R.T @ J[3:]])
        rows = list(_ROWS[self.kind, self.components])
        return e[rows], de[rows]


class TaskSpaceSample(NamedTuple):
    """One solved instant of a task-space reference.

    Attributes:
        t: Time [s].
        reference: Independent coordinates, velocities, accelerations (m,) each.
        q: Configuration (nq,) (loops closed, task met).
        v: Joint velocities (n,) (A v = 0).
        q_ddot: Joint accelerations (n,).
        residual: max |[H; e]| at q [m or rad].
        iterations: Newton iterations of this instant.
    """

    t: float
    reference: ReferenceSample
    q: np.ndarray
    v: np.ndarray
    q_ddot: np.ndarray
    residual: float
    iterations: int


class TaskSpaceTrajectory:
    r"""A target pose of a frame, as a trajectory of the independent coordinates.

    Args:
        robot: The robot.
        task: A :class:`TaskSpace`, or a frame name (a spatial task, or planar with
            ``plane``).
        target: t [s] -> (pose, velocity, acceleration): spatial, a pose (``pin.SE3``,
            (4, 4) or (p, R)) and (6,) LOCAL_WORLD_ALIGNED velocity and acceleration
            (a :class:`~pcontrol.model.pose_trajectory.PoseTrajectory`); planar, arrays
            (d,) of the task coordinates (x, y[, angle]) [m, rad] and their derivatives (any
            :class:`pcontrol.Trajectory` of size d).
        plane: For a frame name: the plane of a planar task (see :class:`TaskSpace`).
        components: For a frame name: ``"pose"`` or ``"position"``.
        guess: Configuration (nq,) whose assembly mode is kept; default the robot's home.
        start_time: The instant solved first, from ``guess`` [s]; every other instant is
            reached from it by continuation in time.
        max_time_step: Largest time step of the continuation between a cached solution and
            a new instant [s], > 0.
        tolerance: Newton's target on max |[H; e]| [m or rad], in (0, 1].
        max_iterations: Newton iterations per instant, 1 .. 10000.

    Attributes:
        size: m, as for any trajectory of the independent coordinates.

    Calling it at t [s] gives a :class:`pcontrol.ReferenceSample`; :meth:`solve` gives the
    full :class:`TaskSpaceSample`.
    """

    def __init__(
        self,
        robot: Robot,
        task: TaskSpace | str,
        target: Callable[[float], Any],
        *,
        plane: Any = None,
        components: str | None = None,
        guess: np.ndarray | Sequence[float] | None = None,
        start_time: float = 0.0,
        max_time_step: float = 0.02,
        tolerance: float = 1e-13,
        max_iterations: int = 50,
    ) -> None:
        robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
        if isinstance(task, str):
            try:
                task = TaskSpace(robot, task, plane=plane, components=components)
            except UnknownNameError as exc:  # the frame name came as ``task``
                raise exc.relocate(suffix=" (task: a TaskSpace or a frame name)") from None
        else:
            as_instance(task, TaskSpace, "task", "a TaskSpace or a frame name")
            if task.robot is not robot:
                raise InvalidInputError(
                    "the task belongs to another robot", name="task", received=task.robot.name
                )
        if not callable(target):
            raise InvalidInputError(
                "target must be a function of time returning (pose, velocity, acceleration)",
                name="target",
                expected="callable",
                received=type(target).__name__,
            )
        max_time_step = as_scalar(max_time_step, "max_time_step", minimum=0.0, strict=True)
        self.robot, self.task, self.target = robot, task, target
        self.size = robot.m
        self.max_time_step = max_time_step
        self.start_time = check_time(start_time, "start_time")
        self.tolerance = as_scalar(tolerance, "tolerance", minimum=0.0, strict=True, maximum=1.0)
        self.max_iterations = as_integer(
            max_iterations, "max_iterations", minimum=1, maximum=10_000
        )
        self._guess = np.array(
            robot.home
            if guess is None
            else check_magnitude(as_vector(guess, robot.nq, "guess"), "guess", unit="rad or m")
        )
        self._data = robot.model.createData()
        self._times: list[float] = []
        self._cache: dict[float, TaskSpaceSample] = {}

    @classmethod
    def from_samples(
        cls,
        robot: Robot,
        task: TaskSpace | str,
        times: Sequence[float],
        poses: Sequence[Any],
        *,
        boundary: str = "clamped",
        **options: Any,
    ) -> TaskSpaceTrajectory:
        """A C2 spline through pose samples (see the class for ``task`` and ``options``).

        Args:
            robot: The robot.
            task: A :class:`TaskSpace` or a frame name.
            times: Strictly increasing times (N,) [s].
            poses: Spatial: N poses (:meth:`PoseTrajectory.from_samples`); planar: an
                (N, d) array of task coordinates (:class:`pcontrol.SampledTrajectory`).
            boundary: The spline's end conditions (default ``"clamped"``: at rest).
            **options: ``plane``, ``components``, ``guess``, ``start_time``,
                ``max_time_step``, ``tolerance``, ``max_iterations`` (the constructor's);
                any other is refused, listing these.
        """
        check_options(options, _OPTIONS, "TaskSpaceTrajectory.from_samples")
        planar = options.get("plane") is not None or (
            isinstance(task, TaskSpace) and task.kind == "planar"
        )
        if planar:
            try:
                target: Any = SampledTrajectory(times, poses, boundary)
            except InvalidInputError as exc:
                if exc.context.get("name") == "positions":  # SampledTrajectory's name of poses
                    raise exc.relocate(prefix="poses", name="poses") from None
                raise
        else:
            target = PoseTrajectory.from_samples(times, poses, boundary)
        return cls(robot, task, target, **options)

    def __repr__(self) -> str:
        return (
            f"TaskSpaceTrajectory({self.robot.name!r}, {self.task!r}, size={self.size}, "
            f"solved instants={len(self._times)})"
        )

    def __call__(self, t: float) -> ReferenceSample:
        """The independent coordinates' reference at time t [s] (copies)."""
        ref = self.solve(t).reference
        return ReferenceSample(ref.position.copy(), ref.velocity.copy(), ref.acceleration.copy())

    # ------------------------------------------------------------------ solving
    def solve(self, t: float) -> TaskSpaceSample:
        """The configuration, velocities and accelerations that realise the target at t.

        Raises:
            AssemblyError: The pose is unreachable (or the assembly mode cannot be kept):
                with ``t`` [s], ``residual`` [m or rad], ``iterations`` and ``q``.
            SingularConfigurationError: The task Jacobian T J_f J is singular there.
            InvalidInputError: t not a finite real number, more than 100000 continuation
                steps (``max_time_step``) from the nearest solved instant, or a target that
                is not a pose with (6,) velocity and acceleration (planar: (d,) arrays).
        """
        t = check_time(t)
        hit = self._cache.get(t)
        if hit is not None:
            return hit
        if not self._times:
            self._store(self._instant(self.start_time, self._guess, None))
        i = bisect.bisect_left(self._times, t)
        near = min(
            (self._times[j] for j in (i - 1, i) if 0 <= j < len(self._times)),
            key=lambda s: abs(s - t),
        )
        sample = self._cache[near]
        span = abs(t - near) / self.max_time_step  # inf when t - near overflows
        if not span <= _MAX_STEPS:
            raise InvalidInputError(
                f"t = {t:g} s is {abs(t - near):.3g} s from the nearest solved instant "
                f"({near:g} s): more than {_MAX_STEPS} continuation steps of max_time_step "
                f"= {self.max_time_step:g} s; solve nearer instants first, or start the "
                "trajectory (start_time) or take its steps (max_time_step) nearer",
                name="t",
                expected=f"|t - {near:g}| <= {_MAX_STEPS} max_time_step",
                received=t,
            )
        steps = int(np.ceil(span - 1e-9))
        for s in np.linspace(near, t, steps + 1)[1:]:
            sample = self._store(self._instant(float(s), sample.q, sample))
        return sample

    def _store(self, sample: TaskSpaceSample) -> TaskSpaceSample:
        if len(self._times) >= _MAX_STEPS:  # bounded memory: keep the latest solution only
            self._times, self._cache = [], {}
        bisect.insort(self._times, sample.t)
        self._cache[sample.t] = sample
        return sample

    def _instant(
        self, t: float, q0: np.ndarray, previous: TaskSpaceSample | None
    ) -> TaskSpaceSample:
        """Solve one instant from q0 (predicted along the previous solution's motion)."""
        robot, task = self.robot, self.task
        sample = self.target(t)
        if not isinstance(sample, tuple) or len(sample) != 3:
            raise InvalidInputError(
                f"the target at t = {t:g} s must give (pose, velocity, acceleration), got "
                f"{type(sample).__name__} {brief(sample)}",
                name="target",
                expected="(pose, velocity, acceleration)",
                received=type(sample).__name__,
            )
        pose, velocity, acceleration = sample
        goal = task.target(pose)
        if previous is not None:
            dt = t - previous.t
            q0 = pin.integrate(
                robot.model, previous.q, dt * previous.v + 0.5 * dt * dt * previous.q_ddot
            )
        q, residual, iterations = self._newton(q0, goal)
        if not residual <= 10.0 * self.tolerance:
            raise AssemblyError(
                f"{robot.name}: the target pose of frame {task.frame!r} at t = {t:.6g} s is "
                f"unreachable from the assembly mode of the trajectory (loop and task residual "
                f"{residual:.3g} after {iterations} Newton iterations)",
                residual=residual,
                iterations=iterations,
                q=q,
                t=t,
            )
        model, data, fid = robot.model, self._data, task.frame_id
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        J_f = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        state0 = State._unchecked(robot, q, np.zeros(robot.n), data)
        J_task = task.T @ J_f @ state0.J
        cond = np.linalg.cond(J_task)
        if not cond < robot.singularity.error:
            raise SingularConfigurationError(
                f"{robot.name}: the task Jacobian of frame {task.frame!r} is singular at "
                f"t = {t:.6g} s (condition number {cond:.3g}): the task does not determine the "
                "independent coordinates there",
                kind="task",
                condition=float(cond),
                threshold=robot.singularity.error,
                t=t,
            )
        theta_dot = np.linalg.solve(J_task, task.rates(velocity, "target velocity"))
        v = state0.J @ theta_dot
        state = State._unchecked(robot, q, v, data)
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        J_f_dot = pin.getFrameJacobianTimeVariation(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        drift = task.T @ (J_f @ (state.J_dot @ theta_dot) + J_f_dot @ v)
        theta_ddot = np.linalg.solve(
            J_task, task.rates(acceleration, "target acceleration") - drift
        )
        q_ddot = state.J @ theta_ddot + state.J_dot @ theta_dot
        reference = ReferenceSample(q[robot.qidx_i].copy(), theta_dot, theta_ddot)
        return TaskSpaceSample(t, reference, q, v, q_ddot, residual, iterations)

    def _newton(self, q: np.ndarray, goal: Any) -> tuple[np.ndarray, float, int]:
        """Newton on [H(q); e(q)] = 0 over all coordinates, clipped and halved steps."""
        robot, task, data = self.robot, self.task, self._data
        model, kinematics = robot.model, robot.kinematics

        def evaluate(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            pin.computeJointJacobians(model, data, x)
            pin.updateFramePlacements(model, data)
            e, de = task.error(data, goal)
            return np.concatenate([kinematics.residual(data), e]), de

        f, de = evaluate(q)
        err, norm, it = float(np.abs(f).max()), float(np.linalg.norm(f)), 0
        while err > self.tolerance and it < self.max_iterations:
            it += 1
            jac = np.vstack([kinematics.jacobian(data), de])
            try:
                step = np.linalg.solve(jac, f)
            except np.linalg.LinAlgError:
                break
            biggest = float(np.abs(step).max())
            if biggest > 0.5:
                step *= 0.5 / biggest
            for _ in range(20):
                q_new = pin.integrate(model, q, -step)
                f_new, de_new = evaluate(q_new)
                norm_new = float(np.linalg.norm(f_new))
                if norm_new < norm or norm < 1e-10:  # better, or at the rounding floor
                    break
                step *= 0.5
            if not norm_new < norm:
                break
            q, f, de, norm = q_new, f_new, de_new, norm_new
            err = float(np.abs(f).max())
        return q, err, it
