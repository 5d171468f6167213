"""OpenLoop's options, checks and hold rules, one case at a time (no simulation).

Mutation testing (docs/testing.md): the expected torques are written out by hand from
the samples, the errors' attributes named."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, OpenLoop, Robot
from pcontrol.trajectory import paper_trajectory


@pytest.fixture(scope="module")
def one_actuator():
    """The five-bar with one actuator (n_a = 1 < m = 2: under-actuated, valid here)."""
    five_bar = pcontrol.load_robot("five_bar")
    return Robot(five_bar.model, five_bar.closures, ["theta1"], home=five_bar.home)


def test_defaults_names_and_robots(seed_robot, one_actuator):
    ctrl = OpenLoop(seed_robot)
    assert ctrl.period == 0.01
    assert ctrl.name == "open_loop"
    assert OpenLoop(seed_robot, name="mine").name == "mine"
    assert OpenLoop(one_actuator).robot is one_actuator  # fewer actuators than m
    with pytest.raises(InvalidInputError, match=r"^OpenLoop: robot must be") as info:
        OpenLoop("redundant_2dof")
    assert info.value.name == "robot"
    assert repr(OpenLoop(seed_robot, lambda t: np.zeros(3))) == (
        "OpenLoop(robot='redundant_2dof', n_a=3, a function of time, period=0.01)"
    )
    assert repr(ctrl) == "OpenLoop(robot='redundant_2dof', n_a=3, constant, period=0.01)"
    two = OpenLoop(seed_robot, np.zeros((2, 3)), times=[0.5, 1.5], hold="linear")
    assert repr(two) == (
        "OpenLoop(robot='redundant_2dof', n_a=3, 2 samples over [0.5, 1.5] s, "
        "hold 'linear', period=0.01)"
    )


def test_the_trajectory_is_checked_and_logged(seed_robot):
    traj = paper_trajectory()
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    out = OpenLoop(seed_robot, trajectory=traj).step(0.3, q, v)
    expected = traj(0.3)
    for got, want in zip(out.reference, expected, strict=True):
        np.testing.assert_array_equal(got, want)
    assert OpenLoop(seed_robot).step(0.3, q, v).reference is None
    assert (
        OpenLoop(seed_robot).evaluate(0.3, seed_robot.state(q), None, np.zeros(0)).output.reference
        is None
    )

    class Sized:
        size = 2  # the right size, not callable

    class Wrong:
        size = 3

        def __call__(self, t):
            return traj(t)

    with pytest.raises(InvalidInputError, match="got Sized of size 2") as info:
        OpenLoop(seed_robot, trajectory=Sized())
    assert (info.value.name, info.value.expected, info.value.received) == ("trajectory", 2, 2)
    with pytest.raises(InvalidInputError, match="got Wrong of size 3") as info:
        OpenLoop(seed_robot, trajectory=Wrong())
    assert info.value.received == 3
    with pytest.raises(InvalidInputError, match="of size None") as info:
        OpenLoop(seed_robot, trajectory=lambda t: traj(t))
    assert info.value.received is None


def test_samples_are_checked(seed_robot):
    with pytest.raises(InvalidInputError, match="not with a function") as info:
        OpenLoop(seed_robot, lambda t: np.zeros(3), times=[0.0])
    assert (info.value.name, info.value.received) == ("times", [0.0])
    assert info.value.expected is None
    with pytest.raises(InvalidInputError, match="not with constant") as info:
        OpenLoop(seed_robot, np.zeros(3), times=[0.0])
    assert (info.value.name, info.value.expected, info.value.received) == ("times", None, [0.0])
    with pytest.raises(InvalidInputError, match=r"shape \(N, 3\), N >= 1") as info:
        OpenLoop(seed_robot, np.zeros((0, 3)))
    assert (info.value.name, info.value.expected) == ("torques", (None, 3))
    bad = np.zeros((2, 3))
    bad[1, 2] = np.nan
    with pytest.raises(InvalidInputError) as info:
        OpenLoop(seed_robot, bad)
    assert info.value.name == "torques"
    with pytest.raises(InvalidInputError) as info:
        OpenLoop(seed_robot, np.full((2, 3), 1e151))
    assert info.value.name == "torques"
    with pytest.raises(InvalidInputError) as info:
        OpenLoop(seed_robot, [[1.0, 2.0, 3.0], [4.0]])  # ragged
    assert info.value.name == "torques"
    # one sample as a (1, n_a) array: a constant
    single = OpenLoop(seed_robot, np.array([[0.1, 0.2, 0.3]]))
    np.testing.assert_array_equal(single.torques_at(5.0), [0.1, 0.2, 0.3])


def test_hold_rules_at_and_between_the_sample_times(seed_robot, one_actuator):
    samples = np.array([[0.0, 1.0, 2.0], [4.0, 5.0, 6.0]])
    held = OpenLoop(seed_robot, samples, times=[1.0, 2.0])
    linear = OpenLoop(seed_robot, samples, times=[1.0, 2.0], hold="linear")
    for ctrl in (held, linear):
        np.testing.assert_array_equal(ctrl.torques_at(1.0), samples[0])
        np.testing.assert_array_equal(ctrl.torques_at(2.0), samples[1])  # the last time
        np.testing.assert_array_equal(ctrl.torques_at(7.0), samples[1])
        np.testing.assert_array_equal(ctrl.torques_at(0.0), samples[0])
    np.testing.assert_array_equal(held.torques_at(1.75), samples[0])
    np.testing.assert_allclose(linear.torques_at(1.75), [3.0, 4.0, 5.0], rtol=0, atol=1e-15)
    # one actuator, three samples: (N, 1) is not a constant
    column = OpenLoop(one_actuator, [[1.0], [2.0], [3.0]], times=[0.0, 1.0, 2.0])
    assert column.torques_at(1.5).tolist() == [2.0]
    assert column.torques_at(2.5).tolist() == [3.0]
    # a function's value is checked
    with pytest.raises(InvalidInputError) as info:
        OpenLoop(seed_robot, lambda t: np.full(3, 1e151)).torques_at(0.0)
    assert info.value.name == "torques"
    for t in (np.nan, 1e151, -1e151):
        with pytest.raises(InvalidInputError) as info:
            held.torques_at(t)
        assert info.value.name == "t"


def test_the_measurement_is_checked_not_used(seed_robot):
    ctrl = OpenLoop(seed_robot, [0.1, 0.2, 0.3])
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    np.testing.assert_array_equal(ctrl.step(0.0, q + 0.1, v + 1.0).tau_a, [0.1, 0.2, 0.3])
    cases = [
        ((np.nan, q, v, None), "t"),
        ((1e151, q, v, None), "t"),
        ((-1e151, q, v, None), "t"),
        ((0.0, np.full(q.size, 1e151), v, None), "q"),
        ((0.0, q, np.full(v.size, 1e151), None), "v"),
        ((0.0, q, v[:2], None), "v"),
        ((0.0, q, v, np.zeros(3)), "force"),
        ((0.0, q, v, np.full(4, 1e151)), "force"),
    ]
    for args, name in cases:
        with pytest.raises(InvalidInputError) as info:
            ctrl.step(*args)
        assert info.value.name == name, args
    ctrl.step(0.0, q, v, np.zeros(4))


def test_evaluate_is_the_step(seed_robot):
    robot = seed_robot.with_torque_limits(0.5)
    ctrl = OpenLoop(robot, lambda t: [t, -t, 0.1], trajectory=paper_trajectory())
    state = robot.state(robot.home)
    ev = ctrl.evaluate(0.25, state, None, np.zeros(0))
    np.testing.assert_array_equal(ev.output.tau_a, [0.25, -0.25, 0.1])
    assert ev.output.status == "ok"
    assert ev.x_dot.shape == (0,)
    np.testing.assert_array_equal(ev.output.reference.position, paper_trajectory()(0.25).position)
    clipped = ctrl.evaluate(0.75, state, None, np.zeros(0)).output
    np.testing.assert_array_equal(clipped.tau_a, [0.5, -0.5, 0.1])
    assert clipped.status == "saturated"
    for t in (np.nan, 1e151, -1e151):
        with pytest.raises(InvalidInputError) as info:
            ctrl.evaluate(t, state, None, np.zeros(0))
        assert info.value.name == "t"


def test_sample_times_and_constants_are_checked(seed_robot):
    samples = np.zeros((2, 3))
    with pytest.raises(InvalidInputError, match=r"got \(0, 3\)") as info:
        OpenLoop(seed_robot, np.zeros((0, 3)))
    assert info.value.received == (0, 3)
    for times in ([0.0, np.nan], [0.0, 1e151], [0.0]):
        with pytest.raises(InvalidInputError) as info:
            OpenLoop(seed_robot, samples, times=times)
        assert info.value.name == "times"
    for times in ([1.0, 0.5], [1.0, 1.0]):  # two samples, not strictly increasing
        with pytest.raises(InvalidInputError, match="strictly increasing") as info:
            OpenLoop(seed_robot, samples, times=times)
        assert (info.value.name, info.value.expected) == ("times", "increasing")
        np.testing.assert_array_equal(info.value.received, times)
    with pytest.raises(InvalidInputError) as info:
        OpenLoop(seed_robot, [1e151, 0.0, 0.0])
    assert info.value.name == "torques"


def test_a_bad_time_names_both_bounds_whichever_check_refuses_it(seed_robot):
    """t is a real number in [-1e150, 1e150]: the error's expected says so for a NaN, a
    string and either side of the range, from evaluate and from step alike."""
    ctrl = OpenLoop(seed_robot, [0.1, 0.2, 0.3])
    state = seed_robot.state(seed_robot.home)
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    calls = (
        lambda t: ctrl.evaluate(t, state, None, np.zeros(0)),
        lambda t: ctrl.step(t, q, v),
    )
    for call in calls:
        for t in (np.nan, "0.5", 1e151, -1e151):
            with pytest.raises(InvalidInputError) as info:
                call(t)
            assert info.value.name == "t"
            assert info.value.expected == "a real number >= -1e+150 and <= 1e+150", t
