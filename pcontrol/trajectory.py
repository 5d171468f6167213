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

Every constructor checks its arguments (:mod:`pcontrol.validation`): real, finite numbers
of consistent sizes; positions, amplitudes, phases and frequencies of magnitude at most
:data:`~pcontrol.validation.MAX_MAGNITUDE` (1e6), so that a sinusoid's samples are finite
at every time at which its phase omega t is (up to 1e302 s at the largest frequency). A
time ``t`` must be a finite real number (not a boolean, not text). A polynomial that
overflows at a late time, or a sinusoid whose phase does, raises instead of returning inf
or NaN.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import InvalidInputError
from .validation import as_choice, as_real_array, as_scalar, as_vector, brief, check_magnitude

__all__ = [
    "BOUNDARIES",
    "Polynomial",
    "ReferenceSample",
    "SampledTrajectory",
    "Sinusoid",
    "Trajectory",
    "check_time",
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


BOUNDARIES = ("clamped", "natural", "not-a-knot", "periodic")
"""End conditions of :class:`SampledTrajectory` (``scipy.interpolate.CubicSpline``'s)."""


_MAX_INT = 2**1023  # ints beyond convert to no float


def check_time(t: float, name: str = "t") -> float:
    """A time [s]: a finite real number (fast for a Python or numpy float or int).

    Raises:
        InvalidInputError: None, text, a boolean, complex, NaN or inf.
    """
    if isinstance(t, float) and math.isfinite(t):
        return float(t)
    if type(t) is int and -_MAX_INT < t < _MAX_INT:  # (math.isfinite overflows past 1e308)
        return float(t)
    return as_scalar(t, name)


def latest_time(frequencies: np.ndarray) -> float:
    """The largest |t| [s] at which every phase omega t + phi (|phi| <= 1e6) is finite."""
    fastest = float(np.abs(frequencies).max(initial=0.0))
    return 1e308 / fastest if fastest > 0.0 else math.inf


def overflowing_time(t: float) -> InvalidInputError:
    """The error for a time at which a periodic trajectory's phase omega t overflows."""
    return InvalidInputError(
        f"t = {t:g} s is too large: the phase omega t overflows (not finite)",
        name="t",
        expected="a time at which omega t is finite",
        received=t,
    )


def _coordinates(
    value: object, name: str, size: int | None = None, like: str = "offset"
) -> np.ndarray:
    """A vector of coordinates, of any size >= 1 (or ``size``, that of ``like``), bounded."""
    if size is None:
        arr = as_real_array(value, name, 1)
    else:
        try:
            arr = as_vector(value, size, name)
        except InvalidInputError as exc:
            if exc.expected == (size,):  # a size mismatch: say with what
                exc.relocate(suffix=f" (the size of {like})")
            raise
    if arr.size == 0:
        raise InvalidInputError(
            f"{name} must have at least one coordinate, got none",
            name=name,
            expected="(m,) with m >= 1",
            received=arr.shape,
        )
    return check_magnitude(arr, name)


class Sinusoid:
    r"""Per-coordinate sinusoids :math:`c + a\sin(\omega t + \varphi)`.

    Args:
        offset: c (m,) [rad or m] (a scalar for m = 1).
        amplitude: a (m,) [rad or m].
        frequency: omega (m,) [rad/s].
        phase: phi (m,) [rad]; default 0.

    Raises:
        InvalidInputError: Non-numeric, non-finite or mismatched arguments, or a magnitude
            above 1e6 (:data:`~pcontrol.validation.MAX_MAGNITUDE`).
    """

    def __init__(
        self,
        offset: np.ndarray | Sequence[float] | float,
        amplitude: np.ndarray | Sequence[float],
        frequency: np.ndarray | Sequence[float],
        phase: np.ndarray | Sequence[float] | None = None,
    ) -> None:
        self.offset = _coordinates(offset, "offset")
        self.size = self.offset.size
        self.amplitude = _coordinates(amplitude, "amplitude", self.size)
        self.frequency = _coordinates(frequency, "frequency", self.size)
        self.phase = (
            np.zeros(self.size) if phase is None else _coordinates(phase, "phase", self.size)
        )
        self._latest = latest_time(self.frequency)

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s].

        Raises:
            InvalidInputError: t not a finite real number, or so large that omega t
                overflows (|t| near 1e308 / omega).
        """
        t = check_time(t)
        if abs(t) > self._latest:
            raise overflowing_time(t)
        arg = self.frequency * t + self.phase
        s, c = np.sin(arg), np.cos(arg)
        w = self.frequency
        return ReferenceSample(
            self.offset + self.amplitude * s,
            self.amplitude * w * c,
            -self.amplitude * w * w * s,
        )

    def __repr__(self) -> str:
        phase = f", phase={brief(self.phase)}" if self.phase.any() else ""
        return (
            f"Sinusoid(size={self.size}, offset={brief(self.offset)}, "
            f"amplitude={brief(self.amplitude)}, frequency={brief(self.frequency)}{phase})"
        )


def paper_trajectory() -> Sinusoid:
    """The paper's section 5 reference: theta1 = 1 + 0.2 sin 5t, theta2 = 2 + 0.2 sin 8t [rad]."""
    return Sinusoid(offset=[1.0, 2.0], amplitude=[0.2, 0.2], frequency=[5.0, 8.0])


