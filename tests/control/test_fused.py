"""The fused (compiled) step equals the plain-numpy reference step to 1e-12, on every
bundled robot, every law, redistribution, policy and fallback."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from pcontrol import (
    ClosureWarning,
    InvalidInputError,
    SingularConfigurationError,
    forward_dynamics,
)
from pcontrol.control import AdaptiveHybridController, ComputedTorqueController, ForceLaw
from pcontrol.distribution import MinimumNorm
from pcontrol.kernels import JIT_ENABLED
from pcontrol.model import perturb_parameters
from pcontrol.trajectory import ReferenceSample

from conftest import reachable_states

pytestmark = pytest.mark.skipif(
    not JIT_ENABLED, reason="compares the compiled path with the numpy path (numba is off)"
)

FIELDS = ("tau_a", "u", "gamma", "e_m", "r", "e_f", "p_hat")


def assert_same(a, b, tol=1e-12):
    """Two ControlOutputs equal to tol relative to the torque scale (1e-12 of max(1, |.|))."""
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        scale = max(1.0, float(np.abs(y).max(initial=0.0)))
        assert np.abs(x - y).max(initial=0.0) <= tol * scale, (name, x, y)
    assert a.status == b.status
    assert abs(a.motion_residual - b.motion_residual) <= tol * max(1.0, float(np.abs(b.u).max()))
    if b.conditioning is None:
        assert a.conditioning is None
    else:
        for x, y in zip(a.conditioning, b.conditioning, strict=True):
            assert abs(x - y) <= tol * y
    np.testing.assert_array_equal(a.reference.position, b.reference.position)


def both(make, steps, **kw):
    """Run the same steps on a fused and a reference controller; compare outputs and
    internal states after each."""
    fused, reference = make(jit=True, **kw), make(jit=False, **kw)
    assert fused.jit
    assert not reference.jit
    outs = []
    for t, q, v, force in steps:
        a = fused.step(t, q, v, force)
        b = reference.step(t, q, v, force)
        assert_same(a, b)
        x, y = fused.internal_state, reference.internal_state
        assert np.abs(x - y).max() <= 1e-12 * max(1.0, float(np.abs(y).max()))
        outs.append(a)
    assert fused._fused not in (None, False)
    return outs


def steps_for(robot, rng, count=3):
    """(t, q, v, force) at random reachable states, forces of random torques."""
    out = []
    for i, s in enumerate(reachable_states(robot, rng, count=count)):
        force = forward_dynamics(s, 0.1 * rng.normal(size=robot.n_a)).multipliers
        out.append((0.01 * i, s.q, s.v, force))
        out.append((0.01 * i + 0.005, s.q, s.v, None))
    return out


def big(robot):
    return robot.with_torque_limits(1e4)


def test_adaptive_step_equals_the_reference(robot, rng):
    robot = big(robot)
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)

    def make(**kw):
        return AdaptiveHybridController(robot, traj, wrong, **kw)

    both(make, steps_for(robot, rng))


@pytest.mark.parametrize("legs", [3, 16])
def test_planar_family_step_equals_the_reference(legs, rng):
    """The generated planar mechanisms: A_d is block diagonal with a dense border column
    there (the structured condition number, pcontrol.kernels.structured), up to k = 30."""
    from pcontrol.robots import planar_legs

    robot = big(planar_legs(legs))
    traj = robot.reference_trajectory()
    wrong = perturb_parameters(robot.model, relative_error=0.1)

    def make(**kw):
        return AdaptiveHybridController(robot, traj, wrong, **kw)

    structured, *_, border, _, _ = make()._make_fused()._dependent_structure()
    assert structured  # with a border column (phi1, in every loop)
    assert border == robot.idx_d[0]
    outs = both(make, steps_for(robot, rng, count=2))
    assert all(out.conditioning is not None for out in outs)


def test_computed_torque_step_equals_the_reference(robot, rng):
    """One regressor call on tangent velocities, two on others (noise): both exact."""
    robot = big(robot)
    traj = robot.reference_trajectory()
    steps = steps_for(robot, rng, count=2)
    t, q, v, f = steps[0]
    steps.append((t, q, v + 1e-3 * rng.normal(size=robot.n), f))  # not tangent: A v != 0

    def make(**kw):
        return ComputedTorqueController(robot, traj, robot.parameters, **kw)

    with pytest.warns(ClosureWarning, match="not tangent to the loops"):  # once per run
        both(make, steps)


@pytest.mark.parametrize(
    ("distribution", "options"),
    [
        ("min_norm", None),
        ("exact_bounded", None),
        ("qp", {"in_place": True}),
        ("qp", {"solver": "osqp"}),
    ],
)
def test_every_redistribution_and_its_fallback(seed_robot, rng, distribution, options):
    """Limits at 0.2 N m: some steps saturate (min_norm) or are infeasible (the others'
    least-motion-error fallback); others are inside the limits."""
    robot = seed_robot.with_torque_limits(0.2)
    traj = robot.reference_trajectory()

    def make(**kw):
        return AdaptiveHybridController(
            robot, traj, robot.parameters, distribution=distribution,
            distribution_options=options, **kw,
        )  # fmt: skip

    steps = []
    for i, t in enumerate(np.linspace(0.0, 1.0, 8)):
        ref = traj(t)
        offset = rng.uniform(-1.0, 1.0, 2) * (1e-4 if i % 2 else 3e-2)
        s = robot.reduced_state(ref.position + offset, ref.velocity)
        steps.append((t, s.q, s.v, forward_dynamics(s, np.zeros(3)).multipliers))
    outs = both(make, steps)
    statuses = {o.status.value for o in outs}
    assert "ok" in statuses
    assert statuses - {"ok"}, statuses  # the limits bind somewhere


def test_redundancy_two_with_the_qp(rng):
    import pcontrol

    robot = big(pcontrol.load_robot("redundant_4leg"))
    traj = robot.reference_trajectory()

    def make(**kw):
        return AdaptiveHybridController(
            robot, traj, robot.parameters, distribution="qp",
            distribution_options={"in_place": True}, **kw,
        )  # fmt: skip

    both(make, steps_for(robot, rng, count=2))


def test_force_law_torque_weight_and_full_gains(robot, rng):
    """The force term (weight > 0, K_f, a desired force function), a torque weight W,
    Lambda2 != 0, a full Gamma^-1: every term of the law."""
    robot = big(robot)
    traj = robot.reference_trajectory()
    k, m, n_a = robot.k, robot.m, robot.n_a
    law = ForceLaw(
        desired=lambda t: np.linspace(-1.0, 1.0, k) * (1.0 + t), A_f=-3.0, gain=0.5, weight=2.0
    )
    W = np.diag(np.linspace(1.0, 2.0, n_a))
    p0 = perturb_parameters(robot.model, relative_error=0.1)
    n_p = p0.size
    G = rng.normal(size=(n_p, n_p))
    Gamma_inv = 1e-3 * (G @ G.T) / n_p

    def make(**kw):
        return AdaptiveHybridController(
            robot, traj, p0, force_law=law, torque_weight=W, adaptation=Gamma_inv,
            Lambda2=0.01 * np.ones((m, k)), parameter_bounds=None, **kw,
        )  # fmt: skip

    both(make, steps_for(robot, rng, count=2))


def test_adaptation_off_and_a_custom_distributor(seed_robot, rng):
    class Named(MinimumNorm):
        name = "my_min_norm"

    robot = big(seed_robot)
    traj = robot.reference_trajectory()

    def make(**kw):
        return AdaptiveHybridController(
            robot, traj, robot.parameters, adaptation=0.0, distribution=Named(), **kw
        )

    outs = both(make, steps_for(robot, rng, count=1))
    assert np.array_equal(outs[0].p_hat, robot.parameters)


def test_singularity_policies_match(seed_robot):
    """Near the workspace boundary: warn raises beyond 1e8 or warns, raise raises, damped
    hands the step to the reference path, ignore reports no conditioning."""
    from conftest import approach_boundary

    q, _ = approach_boundary(seed_robot, np.array([0.0, -1.0]), 2.0)
    v = np.zeros(seed_robot.n)
    traj = seed_robot.reference_trajectory()
    for policy in ("warn", "raise", "damped", "ignore"):
        results = []
        for jit in (True, False):
            ctrl = AdaptiveHybridController(
                seed_robot, traj, seed_robot.parameters, singularity_policy=policy, jit=jit
            )
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                try:
                    out = ctrl.step(0.0, q, v)
                except SingularConfigurationError as exc:
                    out = ("raised", exc.kind, exc.threshold)
            results.append((out, [str(w.message) for w in caught]))
        (a, wa), (b, wb) = results
        assert wa == wb, policy
        if isinstance(b[0], str):
            assert a == b, policy
        else:
            # rounding amplified by the conditioning: cond(A_d) ~ 2e7 here
            assert_same(a, b, tol=100 * np.finfo(float).eps * 2e7)
        if policy == "ignore":
            assert b.conditioning is None


def test_invalid_inputs_raise_the_same_errors(seed_robot):
    q, v = seed_robot.home, np.zeros(seed_robot.n)

    class Broken:
        size = 2

        def __call__(self, t):
            return ReferenceSample(np.array([1.0, np.nan]), np.zeros(2), np.zeros(2))

    cases = [
        (None, (0.0, np.where(np.arange(6) == 1, np.nan, q), v, None)),
        (None, (0.0, q, np.full(6, np.inf), None)),
        (None, (0.0, q, v, np.array([0.0, np.nan, 0.0, 0.0]))),
        (None, (0.0, q[:-1], v, None)),
        (None, (np.nan, q, v, None)),
        (Broken(), (0.0, q, v, None)),
    ]
    for traj, args in cases:
        messages = []
        for jit in (True, False):
            ctrl = AdaptiveHybridController(
                seed_robot, traj or seed_robot.reference_trajectory(), seed_robot.parameters,
                jit=jit,
            )  # fmt: skip
            with pytest.raises(InvalidInputError) as info:
                ctrl.step(*args)
            messages.append((str(info.value), info.value.name))
        assert messages[0] == messages[1]


def test_inputs_of_other_types_are_converted(seed_robot):
    """Lists, float32 and non-contiguous arrays take the validating path, same result."""
    traj = seed_robot.reference_trajectory()
    s = seed_robot.reduced_state(traj(0.0).position, traj(0.0).velocity)
    ref = AdaptiveHybridController(seed_robot, traj, seed_robot.parameters, jit=False)
    expected = ref.step(0.0, s.q, s.v)
    for q, v in (
        (s.q.tolist(), s.v.tolist()),
        (s.q.astype(np.float32).astype(np.float64), s.v),
        (np.repeat(s.q, 2)[::2], np.repeat(s.v, 2)[::2]),
    ):
        ctrl = AdaptiveHybridController(seed_robot, traj, seed_robot.parameters)
        assert_same(ctrl.step(0.0, q, v), ref.step(0.0, q, v) if q is not s.q else expected)


def test_exact_bounded_with_an_active_limit(seed_robot):
    """Limits 3 % below the min-norm torques' peak: still feasible through gamma, which
    the exact bounded solution clamps to its interval's end (a limit is active)."""
    traj = seed_robot.reference_trajectory()
    ref = traj(0.3)
    s = seed_robot.reduced_state(ref.position + 2e-3, ref.velocity)
    free = AdaptiveHybridController(big(seed_robot), traj, seed_robot.parameters, jit=False)
    peak = float(np.abs(free.step(0.3, s.q, s.v).tau_a).max())
    robot = seed_robot.with_torque_limits(0.97 * peak)

    def make(**kw):
        return AdaptiveHybridController(
            robot, traj, robot.parameters, distribution="exact_bounded", **kw
        )

    (out,) = both(make, [(0.3, s.q, s.v, None)])
    assert out.status.value == "ok"
    assert np.abs(out.tau_a).max() == pytest.approx(0.97 * peak, abs=1e-14)
