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
    check_derivatives(s, [0.31, 0.9, 1.77], tol=1e-11)  # 1.4e-13 measured
    assert not np.any(s(-1.0).velocity)
    assert np.allclose(s(3.0).position, positions[-1])
    assert np.abs(s(0.0).velocity).max() < 1e-14  # clamped: starts at rest
    with pytest.raises(InvalidInputError, match="increasing"):
        SampledTrajectory([0, 1, 1], [[0], [1], [2]])
    with pytest.raises(InvalidInputError, match="N >= 2"):
        SampledTrajectory([0], [[0]])
    with pytest.raises(InvalidInputError, match="NaN"):
        SampledTrajectory([0, 1], [[0], [np.nan]])


def test_bad_time_and_sizes():
    traj = Sinusoid([0, 0], [1, 1], [1, 1])
    with pytest.raises(InvalidInputError, match="finite"):
        traj(np.nan)
    with pytest.raises(InvalidInputError, match="shape"):
        Sinusoid([0, 0], [1], [1, 1])


@pytest.mark.parametrize("t", [None, "0.5", True, 1j, [0.5], np.inf, -np.inf])
def test_a_time_is_a_finite_real_number(t):
    for traj in (
        paper_trajectory(),
        Polynomial([[0.0], [1.0]]),
        SampledTrajectory([0.0, 1.0], [[0.0], [1.0]]),
    ):
        with pytest.raises(InvalidInputError) as info:
            traj(t)
        assert info.value.name == "t"


def test_numpy_times_are_times():
    traj = paper_trajectory()
    assert np.array_equal(traj(np.float64(0.3)).position, traj(0.3).position)
    assert np.array_equal(traj(np.int64(1)).position, traj(1).position)
    assert np.array_equal(traj(np.array(0.3)).position, traj(0.3).position)


def test_a_polynomial_that_overflows_raises_instead_of_returning_inf():
    p = Polynomial([[0.0], [0.0], [0.0], [0.0], [0.0], [1.0]])
    assert np.isfinite(p(1e61).position).all()  # 1e305
    with pytest.raises(InvalidInputError, match="overflows at t = 1e\\+62") as info:
        p(1e62)
    assert info.value.name == "t"
    with pytest.raises(InvalidInputError, match="t_end") as info:
        Polynomial([[0.0]], t0=1.0, t_end=0.5)


def test_magnitudes_that_make_samples_overflow_are_refused():
    # a w^2 = 1e200 * 1e6^2 would be finite, but 1e200 is refused before
    for args, name in (
        (([1e7], [0.1], [1.0]), "offset"),
        (([0.0], [1e7], [1.0]), "amplitude"),
        (([0.0], [0.1], [1e200]), "frequency"),
        (([0.0], [0.1], [1.0], [1e7]), "phase"),
    ):
        with pytest.raises(InvalidInputError) as info:
            Sinusoid(*args)
        assert info.value.name == name
    s = Sinusoid([1e6], [1e6], [1e6], [1e6])  # the bound itself: finite everywhere
    assert all(np.isfinite(x).all() for x in s(1e300))
    with pytest.raises(InvalidInputError) as info:
        SampledTrajectory([0.0, 1.0], [[0.0], [2e6]])
    assert info.value.name == "positions"


def test_a_sinusoid_whose_phase_overflows_raises_instead_of_returning_nan():
    s = Sinusoid([0.0], [1.0], [2.0])
    assert all(np.isfinite(x).all() for x in s(4.9e307))  # omega t = 9.8e307
    with pytest.raises(InvalidInputError, match="omega t overflows") as info:
        s(-9e307)  # omega t = -1.8e308: -inf
    assert info.value.name == "t"


@pytest.mark.parametrize("t", [10**400, -(10**400)])
def test_an_int_beyond_the_floats_is_not_a_time(t):
    with pytest.raises(InvalidInputError) as info:
        paper_trajectory()(t)
    assert info.value.name == "t"


def test_a_quintic_of_any_duration_is_finite_or_refused():
    slow = Polynomial.quintic([0.0], [1.0], 1e200)  # delta / T^5 underflows, no OverflowError
    assert slow.t_end == 1e200
    assert slow(1e3).position[0] == 0.0  # 10 (t / T)^3 = 1e-590: at rest, at the start
    with pytest.raises(InvalidInputError, match="overflows at t"):  # t^5 = 1e995
        slow(1e199)
    with pytest.raises(InvalidInputError, match="overflows") as info:
        Polynomial.quintic([0.0], [1.0], 1e-70)  # 10 / T^3 = 1e211, 6 / T^5 = inf
    assert info.value.name == "duration"


def test_a_spline_whose_derivatives_overflow_is_refused():
    with pytest.raises(InvalidInputError, match="overflows") as info:
        SampledTrajectory([0.0, 1e-300, 2e-300], [[0.0], [1e6], [0.0]])
    assert info.value.name == "times"


def test_an_unknown_boundary_lists_the_valid_ones():
    with pytest.raises(InvalidInputError, match="'clamped', 'natural'") as info:
        SampledTrajectory([0.0, 1.0], [[0.0], [1.0]], boundary="free")
    assert info.value.name == "boundary"
    with pytest.raises(InvalidInputError, match="cannot build the spline"):
        SampledTrajectory([0.0, 1.0], [[0.0], [1.0]], boundary="periodic")


def test_reprs_are_short():
    assert repr(paper_trajectory()) == (
        "Sinusoid(size=2, offset=[1, 2], amplitude=[0.2, 0.2], frequency=[5, 8])"
    )
    assert repr(Sinusoid(np.zeros(8), np.ones(8), np.arange(8.0), np.ones(8))) == (
        "Sinusoid(size=8, offset=(8,) in [0, 0], amplitude=(8,) in [1, 1], "
        "frequency=(8,) in [0, 7], phase=(8,) in [1, 1])"
    )
    assert repr(Polynomial.quintic([0.0, 1.0], [1.0, 3.0], 2.0, t0=1.0)) == (
        "Polynomial(size=2, degree=5, t0=1, t_end=3)"
    )
    times = np.linspace(0.0, 5.0, 50)
    assert repr(SampledTrajectory(times, np.zeros((50, 3)))) == (
        "SampledTrajectory(size=3, samples=50, t=[0, 5] s, boundary='clamped')"
    )