class Polynomial:
    r"""Per-coordinate polynomials in time, :math:`\theta_d(t) = \sum_j c_j (t - t_0)^j`.

    Args:
        coefficients: (degree + 1, m) array, lowest degree first ((degree + 1,) for m = 1).
        t0: Time origin [s].
        t_end: After it the trajectory holds its final position (zero velocity and
            acceleration); ``None`` extrapolates. Not before ``t0``.

    Raises:
        InvalidInputError: Non-numeric or non-finite coefficients, an empty array, a
            ``t_end`` before ``t0``; (when called) a time at which the polynomial
            overflows.
    """

    def __init__(
        self,
        coefficients: np.ndarray | Sequence[Sequence[float]],
        t0: float = 0.0,
        t_end: float | None = None,
    ) -> None:
        c = as_real_array(coefficients, "coefficients", (1, 2))
        if c.ndim == 1:
            c = c[:, None]
        if c.shape[0] < 1 or c.shape[1] < 1:
            raise InvalidInputError(
                f"coefficients must be a (degree + 1, m) array, got shape {c.shape}",
                name="coefficients",
                expected="(degree + 1, m)",
                received=c.shape,
            )
        self.coefficients = c
        self.size = c.shape[1]
        self.t0 = check_time(t0, "t0")
        self.t_end = None if t_end is None else check_time(t_end, "t_end")
        if self.t_end is not None and self.t_end < self.t0:
            raise InvalidInputError(
                f"t_end must not be before t0 = {self.t0:g} s, got {self.t_end:g} s",
                name="t_end",
                expected=f">= {self.t0:g}",
                received=self.t_end,
            )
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

        Args:
            start: Start positions (m,) [rad or m].
            goal: Goal positions (m,) [rad or m].
            duration: Time to get there [s], > 0.
            t0: Start time [s].

        Raises:
            InvalidInputError: Non-numeric, non-finite or mismatched arguments, a
                magnitude above 1e6, a duration <= 0 or so short that the coefficients
                overflow.
        """
        start_v = _coordinates(start, "start")
        goal_v = _coordinates(goal, "goal", start_v.size, "start")
        duration = as_scalar(duration, "duration", minimum=0.0, strict=True)
        t0 = check_time(t0, "t0")
        T = duration
        # delta / T**j one division at a time: a long duration underflows to a slow motion
        # instead of overflowing T**5 (a Python float raises OverflowError)
        scaled = [goal_v - start_v]
        with np.errstate(over="ignore", under="ignore"):  # overflow is checked below
            for _ in range(5):
                scaled.append(scaled[-1] / T)
        coeffs = np.zeros((6, start_v.size))
        coeffs[0] = start_v
        coeffs[3] = 10 * scaled[3]
        coeffs[4] = -15 * scaled[4]
        coeffs[5] = 6 * scaled[5]
        t_end = t0 + T
        if not (math.isfinite(t_end) and np.isfinite(coeffs).all()):
            raise InvalidInputError(
                f"a quintic of duration {T:g} s from t0 = {t0:g} s overflows (too short for "
                "its distance, or t0 + duration too large)",
                name="duration",
                expected="finite coefficients and t0 + duration",
                received=T,
            )
        return cls(coeffs, t0=t0, t_end=t_end)

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s].

        Raises:
            InvalidInputError: t not a finite number, or the polynomial overflows there.
        """
        t = check_time(t)
        end = self.t_end
        hold = end is not None and t > end
        tau = (end if end is not None and hold else t) - self.t0
        c = self.coefficients
        with np.errstate(over="ignore", invalid="ignore"):
            powers = tau ** np.arange(c.shape[0])
            pos = powers @ c
            if hold:
                zero = np.zeros(self.size)
                vel, acc = zero, zero.copy()
            else:
                vel = powers @ self._d1[: c.shape[0]]
                acc = powers @ self._d2[: c.shape[0]]
        if not (np.isfinite(pos).all() and np.isfinite(vel).all() and np.isfinite(acc).all()):
            raise InvalidInputError(
                f"the polynomial overflows at t = {t:g} s (not finite there)",
                name="t",
                expected="a time at which the polynomial is finite",
                received=t,
            )
        return ReferenceSample(pos, vel, acc)

    def __repr__(self) -> str:
        end = "" if self.t_end is None else f", t_end={self.t_end:g}"
        return (
            f"Polynomial(size={self.size}, degree={self.coefficients.shape[0] - 1}, "
            f"t0={self.t0:g}{end})"
        )


