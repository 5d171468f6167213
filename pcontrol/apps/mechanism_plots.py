"""Drawings of the mechanism: any robot's open tree at a configuration, snapshots, a GIF.

:func:`draw_mechanism` draws links between joint origins, the loop closure frames and the
base pivots, projected on a plane. Imports: numpy, matplotlib, pinocchio,
:mod:`pcontrol.model`, :mod:`pcontrol.simulation`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin
from matplotlib.figure import Figure

from ..model import Robot
from ..simulation import SimulationResult
from .figure_tools import finish

__all__ = ["draw_mechanism", "end_effector_frame", "save_animation", "save_mechanism_snapshots"]

_PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def end_effector_frame(robot: Robot) -> str:
    """The frame to trace: ``end_effector`` if the model has it, else the first closure's frame1."""
    if robot.model.existFrame("end_effector"):
        return "end_effector"
    return robot.closures[0].frame1


def _segments(
    robot: Robot, q: np.ndarray
) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray, list[np.ndarray]]:
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    joints = [np.array(data.oMi[j].translation) for j in range(model.njoints)]
    segments = []
    for j in range(1, model.njoints):
        parent = model.parents[j]
        if parent > 0:
            segments.append((joints[parent], joints[j]))
    tips = []
    for closure in robot.closures:
        for name in (closure.frame1, closure.frame2):
            fid = model.getFrameId(name)
            tip = np.array(data.oMf[fid].translation)
            segments.append((joints[model.frames[fid].parentJoint], tip))
            tips.append(tip)
    return segments, np.array(joints[1:]), tips


def draw_mechanism(
    robot: Robot,
    q: np.ndarray,
    ax=None,
    *,
    plane: str = "xy",
    color: str = "C0",
    alpha: float = 1.0,
    label: str | None = None,
):
    """Draw the robot at configuration q (nq,) projected on ``plane`` ("xy", "xz", "yz").

    Links are lines between joint origins (and to the closure frames); actuated joints are
    filled circles, passive ones hollow, base pivots triangles, closure points crosses.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 5))
    i, j = _PLANES[plane]
    segments, joints, tips = _segments(robot, q)
    for n, (a, b) in enumerate(segments):
        ax.plot(
            [a[i], b[i]],
            [a[j], b[j]],
            "-",
            color=color,
            lw=2,
            alpha=alpha,
            label=label if n == 0 else None,
        )
    model = robot.model
    actuated = set(robot.actuated_joints)
    for jid in range(1, model.njoints):
        p = joints[jid - 1]
        name = model.names[jid]
        if model.parents[jid] == 0:
            ax.plot(p[i], p[j], "^", color="k", ms=9, alpha=alpha)
        ax.plot(
            p[i],
            p[j],
            "o",
            ms=6,
            alpha=alpha,
            mfc=color if name in actuated else "white",
            mec=color,
        )
    for tip in tips:
        ax.plot(tip[i], tip[j], "x", color="C3", ms=7, alpha=alpha)
    ax.set_aspect("equal")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    return ax.figure


def _path(robot: Robot, q_series: np.ndarray, frame: str) -> np.ndarray:
    data = robot.model.createData()
    fid = robot.model.getFrameId(frame)
    out = np.empty((len(q_series), 3))
    for n, q in enumerate(q_series):
        pin.framesForwardKinematics(robot.model, data, q)
        out[n] = data.oMf[fid].translation
    return out


def save_mechanism_snapshots(
    robot: Robot,
    result: SimulationResult,
    path: str | Path | None,
    *,
    instants: int = 5,
    plane: str = "xy",
) -> Path | Figure:
    """The mechanism at several instants of a run, with the end-effector path.

    Returns:
        The path written, or the figure if ``path`` is None.
    """
    fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    idx = np.linspace(0, len(result.t) - 1, instants).astype(int)
    colors = plt.cm.viridis(np.linspace(0, 0.9, instants))
    for c, n in zip(colors, idx, strict=True):
        draw_mechanism(
            robot,
            result.q[n],
            ax,
            plane=plane,
            color=c,
            alpha=0.9,
            label=f"t = {result.t[n]:.2f} s",
        )
    frame = end_effector_frame(robot)
    path_xyz = _path(robot, result.q, frame)
    i, j = _PLANES[plane]
    ax.plot(path_xyz[:, i], path_xyz[:, j], "-", color="C3", lw=1, label=f"{frame} path")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.set_title(f"{robot.name}: {result.controller} ({result.distribution})")
    return finish(fig, path)


def save_animation(
    robot: Robot, result: SimulationResult, path: str | Path, *, fps: int = 20, plane: str = "xy"
) -> Path:
    """An animated GIF of a run (Pillow writer)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, ax = plt.subplots(figsize=(5, 5))
    frame = end_effector_frame(robot)
    path_xyz = _path(robot, result.q, frame)
    i, j = _PLANES[plane]
    span = np.concatenate(
        [_segments(robot, q)[1] for q in result.q[:: max(1, len(result.q) // 20)]]
    )
    lo, hi = span.min(axis=0) - 0.1, span.max(axis=0) + 0.1
    step = max(1, round(len(result.t) / (fps * (result.t[-1] - result.t[0] + 1e-12))))
    frames = list(range(0, len(result.t), step))

    def update(n):
        ax.clear()
        draw_mechanism(robot, result.q[n], ax, plane=plane)
        ax.plot(path_xyz[: n + 1, i], path_xyz[: n + 1, j], "-", color="C3", lw=1)
        ax.set_xlim(lo[i], hi[i])
        ax.set_ylim(lo[j], hi[j])
        ax.set_title(f"t = {result.t[n]:.2f} s")
        return []

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path
