"""External wrenches on the plant: the virtual-work identity, the measured forces, the
compiled and reference paths, MuJoCo (energy against a spring wall: test_passive.py)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import (
    DistributionProblem,
    ExternalWrench,
    MinimumNorm,
    OpenLoop,
    PinocchioConstraintSolver,
    Simulator,
)
from pcontrol.kernels import JIT_ENABLED

PATHS = [True, False] if JIT_ENABLED else [False]
WRENCH = np.array([0.4, -0.3, 0.0, 0.0, 0.0, 0.05])  # [N, N, N, N m, N m, N m] world axes
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None


def frame_jacobian(robot, q, frame):
    """J_frame (6, n): Pinocchio's LOCAL_WORLD_ALIGNED Jacobian of the frame (the oracle)."""
    data = robot.model.createData()
    return pin.computeFrameJacobian(
        robot.model, data, q, robot.frame_id(frame), pin.LOCAL_WORLD_ALIGNED
    )


def holding_torques(robot, state, frame, wrench):
    """Torques that hold the robot at rest against the wrench and gravity:
    J_a^T tau_a = N_bar - (J_frame J)^T w, minimum norm."""
    u = state.N_bar - (frame_jacobian(robot, state.q, frame) @ state.J).T @ wrench
    problem = DistributionProblem.build(state.J_a, u, robot.torque_lower, robot.torque_upper)
    return MinimumNorm()(problem).tau_a, u


@pytest.mark.parametrize("jit", PATHS)
@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
@pytest.mark.parametrize("frame", ["end_effector", "distal2"])
def test_the_torques_that_hold_the_robot_against_a_wrench(seed_variant, frame, plant_model, jit):
    """u = J_a^T tau_a = -(J_frame J)^T w (+ N_bar with gravity): held at rest for 0.2 s.

    The plant moves unless its wrench force is exactly J_frame^T w (with Pinocchio's
    LOCAL_WORLD_ALIGNED frame Jacobian): the identity, checked through the plant."""
    robot = seed_variant.with_torque_limits(100.0)
    state = robot.reduced_state(START_SEED, np.zeros(2))
    tau_a, u = holding_torques(robot, state, frame, WRENCH)
    np.testing.assert_allclose(state.J_a.T @ tau_a, u, atol=1e-12)
    if not np.any(robot.gravity):
        np.testing.assert_allclose(
            state.J_a.T @ tau_a,
            -(frame_jacobian(robot, state.q, frame) @ state.J).T @ WRENCH,
            atol=1e-10,
        )
    wrench = ExternalWrench(frame, WRENCH)
    res = Simulator(
        robot, OpenLoop(robot, tau_a), plant_model=plant_model, wrenches=wrench, jit=jit
    ).run(0.2, theta0=START_SEED, check=False)
    assert res.termination.completed
    assert np.abs(res.theta - START_SEED).max() < 1e-10
    assert np.abs(res.theta_dot).max() < 1e-9
    # without the wrench the same torques move it: the test has teeth
    free = Simulator(robot, OpenLoop(robot, tau_a), plant_model=plant_model, jit=jit).run(
        0.2, theta0=START_SEED, check=False
    )
    assert np.abs(free.theta - START_SEED).max() > 1e-4


START_SEED = np.array([1.05, 1.95])


@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
def test_the_measured_closure_forces_are_the_plants_under_the_wrench(seed_robot, plant_model):
    """The controller is not told of the wrench; what it measures (lambda) is the plant's:
    pin.constraintDynamics with S tau_a + J_frame^T w."""

    class Recorder:
        def __init__(self, robot):
            self.robot, self.period, self.seen = robot, 0.01, []

        def reset(self):
            self.seen.clear()

        def step(self, t, q, v, force=None):
            self.seen.append((q.copy(), v.copy(), None if force is None else force.copy()))
            return pcontrol.ControlOutput(np.array([0.1, -0.05, 0.02]))

    ctrl = Recorder(seed_robot)
    Simulator(
        seed_robot, ctrl, plant_model=plant_model, wrenches=ExternalWrench("end_effector", WRENCH)
    ).run(0.05, theta0=START_SEED)
    solver = PinocchioConstraintSolver(seed_robot)
    for i, (q, v, force) in enumerate(ctrl.seen[1:4], start=1):
        held = np.array([0.1, -0.05, 0.02])
        tau = seed_robot.S @ held + frame_jacobian(seed_robot, q, "end_effector").T @ WRENCH
        oracle = solver(q, v, tau).multipliers
        assert np.abs(force - oracle).max() < 1e-6 * max(1.0, np.abs(oracle).max()), i
        untouched = solver(q, v, seed_robot.S @ held).multipliers
        assert np.abs(force - untouched).max() > 1e-3  # the wrench changed them


def disturbance(motion):
    """A wrench of time and motion: a sinusoidal push and a viscous drag on the frame."""
    out = np.zeros(6)
    out[:3] = [0.3 * np.sin(7.0 * motion.t), 0.2 * np.cos(5.0 * motion.t), 0.0]
    out[:3] -= 2.0 * motion.linear_velocity
    out[5] = -0.01 * motion.angular_velocity[2]
    return out


@pytest.mark.skipif(not JIT_ENABLED, reason="compares the compiled and the numpy paths")
@pytest.mark.parametrize("plant_model", ["reduced", "constraint_dynamics"])
def test_a_wrench_of_time_and_motion_on_both_paths(seed_robot, plant_model):
    """The adaptive law against a disturbance it does not know: the compiled and the
    reference paths give the same run (1e-12), and the disturbance changes it."""
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(seed_robot.model, relative_error=0.1)
    wrench = ExternalWrench("distal1", disturbance)
    runs = [
        Simulator(
            seed_robot,
            pcontrol.AdaptiveHybridController(seed_robot, traj, wrong, jit=jit),
            plant_model=plant_model,
            wrenches=[wrench],
            jit=jit,
        ).run(0.2)
        for jit in (True, False)
    ]
    for name in ("theta", "tau_a", "multipliers", "p_hat"):
        a, b = getattr(runs[0], name), getattr(runs[1], name)
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max()), name
    calm = Simulator(
        seed_robot,
        pcontrol.AdaptiveHybridController(seed_robot, traj, wrong),
        plant_model=plant_model,
    ).run(0.2)
    assert np.abs(calm.theta - runs[0].theta).max() > 1e-6
    assert runs[0].settings["wrenches"] == [repr(wrench)]


@pytest.mark.skipif(not HAS_MUJOCO, reason="needs mujoco (pip install 'pcontrol[mujoco]')")
def test_the_mujoco_plant_feels_the_wrench(seed_robot):
    """The holding torques keep MuJoCo's robot still too (its loops are soft: 1e-6)."""
    robot = seed_robot.with_torque_limits(100.0)
    state = robot.reduced_state(START_SEED, np.zeros(2))
    tau_a, _ = holding_torques(robot, state, "end_effector", WRENCH)
    wrench = ExternalWrench("end_effector", WRENCH)
    held = Simulator(robot, OpenLoop(robot, tau_a), plant_model="mujoco", wrenches=wrench).run(
        0.2, theta0=START_SEED
    )
    free = Simulator(robot, OpenLoop(robot, tau_a), plant_model="mujoco").run(
        0.2, theta0=START_SEED
    )
    assert held.termination.completed
    assert np.abs(held.theta - START_SEED).max() < 1e-5
    assert np.abs(free.theta - START_SEED).max() > 1e-4
