"""The planar builders: dimensions, closed-form assembly, conditioning, the bundled planar
robots they generate (URDF and MJCF twins give the same numbers), and their errors."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import InvalidInputError, UnknownNameError
from pcontrol.robots import (
    bundled_description,
    planar_legs,
    planar_legs_urdf,
    planar_platform,
    planar_platform_urdf,
    regular_pivots,
    robot_directory,
    two_link_inverse_kinematics,
)

from conftest import reachable_states

BUNDLED = [
    ("five_bar", "urdf"),
    ("five_bar", "mjcf"),
    ("redundant_4leg", "urdf"),
    ("3rrr", "urdf"),
    ("3rrr", "mjcf"),
    ("4rrr", "urdf"),
]


def leg_tip(pivot, theta, phi, l1, l2):
    return np.asarray(pivot) + np.array(
        [
            l1 * np.cos(theta) + l2 * np.cos(theta + phi),
            l1 * np.sin(theta) + l2 * np.sin(theta + phi),
        ]
    )


def test_two_link_inverse_kinematics_is_exact_and_picks_the_elbow(rng):
    """The tip lands on the target (1e-14); +1 puts the elbow left of pivot -> target."""
    for _ in range(200):
        pivot = rng.uniform(-1, 1, 2)
        l1, l2 = rng.uniform(0.1, 0.5, 2)
        reach = rng.uniform(abs(l1 - l2) + 1e-3, l1 + l2 - 1e-3)
        angle = rng.uniform(-np.pi, np.pi)
        target = pivot + reach * np.array([np.cos(angle), np.sin(angle)])
        for elbow in (1, -1):
            theta, phi = two_link_inverse_kinematics(pivot, target, l1, l2, elbow)
            assert np.abs(leg_tip(pivot, theta, phi, l1, l2) - target).max() < 1e-14
            elbow_point = pivot + l1 * np.array([np.cos(theta), np.sin(theta)])
            d, e = target - pivot, elbow_point - pivot
            assert np.sign(d[0] * e[1] - d[1] * e[0]) == elbow
            assert -np.pi < theta <= np.pi
            assert -np.pi < phi <= np.pi


def worst_conditioning_along_reference(robot, dt=0.05):
    """Largest cond(A_d) and cond(J_a) along the robot's reference over 2 pi seconds."""
    traj, q, worst = robot.reference_trajectory(), robot.home, np.zeros(2)
    for t in np.arange(0.0, 2 * np.pi, dt):
        q = robot.assemble(traj(t).position, guess=q).q
        c = robot.state(q).conditioning
        worst = np.maximum(worst, [c.parametrisation, c.actuation])
    return worst


def closed_form_home(robot, pivots, l1, l2, target_of_leg, elbows):
    """The configuration made of every leg's closed-form inverse kinematics."""
    q = np.array(robot.home)
    for i, pivot in enumerate(pivots):
        theta, phi = two_link_inverse_kinematics(pivot, target_of_leg(i), l1, l2, elbows[i])
        q[robot.model.idx_qs[robot.model.getJointId(f"theta{i + 1}")]] = theta
        q[robot.model.idx_qs[robot.model.getJointId(f"phi{i + 1}")]] = phi
    return q


@pytest.mark.parametrize("n_legs", range(3, 9))
def test_planar_legs(n_legs):
    """N legs: n = 2N, k = 2(N - 1), m = 2, r = N - 2; the closed-form home is assembled
    (residual < 1e-12) and well conditioned, the end effector where it was asked."""
    robot = planar_legs(n_legs)
    assert (robot.n, robot.k, robot.m, robot.n_a, robot.r) == (
        2 * n_legs,
        2 * (n_legs - 1),
        2,
        n_legs,
        n_legs - 2,
    )
    assert robot.name == f"planar_legs_{n_legs}"
    pivots = regular_pivots(n_legs, 0.3, phase=np.pi)
    q = closed_form_home(robot, pivots, 0.25, 0.25, lambda i: (0.0, 0.0), (1,) * n_legs)
    assert np.abs(robot.residual(q)).max() < 1e-12
    assert np.abs(q - robot.home).max() < 1e-12  # assembly had nothing left to do
    placement = robot.frame_placement(robot.home, "end_effector")
    assert np.abs(placement.translation).max() < 1e-12
    cond = robot.state(robot.home).check_singularity()
    assert cond.parametrisation < 1.5 * n_legs
    assert cond.actuation < 3.0
    parametrisation, actuation = worst_conditioning_along_reference(robot)
    assert parametrisation < 2.0 * n_legs
    assert actuation < 3.0


