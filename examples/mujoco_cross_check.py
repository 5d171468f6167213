"""Exact closed-chain inverse dynamics, played open loop in MuJoCo and in pcontrol.

1. ``pcontrol.inverse_dynamics`` gives the actuator torques of the paper's trajectory on
   the seed robot (u = M_bar theta_ddot + C_bar theta_dot + N_bar, redistributed by
   minimum norm over the three actuators); the script shows how much the velocity-product
   term J^T M Jdot theta_dot weighs, the term a loop task on the open tree's dynamics drops.
2. The robot is written as MJCF (``pcontrol.model.write_mjcf``: bodies at the home pose,
   ``<connect>`` loops with near-rigid settings, motors at the actuated joints) and
   simulated by MuJoCo (``pcontrol.MujocoPlant``, RK4 at 1 ms) under those torques held
   over 1 ms, open loop for one second; pcontrol's rigid reduced plant (RK4 at 1 ms on
   ``pcontrol.forward_dynamics``) integrates the same torques. The two trajectories agree
   to about 1e-8 rad, and MuJoCo's closure forces, mapped to pcontrol's rows and sign,
   agree with the rigid multipliers to MuJoCo's constraint softness.

Needs MuJoCo (``pip install "pcontrol[mujoco]"``).

    python examples/mujoco_cross_check.py
"""

from __future__ import annotations

import time

import numpy as np

import pcontrol
from pcontrol.simulation.integrators import rk4


def main() -> None:
    """Torques, then both plants, then the comparison."""
    robot = pcontrol.load_robot("redundant_2dof")
    traj = pcontrol.paper_trajectory()
    period, steps = 1e-3, 1000

    torques, q, dropped_peak, u_peak = [], robot.home, 0.0, 0.0
    for k in range(steps):
        ref = traj(k * period)
        state = robot.reduced_state(ref.position, ref.velocity, guess=q)
        q = state.q
        result = pcontrol.inverse_dynamics(state, ref.acceleration)
        torques.append(result.tau_a)
        dropped = state.J.T @ (state.M @ (state.J_dot @ state.theta_dot))
        dropped_peak = max(dropped_peak, float(np.abs(dropped).max()))
        u_peak = max(u_peak, float(np.abs(result.u).max()))
    peak = np.abs(torques).max(axis=0)
    print(robot)
    print(
        f"inverse dynamics of the paper's trajectory: peak torques "
        f"{np.array2string(peak, precision=3)} N m; the velocity-product term "
        f"J^T M Jdot theta_dot reaches {100 * dropped_peak / u_peak:.0f} % of the peak |u|"
    )

    try:
        plant = pcontrol.MujocoPlant(robot)
    except pcontrol.SolverNotInstalledError as exc:
        print(f"MuJoCo is not installed ({exc.install}): skipping the cross-check")
        return
    start = traj(0.0)
    clock = time.perf_counter()
    plant.reset_reduced(start.position, start.velocity)
    mujoco_theta = [plant.q[robot.qidx_i]]
    for tau in torques:
        plant.step(tau, period)
        mujoco_theta.append(plant.q[robot.qidx_i])
    mujoco_time = time.perf_counter() - clock

    clock = time.perf_counter()
    m, guess = robot.m, [robot.home]
    y = np.concatenate([start.position, start.velocity])
    reduced_theta = [y[:m].copy()]
    for tau in torques:

        def deriv(_, z, tau=tau):
            s = robot.reduced_state(z[:m], z[m:], guess=guess[0])
            guess[0] = s.q
            return np.concatenate([z[m:], pcontrol.forward_dynamics(s, tau).theta_ddot])

        y = rk4(deriv, 0.0, y, period)
        reduced_theta.append(y[:m].copy())
    reduced_time = time.perf_counter() - clock

    mujoco_theta, reduced_theta = np.array(mujoco_theta), np.array(reduced_theta)
    desired = np.array([traj(k * period).position for k in range(steps + 1)])
    print(
        f"one second open loop: MuJoCo {mujoco_time:.2f} s, pcontrol's reduced plant "
        f"{reduced_time:.2f} s of computing"
    )
    apart = np.abs(mujoco_theta - reduced_theta).max()
    print(f"  |theta_MuJoCo - theta_pcontrol| max {apart:.1e} rad")
    print(
        f"  both leave the desired trajectory by {np.abs(reduced_theta - desired).max():.1e} rad "
        "(open loop under a 1 ms hold)"
    )
    print(f"  MuJoCo's loop gap at the end: {np.abs(robot.residual(plant.q)).max():.1e} m")
    s = plant.state()
    rigid = pcontrol.forward_dynamics(
        robot.reduced_state(s.theta, s.theta_dot, guess=s.q), torques[-1]
    ).multipliers
    mujoco_forces = plant.closure_forces()
    print(f"  closure forces [N]: MuJoCo {np.array2string(mujoco_forces, precision=5)}")
    print(f"                      rigid  {np.array2string(rigid, precision=5)}")


if __name__ == "__main__":
    main()
