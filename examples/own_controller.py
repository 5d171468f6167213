"""A controller of one's own: a PD with gravity compensation, simulated by pcontrol.

Anything with a ``robot``, a ``period``, ``reset()`` and ``step(t, q, v, force)``
returning a ``pcontrol.ControlOutput`` is a ``pcontrol.Controller``: the simulator drives
it like its own controllers. This one holds the seed robot at a target pose with

    u = N_bar(theta) - K_p (theta - theta_target) - K_d theta_dot,

the reduced generalised force of the independent coordinates, realised by the actuators
with the minimum-norm torques within their limits (J_a^T tau_a = u). It uses exported
types only (``State``, ``DistributionProblem``, ``MinimumNorm``, ``ControlOutput``).
The run starts at rest 0.1 rad away from the target, with gravity in the robot's plane;
the script prints how the error decays and the torques at the end (gravity's).

    python examples/own_controller.py
"""

from __future__ import annotations

import numpy as np

import pcontrol


class PDGravity:
    """u = N_bar - K_p e - K_d theta_dot, minimum-norm torques within the limits."""

    name, distribution = "pd_gravity", "min_norm"

    def __init__(self, robot, target, K_p=30.0, K_d=1.5, period=0.01):
        self.robot, self.period = robot, period
        self.target, self.K_p, self.K_d = np.asarray(target, dtype=float), K_p, K_d

    def reset(self):
        """Nothing to reset: no internal state."""

    def step(self, t, q, v, force=None):
        """The torques for the measured (q, v) at time t [s]."""
        state = self.robot.state(q, v)
        error = state.theta - self.target
        u = state.N_bar - self.K_p * error - self.K_d * state.theta_dot
        robot = self.robot
        problem = pcontrol.DistributionProblem.build(
            state.J_a, u, robot.torque_lower, robot.torque_upper
        )
        torques = pcontrol.MinimumNorm()(problem)
        return pcontrol.ControlOutput(torques.tau_a, u=u, status=torques.status, e_m=error)


def main() -> None:
    """Hold the robot at its home pose from 0.1 rad away, with gravity in its plane."""
    robot = pcontrol.load_robot("redundant_2dof", variant="vertical")  # gravity in the plane
    target = robot.home[robot.qidx_i]
    controller = PDGravity(robot, target)
    assert isinstance(controller, pcontrol.Controller)  # the protocol, checked
    result = pcontrol.Simulator(robot, controller).run(2.0, theta0=target + np.array([0.1, -0.1]))
    error = np.abs(result.theta - target).max(axis=1)
    print(result)
    for t in (0.0, 0.5, 1.0, 2.0):
        print(
            f"t = {t:3.1f} s: max |theta - target| = {error[np.searchsorted(result.t, t)]:.2e} rad"
        )
    state = robot.state(result.q[-1])
    print(
        f"final torques {np.round(result.tau_a[-1], 4)} N m; they balance gravity: "
        f"|J_a^T tau_a - N_bar| = {np.abs(state.J_a.T @ result.tau_a[-1] - state.N_bar).max():.1e}"
    )


if __name__ == "__main__":
    main()
