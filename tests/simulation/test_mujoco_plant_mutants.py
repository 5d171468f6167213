"""The MuJoCo plant's generalised force and the simulator's MuJoCo loop with a wall, a
force-measuring law and a half-millisecond step (skipped without mujoco).

Mutation testing (docs/testing.md). Oracle: the same run on pcontrol's reduced plant
(rigid loops, RK4), and a law whose force coupling must vanish without a force sensor."""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import AdaptiveHybridController, ClosureWarning, InvalidInputError, Simulator
from pcontrol.simulation.wrenches import ExternalWrench, SpringDamperWall

pytest.importorskip("mujoco")

from pcontrol.simulation.mujoco_plant import MujocoPlant


def test_the_generalised_force_lands_on_the_velocity_order(seed_robot):
    plant = MujocoPlant(seed_robot)
    tau = np.arange(1.0, seed_robot.n + 1.0)
    plant.apply_generalized(tau)
    applied = plant.data.qfrc_applied
    assert np.all(np.isfinite(applied))
    np.testing.assert_array_equal(applied[plant._dof], tau)
    assert np.abs(applied).sum() == tau.sum()  # nothing elsewhere
    for bad in (np.full(seed_robot.n, 1e151), np.zeros(seed_robot.n - 1)):
        with pytest.raises(InvalidInputError) as info:
            plant.apply_generalized(bad)
        assert info.value.name == "tau"


def _run(robot, model, measure_force, lambda2):
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.2, seed=1)
    start = robot.reduced_state(traj(0.0).position, traj(0.0).velocity)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, start.q)
    tip = data.oMf[robot.frame_id("tip3")].translation.copy()
    # the tip starts 1 mm inside a soft wall (100 N/m): pushed along +x from the start
    wall = ExternalWrench(
        "tip3", SpringDamperWall(tip + np.array([1e-3, 0.0, 0.0]), [1.0, 0.0, 0.0], 100.0)
    )
    ctrl = AdaptiveHybridController(robot, traj, wrong, Lambda2=lambda2 * np.ones((2, 4)))
    sim = Simulator(
        robot, ctrl, plant_model=model, plant_step=5e-4, measure_force=measure_force,
        wrenches=[wall],
    )  # fmt: skip
    with warnings.catch_warnings():
        # MuJoCo's soft loops: |A v| ~ 3e-6 at the controller (warned once); the
        # simulator's own checks of the plant's state must not warn
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", "controller", ClosureWarning)
        return sim.run(0.2)


def test_the_mujoco_loop_follows_the_reduced_plant(seed_robot):
    """Measured: 4.6e-5 rad apart over 0.2 s (the wall's force is held over each MuJoCo
    step, evaluated at every Runge-Kutta stage in the reduced plant: O(h)); the force
    coupling Lambda2 moves the motion by 4e-3 rad, the wall by 3.5e-2."""
    rigid = _run(seed_robot, "reduced", True, 0.5)
    soft = _run(seed_robot, "mujoco", True, 0.5)
    assert soft.termination.completed, soft.termination
    assert len(soft.t) == 21
    np.testing.assert_array_equal(soft.t, rigid.t)
    assert np.abs(soft.theta - rigid.theta).max() < 5e-4
    assert np.abs(soft.theta_dot - rigid.theta_dot).max() < 5e-2
    np.testing.assert_array_equal(soft.q[:, seed_robot.qidx_i], soft.theta)
    assert np.all(np.isfinite(soft.q))
    blind = _run(seed_robot, "mujoco", False, 0.5)
    assert np.abs(blind.theta - soft.theta).max() > 2e-3  # the force measured matters
    uncoupled = _run(seed_robot, "mujoco", False, 0.0)  # no force: e_f = 0, Lambda2 idle
    np.testing.assert_array_equal(blind.theta, uncoupled.theta)


def test_the_plant_is_the_exporters_default_model_and_checks_its_options(seed_robot):
    from pcontrol.model.mjcf_export import mjcf_string

    plant = MujocoPlant(seed_robot)
    assert plant.xml == mjcf_string(seed_robot)  # joint limits on, tolerance 1e-12, ...
    assert plant.xml != mjcf_string(seed_robot, joint_limits=False)
    assert plant.xml != mjcf_string(seed_robot, solver_tolerance=1e-10)
    fine = MujocoPlant(seed_robot, timestep=1.0)  # the largest step
    assert fine.timestep == 1.0
    assert MujocoPlant(seed_robot, xml=plant.xml).xml == plant.xml
    with pytest.raises(InvalidInputError, match="got str") as info:
        MujocoPlant("redundant_2dof")
    assert (info.value.name, info.value.expected, info.value.received) == (
        "robot",
        "Robot",
        "str",
    )
    for bad in (0.0, -1e-3, 1.5, np.nan):
        with pytest.raises(InvalidInputError) as info:
            MujocoPlant(seed_robot, timestep=bad)
        assert info.value.name == "timestep"


