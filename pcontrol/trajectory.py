r"""Reference trajectories of the independent coordinates.

A trajectory is called with a time ``t`` [s] and returns a :class:`ReferenceSample`: the
desired position, velocity and acceleration of the m independent coordinates theta~.
Three kinds cover the usual needs:

* :class:`Sinusoid`: :math:`\theta_d = c + a\sin(\omega t + \varphi)` per coordinate (the
  paper's section 5: :func:`paper_trajectory`);
* :class:`Polynomial`: :math:`\theta_d = \sum_j c_j t^j` (and :meth:`Polynomial.quintic`
  for rest-to-rest motions);
* :class:`SampledTrajectory`: user samples through a C2 cubic spline (``scipy``), so that the
  acceleration is continuous.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import InvalidInputError
from .validation import as_vector

__all__ = [
    "Polynomial",
    "ReferenceSample",
    "SampledTrajectory",
    "Sinusoid",
    "Trajectory",
    "paper_trajectory",
]


class ReferenceSample(NamedTuple):
    """Desired motion of the independent coordinates at one time.

    Attributes:
        position: theta~_d (m,) [rad or m].
        velocity: Its derivative (m,) [rad/s or m/s].
        acceleration: Its second derivative (m,) [rad/s^2 or m/s^2].
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@runtime_checkable
class Trajectory(Protocol):
    """Anything that maps a time [s] to a :class:`ReferenceSample` of size :attr:`size`.

    Attributes:
        size: Number of coordinates of each sample (the robot's m).
    """

    size: int

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        ...


def _check_time(t: float) -> float:
    t = float(t)
    if not np.isfinite(t):
        raise InvalidInputError(
            f"time must be finite, got {t}", name="t", expected="finite", received=t
        )
    return t


class Sinusoid:
    r"""Per-coordinate sinusoids :math:`c + a\sin(\omega t + \varphi)`.

    Args:
        offset: c (m,) [rad or m].
        amplitude: a (m,) [rad or m].
        frequency: omega (m,) [rad/s].
        phase: phi (m,) [rad]; default 0.
    """

    def __init__(
        self,
        offset: Sequence[float],
        amplitude: Sequence[float],
        frequency: Sequence[float],
        phase: Sequence[float] | None = None,
    ) -> None:
        self.offset = np.atleast_1d(np.array(offset, dtype=float))
        self.size = self.offset.size
        self.amplitude = as_vector(amplitude, self.size, "amplitude")
        self.frequency = as_vector(frequency, self.size, "frequency")
        self.phase = np.zeros(self.size) if phase is None else as_vector(phase, self.size, "phase")
        as_vector(self.offset, self.size, "offset")

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        arg = self.frequency * _check_time(t) + self.phase
        s, c = np.sin(arg), np.cos(arg)
        w = self.frequency
        return ReferenceSample(
            self.offset + self.amplitude * s,
            self.amplitude * w * c,
            -self.amplitude * w * w * s,
        )

    def __repr__(self) -> str:
        return (
            f"Sinusoid(offset={self.offset.tolist()}, amplitude={self.amplitude.tolist()}, "
            f"frequency={self.frequency.tolist()}, phase={self.phase.tolist()})"
        )


def paper_trajectory() -> Sinusoid:
    """The paper's section 5 reference: theta1 = 1 + 0.2 sin 5t, theta2 = 2 + 0.2 sin 8t [rad]."""
    return Sinusoid(offset=[1.0, 2.0], amplitude=[0.2, 0.2], frequency=[5.0, 8.0])