def test_planar_legs_options_reach_the_urdf():
    robot = planar_legs(3, radius=0.35, proximal_length=0.3, effort=2.0, armature=0.01, name="mine")
    assert robot.name == "mine"
    assert robot.torque_upper.tolist() == [2.0] * 3
    assert np.allclose(robot.model.armature[robot.idx_a], 0.01)
    pivot = robot.model.jointPlacements[robot.model.getJointId("theta1")].translation
    assert np.allclose(pivot, [-0.35, 0.0, 0.0])
    elbow = robot.model.jointPlacements[robot.model.getJointId("phi2")].translation
    assert np.allclose(elbow, [0.3, 0.0, 0.0])


@pytest.mark.parametrize("n_legs", range(3, 9))
def test_planar_platform(n_legs):
    """N RRR legs: n = 2N + 1, k = 2(N - 1), m = 3, r = N - 3; the closed-form home puts the
    platform centre at the origin with orientation 0."""
    robot = planar_platform(n_legs)
    assert (robot.n, robot.k, robot.m, robot.n_a, robot.r) == (
        2 * n_legs + 1,
        2 * (n_legs - 1),
        3,
        n_legs,
        n_legs - 3,
    )
    state = robot.state(robot.home)
    assert np.abs(state.residual).max() < 1e-12
    cond = state.check_singularity()
    assert cond.parametrisation < 10.0
    assert cond.actuation < 3.0
    parametrisation, actuation = worst_conditioning_along_reference(robot)
    assert parametrisation < 10.0
    assert actuation < 3.0
    centre = robot.frame_placement(robot.home, "platform_centre")
    assert np.abs(centre.translation).max() < 1e-12
    assert np.abs(centre.rotation - np.eye(3)).max() < 1e-12
    points = regular_pivots(n_legs, 0.1, phase=-np.pi / 2)
    for i in range(1, n_legs):
        tip = robot.frame_placement(robot.home, f"tip{i + 1}").translation[:2]
        assert np.abs(tip - points[i]).max() < 1e-12


# ------------------------------------------------------------------ bundled planar robots
@pytest.mark.parametrize(("name", "fmt"), BUNDLED, ids=[f"{n}-{f}" for n, f in BUNDLED])
def test_committed_files_are_the_builder_output(name, fmt, tmp_path):
    """The committed urdf/NAME.(urdf|xml) gives the numbers its builder call generates."""
    committed = pcontrol.load_robot(name, format=fmt)
    path = tmp_path / f"{name}.{'urdf' if fmt == 'urdf' else 'xml'}"
    path.write_text(bundled_description(name, fmt))
    built = pcontrol.load_robot(path)
    assert built.joint_names == committed.joint_names
    assert built.actuated_joints == committed.actuated_joints
    assert built.independent_joints == committed.independent_joints
    assert built.closure_rows == committed.closure_rows
    assert np.array_equal(built.parameters, committed.parameters)
    assert np.array_equal(built.home, committed.home)
    assert np.array_equal(built.model.armature, committed.model.armature)
    assert np.array_equal(built.torque_upper, committed.torque_upper)
    assert np.array_equal(built.torque_lower, committed.torque_lower)
    assert np.array_equal(built.gravity, committed.gravity)
    for a, b in zip(built.model.jointPlacements, committed.model.jointPlacements, strict=True):
        assert a == b
    ref_b, ref_c = built.reference_trajectory(), committed.reference_trajectory()
    assert np.array_equal(ref_b.amplitude, ref_c.amplitude)
    assert np.array_equal(ref_b.frequency, ref_c.frequency)


@pytest.mark.parametrize("name", ["five_bar", "3rrr"])
def test_mjcf_and_urdf_give_the_same_numbers(name, rng):
    """The MJCF twins: same parameters, home, A, Adot, J, Jdot, M, C, N and forward
    dynamics as the URDF (1e-12; accelerations and multipliers 1e-10)."""
    ru = pcontrol.load_robot(name)
    rm = pcontrol.load_robot(name, format="mjcf")
    assert rm.name == ru.name
    assert rm.joint_names == ru.joint_names
    assert rm.actuated_joints == ru.actuated_joints
    assert rm.independent_joints == ru.independent_joints
    assert rm.closure_rows == ru.closure_rows
    assert np.array_equal(rm.torque_upper, ru.torque_upper)
    assert np.array_equal(rm.gravity, ru.gravity)
    assert np.abs(rm.model.armature - ru.model.armature).max() == 0.0
    assert np.abs(rm.parameters - ru.parameters).max() < 1e-15
    assert np.abs(rm.home - ru.home).max() < 1e-12
    assert np.array_equal(rm.reference_trajectory().amplitude, ru.reference_trajectory().amplitude)
    for su in reachable_states(ru, rng, count=5):
        sm = rm.reduced_state(su.theta, su.theta_dot, guess=su.q)
        assert np.abs(sm.q - su.q).max() < 1e-12
        for quantity in ("A", "A_dot", "J", "J_dot", "M", "C", "N"):
            assert np.abs(getattr(sm, quantity) - getattr(su, quantity)).max() < 1e-12, quantity
        tau_a = rng.normal(size=ru.n_a)
        fu, fm = pcontrol.forward_dynamics(su, tau_a), pcontrol.forward_dynamics(sm, tau_a)
        assert np.abs(fu.q_ddot - fm.q_ddot).max() < 1e-10
        assert np.abs(fu.multipliers - fm.multipliers).max() < 1e-10


