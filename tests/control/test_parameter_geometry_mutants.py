"""The physical geometry's settings, excitation, weights, gains, energy and set, case by
case (each test builds its own metric: no shared fixture hides a call).

Mutation testing (docs/testing.md). Oracles: the excitation of a constant reference from
the finite-difference regressor of tests/control/control_oracles.py; the weights from
their documented definition with hand-computed armature references; the gain through
its properties (every block adapts at the same relative rate, lambda_max(Gamma^-1 E) =
omega_a^2, Gamma^-1 proportional to the scale); the set through hand-built points."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import AdaptiveHybridController, InvalidInputError
from pcontrol.control.parameter_geometry import PhysicalGeometry, PhysicalMetric, excitation
from pcontrol.model.inertia import dynamic_parameters, natural_metric, pseudo_inertia
from pcontrol.trajectory import ReferenceSample, paper_trajectory

from control_oracles import Fixed, reduced_regressor

N_B = 6  # the seed robot's bodies (then its 6 armatures)


def test_geometry_settings_are_checked():
    assert PhysicalGeometry(frequency=0.5).frequency == 0.5
    assert PhysicalGeometry(margin=0.0).margin == 0.0
    with pytest.raises(InvalidInputError) as info:
        PhysicalGeometry(frequency=1e151)
    assert info.value.name == "frequency"
    with pytest.raises(InvalidInputError) as info:
        PhysicalGeometry(margin=-0.1)
    assert info.value.name == "margin"
    with pytest.raises(InvalidInputError) as info:
        PhysicalGeometry(margin=1.0)
    assert (info.value.name, info.value.expected, info.value.received) == (
        "margin",
        "[0, 1)",
        1.0,
    )


def test_excitation_of_a_constant_reference(seed_robot):
    """Sixteen equal samples: E = Y^T M_bar^-1 Y of that one state."""
    robot = seed_robot
    state = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    acc = np.array([0.7, -1.1])
    E = excitation(robot, robot.parameters, Fixed(state.theta, state.theta_dot, acc))
    Y = reduced_regressor(state, state.theta_dot, acc)
    expected = Y.T @ np.linalg.solve(state.M_bar, Y)
    assert np.abs(E - expected).max() < 1e-9 * np.abs(expected).max()


class _OneReachable:
    """Unreachable at every sample time (0.25 k s) but ``reachable``, where it is ``sample``."""

    size = 2

    def __init__(self, robot, sample, reachable):
        self.sample, self.reachable = sample, reachable
        self.far = ReferenceSample(robot.home[robot.qidx_i] + 3.0, np.zeros(2), np.zeros(2))

    def __call__(self, t):
        return self.sample if any(abs(t - r) < 1e-12 for r in self.reachable) else self.far


def test_excitation_keeps_the_reachable_samples(seed_robot):
    robot = seed_robot
    sample = ReferenceSample(np.array([1.05, 1.95]), np.array([0.3, -0.2]), np.array([0.7, -1.1]))
    alone = excitation(robot, robot.parameters, Fixed(*sample))
    for reachable in ([0.75], [0.75, 2.0]):  # after an unreachable first one
        E = excitation(robot, robot.parameters, _OneReachable(robot, sample, reachable))
        assert np.abs(E - alone).max() < 1e-12 * np.abs(alone).max()
    never = _OneReachable(robot, sample, [])
    with pytest.raises(InvalidInputError, match="no sample of the reference") as info:
        excitation(robot, robot.parameters, never)
    assert (info.value.name, info.value.received) == ("trajectory", never)
    assert info.value.expected == "a reference inside the workspace"


def test_default_frequency_is_half_the_slowest_damping_rate(seed_robot):
    robot = seed_robot
    p0 = robot.parameters
    K_d = np.diag([3.0, 0.5])
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), p0, K_d=K_d, parameter_geometry="physical", jit=False
    )
    M = robot.state(robot.home).M_bar
    rate = float(np.min(np.linalg.eigvals(np.linalg.solve(M, K_d)).real))
    assert abs(ctrl._metric.frequency - 0.5 * rate) < 1e-9 * rate
    # a frequency given: realised as it is, whatever K_d; scale 1 by default
    built = PhysicalGeometry(frequency=7.0).build(robot, p0, paper_trajectory(), K_d)
    assert abs(built.frequency - 7.0) < 1e-12
    direct = PhysicalMetric(robot, p0, paper_trajectory(), 7.0, 1e-3)
    assert abs(direct.frequency - 7.0) < 1e-12
    np.testing.assert_array_equal(direct.gamma_inv, built.gamma_inv)


def _raw_weights(p0, E, arm_ref):
    """The documented weights before the floor: tr(G_b^-1 E_bb) per body (G_b the natural
    metric), E_ii a_ref_i^2 per armature (its metric (da / a_ref)^2)."""
    G = natural_metric(p0[: 10 * N_B].reshape(N_B, 10)).G
    body = [
        np.trace(np.linalg.solve(G[b], E[10 * b : 10 * b + 10, 10 * b : 10 * b + 10]))
        for b in range(N_B)
    ]
    return np.concatenate([body, np.diag(E)[10 * N_B :] * np.asarray(arm_ref) ** 2])


@pytest.mark.parametrize(
    ("scale", "armatures", "arm_ref"),
    [
        # a_ref = max(a, 0.1 rms of the positive ones): rms(0.02, 0.005, 0.003) = 0.012028
        (
            0.1,
            [0.02, 0.0, 0.005, 0.0, 0.003, 0.0],
            [0.02, 0.0012028, 0.005, 0.0012028, 0.003, 0.0012028],
        ),
        # no positive armature: a_ref = 0.1
        (1.0, [0.0] * 6, [0.1] * 6),
    ],
)
def test_weights_are_the_documented_ones_floored(seed_robot, scale, armatures, arm_ref):
    robot = seed_robot
    p0 = robot.parameters * scale
    p0[10 * N_B :] = armatures
    traj = paper_trajectory()
    metric = PhysicalMetric(robot, p0, traj, 20.0, 1e-3)
    E = excitation(robot, p0, traj)
    raw = _raw_weights(p0, E, arm_ref)
    expected = np.maximum(raw, 1e-3 * raw.max())
    assert np.abs(metric.weights - expected).max() < 1e-4 * expected.max()  # a_ref to 5 digits
    assert np.all(np.abs(metric.weights / expected - 1.0) < 1e-4)
    assert np.any(raw < 1e-3 * raw.max())  # the floor acts here
    # every block adapts at the same relative rate tr(Gamma_jj^-1 E_jj), but the floored
    # ones (slower); and lambda_max(Gamma^-1 E) = omega_a^2
    G_inv = metric.gamma_inv
    rates = [
        np.trace(
            G_inv[10 * b : 10 * b + 10, 10 * b : 10 * b + 10]
            @ E[10 * b : 10 * b + 10, 10 * b : 10 * b + 10]
        )
        for b in range(N_B)
    ]
    rates += [G_inv[i, i] * E[i, i] for i in range(10 * N_B, p0.size)]
    rates = np.array(rates)
    top = rates.max()
    floored = raw < 1e-3 * raw.max()
    assert np.all(np.abs(rates[~floored] - top) < 1e-9 * top)
    assert np.all(rates[floored] < top)
    omega2 = np.max(np.linalg.eigvals(G_inv @ E).real)
    assert abs(omega2 - 400.0) < 1e-9 * 400.0


def test_energy_is_half_the_metric_norm_and_scales(seed_robot, rng):
    """Gamma^-1 scaled by 2 halves Gamma: the energy halves; on the armatures (a diagonal)
    the energy is 1/2 sum d_i^2 / Gamma^-1_ii exactly."""
    robot = seed_robot
    traj = paper_trajectory()
    one = PhysicalMetric(robot, robot.parameters, traj, 20.0, 1e-3)
    two = PhysicalMetric(robot, robot.parameters, traj, 20.0, 1e-3, scale=2.0)
    assert np.abs(two.gamma_inv - 2.0 * one.gamma_inv).max() < 1e-12 * np.abs(one.gamma_inv).max()
    d = rng.normal(size=robot.parameters.size) * 1e-3
    body, arm = d.copy(), d.copy()
    body[10 * N_B :] = 0.0
    arm[: 10 * N_B] = 0.0
    for metric in (one, two):
        diag = np.diag(metric.gamma_inv)[10 * N_B :]
        expected = 0.5 * float(np.sum(arm[10 * N_B :] ** 2 / diag))
        assert abs(metric.energy(arm) - expected) < 1e-12 * expected
        assert abs(metric.energy(d) - metric.energy(body) - expected) < 1e-9 * metric.energy(d)
    assert abs(two.energy(body) - 0.5 * one.energy(body)) < 1e-12 * one.energy(body)
    off = PhysicalMetric(robot, robot.parameters, traj, 20.0, 1e-3, scale=0.0)
    assert np.isnan(off.energy(d))
    assert not off.gamma_inv.any()


def test_the_set_is_checked_on_every_eigenvalue_and_armature(seed_robot):
    robot = seed_robot
    p0 = robot.parameters
    metric = PhysicalMetric(robot, p0, paper_trajectory(), 20.0, 1e-3)
    assert metric.inside(p0)
    # body 0 with K = I - 1.5 v v^T: one eigenvalue -0.5, the other three 1
    W = pseudo_inertia(p0[:10])
    lam, U = np.linalg.eigh(W)
    half = (U * np.sqrt(lam)) @ U.T
    v = np.array([0.5, 0.5, 0.5, 0.5])
    J = half @ (np.eye(4) - 1.5 * np.outer(v, v)) @ half
    x = p0.copy()
    x[:10] = dynamic_parameters(J)
    assert not metric.inside(x)
    projected = metric.project(x.copy())
    assert metric.inside(projected)
    # a negative armature: outside, whichever armature
    for i in (10 * N_B, p0.size - 1):
        y = p0.copy()
        y[i] = -1e-6
        assert not metric.inside(y)
        assert metric.project(y.copy())[i] == 0.0


def test_singular_bodies_keep_margin_zero():
    """The 3RRR's platform is a lamina (singular pseudo-inertia): its margin is 0 and its
    own estimate is inside the set (a margin > 0 would move it)."""
    import pcontrol

    robot = pcontrol.load_robot("3rrr")
    traj = pcontrol.Sinusoid(robot.home[robot.qidx_i], 0.01 * np.ones(3), np.ones(3))
    metric = PhysicalMetric(robot, robot.parameters, traj, 20.0, 0.25)
    singular = natural_metric(robot.parameters[: 10 * 7].reshape(7, 10)).singular
    assert singular.any()
    assert not singular.all()
    np.testing.assert_array_equal(metric.margins, np.where(singular, 0.0, 0.25))
    p = robot.parameters.copy()
    np.testing.assert_array_equal(metric.project(p), robot.parameters)


def test_a_reference_that_excites_nothing_is_refused(seed_robot):
    """A set-point on the horizontal seed robot: the regressor is zero along it. The gains
    scaled by it would be ~1e300 (the first step overflowed): refused, unless adaptation
    is off (then the gain is zero)."""
    robot = seed_robot
    theta = robot.home[robot.qidx_i]
    still = Fixed(theta, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidInputError, match="does not excite") as info:
        AdaptiveHybridController(robot, still, robot.parameters, parameter_geometry="physical")
    assert (info.value.name, info.value.received) == ("trajectory", still)
    assert info.value.expected == "a reference along which the regressor is not zero"
    off = AdaptiveHybridController(
        robot, still, robot.parameters, parameter_geometry="physical", adaptation=0.0
    )
    assert not off.adapting
    assert not off._gamma_inv.any()
    assert off._metric.frequency == 0.0
