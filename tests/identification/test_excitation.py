"""Fourier excitation trajectories: derivatives by finite differences, the amplitude bound."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError
from pcontrol.identification import fourier_excitation


def test_derivatives_and_bound():
    traj = fourier_excitation([1.0, 2.0], [0.2, 0.1], harmonics=4, base_frequency=3.0, seed=2)
    h = 1e-5
    for t in (0.0, 0.37, 2.1):
        s, plus, minus = traj(t), traj(t + h), traj(t - h)
        assert np.abs((plus.position - minus.position) / (2 * h) - s.velocity).max() < 1e-8
        assert np.abs((plus.velocity - minus.velocity) / (2 * h) - s.acceleration).max() < 1e-6
    samples = np.array([traj(t).position for t in np.linspace(0, 2 * np.pi / 3.0, 500)])
    assert np.all(np.abs(samples - [1.0, 2.0]) <= np.array([0.2, 0.1]) + 1e-12)
    assert np.array_equal(
        traj(1.0).position,
        fourier_excitation([1.0, 2.0], [0.2, 0.1], harmonics=4, base_frequency=3.0, seed=2)(
            1.0
        ).position,
    )


def test_a_time_whose_highest_harmonic_overflows_raises():
    traj = fourier_excitation([1.0], 0.1, harmonics=5, base_frequency=2.0)  # top: 10 rad/s
    assert np.isfinite(traj(9e306).position).all()
    with pytest.raises(InvalidInputError, match="omega t overflows") as info:
        traj(2e307)
    assert info.value.name == "t"


def test_sizes_are_checked_against_the_offset():
    with pytest.raises(InvalidInputError, match="the size of offset") as info:
        fourier_excitation([1.0, 2.0], [0.1, 0.1, 0.1])
    assert info.value.name == "amplitude"
    with pytest.raises(InvalidInputError, match="at least one coordinate") as info:
        fourier_excitation([], 0.1)
    assert info.value.name == "offset"
    with pytest.raises(InvalidInputError, match=">= 0") as info:
        fourier_excitation([1.0], -0.1)
    assert info.value.name == "amplitude"
