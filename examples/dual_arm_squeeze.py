"""Two UR5 arms holding one box: track the box's motion and command the squeeze at once.

``dual_arm`` (``urdf/dual_arm.urdf``) includes example-robot-data's UR5 twice: arm 1
carries a 2 kg box on its flange, arm 2's flange is welded to the box's far face (a 6D
weld closure). n = 12 joints, k = 6 weld rows, m = 6 DOF (arm 1's joints are the
independent coordinates), n_a = 12 actuators: r = 6 internal-force directions, every
component of the wrench the arms exert on the box against each other.

The hybrid law runs twice on the same motion reference (the robot's demonstration
trajectory: the box's pose, 3 cm and 0.1 rad sinusoids about home, through the inverse
kinematics of the closed chain), with a 10 % model error and adaptation on:

1. without a force command (minimum-norm torques): the closure wrench is whatever the
   minimum-norm redistribution makes it;
2. with ``pcontrol.ForceLaw(desired=..., weight=...)``: the desired closure wrench (k = 6
   values, pcontrol's rows: world axes, the wrench the box applies to arm 2's flange) is a
   squeeze of 20 + 10 sin 2t N along the grasp axis (world x; positive pushes arm 2 away
   from the box, i.e. compresses it) plus arm 2 carrying half the box's weight.

The motion is the same in both runs: the force law moves only the null-space coordinate
gamma, u = J_a^T tau_a is unchanged. With the 10 ms zero-order hold a little of the
internal torque leaks into the motion while J_a turns during the hold (a sampling effect
of the order of the tracking error itself); with continuous-time control (no hold) the two
motions agree to rounding.

    python examples/dual_arm_squeeze.py
"""

from __future__ import annotations

import time

import numpy as np

import pcontrol

BOX_WEIGHT = 2.0 * 9.81  # [N]
LABELS = ("fx", "fy", "fz", "mx", "my", "mz")


def squeeze(t: float) -> np.ndarray:
    """Desired closure wrench on arm 2's flange (6,) [N, N m] at time t [s]."""
    return np.array([20.0 + 10.0 * np.sin(2.0 * t), 0.0, -0.5 * BOX_WEIGHT, 0.0, 0.0, 0.0])


def run(robot, law, duration, continuous=False):
    """One closed-loop run with the adaptive hybrid law and a force law."""
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    controller = pcontrol.AdaptiveHybridController(
        robot, robot.reference_trajectory(), wrong, force_law=law
    )
    return pcontrol.Simulator(robot, controller, continuous=continuous).run(duration)


def main() -> None:
    """Both runs, then what they show."""
    robot = pcontrol.load_robot("dual_arm")
    home = robot.state(robot.home)
    directions = home.commandable_forces
    print(robot)
    print(
        f"  commandable closure forces at home: {directions.shape[1]} of k = {robot.k} "
        f"directions (rank {np.linalg.matrix_rank(directions)}): the whole wrench"
    )
    print(f"  cond(A_d) = {home.conditioning[0]:.1f}, cond(J_a) = {home.conditioning[1]:.1f}")

    duration = 2.0
    law = pcontrol.ForceLaw(desired=squeeze, weight=100.0, gain=20.0)
    start = time.perf_counter()
    free = run(robot, pcontrol.ForceLaw(), duration)
    squeezed = run(robot, law, duration)
    elapsed = time.perf_counter() - start
    print(f"\ntwo {duration:g} s runs (10 ms hold, RK4 at 1 ms) in {elapsed:.1f} s")

    settled = squeezed.t >= 0.5
    desired = np.array([squeeze(t) for t in squeezed.t])
    for name, res in (("minimum norm", free), ("squeeze command", squeezed)):
        m = res.metrics()
        error = np.linalg.norm(res.error, axis=1)
        peak = np.asarray(m["peak_abs_torque_Nm"]) / np.asarray(robot.torque_upper)
        print(f"{name}:")
        print(
            f"  tracking error RMS {1e3 * np.sqrt(np.mean(error**2)):.4f} mrad "
            f"(last second {1e3 * np.sqrt(np.mean(error[res.t > duration - 1] ** 2)):.4f}), "
            f"peak torque {100 * peak.max():.0f} % of its limit, "
            f"saturated steps {m['saturated_steps']}"
        )
        fx = res.multipliers[:, 0]
        print(f"  squeeze fx on arm 2's flange: {fx.min():.1f} .. {fx.max():.1f} N")
    deviation = np.sqrt(np.mean((squeezed.multipliers - desired)[settled] ** 2, axis=0))
    print("closure wrench - desired, RMS after 0.5 s [N, N m]:")
    print("  " + "  ".join(f"{n} {d:.3f}" for n, d in zip(LABELS, deviation, strict=True)))
    apart = np.abs(squeezed.theta - free.theta).max()
    print(f"motion: |theta(squeeze) - theta(min norm)| max {apart:.1e} rad with the 10 ms hold")

    # the same comparison without the hold: the force command leaves the motion unchanged
    short = 0.3
    a = run(robot, pcontrol.ForceLaw(), short, continuous=True)
    b = run(robot, law, short, continuous=True)
    print(
        f"        {np.abs(a.theta - b.theta).max():.1e} rad with continuous-time control "
        f"({short:g} s), while fx reaches {b.multipliers[-1, 0]:.1f} N "
        f"against {a.multipliers[-1, 0]:.1f} N"
    )


if __name__ == "__main__":
    main()
