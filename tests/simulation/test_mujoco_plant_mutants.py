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


def test_the_time_step_is_checked_with_an_xml_of_ones_own(seed_robot):
    """timestep in (0, 1] is the documented contract, also when an xml of one's own is
    simulated (whose time step is the xml's)."""
    xml = MujocoPlant(seed_robot).xml
    for bad in (0.0, -1e-3, 1.5, 2.0):
        with pytest.raises(InvalidInputError) as info:
            MujocoPlant(seed_robot, xml=xml, timestep=bad)
        assert info.value.name == "timestep"
        assert info.value.expected == "a real number > 0 and <= 1"
    assert MujocoPlant(seed_robot, xml=xml, timestep=1.0).timestep == 1e-3  # the xml's


def test_an_unbounded_joint_round_trips_through_its_angle(unbounded_phi3):
    """reset then read back is the identity (to rounding); MuJoCo's qpos of the
    continuous joint is its angle atan2(sin, cos), placing the tip where Pinocchio does."""
    import mujoco

    robot = unbounded_phi3
    assert robot.nq == robot.n + 1
    plant = MujocoPlant(robot)
    s = robot.reduced_state(robot.home[robot.qidx_i] + 0.1, [0.3, -0.2])
    plant.reset(s.q, s.v)
    np.testing.assert_allclose(plant.q, s.q, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(plant.v, s.v)
    site = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, "tip3")
    tip = robot.frame_placement(s.q, "tip3").translation
    np.testing.assert_allclose(plant.data.site_xpos[site], tip, rtol=0, atol=1e-14)


def test_the_assembly_guess_picks_the_mode(seed_robot):
    """The mirror assembly (theta3, phi3 on the other elbow) at the same theta: with it as
    the guess, the plant starts there, not in the home pose's mode."""
    robot = seed_robot
    theta = robot.home[robot.qidx_i]
    start = robot.home.copy()
    start[4:6] = (2.2, -1.4)  # theta3, phi3 near the other elbow
    mirror = robot.assemble(theta, guess=start).q
    assert np.abs(robot.residual(mirror)).max() < 1e-12
    assert abs(mirror[4] - robot.home[4]) > 1.0  # another mode
    plant = MujocoPlant(robot)
    state = plant.reset_reduced(theta, [0.1, 0.2], guess=mirror)
    np.testing.assert_allclose(state.q, mirror, rtol=0, atol=1e-12)
    np.testing.assert_allclose(plant.q, mirror, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(state.theta_dot, [0.1, 0.2])


def test_an_excess_of_exactly_the_rounding_is_clipped(seed_robot):
    """An upper limit 0 (lower -1): tau = 1e-12 exceeds it by exactly 1e-12 x max(1, 1),
    still rounding ("up to"); with a second actuator beyond it, only that one is named."""
    robot = seed_robot.with_torque_limits((-np.ones(3), np.array([0.0, 1.0, 1.0])))
    plant = MujocoPlant(robot)
    plant.apply([1e-12, 0.0, 0.0])
    np.testing.assert_array_equal(plant.data.ctrl, [0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match=r"at actuators \[1\] ") as info:
        plant.apply([1e-12, 1.5, 0.0])
    assert info.value.name == "tau_a"


def test_a_generalised_force_leaves_a_dof_outside_the_robot_alone(seed_robot):
    """An xml of one's own with an extra free pendulum (a hinge about gravity's axis, not
    a joint of the robot): the robot's force does not push it."""
    import re

    xml = MujocoPlant(seed_robot).xml
    extra = (
        '<body name="extra" pos="2 2 0"><joint name="extra" type="hinge" axis="0 0 1"/>'
        '<inertial pos="0.1 0 0" mass="0.1" diaginertia="1e-3 1e-3 1e-3"/></body>'
    )
    xml = xml.replace("<worldbody>", "<worldbody>" + extra)
    xml = re.sub(r"<keyframe>.*</keyframe>", "", xml, flags=re.S)
    plant = MujocoPlant(seed_robot, xml=xml)
    assert plant.model.nv == seed_robot.n + 1
    (other,) = sorted(set(range(plant.model.nv)) - set(plant._dof.tolist()))
    plant.apply_generalized(np.arange(1.0, seed_robot.n + 1.0))
    assert plant.data.qfrc_applied[other] == 0.0
    plant.step(np.zeros(3), 0.01)
    assert plant.data.qvel[other] == 0.0


def test_a_duration_is_refused_as_a_number_first(seed_robot):
    """Durations outside (0, 1e9] are refused by their range (as_scalar's attributes),
    before the torques are looked at and before the whole-number check."""
    plant = MujocoPlant(seed_robot)
    for bad in (0.0, -1e-3, 1e9 + 0.5):
        with pytest.raises(InvalidInputError) as info:
            plant.step([5.0, 0.0, 0.0], bad)  # torques beyond the limits, looked at later
        assert info.value.name == "duration"
        assert info.value.expected == "a real number > 0 and <= 1e+09"
        assert info.value.received == bad


def test_closure_forces_leave_out_a_joint_limits_force(seed_robot):
    """phi3 one turn on (7.67 rad, beyond its 2 pi limit: the same geometry, MuJoCo's limit
    pushes it). Oracle: the same plant without joint limits, the limit's generalised force
    (read from MuJoCo's limit rows) applied instead: the same closure forces."""
    import mujoco

    q = seed_robot.home.copy()
    q[5] += 2 * np.pi
    limited = MujocoPlant(seed_robot)
    limited.reset(q)
    lam = limited.closure_forces()
    data = limited.data
    rows = data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT
    assert rows.sum() == 1
    push = np.zeros(limited.model.nv)
    mujoco.mj_mulJacTVec(limited.model, data, push, np.where(rows, data.efc_force, 0.0))
    assert np.abs(push).max() > 1.0  # a real push
    free = MujocoPlant(seed_robot, joint_limits=False)
    free.reset(q)
    free.apply_generalized(push[free._dof])
    expected = free.closure_forces()
    assert np.all(np.isfinite(lam))
    # measured 4.6e-13 relative (MuJoCo's solver, tolerance 1e-12); a unit force on the
    # limit's row would move lambda by 3 N (7e-3 relative)
    np.testing.assert_allclose(lam, expected, rtol=0, atol=2e-11 * np.abs(expected).max())


def test_a_duration_off_by_exactly_the_rounding_is_a_whole_number_of_steps(seed_robot):
    """d = 1e9 x 2^-40 s, h = d - 2^-40: d is one step plus 1e-9 d exactly (in floats:
    1e-9 * d == 2^-40), still rounding ("up to" 1e-9 relative): one step is taken."""
    d = 1e9 * 2.0**-40
    h = d - 2.0**-40
    assert 1e-9 * d == 2.0**-40 == d - h  # the tolerance's boundary, exactly
    plant = MujocoPlant(seed_robot, timestep=h)
    assert plant.timestep == h
    plant.step(np.zeros(3), d)
    assert plant.time == h
