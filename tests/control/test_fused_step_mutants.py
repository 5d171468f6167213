"""The fused step's less travelled branches, each against the reference (numpy) path:
in-place and other QPs with a torque weight or a light force term, inputs of other
layouts, inputs beyond 1e150, an exactly singular A_d, a distributor returning NaN.

Mutation testing (docs/testing.md). The oracle is the reference path (``jit=False``),
which shares no code with the fused step's kernels and buffers."""

from __future__ import annotations

import numpy as np
import pytest
from test_fused import assert_same, both

from pcontrol import (
    AdaptiveHybridController,
    ClosureTolerance,
    ForceLaw,
    InvalidInputError,
    SingularConfigurationError,
    forward_dynamics,
)
from pcontrol.distribution import MinimumNorm
from pcontrol.kernels import JIT_ENABLED
from pcontrol.trajectory import ReferenceSample

pytestmark = pytest.mark.skipif(
    not JIT_ENABLED, reason="compares the compiled path with the numpy path (numba is off)"
)


def _steps(robot, traj, rng, count=4):
    """States near the reference, half of them far enough off for the limits to bind."""
    steps = []
    for i, t in enumerate(np.linspace(0.0, 1.0, count)):
        ref = traj(t)
        offset = rng.uniform(-1.0, 1.0, 2) * (1e-4 if i % 2 else 3e-2)
        s = robot.reduced_state(ref.position + offset, ref.velocity)
        steps.append((t, s.q, s.v, forward_dynamics(s, np.zeros(robot.n_a)).multipliers))
    return steps


@pytest.mark.parametrize("options", [{"in_place": True}, {"solver": "osqp"}])
@pytest.mark.parametrize("term", ["weight", "force"])
def test_qps_with_a_torque_weight_or_a_light_force_term(seed_robot, rng, options, term):
    """W != I, or a force term of weight 0.5 (< 1), with the in-place QP (its P and q
    change: not the plain problem) and with a QP through the problem object."""
    for limit in (1e3, 0.2):
        robot = seed_robot.with_torque_limits(limit)
        traj = robot.reference_trajectory()
        extra = (
            {"torque_weight": np.array([1.0, 3.0, 0.5])}
            if term == "weight"
            else {"force_law": ForceLaw(desired=np.array([2.0, -1.0, 0.5, 1.0]), weight=0.5)}
        )

        def make(robot=robot, traj=traj, extra=extra, **kw):
            return AdaptiveHybridController(
                robot, traj, robot.parameters, distribution="qp",
                distribution_options=options, **extra, **kw,
            )  # fmt: skip

        outs = both(make, _steps(robot, traj, rng))
        if limit < 1:
            assert {o.status.value for o in outs} - {"ok"}
    # the weight changes the torques (the comparison above is not vacuous)
    robot = seed_robot.with_torque_limits(1e3)
    traj = robot.reference_trajectory()
    t, q, v, f = _steps(robot, traj, rng, count=1)[0]
    plain = AdaptiveHybridController(robot, traj, robot.parameters, distribution="qp",
                                     distribution_options=options)  # fmt: skip
    weighted = AdaptiveHybridController(robot, traj, robot.parameters, distribution="qp",
                                        distribution_options=options, **extra)  # fmt: skip
    assert np.abs(plain.step(t, q, v, f).tau_a - weighted.step(t, q, v, f).tau_a).max() > 1e-6


class _Strided:
    """A reference whose samples are strided views (not contiguous)."""

    def __init__(self, traj):
        self.traj, self.size = traj, traj.size

    def __call__(self, t):
        ref = self.traj(t)
        return ReferenceSample(*(np.repeat(x, 2)[::2] for x in ref))


