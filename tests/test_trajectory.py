"""Reference trajectories: derivatives by finite differences, boundary behaviour, errors."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import InvalidInputError
from pcontrol.trajectory import (
    Polynomial,
    SampledTrajectory,
    Sinusoid,
    Trajectory,
    paper_trajectory,
)

from conftest import central_difference


def check_derivatives(traj, times, tol=1e-8):
    for t in times:
        s = traj(t)
        vel = central_difference(lambda h, t=t: traj(t + h).position, h=1e-3)
        acc = central_difference(lambda h, t=t: traj(t + h).velocity, h=1e-3)
        scale = max(1.0, np.abs(s.acceleration).max())
        assert np.abs(vel - s.velocity).max() < tol * scale
        assert np.abs(acc - s.acceleration).max() < tol * scale


def test_paper_trajectory():
    traj = paper_trajectory()
    assert isinstance(traj, Trajectory)
    assert traj.size == 2
    t = 0.37
    s = traj(t)
    assert np.allclose(
        s.position, [1 + 0.2 * np.sin(5 * t), 2 + 0.2 * np.sin(8 * t)], rtol=0, atol=1e-15
    )
    assert np.allclose(s.velocity, [np.cos(5 * t), 1.6 * np.cos(8 * t)], rtol=0, atol=1e-15)
    assert np.allclose(
        s.acceleration, [-5 * np.sin(5 * t), -12.8 * np.sin(8 * t)], rtol=0, atol=1e-14
    )
    check_derivatives(traj, np.linspace(0, 3, 7))


def test_polynomial_and_quintic():
    p = Polynomial([[1.0, 0.0], [2.0, -1.0], [0.5, 0.0], [0.0, 0.25]])
    check_derivatives(p, [0.0, 0.3, 1.7])
    assert np.allclose(p(2.0).position, [1 + 4 + 2, -2 + 2], atol=1e-15)
    q = Polynomial.quintic([0.0, 1.0], [1.0, 3.0], duration=2.0)
    assert np.allclose(q(0).position, [0, 1])
    assert np.allclose(q(2).position, [1, 3])
    for t in (0.0, 2.0):
        assert np.abs(q(t).velocity).max() < 1e-14
        assert np.abs(q(t).acceleration).max() < 1e-12
    check_derivatives(q, [0.4, 1.0, 1.6])
    assert np.allclose(q(5.0).position, [1, 3])
    assert not np.any(q(5.0).velocity)
    with pytest.raises(InvalidInputError):
        Polynomial.quintic([0.0], [1.0], duration=0.0)


def test_sampled_spline():
    times = np.linspace(0, 2, 9)
    positions = np.column_stack([np.sin(times), np.cos(2 * times)])
    s = SampledTrajectory(times, positions)
    assert np.abs(s(times[3]).position - positions[3]).max() < 1e-14
    check_derivatives(s, [0.31, 0.9, 1.77], tol=1e-6)
    assert not np.any(s(-1.0).velocity)
    assert np.allclose(s(3.0).position, positions[-1])
    assert np.abs(s(0.0).velocity).max() < 1e-14  # clamped: starts at rest
    with pytest.raises(InvalidInputError, match="increasing"):
        SampledTrajectory([0, 1, 1], [[0], [1], [2]])
    with pytest.raises(InvalidInputError, match="N >= 2"):
        SampledTrajectory([0], [[0]])
    with pytest.raises(InvalidInputError, match="finite"):
        SampledTrajectory([0, 1], [[0], [np.nan]])


def test_bad_time_and_sizes():
    traj = Sinusoid([0, 0], [1, 1], [1, 1])
    with pytest.raises(InvalidInputError, match="finite"):
        traj(np.nan)
    with pytest.raises(InvalidInputError, match="shape"):
        Sinusoid([0, 0], [1], [1, 1])