def test_mjcf_twins_follow_the_seed_pattern():
    """Bodies at the home pose with joint refs = home angles: qpos0 is the home pose."""
    for name in ("five_bar", "3rrr"):
        rm = pcontrol.load_robot(name, format="mjcf")
        model, constraints, _ = pin.buildModelAndConstraintsFromMJCF(
            str(robot_directory() / f"{name}.xml")
        )
        assert np.abs(model.referenceConfigurations["qpos0"] - rm.home).max() < 1e-12
        assert len(constraints) == len(rm.closures)


def test_bundled_planar_robots():
    """Dimensions and redundancy of the planar family."""
    expected = {
        "five_bar": (4, 2, 2, 2, 0),
        "redundant_4leg": (8, 6, 2, 4, 2),
        "3rrr": (7, 4, 3, 3, 0),
        "4rrr": (9, 6, 3, 4, 1),
    }
    for name, dims in expected.items():
        r = pcontrol.load_robot(name)
        assert (r.n, r.k, r.m, r.n_a, r.r) == dims, name
    seed, four = pcontrol.load_robot("redundant_2dof"), pcontrol.load_robot("redundant_4leg")
    assert np.abs(four.home[:6] - seed.home).max() < 1e-12  # the seed's legs, same pose
    assert np.abs(four.parameters[:60] - seed.parameters[:60]).max() < 1e-15  # 6 bodies


# ------------------------------------------------------------------ errors
def test_builder_errors():
    with pytest.raises(InvalidInputError, match="at least 2 legs") as info:
        planar_legs_urdf([(0.0, 0.0)])
    assert info.value.received == 1
    with pytest.raises(InvalidInputError, match="n_legs must be an integer >= 2"):
        planar_legs(1)
    with pytest.raises(InvalidInputError, match="n_legs must be an integer >= 3"):
        planar_platform(2)
    with pytest.raises(InvalidInputError, match=r"leg 2: unreachable") as info:
        planar_legs_urdf([(0.0, 0.0), (1.5, 0.0)], end_effector=(0.2, 0.2))
    assert info.value.leg == 2
    assert info.value.expected == (0.0, 0.5)
    with pytest.raises(InvalidInputError, match="unreachable"):
        planar_legs_urdf([(0.0, 0.0), (0.2, 0.0)], end_effector=(0.0, 0.0))  # on a pivot
    with pytest.raises(InvalidInputError, match="elbows"):
        planar_legs_urdf([(0.0, 0.0), (0.2, 0.0)], end_effector=(0.1, 0.3), elbows=(1, 0))
    with pytest.raises(InvalidInputError, match="independent"):
        planar_legs_urdf([(0.0, 0.0), (0.2, 0.0)], end_effector=(0.1, 0.3), independent=(0, 0))
    with pytest.raises(InvalidInputError, match="distal_length"):
        planar_legs_urdf([(0.0, 0.0), (0.2, 0.0)], end_effector=(0.1, 0.3), distal_length=-1)
    with pytest.raises(InvalidInputError, match=r"\(N, 2\)"):
        planar_legs_urdf([0.0, 0.2])
    with pytest.raises(InvalidInputError, match="one point per leg"):
        planar_platform_urdf(regular_pivots(3, 0.35), regular_pivots(4, 0.1))
    with pytest.raises(UnknownNameError, match="3rrr"):
        bundled_description("3RRR")
    with pytest.raises(UnknownNameError, match="format"):
        bundled_description("4rrr", "mjcf")


def test_degenerate_legs_and_index_lists_are_refused():
    # a target 5e-324 m from the pivot of equal links: 2 l1 d underflows (no ZeroDivisionError)
    with pytest.raises(InvalidInputError, match="unreachable") as info:
        two_link_inverse_kinematics((0.0, 0.0), (5e-324, 0.0), 0.25, 0.25)
    assert info.value.name == "target"
    with pytest.raises(InvalidInputError, match="unreachable"):
        planar_legs(3, radius=5e-324)
    pivots = regular_pivots(3, 0.3, (0.0, 0.0), np.pi)
    for value in (np.array(1.0), [[1, 1, 1]]):  # a 0-d array, a list of lists
        for option in ("elbows", "independent"):
            with pytest.raises(InvalidInputError) as info:
                planar_legs_urdf(pivots, **{option: value})
            assert info.value.name == option
