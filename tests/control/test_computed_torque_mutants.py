"""ComputedTorqueController: a subclass with a law of its own takes the reference path.

Mutation testing (docs/testing.md). Oracle: the subclass's own law (the plain law's u
written out twice over) against the plain controller's, on the compiled path."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import ComputedTorqueController
from pcontrol.trajectory import paper_trajectory


class Doubled(ComputedTorqueController):
    """The computed-torque law with u doubled (a law the compiled step does not know)."""

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):
        u, a, p_dot, e_m, r = super()._motion(state, ref, p_hat, e_f, e_f_dot)
        return 2.0 * u, a, p_dot, e_m, r


@pytest.mark.skipif(not pcontrol.kernels.JIT_ENABLED, reason="the compiled path is off")
def test_a_law_of_its_own_is_the_one_applied_with_jit(seed_robot):
    """The plain controller takes the compiled step (seconds: it is loaded), the subclass
    its own law on the reference path: twice the plain u."""
    robot = seed_robot.with_torque_limits(1e3)
    traj = paper_trajectory()
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    plain = ComputedTorqueController(robot, traj, robot.parameters)
    own = Doubled(robot, traj, robot.parameters)
    assert own.jit
    assert own.evaluate_compiled(0.0, s.q, s.v, None, own.internal_state) is None
    base = plain.step(0.0, s.q, s.v)
    doubled = own.step(0.0, s.q, s.v)
    assert np.abs(base.u).max() > 1e-3
    np.testing.assert_allclose(doubled.u, 2.0 * base.u, rtol=1e-12, atol=1e-12)


def test_every_option_reaches_the_controller(seed_robot):
    """The documented defaults K_p = 400, K_v = 40 (critically damped at 20 rad/s), and
    each option passed on: a distribution option (an unknown one refused by name), the
    force law (its filter A_f), the thresholds (cond(A_d) = 4.8 here: above an error
    threshold of 3), the policy and the closure tolerance."""
    from pcontrol import ClosureTolerance, ForceLaw, InvalidInputError, SingularityThresholds
    from pcontrol.errors import SingularConfigurationError

    robot = seed_robot.with_torque_limits(1e3)
    traj = paper_trajectory()
    p = robot.parameters
    ctrl = ComputedTorqueController(robot, traj, p, jit=False)
    np.testing.assert_array_equal(ctrl.K_p, 400.0 * np.eye(2))
    np.testing.assert_array_equal(ctrl.K_v, 40.0 * np.eye(2))
    with pytest.raises(InvalidInputError) as info:
        ComputedTorqueController(
            robot, traj, p, distribution="qp", distribution_options={"no_such_option": 1}
        )
    assert info.value.name == "no_such_option"  # the unknown option named
    law = ForceLaw(A_f=-7.0)
    np.testing.assert_array_equal(
        ComputedTorqueController(robot, traj, p, force_law=law).cfg.A_f, -7.0 * np.eye(robot.k)
    )
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    strict = ComputedTorqueController(
        robot, traj, p, jit=False, singularity=SingularityThresholds(warn=2.0, error=3.0)
    )
    with pytest.raises(SingularConfigurationError) as err:
        strict.step(0.0, s.q, s.v)
    assert err.value.threshold == 3.0
    assert (
        ComputedTorqueController(robot, traj, p, singularity_policy="raise").singularity_policy
        == "raise"
    )
    tolerance = ClosureTolerance.ignore()
    assert ComputedTorqueController(robot, traj, p, closure=tolerance).closure is tolerance
