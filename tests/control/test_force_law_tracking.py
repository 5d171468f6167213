r"""The force half of the hybrid law in closed loop, on every bundled robot with internal
forces (r >= 1): the commandable closure forces reach step and sinusoidal targets as the
force law's gains say, and the motion does not change but for the zero-order hold's leakage.

**The loop at rest** (``docs/formulation.md``, "Force law"). At home, with a constant
reference, the exact model and adaptation off, e_m = r = 0 and u = N_bar, so
theta_ddot = 0 whatever gamma: internal torques N_a gamma leave u unchanged and J_a does
not change at rest. The state never moves; only the force loop evolves. Let tau_p be the
minimum-norm torques of u, lambda_0 = lambda(tau_p) their closure forces,
D = d lambda / d gamma (k x r, exact: lambda is affine in tau), B an orthonormal basis of
range(D), Sigma = B^T D (r x r), and in B's coordinates the target F = B^T lambda_d, the
filter x = B^T e_f, the logged force l = B^T lambda and l_0 = B^T lambda_0. With the exact
model the prediction of lambda is exact, and the redistribution with weight rho,

    min_gamma 1/2 |gamma|^2 + rho/2 |l_0 + Sigma gamma - (F - K_f x)|^2,

gives gamma = -rho (I + rho Sigma^T Sigma)^-1 Sigma^T (l_0 - F + K_f x), hence (push-through
identity) l = E l_0 + (I - E)(F - K_f x), E = (I + rho Sigma Sigma^T)^-1, whose eigenvalues
eps_i = 1 / (1 + rho sigma_i^2) (sigma_i the singular values of Sigma, [1/m]) are the
fractions of the target missed. The controller measures at t_j the forces of the torques
held over the previous period, y_j = l_{j-1} (y_0 = B^T lambda(tau = 0): the simulator
holds zero torques before the first sample), and integrates the filter by explicit Euler
with A_f = -a I, K_f = k I, T the period:

    (R)  l_j = E l_0 + (I - E)(F_j - k x_j),    x_{j+1} = (1 - aT) x_j + T (y_j - F_j).

The logged force l_j is that of the torques computed at t_j, so with k = 0 (the default)
every sample has l_j - F_j = -E (F_j - l_0): a step is reached at its first sample
(settling time 0) and a sinusoid is followed without lag, both to the fraction
eps_max = 1 / (1 + rho sigma_min^2). With k > 0 each eigen-direction of E is the
second-order loop

    x_{n+1} - (1 - aT) x_n + T (1 - eps) k x_{n-1} = T (eps l_0 + (1 - eps) F - F),

characteristic polynomial z^2 - (1 - aT) z + T (1 - eps) k; a step's steady error is
(I + (I - E) k / a)^-1 E (l_0 - F): K_f divides the weight's error by 1 + (1 - eps) k / a.
A sinusoid of frequency w leaves the error H(e^{iwT}) times its amplitude, per direction,

    H(z) = -eps - (1 - eps) k T ((1 - eps) z^-1 - 1) / (z - 1 + aT + T (1 - eps) k z^-1).

The tests check (R) sample by sample (to 1e-12 of the force scale; measured 2e-16 to 7e-15)
and the closed forms derived from it; a sign or scale error of the filter, of K_f or of
the weight changes (R) by far more.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
import scipy.linalg

import pcontrol
from pcontrol import forward_dynamics
from pcontrol.control import DEFAULT_FORCE_WEIGHT, AdaptiveHybridController, ForceLaw
from pcontrol.simulation import Simulator

pytestmark = pytest.mark.usefixtures("step_path")  # the fused and the numpy paths

REDUNDANT = [name for name in sorted(pcontrol.bundled_robots()) if pcontrol.load_robot(name).r >= 1]
A, K = 5.0, 20.0  # the filter's rate a [1/s] (the default A_f = -5) and the gain k [1/s]
SIZE = 2.0  # |target step| along the commandable directions [N]


def test_every_redundant_bundled_robot_is_covered():
    assert REDUNDANT == [
        "4rrr",
        "dual_arm",
        "redundant_2dof",
        "redundant_4leg",
        "stewart_redundant",
    ]


@cache
def at_rest(name: str):
    """The force loop's constants at home: robot, B, Sigma, l_0, y_0, lambda_0 (forward
    dynamics and a null-space basis of scipy's, not the controller's)."""
    robot = pcontrol.load_robot(name)
    s = robot.state(robot.home)
    tau_p = np.linalg.lstsq(s.J_a.T, s.J.T @ s.N, rcond=None)[0]  # minimum norm
    lam_0 = forward_dynamics(s, tau_p).multipliers
    null = scipy.linalg.null_space(s.J_a.T)
    D = np.column_stack(
        [forward_dynamics(s, tau_p + null[:, j]).multipliers - lam_0 for j in range(robot.r)]
    )
    B = scipy.linalg.orth(D)
    y_0 = B.T @ forward_dynamics(s, np.zeros(robot.n_a)).multipliers
    return robot, B, B.T @ D, B.T @ lam_0, y_0, lam_0


def direction(r: int) -> np.ndarray:
    """The target's direction in B's coordinates (r,), norm SIZE."""
    c = np.linspace(1.0, 0.5, r)
    return SIZE * c / np.linalg.norm(c)


def run_at_rest(robot, law, duration):
    theta0 = robot.home[robot.qidx_i]
    reference = pcontrol.Sinusoid(theta0, np.zeros(robot.m), np.ones(robot.m))
    ctrl = AdaptiveHybridController(
        robot, reference, robot.parameters, adaptation=0.0, force_law=law
    )
    # plant step = period: at rest RK4 is exact whatever its step (nothing moves)
    res = Simulator(robot, ctrl, plant_step=0.01).run(duration)
    assert res.metrics()["saturated_steps"] == 0  # the limits are not what is tested
    assert np.abs(res.theta - theta0).max() < 1e-12  # at rest: nothing moves (0 measured)
    return res


def recurrence(E, l_0, y_0, F, k, period=0.01):
    """(R) iterated: the logged commandable forces l_j (N, r) for targets F (N, r)."""
    r = E.shape[0]
    x, y, out = np.zeros(r), y_0, []
    for F_j in F:
        l_j = E @ l_0 + (np.eye(r) - E) @ (F_j - k * x)
        out.append(l_j)
        x, y = (1 - A * period) * x + period * (y - F_j), l_j
    return np.array(out)


def check_recurrence(name, res, F, rho, k):
    """The run's commandable forces follow (R), its other forces stay lambda_0's."""
    robot, B, Sigma, l_0, y_0, lam_0 = at_rest(name)
    E = np.linalg.inv(np.eye(robot.r) + rho * Sigma @ Sigma.T)
    logged = res.multipliers @ B
    scale = max(1.0, float(np.abs(F).max()), float(np.abs(lam_0).max()))
    assert np.abs(logged - recurrence(E, l_0, y_0, F, k)).max() < 1e-12 * scale
    other = (res.multipliers - lam_0) @ (np.eye(robot.k) - B @ B.T)
    assert np.abs(other).max() < 1e-12 * scale  # measured 2e-13 (Stewart) at most
    return E, logged


@pytest.mark.parametrize("name", REDUNDANT)
def test_a_step_is_reached_with_the_default_weight(name):
    """ForceLaw(desired=...) alone tracks: the default weight (1e4 m^2) misses the target
    by E (F - l_0) from the first sample on (k = 0, settling time 0), at most
    eps_max = 1 / (1 + 1e4 sigma_min^2) of the step: 1.2e-5 on the seed robot, 6.7e-4 on the
    dual arm (sigma_min 0.39/m). The paper's weight 0 would leave the forces at l_0."""
    robot, B, Sigma, l_0, _, lam_0 = at_rest(name)
    c = direction(robot.r)
    law = ForceLaw(desired=lam_0 + B @ c)
    assert law.weight == DEFAULT_FORCE_WEIGHT
    res = run_at_rest(robot, law, 0.2)
    F = np.tile(l_0 + c, (res.t.size, 1))
    E, logged = check_recurrence(name, res, F, DEFAULT_FORCE_WEIGHT, 0.0)
    assert np.abs(logged - F - E @ (l_0 - F[0])).max() < 1e-12 * SIZE
    eps_max = 1.0 / (1.0 + DEFAULT_FORCE_WEIGHT * np.linalg.svd(Sigma, compute_uv=False)[-1] ** 2)
    assert eps_max < 1e-3
    error = np.linalg.norm(logged - F, axis=1)
    assert error.max() <= eps_max * SIZE * (1 + 1e-9)
    assert error.max() > 0.1 * eps_max * SIZE  # the weight's error is there: rho is finite
    free = ForceLaw(desired=lam_0 + B @ c, weight=0.0)
    assert np.abs(run_at_rest(robot, free, 0.05).multipliers @ B - l_0).max() < 1e-12 * SIZE