class SampledTrajectory:
    """User samples of the independent coordinates through a C2 cubic spline.

    Args:
        times: Strictly increasing sample times (N,) [s], N >= 2.
        positions: Samples (N, m) [rad or m].
        boundary: ``scipy.interpolate.CubicSpline`` boundary condition: ``"clamped"``
            (zero end velocities, the default: starts and ends at rest), ``"natural"``,
            ``"not-a-knot"`` or ``"periodic"``.

    Outside [times[0], times[-1]] it holds the end samples (zero velocity and acceleration).

    Raises:
        InvalidInputError: Non-numeric or non-finite samples, fewer than 2, mismatched
            sizes, times not strictly increasing, positions of magnitude above 1e6, an
            unknown boundary condition (:data:`BOUNDARIES`), or samples whose spline
            overflows (times too close together).
    """

    def __init__(
        self,
        times: Sequence[float],
        positions: np.ndarray | Sequence[Sequence[float]],
        boundary: str = "clamped",
    ) -> None:
        t = as_real_array(times, "times", 1)
        x = check_magnitude(as_real_array(positions, "positions", (1, 2)), "positions")
        boundary = as_choice(boundary, "boundary", BOUNDARIES)
        if x.ndim == 1:
            x = x[:, None]
        if t.size < 2 or x.shape[0] != t.size or x.shape[1] < 1:
            raise InvalidInputError(
                f"need N >= 2 times and (N, m) positions, got times {t.shape} and positions "
                f"{x.shape}",
                name="positions",
                expected=(t.size, "m"),
                received=x.shape,
            )
        if np.any(np.diff(t) <= 0):
            raise InvalidInputError(
                "times must be strictly increasing", name="times", expected="increasing", received=t
            )
        try:
            with np.errstate(all="ignore"):  # overflow is checked below
                self._spline = CubicSpline(t, x, axis=0, bc_type=boundary)
                self._d1 = self._spline.derivative(1)
                self._d2 = self._spline.derivative(2)
        except ValueError as exc:
            raise InvalidInputError(
                f"cannot build the spline: {exc}", name="boundary", received=boundary
            ) from None
        if not (np.isfinite(self._d1.c).all() and np.isfinite(self._d2.c).all()):
            raise InvalidInputError(
                "the spline through these samples overflows (samples too close in time for "
                "their positions)",
                name="times",
                expected="a spline with finite derivatives",
                received=brief(np.diff(t)),
            )
        self.times = t
        self.size = x.shape[1]
        self.boundary = boundary

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        t = check_time(t)
        if t < self.times[0] or t > self.times[-1]:
            end = self.times[0] if t < self.times[0] else self.times[-1]
            zero = np.zeros(self.size)
            return ReferenceSample(np.asarray(self._spline(end)), zero, zero.copy())
        return ReferenceSample(
            np.asarray(self._spline(t)), np.asarray(self._d1(t)), np.asarray(self._d2(t))
        )

    def __repr__(self) -> str:
        return (
            f"SampledTrajectory(size={self.size}, samples={self.times.size}, "
            f"t=[{self.times[0]:g}, {self.times[-1]:g}] s, boundary={self.boundary!r})"
        )
