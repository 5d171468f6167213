r"""Figures of simulation runs (matplotlib, no screen needed).

Every function takes the runs (:class:`~pcontrol.SimulationResult`) and a PNG path, and
returns the path written, or the :class:`~matplotlib.figure.Figure` itself when the path is
``None`` (to compose or inspect it). Runs whose curves coincide (for instance the three
redistributions of the paper's scenario, whose limits are inactive) are drawn once and
labelled as such (:func:`~pcontrol.apps.figure_tools.group_identical`); legends are outside
the data; every axis says its unit.

The drawings of the mechanism are :mod:`pcontrol.apps.mechanism_plots`, the benchmarks'
figures :mod:`pcontrol.apps.benchmark_plots`; both are re-exported here. Imports: numpy,
matplotlib, the model, robots and simulation layers.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..control import ForceLaw
from ..errors import InvalidInputError, PControlError
from ..model import Robot
from ..robots import load_robot
from ..simulation import SimulationResult
from .benchmark_plots import plot_benchmark_distribution, plot_benchmark_scaling
from .figure_tools import figure, finish, group_identical, outside_legend, run_name
from .mechanism_plots import (
    draw_mechanism,
    end_effector_frame,
    save_animation,
    save_mechanism_snapshots,
)

__all__ = [
    "closure_force_names",
    "closure_force_parts",
    "draw_mechanism",
    "end_effector_frame",
    "moving_rms",
    "plot_benchmark_distribution",
    "plot_benchmark_scaling",
    "plot_constraint_forces",
    "plot_errors",
    "plot_lyapunov",
    "plot_parameters",
    "plot_position",
    "plot_torques",
    "save_animation",
    "save_mechanism_snapshots",
]

Desired = np.ndarray | Sequence[float] | Callable[[float], Any] | ForceLaw | None


# ---------------------------------------------------------------------- tracking (Fig. 3)


def _title(ax, text: str, width: int = 95) -> None:
    ax.set_title(textwrap.fill(text, width), fontsize=9)


def plot_position(
    results: Sequence[SimulationResult],
    index: int,
    path: str | Path | None,
    *,
    title: str | None = None,
) -> Path | Figure:
    """Desired and actual independent coordinate ``index`` (the paper's Fig. 3), and the error.

    The desired curve is drawn wide and pale under the actual ones; the tracking error
    theta - theta_d, which is what tells the controllers apart, has its own axis below.

    Args:
        results: The runs (same reference); coinciding runs are drawn once.
        index: Which independent coordinate (0-based).
        path: PNG to write, or None to return the figure.
        title: Figure title (default: "Tracking of theta<index + 1>").
    """
    fig, axes = figure(2, 1, width=10.0, height=5.6, sharex=True, height_ratios=[3, 2])
    top, bottom = axes[0, 0], axes[1, 0]
    ref = results[0]
    top.plot(
        ref.t, ref.theta_des[:, index], "-", color="0.6", lw=5, alpha=0.6, label="desired", zorder=1
    )
    for n, group in enumerate(group_identical(results)):
        res = group.first
        top.plot(res.t, res.theta[:, index], "-", color=f"C{n}", lw=1.0, label=group.label)
        bottom.plot(res.t, 1e3 * res.error[:, index], "-", color=f"C{n}", lw=0.9)
    name = f"theta{index + 1}"
    top.set_ylabel(f"{name} [rad]")
    bottom.set_ylabel(f"{name} - {name}_d [mrad]")
    bottom.axhline(0.0, color="0.6", lw=1)
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.set_title(title or f"Tracking of {name}", fontsize=11)
    outside_legend(fig, top)
    return finish(fig, path)


def moving_rms(t: np.ndarray, x: np.ndarray, window: float = 1.0) -> np.ndarray:
    """Root mean square of the rows of x (N, ...) over the trailing ``window`` [s]."""
    sq = np.sum(np.reshape(x, (len(t), -1)) ** 2, axis=1)
    csum = np.concatenate([[0.0], np.cumsum(sq)])
    start = np.searchsorted(t, t - window + 1e-12)
    count = np.arange(1, len(t) + 1) - start
    return np.sqrt((csum[1:] - csum[start]) / np.maximum(count, 1))


def plot_errors(
    results: Sequence[SimulationResult], path: str | Path | None, window: float = 1.0
) -> Path | Figure:
    """Tracking errors of every run [mrad], and their moving RMS over ``window`` [s]."""
    m = results[0].theta.shape[1]
    fig, axes = figure(m + 1, 1, width=10.0, height=2.2 * (m + 1), sharex=True)
    axes = axes[:, 0]
    for n, group in enumerate(group_identical(results)):
        res = group.first
        for c in range(m):
            axes[c].plot(
                res.t,
                1e3 * res.error[:, c],
                color=f"C{n}",
                lw=0.8,
                label=group.label if c == 0 else None,
            )
        axes[m].plot(res.t, 1e3 * moving_rms(res.t, res.error, window), color=f"C{n}", lw=1.2)
    for c in range(m):
        axes[c].set_ylabel(f"e{c + 1} [mrad]")
    axes[m].set_ylabel(f"|e|, RMS over {window:g} s [mrad]")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Tracking errors e = theta - theta_d", fontsize=11)
    outside_legend(fig, axes[0])
    return finish(fig, path)


def plot_torques(results: Sequence[SimulationResult], path: str | Path | None) -> Path | Figure:
    """Actuator torques against their limits (dashed), one panel per actuator."""
    n_a = results[0].tau_a.shape[1]
    fig, axes = figure(n_a, 1, width=10.0, height=2.0 * n_a + 0.6, sharex=True)
    axes = axes[:, 0]
    for n, group in enumerate(group_identical(results)):
        res = group.first
        for c, ax in enumerate(axes):
            ax.plot(
                res.t, res.tau_a[:, c], color=f"C{n}", lw=1, label=group.label if c == 0 else None
            )
    res = results[0]
    labelled = False
    for c, ax in enumerate(axes):
        for bound in (res.torque_lower[c], res.torque_upper[c]):
            if np.isfinite(bound):
                ax.axhline(bound, color="k", ls="--", lw=1, label=None if labelled else "limits")
                labelled = True
        ax.set_ylabel(f"tau{c + 1} [N m]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("Actuator torques and their limits", fontsize=11)
    outside_legend(fig, axes[0])
    return finish(fig, path)


# ---------------------------------------------------------------------- closure forces (Fig. 4)


def closure_force_names(robot: Robot) -> list[str]:
    """Name of each multiplier: ``"<closure>.<axis>"`` (``"loop12.x"``), in lambda's order."""
    return [
        f"{closure.name}.{axis}"
        for closure, rows in zip(robot.closures, robot.closure_rows, strict=True)
        for axis in rows
    ]


def _desired_series(desired: Desired, t: np.ndarray, k: int) -> np.ndarray:
    if isinstance(desired, ForceLaw):
        return np.array([desired.desired_at(float(s), k) for s in t])
    if callable(desired):
        return np.array([np.asarray(desired(float(s)), float).reshape(k) for s in t])
    value = np.zeros(k) if desired is None else np.asarray(desired, float)
    if value.shape != (k,):
        raise InvalidInputError(
            f"desired closure force must have shape ({k},), got {value.shape}",
            name="desired",
            expected=(k,),
            received=value.shape,
        )
    return np.tile(value, (len(t), 1))


def closure_force_parts(
    robot: Robot, result: SimulationResult, desired: Desired = None
) -> dict[str, np.ndarray]:
    r"""Split the logged closure forces into their commandable and uncommandable parts.

    At each sample the state is rebuilt from the logged q and lambda is projected on
    :attr:`pcontrol.State.commandable_forces` (an orthonormal basis B of the closure forces
    the actuators can change): the commandable part :math:`BB^T\lambda`, which the force
    law acts on, and the rest :math:`(I - BB^T)\lambda`, the loops' reaction to the motion,
    which no torque changes. The desired force is projected the same way.

    Args:
        robot: The robot of the run.
        result: The run.
        desired: lambda_d [N]: None (zero), a (k,) array, a function of time, or the
            run's :class:`~pcontrol.ForceLaw`.

    Returns:
        ``"commandable"``, ``"uncommandable"``, ``"desired"`` (the full lambda_d) and
        ``"desired_commandable"``, each (N, k) [N or N m].
    """
    k = result.multipliers.shape[1]
    if k != robot.k:
        raise InvalidInputError(
            f"the run has {k} closure forces, the robot {robot.name!r} {robot.k}",
            name="robot",
            expected=robot.k,
            received=k,
        )
    lam_d = _desired_series(desired, result.t, k)
    commandable = np.empty_like(result.multipliers)
    desired_c = np.empty_like(result.multipliers)
    for n, q in enumerate(result.q):
        basis = robot.state(q).commandable_forces
        commandable[n] = basis @ (basis.T @ result.multipliers[n])
        desired_c[n] = basis @ (basis.T @ lam_d[n])
    return {
        "commandable": commandable,
        "uncommandable": result.multipliers - commandable,
        "desired": lam_d,
        "desired_commandable": desired_c,
    }


def _force_unit(names: Sequence[str]) -> str:
    rotation = any(n.rsplit(".", 1)[-1].startswith("r") for n in names)
    return "N, N m" if rotation else "N"


def _robot_of(result: SimulationResult, robot: Robot | None) -> Robot:
    if robot is not None:
        return robot
    try:
        return load_robot(result.robot)
    except PControlError as exc:
        raise InvalidInputError(
            f"cannot load the robot {result.robot!r} of this run by name ({exc}); pass robot=",
            name="robot",
            expected="a pcontrol.Robot",
            received=result.robot,
        ) from exc


def _plot_unsplit(result: SimulationResult, path: str | Path | None, desired: Desired):
    """Every multiplier against lambda_d, when the run's robot is not at hand."""
    fig, axes = figure(1, 1, width=10.0, height=4.0)
    ax = axes[0, 0]
    lam_d = _desired_series(desired, result.t, result.multipliers.shape[1])
    for c in range(result.multipliers.shape[1]):
        ax.plot(result.t, result.multipliers[:, c], color=f"C{c % 10}", label=f"lambda{c + 1}")
        ax.plot(result.t, lam_d[:, c], color=f"C{c % 10}", ls=":", lw=1.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("closure force [N]")
    ax.grid(alpha=0.3)
    _title(
        ax,
        f"Closure forces (solid) and lambda_d (dotted): {run_name(result)}. Not split into "
        f"commandable and uncommandable parts: the robot {result.robot!r} could not be "
        "loaded by name (pass robot=)",
    )
    outside_legend(fig, ax)
    return finish(fig, path)


def plot_constraint_forces(
    result: SimulationResult,
    path: str | Path | None,
    desired: Desired = None,
    *,
    robot: Robot | None = None,
    tracking: SimulationResult | None = None,
    tracking_desired: Desired = None,
) -> Path | Figure:
    """The closure forces as the paper's Fig. 4 means them: commandable part against desired.

    Panel 1: the commandable part of each multiplier (solid) and of its desired value
    (dotted), named by loop and axis; panel 2: the uncommandable part, which no torque
    changes (labelled as such). With ``tracking``, a force-tracking run (a
    :class:`~pcontrol.ForceLaw` with weight > 0 and a non-zero desired force): panel 3, its
    commandable part against its desired one. (:func:`closure_force_parts` splits them.)

    Args:
        result: The main run (in the paper's scenario the force weight is 0: the force
            error is only logged, nothing tracks lambda_d).
        path: PNG to write, or None to return the figure.
        desired: The main run's lambda_d [N] (default zero).
        robot: The robot of the runs (default: loaded by the run's robot name; if that
            fails, the multipliers are drawn unsplit and the title says why).
        tracking: A force-tracking run of the same robot.
        tracking_desired: Its lambda_d: a (k,) array, a function of time, or its ForceLaw.
    """
    try:
        robot = _robot_of(result, robot)
    except InvalidInputError:  # e.g. a robot loaded from a file: say why nothing is split
        return _plot_unsplit(result, path, desired)
    names = closure_force_names(robot)
    unit = _force_unit(names)
    rows = 3 if tracking is not None else 2
    fig, axes = figure(rows, 1, width=10.0, height=2.5 * rows + 0.6, sharex=True)
    axes = axes[:, 0]
    parts = closure_force_parts(robot, result, desired)
    t = result.t
    for c, name in enumerate(names):
        color = f"C{c % 10}"
        axes[0].plot(t, parts["commandable"][:, c], color=color, lw=1.2, label=f"lambda {name}")
        axes[0].plot(t, parts["desired_commandable"][:, c], color=color, ls=":", lw=1.5)
        axes[1].plot(t, parts["uncommandable"][:, c], color=color, lw=1.0)
    rms = float(np.sqrt(np.mean(np.sum(parts["commandable"] ** 2, axis=1))))
    weight = "force weight 0: lambda_d not tracked" if tracking is not None else ""
    _title(
        axes[0],
        f"Commandable part of lambda (solid) and of lambda_d (dotted): {run_name(result)}, "
        f"{rms:.2g} {unit.split(',')[0]} RMS" + (f"; {weight}" if weight else ""),
    )
    axes[0].set_ylabel(f"commandable [{unit}]")
    _title(
        axes[1], "Uncommandable part: the loops' reaction to the motion, which no torque changes"
    )
    axes[1].set_ylabel(f"uncommandable [{unit}]")
    if tracking is not None:
        tparts = closure_force_parts(robot, tracking, tracking_desired)
        err = tparts["commandable"] - tparts["desired_commandable"]
        err_rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
        for c in range(len(names)):
            color = f"C{c % 10}"
            axes[2].plot(tracking.t, tparts["commandable"][:, c], color=color, lw=1.2)
            axes[2].plot(
                tracking.t, tparts["desired_commandable"][:, c], color=color, ls=":", lw=1.5
            )
        _title(
            axes[2],
            f"Force tracking ({run_name(tracking)}, force weight > 0): commandable part "
            f"(solid) against its desired value (dotted), error {err_rms:.2g} "
            f"{unit.split(',')[0]} RMS",
        )
        axes[2].set_ylabel(f"commandable [{unit}]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.axhline(0.0, color="0.7", lw=0.8)
    axes[-1].set_xlabel("t [s]")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", fontsize=8, title=f"r = {robot.r}")
    return finish(fig, path)


# ---------------------------------------------------------------------- parameters, Lyapunov


def _parameter_groups(names: Sequence[str]) -> dict[str, list[int]]:
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        body, _, kind = name.rpartition(".")
        key = "armatures" if kind == "armature" else body or "parameters"
        groups.setdefault(key, []).append(i)
    return groups


def plot_parameters(
    result: SimulationResult, path: str | Path | None, names: Sequence[str] | None = None
) -> Path | Figure:
    """Relative error of the parameter estimates, one panel per body (and one for armatures).

    Only parameters whose true value is non-zero are drawn ((p_hat - p) / p [%]); each
    line is named by its kind (m, mcx, Ixx, ..., or the joint of an armature), with the
    same colour for the same kind in every panel.

    Args:
        result: The run (``p_hat`` over time, ``p_true``).
        path: PNG to write, or None to return the figure.
        names: The parameters' names, ``"<body>.<kind>"`` (``robot.parameter_names``);
            default: groups of ten per body.
    """
    true = result.p_true
    if names is None:
        names = [f"body{i // 10 + 1}.p{i % 10 + 1}" for i in range(true.size)]
    nonzero = np.abs(true) > 1e-12
    groups = {
        body: [i for i in idx if nonzero[i]]
        for body, idx in _parameter_groups(names).items()
        if any(nonzero[i] for i in idx)
    }
    cols = min(3, len(groups))
    rows = -(-len(groups) // cols)
    fig, axes = figure(rows, cols, width=11.0, height=2.3 * rows + 0.8, sharex=True, sharey=True)
    kinds: dict[str, str] = {}
    for ax, (body, idx) in zip(axes.flat, groups.items(), strict=False):
        for i in idx:
            kind = names[i].rpartition(".")[2] if body != "armatures" else names[i].split(".")[0]
            color = kinds.setdefault(kind, f"C{len(kinds) % 10}")
            error = 100.0 * (result.p_hat[:, i] - true[i]) / true[i]
            ax.plot(result.t, error, color=color, lw=1.0, label=kind)
        ax.axhline(0.0, color="k", lw=0.8, ls=":")
        ax.set_title(body, fontsize=9)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), borderaxespad=0.2)
        ax.set_ylabel("(p_hat - p) / p [%]", fontsize=8)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(groups) :]:
        ax.set_visible(False)
    fig.suptitle(
        f"Parameter estimates, relative error per body ({int(nonzero.sum())} non-zero "
        f"parameters): {run_name(result)}",
        fontsize=11,
    )
    return finish(fig, path)


def plot_lyapunov(results: Sequence[SimulationResult], path: str | Path | None) -> Path | Figure:
    r"""The Lyapunov function (29): its motion part [J] and the rest, on separate axes.

    Top: :math:`V_\text{motion} = \tfrac12 r^T\bar M r + \tfrac12\tilde p^T\Gamma\tilde p`
    [J], the energy that is non-increasing in continuous time (``docs/formulation.md``,
    (29)); under the 10 ms zero-order hold it can rise slightly between samples (the
    largest rise is given). Bottom: :math:`V - V_\text{motion} = \tfrac12e_m^TP_1e_m +
    \tfrac12e_f^TP_2e_f` (P from (30)-(31) with Q = I, so rad² s and N² s³, not J). Its
    bumps are not an artefact of the hold: they are the force filter's term, e_f
    integrating the commandable closure force, which the paper's scenario leaves free
    (force weight 0); without a force measurement they vanish, and the e_m term is four
    orders of magnitude smaller.

    Args:
        results: Runs of the adaptive controller (others have no V and are skipped).
        path: PNG to write, or None to return the figure.
    """
    fig, axes = figure(2, 1, width=10.0, height=5.8, sharex=True, height_ratios=[3, 2])
    top, bottom = axes[0, 0], axes[1, 0]
    rises = []
    with_v = [r for r in results if not np.all(np.isnan(r.lyapunov))]
    for n, group in enumerate(group_identical(with_v)):
        res = group.first
        top.plot(res.t, res.lyapunov_motion, color=f"C{n}", lw=1.2, label=group.label)
        bottom.plot(res.t, res.lyapunov - res.lyapunov_motion, color=f"C{n}", lw=1.0)
        rises.append(float(np.max(np.diff(res.lyapunov_motion), initial=0.0)))
    top.set_ylabel("V_motion [J]")
    bottom.set_ylabel("V - V_motion [rad² s, N² s³]")
    bottom.set_xlabel("t [s]")
    _title(
        top,
        "Motion part of V (29), 1/2 r'M_bar r + 1/2 p~'Gamma p~: non-increasing in continuous "
        f"time; the hold's largest rise between samples {max(rises, default=0.0):.1e} J",
    )
    _title(
        bottom,
        "1/2 e_m'P1 e_m + 1/2 e_f'P2 e_f: the bumps are the force filter's term (e_f "
        "integrates the commandable closure force, free when the force weight is 0)",
    )
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    outside_legend(fig, top)
    return finish(fig, path)
