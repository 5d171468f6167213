"""The physical parameter geometry in closed loop: the Lyapunov function in continuous
time (with the projection active), every bundled robot kept physical at every step, and
the Stewart platform with its real 0.5 kg actuators."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import AdaptiveHybridController, Simulator, paper_trajectory, perturb_parameters
from pcontrol.control.parameter_geometry import PhysicalGeometry
from pcontrol.model.inertia import pseudo_inertia
from pcontrol.model.parameters import physical_consistency


def on_boundary(metric, p_hat, margin):
    """Steps whose estimate has a body on the projection's boundary J_b = margin W_b."""
    n_b = metric.margins.size
    count = 0
    for p in p_hat:
        K = metric._W_inv_half @ pseudo_inertia(p[: 10 * n_b].reshape(n_b, 10))
        K = K @ metric._W_inv_half
        lam = np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, -1, -2)))[:, 0]
        count += bool(np.any(lam < margin + 1e-9))
    return count


@pytest.mark.parametrize(
    ("margin", "duration"), [(1e-3, 1.0), (0.9, 0.5)], ids=["default", "projecting"]
)
def test_lyapunov_is_non_increasing_in_continuous_time(seed_robot, margin, duration):
    """V = 1/2 r^T M_bar r + 1/2 p~^T Gamma p~ never increases (Lambda2 = 0, no hold),
    also while the projection acts: with margin 0.9 and +10 % error the true bodies
    (1/1.1 = 0.91 of the estimates) are inside J_b >= 0.9 J_b(0), and the adaptation
    overshoots onto that boundary (96 of 501 steps measured)."""
    wrong = perturb_parameters(seed_robot.model, relative_error=0.1)
    geometry = PhysicalGeometry(margin=margin)
    ctrl = AdaptiveHybridController(
        seed_robot, paper_trajectory(), wrong, period=1e-3, parameter_geometry=geometry
    )
    res = Simulator(seed_robot, ctrl, plant_step=1e-3, continuous=True).run(duration)
    V = res.lyapunov_motion
    assert V[0] > 0
    # measured: V falls at every step (largest change -5e-8 V[0]); RK4 errors ~ 1e-13
    assert np.diff(V).max() < 1e-12 * V[0]
    assert V[-1] < 0.85 * V[0]
    projected = on_boundary(ctrl._metric, res.p_hat, margin)
    if margin > 0.5:
        assert projected > 20
    else:
        assert projected == 0
    assert all(ctrl._metric.inside(p) for p in res.p_hat)


@pytest.mark.parametrize("name", pcontrol.bundled_robots())
def test_every_bundled_robot_stays_physical(name, record_property):
    """Default gains, 10 % error, the robot's reference: every estimate at every step is a
    physical body (the one pseudo-inertia test), and the robot tracks."""
    robot = pcontrol.load_robot(name)
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    ctrl = AdaptiveHybridController(robot, traj, wrong, parameter_geometry="physical")
    duration = 1.0  # the largest errors are in the first period of the reference
    res = Simulator(robot, ctrl).run(duration)
    assert all(physical_consistency(robot.model, p) == [] for p in res.p_hat)
    assert all(ctrl._metric.inside(p) for p in res.p_hat)
    err = np.linalg.norm(res.error, axis=1)
    # the reference's amplitude in the independent coordinates (joint- or task-space)
    amplitude = float(0.5 * np.ptp(res.theta_des, axis=0).max())
    record_property("max_error_over_amplitude", float(err.max() / amplitude))
    # measured: 0.23-0.41 % of the amplitude on the planar robots, 0.7-0.8 % on the Stewart
    # platforms, 2.5 % on the dual arm (its 10 % gravity error at K_d = 40 M_bar)
    assert err.max() < 0.04 * amplitude
    assert res.metrics()["limit_violation_Nm"] == 0.0


def test_stewart_with_real_actuator_inertia(tmp_path):
    """0.5 kg reflected actuator inertia (the bundled file has 10 kg because the box law
    needs it): the box law's loop is too fast for the 10 ms period and diverges; the
    physical geometry's per-body scaling tracks, every estimate physical."""
    from pcontrol.robots.stewart import stewart_urdf

    path = tmp_path / "stewart_light.urdf"
    path.write_text(stewart_urdf(6, armature=0.5, name="stewart_light"))
    robot = pcontrol.load_robot(path)
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)
    runs = {}
    for geometry, duration in (("box", 1.0), ("physical", 1.5)):
        ctrl = AdaptiveHybridController(robot, traj, wrong, parameter_geometry=geometry)
        runs[geometry] = Simulator(robot, ctrl).run(duration, check=False)
    err = {g: np.linalg.norm(r.error, axis=1) for g, r in runs.items()}
    # the reference's amplitude in the independent coordinates (a task-space reference)
    amplitude = float(0.5 * np.ptp(runs["physical"].theta_des, axis=0).max())
    t = runs["physical"].t
    first = np.sqrt(np.mean(err["physical"][t < 0.5] ** 2))
    last = np.sqrt(np.mean(err["physical"][t > 1.0] ** 2))
    # measured: box 12 x the amplitude within 1 s; physical max 5.4 % (the first period's
    # 10 % gravity error at K_d = 40 M_bar), last half second 0.024 x the first
    assert err["box"].max() > amplitude
    assert err["physical"].max() < 0.1 * amplitude
    assert last < 0.2 * first
    assert all(physical_consistency(robot.model, p) == [] for p in runs["physical"].p_hat)


def test_the_box_law_leaves_the_physical_set(seed_robot):
    """Why the geometry exists: the box keeps signs only, and a thin rod's Izz adapted
    down breaks the triangle inequality (measured: 96 of the 101 steps of 1 s)."""
    wrong = perturb_parameters(seed_robot.model, relative_error=0.1)
    runs = {}
    for geometry in ("box", "physical"):
        ctrl = AdaptiveHybridController(
            seed_robot, paper_trajectory(), wrong, parameter_geometry=geometry
        )
        res = Simulator(seed_robot, ctrl).run(1.0)
        runs[geometry] = sum(bool(physical_consistency(seed_robot.model, p)) for p in res.p_hat)
    assert runs["box"] > 50
    assert runs["physical"] == 0
