r"""How far a state given in full coordinates may be off the loops: the closure policy.

A closed chain's configurations satisfy the closure equations :math:`H(q) = 0` and its
velocities :math:`Av = 0` (``docs/formulation.md``, "Closure kinematics"). A state built
from reduced coordinates (``robot.reduced_state``) satisfies both to rounding; a state
given in full coordinates (``robot.state(q, v)``, ``State(robot, q, v)``, a measured
(q, v) in ``controller.step``) may not: a typo, a stale sample, a sensor far off, soft
loops in another simulator. Everything pcontrol computes from such a state (J, the
multipliers, the reduced dynamics) assumes the loops closed, so it is checked, as
singularities are (:class:`~pcontrol.model.singularity.SingularityThresholds`):

* :class:`ClosureTolerance`: two thresholds on the closure residual
  :math:`\max_i|H_i(q)|` [m or rad] and two on the velocity residual
  :math:`\max_i|(Av)_i|` [m/s or rad/s]. Above ``warn`` a
  :class:`~pcontrol.errors.ClosureWarning`; above ``error`` an
  :class:`~pcontrol.errors.InvalidInputError` naming ``q`` or ``v``. The default warns
  above 1e-6 and raises above 1e-2, for both; ``ClosureTolerance.ignore()`` checks
  nothing. Every robot carries one (``Robot(..., closure_tolerance=...)``,
  :attr:`pcontrol.Robot.closure_tolerance`), and ``robot.state`` / ``State`` accept one
  per call.
* :meth:`ClosureTolerance.check`: the decision for given residuals (no kinematics);
  :func:`check_closure`: the residuals of (q, v) computed and checked, for callers that
  build no :class:`~pcontrol.State` (a compiled control step); :meth:`pcontrol.State.
  check_closure`: the same for a state's own (q, v).

Internal callers whose states are on the loops by construction (assembly, the plants,
the fused step) do not pay for the check.

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation` (and
:class:`pcontrol.Robot` for type hints only).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import ClosureWarning, InvalidInputError
from ..validation import as_instance, as_integer, as_scalar, as_text, as_vector, check_magnitude
from .robot_description import RobotDescription

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["ClosureCheck", "ClosureTolerance", "check_closure"]


class ClosureCheck(NamedTuple):
    """How far a state is off the loops.

    Attributes:
        residual: max |H(q)| over the selected closure rows [m or rad].
        velocity_residual: max |A v| [m/s or rad/s].
    """

    residual: float
    velocity_residual: float


@dataclass(frozen=True)
class ClosureTolerance:
    """Tolerances on how far a state given in full coordinates may be off the loops.

    Attributes:
        warn: Closure residual max |H(q)| above which a
            :class:`~pcontrol.errors.ClosureWarning` is issued [m or rad].
        error: Closure residual above which the state is refused (an
            :class:`~pcontrol.errors.InvalidInputError` naming ``q``) [m or rad].
        velocity_warn: Velocity residual max |A v| above which a warning is issued
            [m/s or rad/s].
        velocity_error: Velocity residual above which the state is refused (naming
            ``v``) [m/s or rad/s].

    Each is >= 0 and may be ``inf`` (never); ``warn <= error`` and
    ``velocity_warn <= velocity_error``.

    Raises:
        InvalidInputError: A threshold that is not a number >= 0, or warn above error.
    """

    warn: float = 1e-6
    error: float = 1e-2
    velocity_warn: float = 1e-6
    velocity_error: float = 1e-2

    def __post_init__(self) -> None:
        for name in ("warn", "error", "velocity_warn", "velocity_error"):
            value = as_scalar(getattr(self, name), name, minimum=0.0, allow_inf=True)
            object.__setattr__(self, name, value)
        for low, high in (("warn", "error"), ("velocity_warn", "velocity_error")):
            if getattr(self, low) > getattr(self, high):
                raise InvalidInputError(
                    f"closure tolerance: {low} = {getattr(self, low):g} exceeds "
                    f"{high} = {getattr(self, high):g}; need {low} <= {high}",
                    name=low,
                    expected=f"<= {high}",
                    received=getattr(self, low),
                )

    @classmethod
    def ignore(cls) -> ClosureTolerance:
        """A tolerance that checks nothing (every threshold infinite)."""
        return cls(math.inf, math.inf, math.inf, math.inf)

    def check(
        self, residual: float, velocity_residual: float, where: str = "", stacklevel: int = 3
    ) -> ClosureCheck:
        """Warn or raise for a state's closure and velocity residuals.

        Args:
            residual: max |H(q)| [m or rad].
            velocity_residual: max |A v| [m/s or rad/s].
            where: The robot (or caller), for the messages.
            stacklevel: Of the warning (3: the caller's caller), 1 .. 1000.

        Returns:
            The two residuals.

        Raises:
            InvalidInputError: A residual above its error threshold (or NaN), naming ``q``
                (closure) or ``v`` (velocity); it carries ``residual`` and ``tolerance``.
        """
        residual = as_scalar(residual, "residual", minimum=0.0, allow_inf=True)
        velocity_residual = as_scalar(
            velocity_residual, "velocity_residual", minimum=0.0, allow_inf=True
        )
        where = as_text(where, "where", allow_empty=True)
        stacklevel = as_integer(stacklevel, "stacklevel", minimum=1, maximum=1000)
        prefix = f"{where}: " if where else ""
        for value, name, warn, error, what, unit, fix in (
            (
                residual,
                "q",
                self.warn,
                self.error,
                "the configuration q is off the loops: closure residual max |H(q)|",
                "m or rad",
                "assemble it (robot.assemble, robot.reduced_state)",
            ),
            (
                velocity_residual,
                "v",
                self.velocity_warn,
                self.velocity_error,
                "the velocity v is not tangent to the loops: velocity residual max |A v|",
                "m/s or rad/s",
                "project it (v = J theta_dot, robot.reduced_state)",
            ),
        ):
            if not value <= error:  # NaN included
                raise InvalidInputError(
                    f"{prefix}{what} = {value:.3g} [{unit}] exceeds the closure tolerance "
                    f"{error:g}; {fix}, or relax the robot's closure_tolerance "
                    "(pcontrol.ClosureTolerance)",
                    name=name,
                    expected=f"<= {error:g} [{unit}]",
                    received=value,
                    residual=value,
                    tolerance=error,
                )
            if value > warn:
                warnings.warn(
                    f"{prefix}{what} = {value:.3g} [{unit}] exceeds {warn:g} (the closure "
                    "tolerance's warning threshold); the results assume the loops closed",
                    ClosureWarning,
                    stacklevel=stacklevel,
                )
        return ClosureCheck(float(residual), float(velocity_residual))


def check_closure(
    robot: Robot,
    q: np.ndarray,
    v: np.ndarray | None = None,
    *,
    tolerance: ClosureTolerance | None = None,
    data: pin.Data | None = None,
) -> ClosureCheck:
    """The closure and velocity residuals of (q, v), checked against a closure tolerance.

    For callers that build no :class:`~pcontrol.State` (a state has
    :meth:`~pcontrol.State.check_closure`): one ``pin.computeJointJacobians`` pass.

    Args:
        robot: The robot.
        q: Configuration (nq,).
        v: Joint velocities (n,); default zero.
        tolerance: Default ``robot.closure_tolerance``.
        data: Pinocchio data to work in (default ``robot.workspace``).

    Returns:
        The two residuals.

    Raises:
        InvalidInputError: Malformed arguments, or a residual above its error threshold.
    """
    robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
    q = check_magnitude(as_vector(q, robot.nq, "q"), "q", unit="rad or m")
    v = (
        np.zeros(robot.n)
        if v is None
        else check_magnitude(as_vector(v, robot.n, "v"), "v", unit="rad/s or m/s")
    )
    tolerance = robot.closure_tolerance if tolerance is None else tolerance
    tolerance = as_instance(tolerance, ClosureTolerance, "tolerance", "a ClosureTolerance")
    data = robot.workspace if data is None else as_instance(data, pin.Data, "data")
    model = robot.model
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    residual = float(np.abs(robot.kinematics.residual(data)).max(initial=0.0))
    velocity = float(np.abs(robot.kinematics.jacobian(data) @ v).max(initial=0.0))
    return tolerance.check(residual, velocity, robot.name)