def step_response(eps, delta, y_gap, k, n, period=0.01):
    """Closed form of one eigen-direction of (R) after a step from l_0 to l_0 + delta at
    t = 0 (x_0 = 0, y_0 = l_0 + y_gap): the error l_n - F (n,).

    x_n = x_ss + c1 z1^n + c2 z2^n with z1, z2 the roots of the characteristic polynomial,
    x_ss = u_ss / a, u_ss = -eps delta / (1 + (1 - eps) k / a), from x_0 = 0 and
    x_1 = T (y_0 - F); then l_n - F = -eps delta - (1 - eps) k x_n.
    """
    u_ss = -eps * delta / (1 + (1 - eps) * k / A)
    x_ss = u_ss / A
    z1, z2 = np.roots([1.0, -(1 - A * period), period * (1 - eps) * k]).astype(complex)
    x1 = period * (y_gap - delta)
    c1 = (x1 - x_ss + x_ss * z2) / (z1 - z2)  # c1 + c2 = -x_ss, c1 z1 + c2 z2 = x1 - x_ss
    c2 = -x_ss - c1
    j = np.arange(n)
    x = x_ss + (c1 * z1**j + c2 * z2**j).real
    return -eps * delta - (1 - eps) * k * x


def settling_index(deviation, size):
    """First sample from which |deviation| stays within 2 % of size."""
    outside = np.flatnonzero(deviation > 0.02 * size)
    return 0 if outside.size == 0 else int(outside[-1]) + 1


