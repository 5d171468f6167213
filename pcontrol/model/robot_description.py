"""What every robot exposes: sizes, names, indices, limits, home pose (read-only).

:class:`RobotDescription` is the read-only part of :class:`pcontrol.Robot`: the
properties that describe a closed chain once it is built (``docs/formulation.md``,
"Symbols": ``n`` joint velocities, ``nq`` positions, ``k`` independent closure rows,
``m = n - k`` degrees of freedom, ``n_a`` actuators, ``r = n_a - m``; velocity indices
``idx_i`` (independent), ``idx_d`` (dependent), ``idx_a`` (actuated)) and names to
indices (:meth:`RobotDescription.q_index`, :meth:`~RobotDescription.v_index`,
:meth:`~RobotDescription.frame_id`, logic in :mod:`pcontrol.model.coordinates`).
:class:`pcontrol.Robot` builds it (its constructor fills the attributes read here) and
adds assembly, states and variants.

Imports: pinocchio, numpy, :mod:`pcontrol.model.coordinates`,
:mod:`pcontrol.model.parameters` (and the model's classes for type hints only).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from . import coordinates
from .parameters import model_parameters, parameter_names

if TYPE_CHECKING:
    from .closure_policy import ClosureTolerance
    from .closures import ClosureKinematics, LoopClosure
    from .singularity import SingularityThresholds

__all__ = ["RobotDescription"]


class RobotDescription:
    """The read-only description of a closed-chain robot (the base of :class:`pcontrol.Robot`).

    Not built on its own: :class:`pcontrol.Robot`'s constructor sets what it reads.
    """

    _model: pin.Model
    _data: pin.Data
    _name: str
    _source: str | None
    _variants: tuple[str, ...]
    _kinematics: ClosureKinematics
    _actuated: tuple[str, ...]
    _independent: tuple[str, ...]
    _k: int
    _m: int
    _idx_i: np.ndarray
    _idx_d: np.ndarray
    _idx_a: np.ndarray
    _qidx_i: np.ndarray
    _qidx_a: np.ndarray
    _S: np.ndarray
    _tau_lower: np.ndarray
    _tau_upper: np.ndarray
    _home: np.ndarray
    _singularity: SingularityThresholds
    _closure_tolerance: ClosureTolerance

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

    @property
    def singularity(self) -> SingularityThresholds:
        """Thresholds used for singularity warnings and errors."""
        return self._singularity

    @property
    def closure_tolerance(self) -> ClosureTolerance:
        """How far states given in full coordinates may be off the loops (warn, raise)."""
        return self._closure_tolerance

    @property
    def parameters(self) -> np.ndarray:
        """Dynamic parameters p of the open tree (see :mod:`pcontrol.model.parameters`)."""
        return model_parameters(self._model)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """Names of the entries of :attr:`parameters`."""
        return parameter_names(self._model)

    @property
    def _selected_closures(self) -> list[LoopClosure]:
        return self._kinematics.selected()

    @property
    def kinematics(self) -> ClosureKinematics:
        """The resolved loop closures: residual, Jacobian and its time variation."""
        return self._kinematics

    def __repr__(self) -> str:
        return (
            f"Robot({self._name!r}, n={self.n}, k={self.k}, m={self.m}, n_a={self.n_a}, r={self.r})"
        )

    # ------------------------------------------------------------------ names
    def q_index(self, joint: str) -> int | slice:
        """A joint's entries of q (nq,): an int (one coordinate) or a slice.

        A URDF ``continuous`` joint has two (cos, sin), a spherical one four (a quaternion).
        An unknown name raises UnknownNameError listing the valid ones.
        """
        return coordinates.q_index(self._model, joint, self._name)

    def v_index(self, joint: str) -> int | slice:
        """A joint's entries of v (n,) and tau: an int (one DoF) or a slice (UnknownNameError)."""
        return coordinates.v_index(self._model, joint, self._name)

    def frame_id(self, frame: str) -> int:
        """The Pinocchio id of a frame, for ``data.oMf[id]`` (UnknownNameError if none)."""
        return coordinates.frame_id(self._model, frame, self._name)
