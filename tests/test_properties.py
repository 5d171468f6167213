"""Property-based tests (hypothesis, derandomised: the same examples every run).

Over random reachable poses, velocities, torques and limits: the projector and reduced
dynamics identities hold; redistribution either satisfies the limits and J_a^T tau = u or
says that it cannot; assembly either converges to a residual below 1e-12 or raises.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import pcontrol
from pcontrol import AssemblyError, SingularConfigurationError, forward_dynamics
from pcontrol.distribution import (
    DISTRIBUTORS,
    DistributionProblem,
    DistributionStatus,
    make_distributor,
)

from conftest import walk_to

ROBOT = pcontrol.load_robot("redundant_2dof")
PROFILE = settings(
    derandomize=True, deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow]
)
offset = st.floats(-0.3, 0.3, allow_nan=False)
speed = st.floats(-3.0, 3.0, allow_nan=False)
torque = st.floats(-2.0, 2.0, allow_nan=False)


def state_at(d1, d2, w1, w2):
    theta = ROBOT.home[ROBOT.qidx_i] + np.array([d1, d2])
    q = walk_to(ROBOT, theta)
    return ROBOT.reduced_state(theta, [w1, w2], guess=q)


@PROFILE
@given(offset, offset, speed, speed, torque, torque, torque)
def test_projector_and_reduced_dynamics(d1, d2, w1, w2, t1, t2, t3):
    s = state_at(d1, d2, w1, w2)
    P = s.P_omega
    assert np.abs(P @ P - P).max() < 1e-10
    assert np.abs(P @ s.A.T).max() < 1e-10
    assert np.abs(s.J.T @ P - s.J.T).max() < 1e-10
    assert np.abs(P - s.P_omega_from_J()).max() < 1e-10
    tau_a = np.array([t1, t2, t3])
    fd = forward_dynamics(s, tau_a)
    lhs = s.M_bar @ fd.theta_ddot + s.C_bar @ s.theta_dot + s.N_bar
    assert np.abs(lhs - s.J_a.T @ tau_a).max() < 1e-10
    assert np.abs(s.A @ fd.q_ddot + s.drift).max() < 1e-10


@st.composite
def problems(draw):
    d1, d2 = draw(offset), draw(offset)
    s = state_at(d1, d2, 0.0, 0.0)
    u = np.array([draw(st.floats(-3, 3)), draw(st.floats(-3, 3))])
    lower = np.array([draw(st.floats(-2.0, 0.0)) for _ in range(3)])
    width = np.array([draw(st.floats(0.0, 2.0)) for _ in range(3)])
    return DistributionProblem.build(s.J_a, u, lower, lower + width)


@pytest.mark.parametrize("name", DISTRIBUTORS)
@PROFILE
@given(problem=problems())
def test_redistribution_realises_u_or_says_so(name, problem):
    d = make_distributor(name)(problem)
    event(d.status.value)
    assert np.all(np.isfinite(d.tau_a))
    assert np.all(d.tau_a >= problem.lower)
    assert np.all(d.tau_a <= problem.upper)
    assert d.limit_violation == 0.0
    if d.status in (DistributionStatus.OK, DistributionStatus.SOLVER_FAILED):
        # realised (a failed QP solve falls back to the exact bounded solution: the
        # examples include lower == upper and 1e-7-wide boxes, where OSQP can fail)
        assert d.motion_residual < 1e-8 * problem.scale
    else:
        assert d.status in (DistributionStatus.SATURATED, DistributionStatus.INFEASIBLE)
        assert d.motion_residual > 0.0
    if name != "min_norm" and d.status is DistributionStatus.INFEASIBLE:
        # really infeasible: the least-squares fallback cannot realise u either
        assert d.motion_residual > 1e-10 * problem.scale


def test_assembly_converges_or_raises():
    """Over 40 derandomised poses within +-pi of home: each either assembles (residual
    below 1e-12, the independent coordinates kept) or raises an error carrying its
    residual or condition number. Both outcomes are counted: 19 of 40 assemble and 21 raise
    (measured), so an assembly that always raised (or never did) fails here."""
    outcomes: dict[str, int] = {"assembled": 0, "raised": 0}

    @PROFILE
    @given(st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi))
    def check(d1, d2):
        theta = ROBOT.home[ROBOT.qidx_i] + np.array([d1, d2])
        try:
            result = ROBOT.assemble(theta)
        except (AssemblyError, SingularConfigurationError) as exc:
            event(type(exc).__name__)
            context = exc.context  # the error carries its context (residual or condition)
            assert "residual" in context or "condition" in context
            outcomes["raised"] += 1
            return
        event("assembled")
        assert result.residual < 1e-12
        assert np.abs(ROBOT.residual(result.q)).max() < 1e-12
        assert np.array_equal(result.q[ROBOT.qidx_i], theta)
        outcomes["assembled"] += 1

    check()
    assert outcomes["assembled"] + outcomes["raised"] >= 40
    assert outcomes["assembled"] >= 15
    assert outcomes["raised"] >= 15