def test_inputs_of_other_layouts(seed_robot, rng):
    robot = seed_robot.with_torque_limits(1e3)
    traj = _Strided(robot.reference_trajectory())
    steps = [
        (t, q, v, np.repeat(f, 2)[::2])
        for t, q, v, f in _steps(robot, robot.reference_trajectory(), rng, 2)
    ]

    def make(**kw):
        return AdaptiveHybridController(robot, traj, robot.parameters, **kw)

    outs = both(make, steps)
    assert all(isinstance(o.reference, ReferenceSample) for o in outs)
    # evaluate_compiled with a strided force: the law at x, no side effect
    fused, reference = make(jit=True), make(jit=False)
    t, q, v, f = steps[0]
    x = fused.internal_state
    x[: x.size - robot.k] *= 1.1
    x[x.size - robot.k :] = 0.01
    before = fused.internal_state
    out, x_dot = fused.evaluate_compiled(t, q, v, f, x)
    assert np.array_equal(fused.internal_state, before)
    expected = reference.evaluate(t, robot.state(q, v), np.ascontiguousarray(f), x)
    assert_same(out, expected.output)
    assert np.abs(x_dot - expected.x_dot).max() <= 1e-12 * max(1.0, np.abs(expected.x_dot).max())


def test_inputs_beyond_the_bound_and_a_bad_reference_velocity(seed_robot):
    """Refused by name on both paths (the fused step took a finite t beyond 1e150)."""
    q, v = seed_robot.home, np.zeros(seed_robot.n)

    class Broken:
        size = 2

        def __call__(self, t):
            return ReferenceSample(np.ones(2), np.array([0.0, np.nan]), np.zeros(2))

    cases = [
        (None, (0.0, np.where(np.arange(6) == 1, 1e151, q), v, None), "q"),
        (None, (0.0, q, np.full(6, -1e151), None), "v"),
        (None, (0.0, q, v, np.array([0.0, 1e151, 0.0, 0.0])), "force"),
        (Broken(), (0.0, q, v, None), "reference velocity"),
        (None, (0.0, q, v, np.repeat(np.zeros(3), 2)[::2]), "force"),  # strided, 3 rows
        (None, (1e151, q, v, None), "t"),
        (None, (-1e151, q, v, None), "t"),
    ]
    for traj, args, name in cases:
        for jit in (True, False):
            ctrl = AdaptiveHybridController(
                seed_robot, traj or seed_robot.reference_trajectory(), seed_robot.parameters,
                jit=jit,
            )  # fmt: skip
            with pytest.raises(InvalidInputError) as info:
                ctrl.step(*args)
            assert info.value.name == name, (name, jit)


def test_an_exactly_singular_A_d_is_the_reference_paths_error(seed_robot):
    """At q = 0 the seed robot's A_d is exactly singular: the same error on both paths."""
    errors = []
    for jit in (True, False):
        ctrl = AdaptiveHybridController(
            seed_robot, seed_robot.reference_trajectory(), seed_robot.parameters, jit=jit,
            closure=ClosureTolerance.ignore(),
        )  # fmt: skip
        with pytest.raises(SingularConfigurationError) as info:
            ctrl.step(0.0, np.zeros(6), np.zeros(6))
        e = info.value
        errors.append((str(e), e.kind, e.condition, e.threshold))
    assert errors[0] == errors[1]
    assert errors[0][1:] == ("parametrisation", np.inf, seed_robot.singularity.error)


def test_a_distributor_returning_nan_is_refused_on_both_paths(seed_robot):
    class Broken(MinimumNorm):
        name = "broken"

        def __call__(self, problem):
            result = super().__call__(problem)
            return result._replace(tau_a=np.full(problem.n_a, np.nan))

    s = seed_robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    for jit in (True, False):
        ctrl = AdaptiveHybridController(
            seed_robot, seed_robot.reference_trajectory(), seed_robot.parameters,
            distribution=Broken(), jit=jit,
        )  # fmt: skip
        with pytest.raises(InvalidInputError, match="'broken' returned non-finite") as info:
            ctrl.step(0.0, s.q, s.v)
        assert (info.value.name, info.value.expected) == ("distribution", "finite torques")
        assert np.isnan(info.value.received).all()
