"""Shared tools of pcontrol's figures: saving, runs that coincide, legends outside the data.

Imports: numpy, matplotlib, :mod:`pcontrol.simulation` (the results it compares).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from ..simulation import SimulationResult

__all__ = [
    "IDENTITY_RTOL",
    "RunGroup",
    "figure",
    "finish",
    "group_identical",
    "limits_active",
    "outside_legend",
    "run_name",
]

#: Runs whose angles and torques differ by less than this fraction of each series' range
#: are drawn once: below a pixel on any figure.
IDENTITY_RTOL = 1e-6


def run_name(result: SimulationResult) -> str:
    """``controller / distribution`` of a run."""
    return f"{result.controller} / {result.distribution}"


def limits_active(result: SimulationResult, tol: float = 1e-9) -> bool:
    """Whether a torque reached a limit or a redistribution was not ``ok`` in the run."""
    status = np.asarray(result.status).astype(str)
    if np.any(status != "ok"):
        return True
    upper = np.where(np.isfinite(result.torque_upper), result.torque_upper, np.inf)
    lower = np.where(np.isfinite(result.torque_lower), result.torque_lower, -np.inf)
    return bool(np.any(result.tau_a >= upper - tol) or np.any(result.tau_a <= lower + tol))


@dataclass(frozen=True)
class RunGroup:
    """Runs that coincide to drawing precision, drawn as one curve.

    Attributes:
        runs: The runs, the first one drawn.
        difference: Largest difference to the first run of each compared series
            (``"theta"`` [rad], ``"tau_a"`` [N m]).
    """

    runs: tuple[SimulationResult, ...]
    difference: dict[str, float]

    @property
    def first(self) -> SimulationResult:
        """The run drawn for the group."""
        return self.runs[0]

    @property
    def label(self) -> str:
        """Legend text; a group of several says that they coincide and why."""
        runs = self.runs
        if len(runs) == 1:
            return run_name(runs[0])
        if len({r.controller for r in runs}) == 1:
            name = f"{runs[0].controller} / " + " = ".join(r.distribution for r in runs)
        else:
            name = " = ".join(run_name(r) for r in runs)
        why = "limits inactive" if not any(limits_active(r) for r in runs) else "identical"
        worst = max(self.difference.values(), default=0.0)
        return f"{name}\n({why}: curves equal to {worst:.0e})"


def _difference(a: SimulationResult, b: SimulationResult, quantities: Sequence[str]):
    out = {}
    for name in quantities:
        x, y = getattr(a, name), getattr(b, name)
        if x.shape != y.shape:
            return None
        scale = max(float(np.ptp(x)), float(np.abs(x).max()), 1e-300)
        diff = float(np.abs(x - y).max())
        if diff > IDENTITY_RTOL * scale:
            return None
        out[name] = diff
    return out


def group_identical(
    results: Sequence[SimulationResult], quantities: Sequence[str] = ("theta", "tau_a")
) -> list[RunGroup]:
    """Group the runs whose ``quantities`` coincide (within :data:`IDENTITY_RTOL`), in order.

    Args:
        results: The runs.
        quantities: Time series compared, attributes of :class:`~pcontrol.SimulationResult`.

    Returns:
        One group per distinct curve, in the order of the first run of each.
    """
    groups: list[list[SimulationResult]] = []
    diffs: list[dict[str, float]] = []
    for res in results:
        for n, group in enumerate(groups):
            d = _difference(group[0], res, quantities)
            if d is not None:
                group.append(res)
                diffs[n] = {k: max(v, diffs[n].get(k, 0.0)) for k, v in d.items()}
                break
        else:
            groups.append([res])
            diffs.append({})
    return [RunGroup(tuple(g), d) for g, d in zip(groups, diffs, strict=True)]


def figure(rows: int = 1, cols: int = 1, *, width: float = 9.0, height: float = 4.0, **kw):
    """A figure with constrained layout (legends may go outside the axes), and its axes."""
    fig, axes = plt.subplots(
        rows, cols, figsize=(width, height), layout="constrained", squeeze=False, **kw
    )
    return fig, axes


def outside_legend(fig: Figure, ax, **kw) -> None:
    """One legend for the figure, right of the axes, from ``ax``'s labelled artists."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside right upper", fontsize=8, **kw)


def finish(fig: Figure, path: str | Path | None) -> Path | Figure:
    """Save ``fig`` to ``path`` (PNG, 120 dpi) and close it; ``None`` returns the figure."""
    if path is None:
        return fig
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
