r"""Exciting trajectories for identification: finite Fourier series.

:math:`\tilde\theta_j(t) = c_j + \sum_{l=1}^{L} a_{jl}\sin(l\,\omega_f t + \varphi_{jl})`,
a periodic, smooth motion (the classic excitation of Swevers et al.) whose harmonics
excite inertial, Coriolis and gravity terms at once. :func:`fourier_excitation` draws
amplitudes and phases from a seed and scales them to a given amplitude per coordinate.

Imports: numpy, :mod:`pcontrol.trajectory`, :mod:`pcontrol.validation`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import InvalidInputError
from ..trajectory import ReferenceSample, check_time, latest_time, overflowing_time
from ..validation import (
    as_integer,
    as_real_array,
    as_scalar,
    as_vector,
    brief,
    check_magnitude,
)

__all__ = ["FourierTrajectory", "fourier_excitation"]


class FourierTrajectory:
    r"""Finite Fourier series per coordinate (a trajectory: call it with t [s]).

    Args:
        offset: c (m,) [rad or m], m >= 1.
        amplitudes: a (m, L) [rad or m], harmonic l + 1 in column l.
        phases: phi (m, L) [rad].
        base_frequency: omega_f [rad/s], > 0.

    Raises:
        InvalidInputError: Not finite real numbers, mismatched shapes, magnitudes above
            1e6 (the highest harmonic's frequency included).
    """

    def __init__(
        self,
        offset: np.ndarray | Sequence[float],
        amplitudes: np.ndarray,
        phases: np.ndarray,
        base_frequency: float,
    ) -> None:
        self.offset = _offset(offset)
        self.size = self.offset.size
        self.amplitudes = _table(amplitudes, "amplitudes", self.size)
        self.phases = _table(phases, "phases", self.size)
        if self.phases.shape != self.amplitudes.shape:
            raise InvalidInputError(
                f"phases must have the shape of amplitudes {self.amplitudes.shape}, got "
                f"{self.phases.shape}",
                name="phases",
                expected=self.amplitudes.shape,
                received=self.phases.shape,
            )
        self.base_frequency = as_scalar(base_frequency, "base_frequency", minimum=0.0, strict=True)
        self.frequencies = self.base_frequency * np.arange(1, self.amplitudes.shape[1] + 1)
        check_magnitude(self.frequencies, "base_frequency", unit="rad/s")
        self._latest = latest_time(self.frequencies)

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s].

        Raises:
            InvalidInputError: t not a finite real number, or so large that the highest
                harmonic's phase overflows.
        """
        w = self.frequencies
        t = check_time(t)
        if abs(t) > self._latest:
            raise overflowing_time(t)
        arg = w * t + self.phases
        s, c = np.sin(arg), np.cos(arg)
        a = self.amplitudes
        return ReferenceSample(
            self.offset + (a * s).sum(axis=1),
            (a * w * c).sum(axis=1),
            -(a * w**2 * s).sum(axis=1),
        )

    def __repr__(self) -> str:
        return (
            f"FourierTrajectory(size={self.size}, harmonics={self.amplitudes.shape[1]}, "
            f"base_frequency={self.base_frequency:g}, offset={brief(self.offset)})"
        )


def _offset(value: object) -> np.ndarray:
    """The centre c (m,), m >= 1, magnitudes <= 1e6 (internal)."""
    offset = check_magnitude(as_real_array(value, "offset", 1), "offset")
    if offset.size == 0:
        raise InvalidInputError(
            "offset must have at least one coordinate, got none",
            name="offset",
            expected="(m,) with m >= 1",
            received=offset.shape,
        )
    return offset


def _table(value: object, name: str, rows: int) -> np.ndarray:
    """A finite (rows, L) table, L >= 1, magnitudes <= 1e6 (internal)."""
    arr = check_magnitude(as_real_array(value, name, (1, 2)), name)
    arr = arr.reshape(rows, -1) if arr.ndim == 1 and arr.size % max(rows, 1) == 0 else arr
    if arr.ndim != 2 or arr.shape[0] != rows or arr.shape[1] < 1:
        raise InvalidInputError(
            f"{name} must have shape ({rows}, L) with L >= 1 harmonics (m = {rows}, the size "
            f"of offset), got {arr.shape}",
            name=name,
            expected=(rows, "L"),
            received=arr.shape,
        )
    return arr


def fourier_excitation(
    offset: np.ndarray | Sequence[float],
    amplitude: float | np.ndarray | Sequence[float],
    *,
    harmonics: int = 5,
    base_frequency: float = 2.0,
    seed: int = 0,
) -> FourierTrajectory:
    """A seeded Fourier excitation whose peak excursion per coordinate is ``amplitude``.

    Args:
        offset: Centre of the motion (m,), m >= 1 (e.g. the home pose's independent
            coordinates).
        amplitude: Peak excursion per coordinate (scalar or (m,)) [rad or m], >= 0 (the
            sum of the harmonics' amplitudes, a bound on the excursion).
        harmonics: L, the number of harmonics.
        base_frequency: omega_f [rad/s]; the period is 2 pi / omega_f.
        seed: Seed of the random amplitudes and phases (an integer >= 0).

    Raises:
        InvalidInputError: Malformed arguments (harmonics 1 .. 100, base_frequency > 0).
    """
    centre = _offset(offset)
    m = centre.size
    if isinstance(amplitude, (list, tuple, np.ndarray)):
        try:
            peaks = as_vector(amplitude, m, "amplitude")
        except InvalidInputError as exc:
            if exc.context.get("expected") == (m,):  # a size mismatch: say with what
                exc.relocate(suffix=" (the size of offset)")
            raise
    else:
        peaks = np.full(m, as_scalar(amplitude, "amplitude"))
    check_magnitude(peaks, "amplitude")
    if (peaks < 0).any():
        raise InvalidInputError(
            f"amplitude must be >= 0 (a peak excursion), got {brief(peaks)}",
            name="amplitude",
            expected=">= 0",
            received=peaks,
        )
    harmonics = as_integer(harmonics, "harmonics", minimum=1, maximum=100)
    seed = as_integer(seed, "seed", minimum=0, maximum=2**63 - 1)
    rng = np.random.default_rng(seed)
    raw = rng.uniform(0.2, 1.0, (m, harmonics)) / np.arange(1, harmonics + 1)
    raw *= (peaks / raw.sum(axis=1))[:, None]
    phases = rng.uniform(0.0, 2.0 * np.pi, (m, harmonics))
    return FourierTrajectory(centre, raw, phases, base_frequency)
