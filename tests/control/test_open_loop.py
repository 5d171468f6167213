"""OpenLoop: torques as a function of time, constant, or samples with a hold rule."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import InvalidInputError, OpenLoop, Simulator, inverse_dynamics


def test_torques_from_a_function_constants_and_samples(seed_robot):
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    fn = OpenLoop(seed_robot, lambda t: [0.1 * t, -0.2, 0.3])
    np.testing.assert_allclose(fn.step(2.0, q, v).tau_a, [0.2, -0.2, 0.3])
    const = OpenLoop(seed_robot, [0.1, 0.0, -0.1])
    np.testing.assert_allclose(const.step(5.0, q, v).tau_a, [0.1, 0.0, -0.1])
    samples = np.array([[0.0, 0.0, 0.0], [0.2, 0.4, -0.2], [0.4, 0.0, 0.2]])
    held = OpenLoop(seed_robot, samples, times=[0.0, 1.0, 2.0])
    linear = OpenLoop(seed_robot, samples, times=[0.0, 1.0, 2.0], hold="linear")
    np.testing.assert_allclose(held.torques_at(1.5), samples[1])  # the last one before
    np.testing.assert_allclose(linear.torques_at(1.5), [0.3, 0.2, 0.0])
    np.testing.assert_allclose(held.torques_at(-1.0), samples[0])  # before: the first
    np.testing.assert_allclose(linear.torques_at(9.0), samples[2])  # after: the last
    np.testing.assert_allclose(held.torques_at(1.0), samples[1])  # at a sample: it
    default_times = OpenLoop(seed_robot, samples, period=0.5)
    np.testing.assert_allclose(default_times.torques_at(0.75), samples[1])
    assert "3 samples over [0, 2] s" in repr(held)
    assert OpenLoop(seed_robot).step(0.0, q, v).tau_a.tolist() == [0.0, 0.0, 0.0]


def test_torques_beyond_the_limits_are_clipped_and_flagged(seed_robot):
    robot = seed_robot.with_torque_limits(0.5)
    out = OpenLoop(robot, [0.7, -0.2, -3.0]).step(0.0, robot.home, np.zeros(robot.n))
    np.testing.assert_allclose(out.tau_a, [0.5, -0.2, -0.5])
    assert out.status == "saturated"
    assert OpenLoop(robot, [0.1, 0.0, 0.0]).step(0.0, robot.home, np.zeros(6)).status == "ok"


def test_bad_torques_are_refused(seed_robot):
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    with pytest.raises(InvalidInputError, match="torques") as info:
        OpenLoop(seed_robot, [1.0, 2.0])
    assert info.value.name == "torques"
    with pytest.raises(InvalidInputError, match="times"):
        OpenLoop(seed_robot, np.zeros((3, 3)), times=[0.0, 2.0, 1.0])
    with pytest.raises(InvalidInputError, match="hold"):
        OpenLoop(seed_robot, np.zeros((3, 3)), hold="cubic")
    with pytest.raises(InvalidInputError, match="torques"):
        OpenLoop(seed_robot, lambda t: [np.nan, 0.0, 0.0]).step(0.0, q, v)
    with pytest.raises(InvalidInputError, match="q"):
        OpenLoop(seed_robot).step(0.0, q[:3], v)


def test_inverse_dynamics_played_open_loop_follows_the_trajectory(seed_robot):
    """The exact torques of the paper's trajectory, sampled every 1 ms: held, the plant
    follows it to the hold's error (open loop: nothing corrects it, the error grows), and
    interpolated (asked every 0.25 ms) four times closer. The reference given to OpenLoop
    is logged: the error is the tracking error."""
    traj = pcontrol.paper_trajectory()
    period, steps = 1e-3, 300
    q, torques = seed_robot.home, []
    for k in range(steps + 1):
        ref = traj(k * period)
        state = seed_robot.reduced_state(ref.position, ref.velocity, guess=q)
        q = state.q
        torques.append(inverse_dynamics(state, ref.acceleration).tau_a)
    times = period * np.arange(steps + 1)
    errors = {}
    for hold in ("previous", "linear"):
        ctrl = OpenLoop(
            seed_robot, np.array(torques), times=times, hold=hold, period=2.5e-4, trajectory=traj
        )
        assert isinstance(ctrl, pcontrol.ContinuousController)
        res = Simulator(seed_robot, ctrl, plant_step=2.5e-4).run(steps * period)
        errors[hold] = (np.abs(res.error).max(), np.abs(res.error[res.t < 0.0101]).max())
    # measured: 1.7e-3 rad after 0.3 s and 2.6e-6 after 10 ms (held), 4.2e-4 and 6.6e-7
    # (interpolated)
    assert errors["previous"][0] < 5e-3
    assert errors["previous"][1] < 1e-5
    assert errors["linear"][0] < 0.35 * errors["previous"][0]
    assert errors["linear"][1] < 0.35 * errors["previous"][1]
