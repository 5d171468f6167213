"""The compiled plants equal the reference plants: same trajectories to 1e-12."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import AdaptiveHybridController, ComputedTorqueController, Faults, Simulator
from pcontrol.kernels import JIT_ENABLED
from pcontrol.model import perturb_parameters
from pcontrol.simulation.plants import ReducedPlant

pytestmark = pytest.mark.skipif(
    not JIT_ENABLED, reason="compares the compiled path with the numpy path (numba is off)"
)

FIELDS = ("theta", "theta_dot", "q", "tau_a", "u", "gamma", "multipliers", "p_hat", "lyapunov")


def assert_same_runs(a, b, tol=1e-12):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        scale = max(1.0, float(np.nanmax(np.abs(y), initial=0.0)))
        assert np.nanmax(np.abs(x - y), initial=0.0) <= tol * scale, name
    assert list(a.status) == list(b.status)
    if a.settings["plant_model"] == "reduced":
        assert a.closure_residual_max <= 1e-12
        assert b.closure_residual_max <= 1e-12


def both(robot, make, duration, **options):
    runs = [
        Simulator(robot, make(jit), jit=jit, **options).run(duration, check=False)
        for jit in (True, False)
    ]
    return runs


def test_reduced_plant_equals_the_reference(robot):
    """Every bundled robot: the adaptive law on the compiled and the reference reduced
    plants, 0.2 s (200 RK4 steps with 800 assemblies)."""
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)

    def make(jit):
        return AdaptiveHybridController(robot, traj, wrong, jit=jit)

    fast, reference = both(robot, make, 0.2)
    assert_same_runs(fast, reference)


@pytest.mark.parametrize("name", ["redundant_2dof", "dual_arm"])
def test_constraint_plant_equals_the_reference(name):
    """pin.constraintDynamics with Baumgarte terms: compiled stages, same trajectory (a
    point closure and a weld)."""
    robot = pcontrol.load_robot(name)
    traj = robot.reference_trajectory()

    def make(jit):
        return ComputedTorqueController(robot, traj, robot.parameters, jit=jit)

    fast, reference = both(robot, make, 0.3, plant_model="constraint_dynamics")
    assert_same_runs(fast, reference)
    assert fast.closure_residual_max == pytest.approx(reference.closure_residual_max, abs=1e-15)


def test_options_in_the_compiled_loop(seed_robot):
    """Faults, no force measurement, several RK4 steps per period: the same."""
    traj = pcontrol.paper_trajectory()
    wrong = perturb_parameters(seed_robot.model, relative_error=0.3, seed=4)
    faults = Faults(position_noise=1e-5, velocity_noise=1e-4, force_noise=0.01, seed=3)

    def make(jit):
        return AdaptiveHybridController(seed_robot, traj, wrong, period=0.005, jit=jit)

    for options in ({"faults": faults}, {"measure_force": False, "plant_step": 2.5e-4}):
        assert_same_runs(*both(seed_robot, make, 0.2, **options))


def test_assembly_falls_back_to_the_reference_iteration(seed_robot, rng):
    """When Newton without step control does not converge from a poor guess, the stage is
    assembled by the reference iteration (line search): still on the manifold."""
    robot = seed_robot
    plant = ReducedPlant(robot, 1e-3)
    theta = robot.home[robot.qidx_i]
    for _ in range(30):
        guess = robot.home.copy()
        guess[robot.idx_d] += rng.uniform(-0.6, 0.6, robot.k)
        guess[robot.qidx_i] = theta
        plant.start(guess, np.zeros(robot.m))
        assert np.abs(robot.residual(plant.q)).max() <= 1e-12
        assert plant.sample().closure_residual <= 1e-12
    assert plant.fallbacks > 0


def test_continuous_control_on_the_compiled_plant(seed_robot):
    """No hold: the fused law at every stage of the compiled plant, with the force law's
    term and measured forces, equals the reference (State, evaluate) to 1e-12."""
    traj = pcontrol.paper_trajectory()
    wrong = perturb_parameters(seed_robot.model, relative_error=0.1)
    law = pcontrol.ForceLaw(desired=np.array([1.0, 0.0, -1.0, 0.5]), weight=1.0)

    def make(jit):
        return AdaptiveHybridController(
            seed_robot, traj, wrong, period=1e-3, force_law=law, jit=jit
        )

    fast, reference = both(seed_robot, make, 0.1, continuous=True)
    assert_same_runs(fast, reference)


@pytest.mark.parametrize("mode", ["placements by Pinocchio", "joint Jacobians by Pinocchio"])
def test_the_plant_without_its_own_kinematics(seed_robot, mode):
    """The stages of robots whose joints the kernels cannot move themselves (placements
    from pin.forwardKinematics, or data.J from pin.computeJointJacobians): the same
    states as the default (1e-13)."""
    traj = pcontrol.paper_trajectory()
    q0 = seed_robot.assemble(traj(0.0).position).q
    tau = np.array([0.1, -0.2, 0.05])
    states = []
    for fallback in (False, True):
        plant = ReducedPlant(seed_robot, 1e-3)
        if fallback:
            plant._own_placements = False
            plant._placements_only = mode.startswith("placements")
        plant.start(q0, traj(0.0).velocity)
        for _ in range(5):
            plant.multipliers(tau)
            plant.advance(tau, 10)
        states.append(np.concatenate([plant.q, plant.v]))
    np.testing.assert_allclose(states[0], states[1], atol=1e-13)
