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

Names to indices: :meth:`Robot.q_index`, :meth:`Robot.v_index` and :meth:`Robot.frame_id`
(logic in :mod:`pcontrol.model.coordinates`).

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory` and the modules of :mod:`pcontrol.model` below it (closures,
coordinates, assembly, singularity, parameters, reference, state).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, LoopClosureError, RobotDescriptionError
from ..trajectory import Sinusoid
from ..validation import as_vector
from . import assembly, coordinates
from .assembly import AssemblyResult, CompatibilityResult
from .closures import ClosureKinematics, LoopClosure
from .coordinates import choose_independent, one_dof_indices, resolve_configuration
from .limits import resolve_torque_limits
from .parameters import model_parameters, parameter_names, set_model_parameters
from .reference import demonstration_trajectory, resolve_reference
from .singularity import SingularityThresholds
from .state import State
from .task_space import TaskSpaceTrajectory

__all__ = ["Robot"]


class Robot:
    """An immutable closed-chain robot: open tree + loop closures + actuation.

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

    Raises:
        RobotDescriptionError: On unknown names, closures between frames of one body,
            dependent closure rows, independent coordinates that do not parametrise the
            loops, or a loop that cannot close near the home guess
            (:class:`~pcontrol.errors.LoopClosureError`).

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
    ) -> None:
        self._model = pin.Model(model)
        self._name = name or model.name or "robot"
        self._source = source
        self._variants = tuple(variants)
        self._singularity = singularity or SingularityThresholds()
        where = f"robot {self._name!r}" + (f" ({source})" if source else "")
        if gravity is not None:
            self._model.gravity.linear = as_vector(gravity, 3, "gravity")

        # --- actuation --------------------------------------------------------------
        self._actuated = tuple(actuated_joints)  # may be empty: a passive mechanism
        if len(set(self._actuated)) != len(self._actuated):
            raise RobotDescriptionError(
                f"{where}: actuated joints repeated: {self._actuated}", robot=self._name
            )
        indices = [one_dof_indices(self._model, j, where) for j in self._actuated]
        self._idx_a = np.array([v for v, _ in indices], dtype=int)
        self._qidx_a = np.array([q for _, q in indices], dtype=int)
        if armature is not None:
            arm = as_vector(armature, len(self._actuated), "armature")
            if np.any(arm < 0):
                raise InvalidInputError(
                    f"{where}: armature must be >= 0, got {arm}",
                    name="armature",
                    expected=">= 0",
                    received=arm,
                )
            self._model.armature[self._idx_a] += arm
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
        if independent_joints is None:
            independent_joints = choose_independent(
                self._model, a_home, self._idx_a, self._actuated, self._m, self._singularity.warn
            )
        self._independent = tuple(independent_joints)
        if len(self._independent) != self._m or len(set(self._independent)) != self._m:
            raise RobotDescriptionError(
                f"{where}: {len(self._independent)} independent coordinates given "
                f"({self._independent}); the mechanism has m = n - k = {n} - {self._k} = "
                f"{self._m} degrees of freedom and needs m distinct ones",
                m=self._m,
                received=self._independent,
            )
        indices = [one_dof_indices(self._model, j, where) for j in self._independent]
        self._idx_i = np.array([v for v, _ in indices])
        self._qidx_i = np.array([q for _, q in indices])
        independent_set = set(self._idx_i.tolist())
        self._idx_d = np.array([i for i in range(n) if i not in independent_set])
        cond = float(np.linalg.cond(a_home[:, self._idx_d]))
        if not np.isfinite(cond) or cond > self._singularity.error:
            raise RobotDescriptionError(
                f"{where}: the independent coordinates {self._independent} do not parametrise "
                f"the loops at the home pose (condition number of A_d {cond:.3g}); choose "
                "joints whose motion is not fixed by the others",
                independent=self._independent,
                condition=cond,
            )
        # the actuation selection matrix S (n, n_a): tau = S tau_a
        self._S = np.zeros((n, len(self._actuated)))
        self._S[self._idx_a, np.arange(len(self._actuated))] = 1.0
        self._S.setflags(write=False)
        # keep the guess's independent values exactly
        q0[self._qidx_i] = q_guess[self._qidx_i]
        self._home = self.assemble(q_guess[self._qidx_i], guess=q0).q
        self._home.setflags(write=False)
        self._reference = resolve_reference(self._model, reference, self._m, where)

    # ------------------------------------------------------------------ description
    @property
    def name(self) -> str:
        """Name of the robot."""
        return self._name

    @property
    def source(self) -> str | None:
        """Path (or description) the robot was loaded from."""
        return self._source

    @property
    def variants(self) -> tuple[str, ...]:
        """Variants offered by the robot's description file."""
        return self._variants

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model of the open tree (treat as read-only)."""
        return self._model

    @property
    def workspace(self) -> pin.Data:
        """The robot's shared Pinocchio data, used by states built without one.

        Not thread-safe: give each thread its own ``model.createData()``.
        """
        return self._data

    @property
    def closures(self) -> tuple[LoopClosure, ...]:
        """The loop closures."""
        return self._kinematics.closures

    @property
    def closure_rows(self) -> tuple[tuple[str, ...], ...]:
        """Selected rows of each closure (names, world axes)."""
        return self._kinematics.row_names

    @property
    def closure_row_indices(self) -> tuple[np.ndarray, ...]:
        """Selected rows of each closure as indices into its 3 (point) or 6 (weld) rows."""
        return self._kinematics.row_indices

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joints of the open tree, in model order (universe excluded)."""
        return tuple(self._model.names)[1:]

    @property
    def actuated_joints(self) -> tuple[str, ...]:
        """Names of the actuated joints, in the order of ``tau_a``."""
        return self._actuated

    @property
    def independent_joints(self) -> tuple[str, ...]:
        """Names of the independent coordinates theta~, in order."""
        return self._independent

    @property
    def n(self) -> int:
        """Number of joint velocities of the open tree."""
        return int(self._model.nv)

    @property
    def nq(self) -> int:
        """Number of joint positions of the open tree."""
        return int(self._model.nq)

    @property
    def k(self) -> int:
        """Number of independent closure rows."""
        return self._k

    @property
    def m(self) -> int:
        """Degrees of freedom of the closed chain, ``n - k``."""
        return self._m

    @property
    def n_a(self) -> int:
        """Number of actuated joints."""
        return len(self._actuated)

    @property
    def r(self) -> int:
        """Degree of redundancy, ``n_a - m`` (negative for an under-actuated mechanism)."""
        return self.n_a - self._m

    @property
    def idx_i(self) -> np.ndarray:
        """Velocity indices of the independent coordinates (m,)."""
        return self._idx_i

    @property
    def idx_d(self) -> np.ndarray:
        """Velocity indices of the dependent coordinates (k,)."""
        return self._idx_d

    @property
    def idx_a(self) -> np.ndarray:
        """Velocity indices of the actuated joints (n_a,)."""
        return self._idx_a

    @property
    def qidx_i(self) -> np.ndarray:
        """Position indices of the independent coordinates (m,)."""
        return self._qidx_i

    @property
    def qidx_a(self) -> np.ndarray:
        """Position indices of the actuated joints (n_a,)."""
        return self._qidx_a

    @property
    def S(self) -> np.ndarray:
        """Actuation selection matrix (n, n_a): ``tau = S tau_a``."""
        return self._S

    @property
    def torque_lower(self) -> np.ndarray:
        """Lower actuator limits (n_a,) [N m or N]."""
        return self._tau_lower

    @property
    def torque_upper(self) -> np.ndarray:
        """Upper actuator limits (n_a,) [N m or N]."""
        return self._tau_upper

    @property
    def gravity(self) -> np.ndarray:
        """Gravity vector (3,) [m/s^2]."""
        return np.array(self._model.gravity.linear)

    @property
    def home(self) -> np.ndarray:
        """The assembled home configuration (nq,) (read-only)."""
        return self._home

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

    @property
    def singularity(self) -> SingularityThresholds:
        """Thresholds used for singularity warnings and errors."""
        return self._singularity

    @property
    def parameters(self) -> np.ndarray:
        """Dynamic parameters p of the open tree (see :mod:`pcontrol.model.parameters`)."""
        return model_parameters(self._model)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the entries of :attr:`parameters`."""
        return parameter_names(self._model)

    @property
    def kinematics(self) -> ClosureKinematics:
        """The resolved loop closures: residual, Jacobian and its time variation."""
        return self._kinematics

    def __repr__(self) -> str:
        return (
            f"Robot({self._name!r}, n={self.n}, k={self.k}, m={self.m}, n_a={self.n_a}, r={self.r})"
        )

    # ------------------------------------------------------------------ variants
    def _replace(self, **changes) -> Robot:
        kwargs = dict(
            model=self._model,
            closures=self._kinematics.selected(),
            actuated_joints=self._actuated,
            independent_joints=self._independent,
            torque_limits=(self._tau_lower, self._tau_upper),
            home=self._home,
            gravity=None,
            name=self._name,
            singularity=self._singularity,
            source=self._source,
            variants=self._variants,
            reference=self._reference,
        )
        kwargs.update(changes)
        model = kwargs.pop("model")
        closures = kwargs.pop("closures")
        actuated = kwargs.pop("actuated_joints")
        return Robot(model, closures, actuated, **kwargs)

    def with_parameters(self, p: np.ndarray | Sequence[float]) -> Robot:
        """A copy whose bodies and armatures carry the dynamic parameters ``p``.

        Args:
            p: Parameter vector (n_p,) as returned by :attr:`parameters`.
        """
        model = pin.Model(self._model)
        set_model_parameters(model, p)
        return self._replace(model=model)

    def with_gravity(self, gravity: Sequence[float]) -> Robot:
        """A copy with another gravity vector (3,) [m/s^2]."""
        return self._replace(gravity=gravity)

    def with_torque_limits(self, limits) -> Robot:
        """A copy with other actuator limits (same forms as the constructor's)."""
        return self._replace(torque_limits=limits)

    def with_independent_joints(self, joints: Sequence[str]) -> Robot:
        """A copy parametrised by other independent coordinates."""
        return self._replace(independent_joints=tuple(joints))

    # ------------------------------------------------------------------ kinematics
    def residual(self, q: np.ndarray | Sequence[float]) -> np.ndarray:
        """Selected closure residual H(q) (k,) [m or rad] at a configuration (nq,)."""
        q = as_vector(q, self.nq, "q")
        pin.framesForwardKinematics(self._model, self._data, q)
        return self._kinematics.residual(self._data)

    def q_index(self, joint: str) -> int | slice:
        """A joint's entries of q (nq,): an int (one coordinate) or a slice (UnknownNameError).

        A URDF ``continuous`` joint has two (cos, sin), a spherical one four (a quaternion).
        """
        return coordinates.q_index(self._model, joint, self._name)

    def v_index(self, joint: str) -> int | slice:
        """A joint's entries of v (n,) and tau: an int (one DoF) or a slice (UnknownNameError)."""
        return coordinates.v_index(self._model, joint, self._name)

    def frame_id(self, frame: str) -> int:
        """The Pinocchio id of a frame, for ``data.oMf[id]`` (UnknownNameError if none)."""
        return coordinates.frame_id(self._model, frame, self._name)

    def frame_placement(self, q: np.ndarray | Sequence[float], frame: str) -> pin.SE3:
        """World placement of a frame at configuration ``q`` (nq,)."""
        q = as_vector(q, self.nq, "q")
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
            tolerance: Convergence threshold on max |H| [m or rad]; the solution is accepted
                at up to 10 x ``tolerance`` when rounding prevents further progress.
            max_iterations: Newton iterations before giving up.
            max_step: Largest change of one dependent coordinate per iteration [rad or m].
            data: Pinocchio data to work in (default :attr:`workspace`).

        Returns:
            The assembled configuration (nq,), its residual and the iterations used.

        Raises:
            AssemblyError: No solution found, e.g. an unreachable pose; it carries the final
                residual, the iterations and the last iterate.
            SingularConfigurationError: A_d is exactly singular on the way.
            InvalidInputError: Wrong shapes or non-finite values.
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
            tolerance: Max closure residual [m or rad] below which they are compatible.
            max_iterations: Gauss-Newton iterations.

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
    ) -> State:
        """The configuration-dependent quantities at (q, v) (see :class:`pcontrol.State`).

        Args:
            q: Configuration (nq,), on the closure manifold.
            v: Joint velocities (n,) with A v = 0; default zero.
            data: Pinocchio data to work in (default :attr:`workspace`).
        """
        return State(self, q, v, data=data)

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
            independent: Independent coordinates theta~ (m,).
            independent_velocity: Their velocities (m,).
            guess: Assembly guess (nq,) (warm start); default :attr:`home`.
            data: Pinocchio data to work in (default :attr:`workspace`).
        """
        qd_i = as_vector(independent_velocity, self._m, "independent velocity")
        result = self.assemble(independent, guess, data=data)
        # assemble() leaves the joint Jacobians at the solution in the data
        a = self._kinematics.jacobian(self._data if data is None else data)
        v = np.zeros(self.n)
        v[self._idx_i] = qd_i
        v[self._idx_d] = -np.linalg.solve(a[:, self._idx_d], a[:, self._idx_i] @ qd_i)
        return State(self, result.q, v, data=data)