@pytest.mark.parametrize("name", REDUNDANT)
def test_a_step_with_force_feedback(name):
    """K_f = 20/s, A_f = -5/s and rho = 1 / sigma_min^2 (half the target missed without
    feedback along the weakest direction): the steady error is
    (I + (I - E) k / a)^-1 E (l_0 - F), along that direction (l_0 - F) / 6, and the
    settling time (2 %) is that of the closed-form modal response: 0.15 s on the seed
    robot and 4RRR (roots 0.829 and 0.121 per 10 ms period), 0.11 s (4 legs), 0.13 s
    (Stewart), 0.20 s (dual arm, six directions mixed); the measured ones are the same
    samples (allowed: one sample, as the robots with gravity start the step with the
    filter's response to their first measurement, lambda(tau = 0))."""
    robot, B, Sigma, l_0, y_0, lam_0 = at_rest(name)
    rho = 1.0 / np.linalg.svd(Sigma, compute_uv=False)[-1] ** 2
    c = direction(robot.r)
    law = ForceLaw(desired=lam_0 + B @ c, A_f=-A, gain=K, weight=rho)
    res = run_at_rest(robot, law, 1.5)
    F = np.tile(l_0 + c, (res.t.size, 1))
    E, logged = check_recurrence(name, res, F, rho, K)
    eps, V = np.linalg.eigh(E)
    assert eps.max() == pytest.approx(0.5, rel=1e-12)
    steady = np.linalg.solve(np.eye(robot.r) + (np.eye(robot.r) - E) * K / A, E @ (l_0 - F[0]))
    assert np.abs(logged[-1] - F[-1] - steady).max() < 1e-9 * SIZE  # 1.4e-12 N measured
    modes = [
        step_response(e, d, g, K, res.t.size)
        for e, d, g in zip(eps, V.T @ c, V.T @ (y_0 - l_0), strict=True)
    ]
    predicted = np.array(modes).T @ V.T  # (N, r) errors l - F
    size = float(np.linalg.norm(c + steady))  # l_ss - l_0
    expected = settling_index(np.linalg.norm(predicted - steady, axis=1), size)
    measured = settling_index(np.linalg.norm(logged - F - steady, axis=1), size)
    assert abs(measured - expected) <= 1
    assert 0.1 <= 0.01 * measured <= 0.2
    if name == "redundant_2dof":
        assert 0.01 * measured == pytest.approx(0.15)
        assert steady[0] == pytest.approx(-c[0] / 6, rel=1e-9)


def frequency_response(eps, k, w, period=0.01):
    """H(e^{iwT}) of one eigen-direction: the error l - F per unit of target."""
    z = np.exp(1j * w * period)
    den = z - 1 + A * period + period * (1 - eps) * k / z
    return -eps - (1 - eps) * k * period * ((1 - eps) / z - 1) / den


