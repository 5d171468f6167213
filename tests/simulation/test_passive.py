"""A passive closed chain swings under gravity, freely or against a spring wall: both
plants conserve its energy to the integrator's order (RK4: the drift falls by 2^4 when
the step halves)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import ExternalWrench, OpenLoop, Robot, Simulator, SpringDamperWall
from pcontrol.kernels import JIT_ENABLED

# the stable equilibrium of the free five-bar hanging along +y (minimum of its potential,
# found with Nelder-Mead), and a start 0.2 and 0.1 rad off it
EQUILIBRIUM = np.array([-0.26363477, 1.79243524])
START = EQUILIBRIUM + np.array([0.2, -0.1])
PATHS = [True, False] if JIT_ENABLED else [False]


@pytest.fixture(scope="module")
def passive():
    five_bar = pcontrol.load_robot("five_bar")
    return Robot(
        five_bar.model,
        five_bar.closures,
        [],
        home=five_bar.home,
        gravity=[0.0, 9.81, 0.0],
        name="free_five_bar",
    )


def energy(robot, result, extra=None):
    """Kinetic + gravity potential (+ extra(state)) at every logged instant [J]."""
    data = robot.model.createData()
    values = []
    for q, theta_dot in zip(result.q, result.theta_dot, strict=True):
        s = robot.reduced_state(q[robot.qidx_i], theta_dot, guess=q)
        e = 0.5 * s.v @ s.M @ s.v + pin.computePotentialEnergy(robot.model, data, s.q)
        values.append(e + (0.0 if extra is None else extra(s)))
    return np.array(values)


def drift(robot, h, plant_model, jit, wrenches=None, extra=None, duration=1.0):
    res = Simulator(
        robot,
        OpenLoop(robot, period=0.02),
        plant_step=h,
        plant_model=plant_model,
        wrenches=wrenches,
        jit=jit,
    ).run(duration, theta0=START)
    assert res.termination.completed, res.termination
    e = energy(robot, res, extra)
    return float(np.abs(e - e[0]).max()), res


@pytest.mark.parametrize("jit", PATHS)
@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
def test_a_passive_five_bar_conserves_its_energy(passive, plant_model, jit):
    coarse, res = drift(passive, 4e-3, plant_model, jit)
    fine, _ = drift(passive, 2e-3, plant_model, jit)
    # measured: 4.5e-11 and 3.0e-12 J of a 2e-3 J swing (the reduced plant; 2.1e-10 and
    # 1.2e-11 for Baumgarte's): ratios 14.7 and 16.7, fourth order
    assert fine < 1e-10
    assert 8.0 < coarse / fine < 40.0
    assert np.ptp(res.theta, axis=0).min() > 0.05  # it swings
    assert res.tau_a.shape == (res.t.size, 0)
    assert res.metrics()["peak_abs_torque_Nm"] == []


def test_an_under_actuated_five_bar_with_zero_torque_is_the_passive_one(passive):
    five_bar = pcontrol.load_robot("five_bar")
    one = Robot(
        five_bar.model,
        five_bar.closures,
        ["theta1"],
        home=five_bar.home,
        gravity=[0.0, 9.81, 0.0],
        independent_joints=passive.independent_joints,
    )
    a = Simulator(one, OpenLoop(one)).run(0.3, theta0=START)
    b = Simulator(passive, OpenLoop(passive)).run(0.3, theta0=START)
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-14)
    # a torque on its one actuator moves it otherwise, and its limit holds (clipped)
    pushed = Simulator(one, OpenLoop(one, [5.0])).run(0.3, theta0=START)
    assert np.abs(pushed.theta - b.theta).max() > 1e-3
    assert np.all(pushed.tau_a == one.torque_upper)
    assert set(pushed.status) == {"saturated"}


def test_the_controllers_refuse_an_under_actuated_robot(passive):
    traj = pcontrol.Sinusoid(START, [0.01, 0.01], [1.0, 1.0])
    for make in (pcontrol.AdaptiveHybridController, pcontrol.ComputedTorqueController):
        with pytest.raises(pcontrol.InvalidInputError, match="n_a = 0 for m = 2") as info:
            make(passive, traj, passive.parameters)
        assert info.value.name == "robot"
    with pytest.raises(pcontrol.InvalidInputError, match="OpenLoop"):
        pcontrol.inverse_dynamics(passive.state(passive.home), [0.0, 0.0])


@pytest.mark.parametrize("jit", PATHS)
@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
def test_a_passive_swing_against_a_spring_wall_keeps_its_energy(passive, plant_model, jit):
    """Kinetic + gravity + the wall's spring energy: conserved to fourth order. The wall
    (k = 100 N/m, 5 cm deep at the start) is in contact over the whole swing (at least
    2.6 cm deep), so that its force is smooth."""
    q0 = passive.reduced_state(START, np.zeros(2)).q
    tip = passive.frame_placement(q0, "end_effector").translation
    wall = SpringDamperWall(point=tip - [0.0, 0.05, 0.0], normal=[0.0, -1.0, 0.0], stiffness=100.0)
    fid = passive.frame_id("end_effector")
    data = passive.model.createData()

    def spring(state):
        pin.framesForwardKinematics(passive.model, data, state.q)
        return wall.energy(data.oMf[fid].translation)

    drifts, swings = [], []
    for h in (4e-3, 2e-3):
        res = Simulator(
            passive,
            OpenLoop(passive, period=0.02),
            plant_step=h,
            plant_model=plant_model,
            wrenches=ExternalWrench("end_effector", wall),
            jit=jit,
        ).run(1.0, theta0=START)
        assert res.termination.completed
        e = energy(passive, res, spring)
        drifts.append(float(np.abs(e - e[0]).max()))
        swings.append(np.ptp(res.theta, axis=0).min())
        depths = [wall.depth(passive.frame_placement(q, "end_effector").translation) for q in res.q]
        assert min(depths) > 0  # always in contact
    coarse, fine = drifts
    # measured: 7.4e-10 and 4.8e-11 J (reduced), 9.9e-10 and 6.8e-11 J (Baumgarte's)
    assert fine < 1e-9
    assert 8.0 < coarse / fine < 40.0
    assert swings[1] > 0.1
