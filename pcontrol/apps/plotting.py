"""Figures of simulation runs and drawings of the mechanism (matplotlib, no screen needed).

:func:`draw_mechanism` draws any robot's open tree (links between joint origins, the loop
closure frames, the base pivots) projected on a plane; the other functions draw the time
series of :class:`~pcontrol.SimulationResult` runs. Every function takes an optional
``ax`` and returns the figure, so users can compose their own.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pinocchio as pin

from ..model import Robot
from ..simulation import SimulationResult

__all__ = [
    "draw_mechanism",
    "end_effector_frame",
    "moving_rms",
    "plot_constraint_forces",
    "plot_errors",
    "plot_lyapunov",
    "plot_parameters",
    "plot_position",
    "plot_torques",
    "save_animation",
    "save_mechanism_snapshots",
]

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
    path: str | Path,
    *,
    instants: int = 5,
    plane: str = "xy",
) -> Path:
    """The mechanism at several instants of a run, with the end-effector path."""
    fig, ax = plt.subplots(figsize=(6.5, 6))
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
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{robot.name}: {result.controller} ({result.distribution})")
    fig.tight_layout()
    return _save(fig, path)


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


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _name(result: SimulationResult) -> str:
    return f"{result.controller} / {result.distribution}"


def plot_position(
    results: Sequence[SimulationResult], index: int, path: str | Path, *, title: str | None = None
) -> Path:
    """Desired (dotted) and actual (solid) independent coordinate ``index`` (the paper's Fig. 3)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(results[0].t, results[0].theta_des[:, index], "k:", lw=2, label="desired")
    for n, res in enumerate(results):
        ax.plot(res.t, res.theta[:, index], "-", color=f"C{n}", lw=1.2, label=_name(res))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"theta{index + 1} [rad]")
    ax.set_title(title or f"Tracking of theta{index + 1}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_constraint_forces(
    result: SimulationResult, path: str | Path, desired: np.ndarray | None = None
) -> Path:
    """Closure forces lambda (each row) against the desired ones (the paper's Fig. 4)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    k = result.multipliers.shape[1]
    want = np.zeros(k) if desired is None else np.asarray(desired)
    for c in range(k):
        ax.plot(result.t, result.multipliers[:, c], color=f"C{c}", lw=1.2, label=f"lambda{c + 1}")
        ax.axhline(want[c], color=f"C{c}", ls=":", lw=1)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("closure force [N]")
    ax.set_title(f"Constraint forces: {_name(result)} (dotted: desired)")
    ax.legend(fontsize=8, ncol=k)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def moving_rms(t: np.ndarray, x: np.ndarray, window: float = 1.0) -> np.ndarray:
    """Root mean square of the rows of x (N, ...) over the trailing ``window`` [s]."""
    sq = np.sum(np.reshape(x, (len(t), -1)) ** 2, axis=1)
    csum = np.concatenate([[0.0], np.cumsum(sq)])
    start = np.searchsorted(t, t - window + 1e-12)
    count = np.arange(1, len(t) + 1) - start
    return np.sqrt((csum[1:] - csum[start]) / np.maximum(count, 1))


def plot_errors(results: Sequence[SimulationResult], path: str | Path, window: float = 1.0) -> Path:
    """Tracking errors of every run [mrad], and their moving RMS over ``window`` [s]."""
    m = results[0].theta.shape[1]
    fig, axes = plt.subplots(m + 1, 1, figsize=(8, 2.4 * (m + 1)), sharex=True)
    for c in range(m):
        for n, res in enumerate(results):
            axes[c].plot(res.t, 1e3 * res.error[:, c], color=f"C{n}", lw=0.8, label=_name(res))
        axes[c].set_ylabel(f"e{c + 1} [mrad]")
        axes[c].grid(alpha=0.3)
    for n, res in enumerate(results):
        axes[m].plot(res.t, 1e3 * moving_rms(res.t, res.error, window), color=f"C{n}", lw=1.2)
    axes[m].set_ylabel(f"|e| RMS over {window:g} s [mrad]")
    axes[m].grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return _save(fig, path)


def plot_torques(results: Sequence[SimulationResult], path: str | Path) -> Path:
    """Actuator torques against their limits, one panel per actuator."""
    n_a = results[0].tau_a.shape[1]
    fig, axes = plt.subplots(n_a, 1, figsize=(8, 2.3 * n_a), sharex=True)
    axes = np.atleast_1d(axes)
    for c, ax in enumerate(axes):
        for n, res in enumerate(results):
            ax.plot(res.t, res.tau_a[:, c], color=f"C{n}", lw=1, label=_name(res))
        res = results[0]
        for bound in (res.torque_lower[c], res.torque_upper[c]):
            if np.isfinite(bound):
                ax.axhline(bound, color="k", ls="--", lw=1)
        ax.set_ylabel(f"tau{c + 1} [N m]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    return _save(fig, path)


def plot_parameters(
    result: SimulationResult, path: str | Path, names: Sequence[str] | None = None
) -> Path:
    """Parameter estimates relative to the true values (nonzero true parameters only)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    true = result.p_true
    idx = np.flatnonzero(np.abs(true) > 1e-12)
    ratio = result.p_hat[:, idx] / true[idx]
    for n, c in enumerate(idx):
        ax.plot(result.t, ratio[:, n], lw=0.8, label=None if names is None else names[c])
    ax.axhline(1.0, color="k", ls=":")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("estimate / true value")
    ax.set_title(f"Parameter estimates ({len(idx)} nonzero parameters): {_name(result)}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_lyapunov(results: Sequence[SimulationResult], path: str | Path) -> Path:
    """The Lyapunov function (29) and its motion part over time (log scale)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    for n, res in enumerate(results):
        if np.all(np.isnan(res.lyapunov)):
            continue
        ax.semilogy(res.t, res.lyapunov, color=f"C{n}", lw=1.2, label=f"V (29): {_name(res)}")
        ax.semilogy(
            res.t, res.lyapunov_motion, color=f"C{n}", ls="--", lw=1, label="r and p~ terms"
        )
    ax.set_xlabel("t [s]")
    ax.set_ylabel("V")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
