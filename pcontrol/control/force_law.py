r"""The force part of the hybrid law: the paper's (23), realised through gamma.

Imports: numpy, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from ..validation import LARGEST, as_scalar, as_vector

__all__ = ["DEFAULT_FORCE_WEIGHT", "ForceLaw"]

DEFAULT_FORCE_WEIGHT = 1e4
r"""The force weight rho [m^2] a :class:`ForceLaw` with a ``desired`` force takes by default.

rho weighs the squared force error [N^2] against the squared torques [N^2 m^2], hence m^2
for revolute actuators and force rows (dimensionless with prismatic actuators and force
rows). Along each commandable direction of gain :math:`\sigma = |\partial\lambda/\partial
\gamma|` [1/m] the model's commandable force misses its target by the fraction
:math:`\varepsilon = 1/(1 + \rho\sigma^2)` (``docs/formulation.md``, "Force law"): at
:math:`10^4` m^2 and the home pose, :math:`1.2\times10^{-5}` on the seed robot
(:math:`\sigma = 2.94`/m) and at most :math:`6.7\times10^{-4}` on the bundled robots (the
dual arm's smallest :math:`\sigma`, 0.39/m)."""


@dataclass(frozen=True, eq=False)
class ForceLaw:
    r"""The force part of the hybrid law (the paper's (23), realised through gamma).

    The commandable part of the closure-force error is filtered as in (21):
    :math:`\dot e_f = A_f e_f + P_c(\lambda - \lambda_d)`, :math:`A_f` Hurwitz, where
    :math:`P_c` projects on the closure forces the actuators can change
    (:attr:`pcontrol.State.commandable_forces`): the rest of lambda is the loops' reaction
    to the motion, which no torque can change, and would only wind the filter up. The
    command
    :math:`\lambda_c = \lambda_d - K_f e_f` enters the redistribution objective as
    :math:`\tfrac{\rho}{2}|\hat\lambda(\tau_a) - \lambda_c|^2`, where
    :math:`\hat\lambda(\tau_a) = (AA^T)^{-1}A(\hat h - S\tau_a)` is the model's prediction
    of the multipliers for the reference motion (:math:`\hat h` = inverse dynamics of the
    open tree with the estimates). Only its component along the actuators' null space
    changes with tau_a, so the motion is untouched. ``weight = 0`` gives the paper's
    section 4: minimum-norm torques, the force error only logged; it is the default
    without a ``desired`` force, and with one the default is
    :data:`DEFAULT_FORCE_WEIGHT` (the desired force is tracked).

    Attributes:
        desired: lambda_d [N]: None (zero), a (k,) array, or a function of time [s]
            returning one.
        A_f: Filter matrix (k, k), its diagonal (k,) or a scalar [1/s], Hurwitz; default
            -5.
        gain: K_f (k, k), its diagonal (k,) or a scalar [1/s]; default 0 (feed-forward
            only).
        weight: rho >= 0 [m^2] (revolute actuators, force rows; see
            :data:`DEFAULT_FORCE_WEIGHT`): weight of the force error against the torque
            norm. Default None: 0 without ``desired``, :data:`DEFAULT_FORCE_WEIGHT` with.

    Every value is checked here (real, finite, at most 1e150 in magnitude); the shapes
    against the robot's k closure rows by the controller.

    Raises:
        InvalidInputError: A value that is not real, finite, or a weight < 0.
    """

    desired: Any = None
    A_f: Any = -5.0
    gain: Any = 0.0
    weight: float | None = None

    def __post_init__(self) -> None:
        if self.weight is None:
            weight = 0.0 if self.desired is None else DEFAULT_FORCE_WEIGHT
        else:
            weight = as_scalar(self.weight, "weight", minimum=0.0, maximum=LARGEST)
        object.__setattr__(self, "weight", weight)
        for name in ("A_f", "gain"):
            object.__setattr__(self, name, _real(getattr(self, name), name))
        if self.desired is not None and not callable(self.desired):
            object.__setattr__(self, "desired", _real(self.desired, "desired"))

    def check_desired(self, k: int) -> None:
        """Check a constant lambda_d against k closure rows (a function: at each call).

        Raises:
            InvalidInputError: Not of shape (k,).
        """
        if self.desired is not None and not callable(self.desired):
            as_vector(self.desired, k, "desired")

    @property
    def rho(self) -> float:
        """The weight rho >= 0 [m^2] in force (``weight`` after its default is resolved)."""
        return float(self.weight or 0.0)  # a number after __post_init__

    def desired_at(self, t: float, k: int) -> np.ndarray:
        """lambda_d(t) (k,) [N].

        Raises:
            InvalidInputError: A value (of the function) not of shape (k,), not finite, or
                beyond 1e150 in magnitude.
        """
        if self.desired is None:
            return np.zeros(k)
        value = self.desired(t) if callable(self.desired) else self.desired
        return as_vector(value, k, "desired", magnitude=LARGEST)


def _real(value: Any, name: str) -> Any:
    """A real scalar (float) or array (read-only copy): finite, at most LARGEST."""
    if not isinstance(value, (list, tuple, dict)) and np.ndim(value) == 0:  # ragged: below
        return as_scalar(value, name, minimum=-LARGEST, maximum=LARGEST)
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim not in (1, 2):
        raise InvalidInputError(
            f"{name} must be a real number, a vector or a matrix, got {type(value).__name__}",
            name=name,
            expected="a real scalar, vector or matrix",
            received=repr(value)[:60],
        )
    size = arr.shape[0]
    if arr.ndim == 1:
        arr = as_vector(value, size, name, magnitude=LARGEST)
    else:
        arr = as_vector(arr.reshape(-1), arr.size, name, magnitude=LARGEST).reshape(arr.shape)
    arr.setflags(write=False)
    return arr
