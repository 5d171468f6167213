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

from ..trajectory import ReferenceSample
from ..validation import as_vector

__all__ = ["FourierTrajectory", "fourier_excitation"]


class FourierTrajectory:
    r"""Finite Fourier series per coordinate (a trajectory: call it with t [s]).

    Args:
        offset: c (m,) [rad or m].
        amplitudes: a (m, L) [rad or m], harmonic l + 1 in column l.
        phases: phi (m, L) [rad].
        base_frequency: omega_f [rad/s].
    """

    def __init__(
        self,
        offset: Sequence[float],
        amplitudes: np.ndarray,
        phases: np.ndarray,
        base_frequency: float,
    ) -> None:
        self.offset = np.atleast_1d(np.asarray(offset, dtype=float))
        self.size = self.offset.size
        self.amplitudes = np.asarray(amplitudes, dtype=float).reshape(self.size, -1)
        self.phases = np.asarray(phases, dtype=float).reshape(self.amplitudes.shape)
        self.base_frequency = float(base_frequency)
        self.frequencies = self.base_frequency * np.arange(1, self.amplitudes.shape[1] + 1)

    def __call__(self, t: float) -> ReferenceSample:
        """The desired motion at time t [s]."""
        w = self.frequencies
        arg = w * float(t) + self.phases
        s, c = np.sin(arg), np.cos(arg)
        a = self.amplitudes
        return ReferenceSample(
            self.offset + (a * s).sum(axis=1),
            (a * w * c).sum(axis=1),
            -(a * w**2 * s).sum(axis=1),
        )


def fourier_excitation(
    offset: Sequence[float],
    amplitude: float | Sequence[float],
    *,
    harmonics: int = 5,
    base_frequency: float = 2.0,
    seed: int = 0,
) -> FourierTrajectory:
    """A seeded Fourier excitation whose peak excursion per coordinate is ``amplitude``.

    Args:
        offset: Centre of the motion (m,) (e.g. the home pose's independent coordinates).
        amplitude: Peak excursion per coordinate (scalar or (m,)) [rad or m] (the sum of
            the harmonics' amplitudes, a bound on the excursion).
        harmonics: L, the number of harmonics.
        base_frequency: omega_f [rad/s]; the period is 2 pi / omega_f.
        seed: Seed of the random amplitudes and phases.
    """
    offset = np.atleast_1d(np.asarray(offset, dtype=float))
    m = offset.size
    amplitude = as_vector(np.broadcast_to(amplitude, (m,)), m, "amplitude")
    rng = np.random.default_rng(seed)
    raw = rng.uniform(0.2, 1.0, (m, harmonics)) / np.arange(1, harmonics + 1)
    raw *= (amplitude / raw.sum(axis=1))[:, None]
    phases = rng.uniform(0.0, 2.0 * np.pi, (m, harmonics))
    return FourierTrajectory(offset, raw, phases, base_frequency)