class Polynomial:
    r"""Per-coordinate polynomials in time, :math:`\theta_d(t) = \sum_j c_j (t - t_0)^j`.

    Args:
        coefficients: (degree + 1, m) array, lowest degree first.
        t0: Time origin [s].
        t_end: After it the trajectory holds its final position (zero velocity and
            acceleration); ``None`` extrapolates.
    """

    def __init__(
        self,
        coefficients: np.ndarray | Sequence[Sequence[float]],
        t0: float = 0.0,
        t_end: float | None = None,
    ) -> None:
        c = np.array(coefficients, dtype=float)
        if c.ndim == 1:
            c = c[:, None]
        if c.ndim != 2 or c.shape[0] < 1 or not np.all(np.isfinite(c)):
            raise InvalidInputError(
                f"coefficients must be a finite (degree + 1, m) array, got shape {c.shape}",
                name="coefficients",
                expected="(degree + 1, m)",
                received=c.shape,
            )
        self.coefficients = c
        self.size = c.shape[1]
        self.t0 = float(t0)
        self.t_end = None if t_end is None else float(t_end)
        j = np.arange(c.shape[0], dtype=float)
        # derivative coefficients, lowest degree first (zero rows for low degrees)
        self._d1 = np.vstack([(j[1:, None] * c[1:]), np.zeros((1, self.size))])
        self._d2 = np.vstack([(j[2:, None] * (j[2:, None] - 1) * c[2:]), np.zeros((2, self.size))])

    @classmethod
    def quintic(
        cls, start: Sequence[float], goal: Sequence[float], duration: float, t0: float = 0.0
    ) -> Polynomial:
        """Rest-to-rest quintic from ``start`` to ``goal`` in ``duration`` [s].

        Velocity and acceleration are zero at both ends.
        """
        start_v = np.atleast_1d(np.array(start, dtype=float))
        goal_v = as_vector(goal, start_v.size, "goal")
        duration = float(duration)
        if not duration > 0:
            raise InvalidInputError(
                f"duration must be > 0, got {duration}",
                name="duration",
                expected="> 0",
                received=duration,
            )
        delta = goal_v - start_v
        T = duration
        coeffs = np.zeros((6, start_v.size))
        coeffs[0] = start_v
        coeffs[3] = 10 * delta / T**3
        coeffs[4] = -15 * delta / T**4
        coeffs[5] = 6 * delta / T**5
        return cls(coeffs, t0=t0, t_end=t0 + T)

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        t = _check_time(t)
        hold = self.t_end is not None and t > self.t_end
        tau = (self.t_end if hold else t) - self.t0
        c = self.coefficients
        powers = tau ** np.arange(c.shape[0])
        pos = powers @ c
        if hold:
            zero = np.zeros(self.size)
            return ReferenceSample(pos, zero, zero.copy())
        vel = powers @ self._d1[: c.shape[0]]
        acc = powers @ self._d2[: c.shape[0]]
        return ReferenceSample(pos, vel, acc)


class SampledTrajectory:
    """User samples of the independent coordinates through a C2 cubic spline.

    Args:
        times: Strictly increasing sample times (N,) [s], N >= 2.
        positions: Samples (N, m) [rad or m].
        boundary: ``scipy.interpolate.CubicSpline`` boundary condition: ``"clamped"``
            (zero end velocities, the default: starts and ends at rest), ``"natural"``,
            ``"not-a-knot"`` or ``"periodic"``.

    Outside [times[0], times[-1]] it holds the end samples (zero velocity and acceleration).
    """

    def __init__(
        self,
        times: Sequence[float],
        positions: np.ndarray | Sequence[Sequence[float]],
        boundary: str = "clamped",
    ) -> None:
        t = np.array(times, dtype=float)
        x = np.array(positions, dtype=float)
        if x.ndim == 1:
            x = x[:, None]
        if t.ndim != 1 or t.size < 2 or x.shape[0] != t.size:
            raise InvalidInputError(
                f"need N >= 2 times and (N, m) positions, got times {t.shape} and positions "
                f"{x.shape}",
                name="positions",
                expected=(t.size, "m"),
                received=x.shape,
            )
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise InvalidInputError(
                "times and positions must be finite", name="positions", received="NaN or inf"
            )
        if np.any(np.diff(t) <= 0):
            raise InvalidInputError(
                "times must be strictly increasing", name="times", expected="increasing", received=t
            )
        try:
            self._spline = CubicSpline(t, x, axis=0, bc_type=boundary)
        except ValueError as exc:
            raise InvalidInputError(
                f"cannot build the spline: {exc}", name="boundary", received=boundary
            ) from None
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        self.times = t
        self.size = x.shape[1]

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        t = _check_time(t)
        if t < self.times[0] or t > self.times[-1]:
            end = self.times[0] if t < self.times[0] else self.times[-1]
            zero = np.zeros(self.size)
            return ReferenceSample(np.asarray(self._spline(end)), zero, zero.copy())
        return ReferenceSample(
            np.asarray(self._spline(t)), np.asarray(self._d1(t)), np.asarray(self._d2(t))
        )
