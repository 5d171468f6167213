"""A Gough-Stewart platform following a 6D pose trajectory of its platform.

The reference is given in the task space, as users of parallel robots think of it: poses
of the platform's centre (frame ``platform_center``), a few waypoints 0.25 s apart (a
circle of 3 cm radius, up and down by 2 cm, tilting by 0.06 rad), through a C2 spline in
SE(3). ``pcontrol.TaskSpaceTrajectory`` turns them into the six independent leg lengths
by the closed chain's inverse kinematics (Newton on the five loops and the pose together,
velocities and accelerations through the task Jacobian and its derivative), so that the
adaptive hybrid controller, which works in the independent coordinates, follows it with
every mass and inertia 10 % off. The script prints the platform's pose error (what the
user asked for, measured by forward kinematics of the simulated joints) and writes its
figure, ``stewart_task_space.png``.

    python examples/stewart_task_space.py
"""

from __future__ import annotations

import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

import pcontrol

FRAME = "platform_center"


def waypoints(home: pin.SE3) -> tuple[list[float], list[pin.SE3]]:
    """Poses of the platform's centre every 0.25 s: a tilted circle about home."""
    times, poses = [], []
    for i, angle in enumerate(np.linspace(0.0, 2.0 * np.pi, 9)):
        offset = np.array([0.03 * np.sin(angle), 0.03 * (1 - np.cos(angle)), 0.02 * np.sin(angle)])
        tilt = np.array([0.06 * np.sin(angle), 0.06 * (1 - np.cos(angle)) / 2, 0.0])
        times.append(0.25 * i)
        poses.append(pin.SE3(home.rotation @ pin.exp3(tilt), home.translation + offset))
    return times, poses


def main() -> None:
    """Plan, simulate, measure the pose error, draw it."""
    robot = pcontrol.load_robot("stewart")
    home = robot.frame_placement(robot.home, FRAME)
    times, poses = waypoints(home)
    reference = pcontrol.TaskSpaceTrajectory.from_samples(robot, FRAME, times, poses)
    print(robot)
    print(f"  task: the pose of {FRAME!r} through {len(poses)} waypoints over {times[-1]:g} s")

    start = time.perf_counter()
    theta = np.array([reference(t).position for t in np.arange(0.0, times[-1] + 1e-9, 0.01)])
    planning = (time.perf_counter() - start) / len(theta)
    stroke = 1e3 * (theta.max(axis=0) - theta.min(axis=0))
    print(
        f"  inverse kinematics: {1e3 * planning:.2f} ms per sample; leg strokes "
        f"{np.array2string(stroke, precision=1)} mm"
    )

    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    controller = pcontrol.AdaptiveHybridController(robot, reference, wrong)
    start = time.perf_counter()
    result = pcontrol.Simulator(robot, controller).run(times[-1])
    print(f"simulated {times[-1]:g} s in {time.perf_counter() - start:.1f} s (10 % model error)")

    # the pose error: forward kinematics of the simulated joints against the target
    position_error, rotation_error = [], []
    for t, q in zip(result.t, result.q, strict=True):
        reached = robot.frame_placement(q, FRAME)
        target = reference.target(float(t)).pose
        position_error.append(reached.translation - target.translation)
        rotation_error.append(target.rotation @ pin.log3(target.rotation.T @ reached.rotation))
    position_error, rotation_error = np.array(position_error), np.array(rotation_error)
    p_norm = np.linalg.norm(position_error, axis=1)
    r_norm = np.linalg.norm(rotation_error, axis=1)
    print("platform pose error (forward kinematics of the simulated legs):")
    for label, e, unit in (("position", 1e3 * p_norm, "mm"), ("orientation", 1e3 * r_norm, "mrad")):
        last = e[result.t > times[-1] - 1.0]
        print(
            f"  {label}: RMS {np.sqrt(np.mean(e**2)):.4f} {unit}, largest {e.max():.4f} {unit}, "
            f"last second RMS {np.sqrt(np.mean(last**2)):.4f} {unit}"
        )
    print(f"  leg forces: peak {np.abs(result.tau_a).max():.1f} N of +-{robot.torque_upper[0]:g} N")

    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for i, axis in enumerate("xyz"):
        axes[0].plot(result.t, 1e3 * position_error[:, i], label=axis)
        axes[1].plot(result.t, 1e3 * rotation_error[:, i], label=f"r{axis}")
    axes[0].set_ylabel("position error [mm]")
    axes[1].set_ylabel("orientation error [mrad]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.legend(ncol=3, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].set_title("Stewart platform: pose error of the platform, adaptive hybrid control")
    fig.tight_layout()
    fig.savefig("stewart_task_space.png", dpi=120)
    print("wrote stewart_task_space.png")


if __name__ == "__main__":
    main()