@pytest.mark.parametrize("gains", ["default", "feedback"])
@pytest.mark.parametrize("name", REDUNDANT)
def test_a_sinusoidal_target(name, gains):
    """lambda_d(t) = lambda_0 + B c sin(2 pi t), a function of time. Default gains: the
    error is -E c sin(2 pi t_j) at every sample (no lag, at most eps_max of the amplitude).
    K_f = 20/s, rho = 1 / sigma_min^2: after the transient (1.2 s, 0.83^120 = 2e-10) the
    error is Im(H(e^{iwT}) c e^{iwt}) per eigen-direction; |H| = 0.219 along the weakest
    one (the error a quarter of what rho alone leaves at w = 2 pi rad/s: |H| = 0.5)."""
    robot, B, Sigma, l_0, _, lam_0 = at_rest(name)
    c = direction(robot.r)
    w = 2 * np.pi
    rho, k = (
        (None, 0.0)
        if gains == "default"
        else (1.0 / np.linalg.svd(Sigma, compute_uv=False)[-1] ** 2, K)
    )
    law = ForceLaw(desired=lambda t: lam_0 + B @ c * np.sin(w * t), A_f=-A, gain=k, weight=rho)
    res = run_at_rest(robot, law, 1.6 if k else 0.2)
    F = l_0 + np.sin(w * res.t)[:, None] * c
    E, logged = check_recurrence(name, res, F, law.weight, k)
    eps, V = np.linalg.eigh(E)
    H = np.array([frequency_response(e, k, w) for e in eps])
    predicted = np.imag(np.exp(1j * w * res.t)[:, None] * (H * (V.T @ c))) @ V.T
    late = res.t >= (1.2 if k else 0.0)
    assert np.abs(logged - F - predicted)[late].max() < 1e-9 * SIZE
    if gains == "default":
        assert np.abs(H + eps).max() < 1e-15
        assert np.linalg.norm(logged - F, axis=1).max() <= eps.max() * SIZE * (1 + 1e-9)
    else:
        assert np.abs(H[np.argmax(eps)]) == pytest.approx(0.2187, abs=1e-4)


@pytest.mark.parametrize("name", REDUNDANT)
def test_the_motion_is_unchanged_but_for_the_hold(name):
    """The demonstration trajectory, exact model, adaptation off, 10 ms hold, limits x10
    (saturation would change u), 0.5 s: with and without lambda_d(t) = lambda_0 + B c
    (1 + 0.5 sin 4 pi t) (default weight), B at home.

    The force command changes theta by the hold's leakage only (internal torques held
    while J_a turns): measured 3.5e-4 rad (seed), 2.8e-5 (4 legs), 3.4e-5 (4RRR), 3.9e-8 m
    (Stewart), 8.1e-6 rad (dual arm), at most 1.8e-3 of the motion's amplitude and below
    the free run's own tracking error under the hold on every robot (7.6e-4, 7.9e-4,
    3.2e-4, 6.1e-6, 8.6e-5). The commandable force misses its 1-3 N target by at most
    3.7e-2, 2.2e-2, 8.3e-3, 9.5e-3, 3.6e-2 N (the prediction takes the reference
    acceleration a_r, from which the acceleration u produces differs by
    M_bar^-1 (C_bar + K_d) r, r != 0 under the hold), against 2.7-7.8 N without it.
    """
    robot = pcontrol.load_robot(name)
    robot = robot.with_torque_limits(10 * robot.torque_upper)
    _, B, _, _, _, lam_0 = at_rest(name)
    c = direction(robot.r)

    def desired(t):
        return lam_0 + B @ c * (1.0 + 0.5 * np.sin(4 * np.pi * t))

    runs = {}
    for label, law in (("free", ForceLaw()), ("force", ForceLaw(desired=desired))):
        ctrl = AdaptiveHybridController(
            robot, robot.reference_trajectory(), robot.parameters, adaptation=0.0, force_law=law
        )
        runs[label] = Simulator(robot, ctrl).run(0.5)
        assert runs[label].metrics()["saturated_steps"] == 0

    def commandable_error(res, every=1):
        return max(
            np.linalg.norm(robot.state(q).commandable_forces.T @ (lam - desired(t)))
            for t, q, lam in zip(
                res.t[::every], res.q[::every], res.multipliers[::every], strict=True
            )
        )

    leak = float(np.abs(runs["force"].theta - runs["free"].theta).max())
    assert leak < float(np.abs(runs["free"].error).max())
    amplitude = float(np.abs(runs["free"].theta_des - runs["free"].theta_des[0]).max())
    assert leak < 5e-3 * amplitude  # 1.8e-3 measured (seed)
    assert commandable_error(runs["force"]) < 0.1  # 3.7e-2 N measured (seed)
    assert commandable_error(runs["free"], every=10) > 1.0