def test_without_mujoco_the_error_says_how_to_install_it(monkeypatch):
    import sys

    from pcontrol import SolverNotInstalledError
    from pcontrol.simulation.mujoco_plant import import_mujoco

    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    with pytest.raises(SolverNotInstalledError, match="needs the mujoco package") as info:
        import_mujoco()
    assert (info.value.solver, info.value.installed) == ("mujoco", ())
    assert info.value.install == "pip install 'pcontrol[mujoco]'"


def test_torques_within_rounding_of_the_limits_are_clipped_others_refused(seed_robot):
    """Limits +-1: an excess up to 1e-12 x max(1, |limit|) is rounding (clipped), beyond
    it an error naming the actuators and their torques (6 digits)."""
    plant = MujocoPlant(seed_robot)
    plant.apply([1.0 + 5e-13, 0.0, -1.0 - 5e-13])
    np.testing.assert_array_equal(plant.data.ctrl, [1.0, 0.0, -1.0])
    cases = [
        ([1.0 + 1.5e-12, 0.0, 0.0], r"at actuators \[0\]"),
        ([0.0, -1.5, 0.0], r"at actuators \[1\] \(\[-1\.5\]\)"),
        ([1.2345678, 0.0, 0.0], r"\(\[1\.234568\]\)"),
    ]
    for tau, message in cases:
        with pytest.raises(InvalidInputError, match=message) as info:
            plant.apply(tau)
        assert info.value.name == "tau_a"
        np.testing.assert_array_equal(info.value.received, tau)
        lower, upper = info.value.expected
        np.testing.assert_array_equal(lower, seed_robot.torque_lower)
        np.testing.assert_array_equal(upper, seed_robot.torque_upper)
    with pytest.raises(InvalidInputError) as info:
        plant.apply([0.0, 0.0])
    assert info.value.name == "tau_a"
    # large limits: the rounding scales with them
    big = MujocoPlant(seed_robot.with_torque_limits(1e3))
    big.apply([1e3 + 5e-10, 0.0, 0.0])
    # a one-sided infinite limit: the finite side's rounding is 1e-12
    one_sided = MujocoPlant(seed_robot.with_torque_limits((-np.ones(3), np.full(3, np.inf))))
    one_sided.apply([5.0, 0.0, -1.0 - 5e-13])
    for tau in ([0.0, -5.0, 0.0], [0.0, 0.0, -1.0 - 1.5e-12]):
        with pytest.raises(InvalidInputError):
            one_sided.apply(tau)


def test_reset_checks_its_state_and_clears_the_torques(seed_robot):
    plant = MujocoPlant(seed_robot)
    plant.apply([0.5, -0.5, 0.25])
    plant.reset(seed_robot.home)
    assert not plant.data.ctrl.any()
    assert plant.time == 0.0
    q, v = seed_robot.home, np.zeros(seed_robot.n)
    for args, name in (
        ((np.full(q.size, 1e151),), "q"),
        ((q[:-1],), "q"),
        ((q, np.full(v.size, 1e151)), "v"),
        ((q, v[:-1]), "v"),
    ):
        with pytest.raises(InvalidInputError) as info:
            plant.reset(*args)
        assert info.value.name == name


def test_the_exporters_options_are_passed_on(seed_robot):
    from pcontrol.model.mjcf_export import mjcf_string

    options = dict(
        timestep=2e-3, integrator="Euler", solref=(0.006, 1.0),
        solimp=(0.95, 0.99, 0.001, 0.5, 2.0), joint_limits=False, solver_tolerance=1e-10,
    )  # fmt: skip
    assert MujocoPlant(seed_robot, **options).xml == mjcf_string(seed_robot, **options)
    broken = MujocoPlant(seed_robot).xml.replace('name="phi1"', 'name="other"')
    with pytest.raises(InvalidInputError, match="no joint 'phi1'") as info:
        MujocoPlant(seed_robot, xml=broken)
    assert (info.value.name, info.value.expected, info.value.received) == ("xml", "phi1", None)


def test_a_model_with_another_number_of_actuators_is_refused(seed_robot):
    xml = MujocoPlant(seed_robot).xml
    lines = [line for line in xml.splitlines() if 'name="theta3_motor"' not in line]
    with pytest.raises(InvalidInputError, match="has 2 actuators for the robot's 3") as info:
        MujocoPlant(seed_robot, xml="\n".join(lines))
    assert (info.value.name, info.value.expected, info.value.received) == ("xml", 3, 2)
