"""The robot description: an open kinematic tree, its loop closures and its actuation.

A :class:`Robot` is immutable: a Pinocchio model of the open tree (the URDF), the loop
closures that make it a closed chain (:class:`~pcontrol.model.closures.ClosureKinematics`),
the actuated joints with their torque limits, the choice of independent coordinates and an
assembled home pose. Everything that depends on a configuration lives in
:class:`pcontrol.State` instead; closure kinematics and assembly are delegated to
:mod:`pcontrol.model.closures` and :mod:`pcontrol.model.assembly`.

Conventions (``docs/formulation.md``, "Symbols", and the paper's section 2):

* ``n`` = ``model.nv`` joint velocities (the paper's theta in R^n), ``nq`` positions;
* ``k`` independent closure rows, ``m = n - k`` degrees of freedom;
* ``n_a`` actuated joints, degree of redundancy ``r = n_a - m``;
* indices ``idx_i`` (independent), ``idx_d`` (dependent), ``idx_a`` (actuated) are
  velocity indices; independent and actuated joints are one-DoF joints (``nq = nv = 1``).

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory` and the modules of :mod:`pcontrol.model` below it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import LoopClosureError
from ..trajectory import Sinusoid
from ..validation import (
    as_instance,
    as_names,
    as_text,
    as_vector,
    check_magnitude,
    check_options,
)
from . import assembly
from .assembly import AssemblyResult, CompatibilityResult
from .closure_policy import ClosureTolerance
from .closures import ClosureKinematics, LoopClosure, as_closures
from .coordinates import one_dof_joints, resolve_configuration, resolve_independent
from .limits import add_armature, resolve_torque_limits, selection_matrix
from .parameters import set_model_parameters
from .reference import demonstration_trajectory, resolve_reference
from .robot_description import RobotDescription
from .singularity import SingularityThresholds
from .state import State
from .task_space import TaskSpaceTrajectory

__all__ = ["ROBOT_OPTIONS", "Robot"]

ROBOT_OPTIONS = (
    "independent_joints",
    "torque_limits",
    "armature",
    "home",
    "gravity",
    "name",
    "singularity",
    "source",
    "variants",
    "reference",
    "closure_tolerance",
)
"""The keyword options of :class:`Robot` (and so of :func:`pcontrol.load_robot`)."""


class Robot(RobotDescription):
    """An immutable closed-chain robot: open tree + loop closures + actuation.

    Its read-only description (sizes n, nq, k, m, n_a, r; names; indices; limits; the
    home pose; names to indices) is :class:`~pcontrol.model.robot_description.
    RobotDescription`'s; here: construction, assembly, states and variants.

    Args:
        model: Pinocchio model of the open tree. It is copied.
        closures: The loop closures.
        actuated_joints: Names of the actuated one-DoF joints (their order is the order of
            ``tau_a``); empty for a passive mechanism.
        independent_joints: Names of the m independent coordinates (one-DoF joints). If
            ``None``, chosen among the actuated joints: the combination with the smallest
            condition number of A_d at the home pose (all combinations are tried when there
            are at most 5000, otherwise, or with fewer actuators than m, a column-pivoted
            QR of A picks the dependent ones).
        torque_limits: ``(lower, upper)`` arrays of shape (n_a,) [N m or N], or one
            scalar/array ``effort`` meaning ``(-effort, effort)``. ``None`` takes
            ``model.effortLimit`` of the actuated joints.
        armature: Rotor inertia per actuated joint (n_a,) [kg m^2], added to the model's
            armature. ``None`` keeps the model's.
        home: Guess of the home configuration, as an (nq,) array or a mapping from joint
            names to positions (joints not given are 0). It selects the assembly mode and
            is assembled (Newton on the dependent coordinates) at construction.
        gravity: Gravity vector (3,) [m/s^2]; ``None`` keeps the model's.
        name: Name of the robot.
        singularity: Thresholds for singularity warnings and errors.
        source: Where the robot was loaded from (for messages).
        variants: Names of the variants its description offers (for ``pcontrol info``).
        reference: ``(amplitude, frequency)`` (m,) each [rad or m, rad/s] of the robot's
            demonstration trajectory, sinusoids about the home pose
            (:meth:`reference_trajectory`); default 0.05 and 2, 3, 5, 7, ... rad/s. Or
            ``(amplitude, frequency, frame)``, (6,) each: sinusoids of that frame's pose
            [m, rad] (:mod:`pcontrol.model.reference`).
        closure_tolerance: How far states given in full coordinates may be off the loops
            (:class:`~pcontrol.model.closure_policy.ClosureTolerance`; default: warn above
            1e-6, raise above 1e-2 [m or rad], for the closure residual and for |A v|).

    Raises:
        RobotDescriptionError: On unknown names, closures between frames of one body,
            dependent closure rows, independent coordinates that do not parametrise the
            loops, or a loop that cannot close near the home guess
            (:class:`~pcontrol.errors.LoopClosureError`).
        InvalidInputError: A malformed argument (each is checked, :mod:`pcontrol.validation`)
            or an unknown option (the error lists :data:`ROBOT_OPTIONS`).

    Fewer actuators than degrees of freedom (n_a < m, even none) make a valid robot: an
    under-actuated or passive mechanism, with kinematics, dynamics, forward dynamics and
    simulation (:class:`pcontrol.OpenLoop`); the controllers that set every generalised
    force refuse it.
    """

    def __init__(
        self,
        model: pin.Model,
        closures: Sequence[LoopClosure],
        actuated_joints: Sequence[str],
        *,
        independent_joints: Sequence[str] | None = None,
        torque_limits: float
        | Sequence[float]
        | tuple[Sequence[float], Sequence[float]]
        | None = None,
        armature: Sequence[float] | None = None,
        home: np.ndarray | Sequence[float] | Mapping[str, float] | None = None,
        gravity: Sequence[float] | None = None,
        name: str | None = None,
        singularity: SingularityThresholds | None = None,
        source: str | None = None,
        variants: Sequence[str] = (),
        reference: tuple[Sequence[float], Sequence[float]] | None = None,
        closure_tolerance: ClosureTolerance | None = None,
        **unknown: Any,
    ) -> None:
        check_options(unknown, ROBOT_OPTIONS, "Robot")
        model = as_instance(model, pin.Model, "model", "a pinocchio.Model")
        closures = as_closures(closures)
        self._model = pin.Model(model)
        self._name = (model.name or "robot") if name is None else as_text(name, "name")
        self._source = None if source is None else as_text(source, "source")
        self._variants = as_names(variants, "variants", minimum=0)
        self._singularity = _option(singularity, SingularityThresholds, "singularity")
        self._closure_tolerance = _option(closure_tolerance, ClosureTolerance, "closure_tolerance")
        where = f"robot {self._name!r}" + (f" ({source})" if source else "")
        if gravity is not None:
            self._model.gravity.linear = check_magnitude(
                as_vector(gravity, 3, "gravity"), "gravity", unit="m/s^2"
            )

        # --- actuation --------------------------------------------------------------
        # may be empty: a passive mechanism
        self._actuated = as_names(actuated_joints, "actuated_joints", minimum=0)
        indices = one_dof_joints(self._model, self._actuated, "actuated_joints", where)
        self._idx_a = np.array([v for v, _ in indices], dtype=int)
        self._qidx_a = np.array([q for _, q in indices], dtype=int)
        add_armature(self._model, self._idx_a, armature, where)
        self._tau_lower, self._tau_upper = resolve_torque_limits(
            torque_limits, np.asarray(self._model.effortLimit)[self._idx_a], self._actuated, where
        )

        # --- closures ---------------------------------------------------------------
        self._data = self._model.createData()
        self._kinematics = ClosureKinematics(self._model, closures, where)
        self._k = self._kinematics.k
        n = self._model.nv
        self._m = n - self._k
        if self._m < 1:
            raise LoopClosureError(
                f"{where}: the closures have {self._k} independent rows for {n} joints: "
                "no degree of freedom is left (over-constrained mechanism)",
                k=self._k,
                n=n,
            )
        # --- home: onto the manifold, rank, independent coordinates, assembly ---------
        q_guess = resolve_configuration(self._model, home, "home", where)
        q0, a_home = assembly.close_loops(self._model, self._kinematics, q_guess, self._data, where)
        self._independent, self._idx_i, self._qidx_i, self._idx_d = resolve_independent(
            self._model,
            a_home,
            independent_joints,
            self._idx_a,
            self._actuated,
            self._k,
            self._singularity,
            where,
        )
        self._S = selection_matrix(n, self._idx_a)  # (n, n_a): tau = S tau_a
        # keep the guess's independent values exactly
        q0[self._qidx_i] = q_guess[self._qidx_i]
        self._home = self.assemble(q_guess[self._qidx_i], guess=q0).q
        self._home.setflags(write=False)
        self._reference = resolve_reference(self._model, reference, self._m, where)

    def reference_trajectory(self) -> Sinusoid | TaskSpaceTrajectory:
        """The robot's demonstration trajectory, inside its workspace, from the home pose.

        Sinusoids of the independent coordinates about the home pose (the seed robot's is
        the paper's section 5 trajectory), or, when the description names a frame (the
        Stewart platforms' platform, the dual arm's box), sinusoids of that frame's pose
        about its home pose through the inverse kinematics (a
        :class:`~pcontrol.TaskSpaceTrajectory`); amplitudes and frequencies from the
        description.
        """
        return demonstration_trajectory(self, self._reference)

    # ------------------------------------------------------------------ variants
    def _replace(self, **changes: Any) -> Robot:
        """A robot built with this one's arguments, some changed (internal)."""
        kwargs = {name: getattr(self, attribute) for name, attribute in _ARGUMENTS.items()}
        kwargs["torque_limits"] = (self._tau_lower, self._tau_upper)
        kwargs.update(changes)
        model, closures = kwargs.pop("model"), kwargs.pop("closures")
        return Robot(model, closures, kwargs.pop("actuated_joints"), **kwargs)

    def with_parameters(self, p: np.ndarray | Sequence[float]) -> Robot:
        """A copy whose bodies and armatures carry the dynamic parameters ``p``.

        Args:
            p: Parameter vector (n_p,) as returned by :attr:`parameters`, physical
                (:func:`~pcontrol.model.parameters.physical_consistency`).

        Raises:
            InvalidInputError: p malformed (not real, wrong length, not finite) or not
                physical.
        """
        model = pin.Model(self._model)
        set_model_parameters(model, p)
        return self._replace(model=model)

    def with_gravity(self, gravity: Sequence[float]) -> Robot:
        """A copy with another gravity vector (3,) [m/s^2] (magnitude <= 1e6)."""
        vector = check_magnitude(as_vector(gravity, 3, "gravity"), "gravity", unit="m/s^2")
        return self._replace(gravity=vector)

    def with_torque_limits(self, limits: Any) -> Robot:
        """A copy with other actuator limits (the constructor's ``torque_limits`` forms).

        ``None`` takes the model's effort limits.
        """
        return self._replace(torque_limits=limits)

    def with_independent_joints(self, joints: Sequence[str]) -> Robot:
        """A copy parametrised by other independent coordinates (m joint names)."""
        return self._replace(independent_joints=as_names(joints, "joints"))

    def with_closure_tolerance(self, tolerance: ClosureTolerance) -> Robot:
        """A copy with another closure policy (:class:`ClosureTolerance`)."""
        return self._replace(
            closure_tolerance=as_instance(tolerance, ClosureTolerance, "tolerance")
        )

    # ------------------------------------------------------------------ kinematics
    def residual(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """Selected closure residual H(q) (k,) [m or rad] at a configuration (nq,)."""
        q = assembly.configuration(self, q, "q")
        pin.framesForwardKinematics(self._model, self._data, q)
        return self._kinematics.residual(self._data)

    def frame_placement(self, q: np.ndarray | Sequence[float], frame: str) -> pin.SE3:
        """World placement of a frame at configuration ``q`` (nq,)."""
        q = assembly.configuration(self, q, "q")
        fid = self.frame_id(frame)
        pin.framesForwardKinematics(self._model, self._data, q)
        return pin.SE3(self._data.oMf[fid])

    def assemble(
        self,
        independent: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-13,
        max_iterations: int = 50,
        max_step: float = 0.5,
        data: pin.Data | None = None,
    ) -> AssemblyResult:
        r"""Solve the closure equations H(q) = 0 for the dependent coordinates.

        Newton's method on the dependent coordinates, :math:`A_d\,\delta q_d = -H`, the
        independent ones held at ``independent``. Steps are limited to ``max_step`` and
        halved while they do not reduce :math:`|H|`, so that the solution stays in the
        assembly mode of the guess: warm-start from the last solution along a motion.
        On return, ``data`` holds the joint Jacobians and frame placements at ``q``
        (:func:`pcontrol.model.assembly.assemble`).

        Args:
            independent: Values of the independent coordinates theta~ (m,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Convergence threshold on max |H| [m or rad], in (0, 1]; the solution
                is accepted at up to 10 x ``tolerance`` when rounding prevents progress.
            max_iterations: Newton iterations before giving up (an integer, 1 .. 10000).
            max_step: Largest change of one dependent coordinate per iteration [rad or
                m], in (0, 1e6].
            data: Pinocchio data to work in (default :attr:`workspace`).

        Returns:
            The assembled configuration (nq,), its residual and the iterations used.

        Raises:
            AssemblyError: No solution found, e.g. an unreachable pose; it carries the final
                residual, the iterations and the last iterate.
            SingularConfigurationError: A_d is exactly singular on the way.
            InvalidInputError: Wrong types, shapes, non-finite values or out of range (the
                coordinates' magnitudes <= 1e6).
        """
        return assembly.assemble(
            self,
            independent,
            guess,
            tolerance=tolerance,
            max_iterations=max_iterations,
            max_step=max_step,
            data=data,
        )

    def actuator_compatibility(
        self,
        actuated: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-9,
        max_iterations: int = 50,
    ) -> CompatibilityResult:
        """Whether all actuated joint positions can hold at once on the closed chain.

        With redundant actuation (r > 0) the n_a actuated positions over-determine the
        m-DOF mechanism; they are compatible only on an r-codimensional subset. Gauss-Newton
        fits the passive coordinates in the least-squares sense.

        Args:
            actuated: Positions of the actuated joints (n_a,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Max closure residual [m or rad] below which they are compatible, in
                (0, 1].
            max_iterations: Gauss-Newton iterations (1 .. 10000).

        Returns:
            Compatibility flag, max closure residual at the fit, and the fitted configuration.
        """
        return assembly.actuator_compatibility(
            self, actuated, guess, tolerance=tolerance, max_iterations=max_iterations
        )

    def assemble_actuated(
        self,
        actuated: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        tolerance: float = 1e-9,
    ) -> AssemblyResult:
        """The configuration at given positions of ALL actuated joints.

        With redundant actuation the n_a positions over-determine the mechanism: they must
        be mutually consistent (:meth:`actuator_compatibility`), which is checked here.

        Args:
            actuated: Positions of the actuated joints (n_a,) [rad or m].
            guess: Starting configuration (nq,); default :attr:`home`.
            tolerance: Largest closure residual accepted [m or rad].

        Raises:
            AssemblyError: The positions are mutually inconsistent (or unreachable): it
                carries the least-squares closure residual and configuration.
        """
        return assembly.assemble_actuated(self, actuated, guess, tolerance=tolerance)

    # ------------------------------------------------------------------ states
    def state(
        self,
        q: np.ndarray | Sequence[float],
        v: np.ndarray | Sequence[float] | None = None,
        *,
        data: pin.Data | None = None,
        closure_tolerance: ClosureTolerance | None = None,
    ) -> State:
        """The configuration-dependent quantities at (q, v) (see :class:`pcontrol.State`).

        (q, v) is checked against the loops (:meth:`pcontrol.State.check_closure`): a
        closure residual or |A v| above the closure tolerance warns, far above it raises.

        Args:
            q: Configuration (nq,), on the closure manifold.
            v: Joint velocities (n,) with A v = 0; default (None) zero.
            data: Pinocchio data to work in (default :attr:`workspace`).
            closure_tolerance: Default :attr:`closure_tolerance`.

        Raises:
            InvalidInputError: Malformed q or v (magnitudes <= 1e6), or a state off the
                loops beyond the closure tolerance's error thresholds.
        """
        return State(self, q, v, data=data, closure_tolerance=closure_tolerance)

    def reduced_state(
        self,
        independent: np.ndarray | Sequence[float],
        independent_velocity: np.ndarray | Sequence[float],
        guess: np.ndarray | Sequence[float] | None = None,
        *,
        data: pin.Data | None = None,
    ) -> State:
        """The state at reduced coordinates (theta~, theta~dot): assembles q, v = J theta~dot.

        Args:
            independent: Independent coordinates theta~ (m,) [rad or m].
            independent_velocity: Their velocities (m,) [rad/s or m/s].
            guess: Assembly guess (nq,) (warm start); default :attr:`home`.
            data: Pinocchio data to work in (default :attr:`workspace`).

        Raises:
            InvalidInputError: Malformed arguments (magnitudes <= 1e6).
            AssemblyError: The loops cannot be closed there.
        """
        qd_i = check_magnitude(
            as_vector(independent_velocity, self._m, "independent_velocity"),
            "independent_velocity",
            unit="rad/s or m/s",
        )
        result = self.assemble(independent, guess, data=data)
        data = self._data if data is None else data
        return State._unchecked(self, result.q, assembly.tangent_velocity(self, data, qd_i), data)


# the constructor's arguments of Robot._replace, from the attributes that hold them
_ARGUMENTS = {
    "model": "_model",
    "closures": "_selected_closures",
    "actuated_joints": "_actuated",
    "independent_joints": "_independent",
    "home": "_home",
    "name": "_name",
    "singularity": "_singularity",
    "source": "_source",
    "variants": "_variants",
    "reference": "_reference",
    "closure_tolerance": "_closure_tolerance",
}


def _option(value: Any, cls: type, name: str) -> Any:
    """``cls()`` for None, else ``value`` checked to be a ``cls`` (internal)."""
    return cls() if value is None else as_instance(value, cls, name)
