"""Figures of the benchmarks' JSON (``benchmarks/scaling.py``, ``benchmarks/distribution.py``).

Each function takes the content of the JSON file a benchmark writes (``--json``), so a
figure can be drawn again from a stored run. Imports: numpy, matplotlib.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .figure_tools import figure, finish

__all__ = ["plot_benchmark_distribution", "plot_benchmark_scaling"]

_MARKERS = "osD^v<>PXh*p"


def _machine(payload: Mapping[str, Any]) -> str:
    machine = payload.get("machine", {})
    cores = machine.get("usable_cores") or machine.get("logical_cores")
    versions = payload.get("versions", {})
    parts = [
        f"{cores} cores" if cores else "",
        f"pin {versions['pin']}" if "pin" in versions else "",
    ]
    text = ", ".join(p for p in parts if p)
    return f" ({text})" if text else ""


def plot_benchmark_scaling(payload: Mapping[str, Any], path: str | Path | None) -> Path | Figure:
    """Controller step and State cost against the number of joints (``scaling.py``'s JSON).

    Every robot has its own marker, named in the legend (no labels on the data); the
    dashed line is the power-law fit over all robots.

    Args:
        payload: The JSON content: ``rows`` (``robot``, ``n``, ``state_us``, ``step_us``)
            and ``fits`` (``all_step``: ``coefficient_us``, ``exponent``).
        path: PNG to write, or None to return the figure.
    """
    rows = sorted(payload["rows"], key=lambda r: (r["n"], r["robot"]))
    fig, axes = figure(width=9.0, height=4.6)
    ax = axes[0, 0]
    for i, row in enumerate(rows):
        color, marker = f"C{i % 10}", _MARKERS[i % len(_MARKERS)]
        ax.loglog(
            row["n"],
            row["step_us"],
            marker,
            color=color,
            ms=8,
            label=f"{row['robot']} (n = {row['n']})",
        )
        ax.loglog(row["n"], row["state_us"], marker, color=color, ms=8, mfc="white")
        if "numpy_step_us" in row:  # the plain-numpy reference path of the same step
            ax.loglog(row["n"], row["numpy_step_us"], "x", color=color, ms=7)
    n = np.array([r["n"] for r in rows], float)
    fit = payload.get("fits", {}).get("all_step")
    if fit:
        grid = np.geomspace(n.min(), n.max(), 50)
        ax.loglog(
            grid,
            fit["coefficient_us"] * grid ** fit["exponent"],
            "k--",
            lw=1,
            label=f"fit of the step: n^{fit['exponent']:.2f}",
        )
    ax.set_xlabel("joints of the open tree n [-]")
    ax.set_ylabel("median time per call [us]")
    ax.grid(alpha=0.3, which="both")
    ax.set_title(
        "Cost of a controller step (filled: fused; x: numpy path) and of a State (hollow)"
        + _machine(payload),
        fontsize=10,
    )
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    return finish(fig, path)


def plot_benchmark_distribution(
    payload: Mapping[str, Any], path: str | Path | None
) -> Path | Figure:
    """Time per call of every redistribution method, per scenario (``distribution.py``'s JSON).

    Args:
        payload: The JSON content: ``rows`` (``scenario``, ``method``, ``median_us``,
            ``p90_us``).
        path: PNG to write, or None to return the figure.
    """
    rows = payload["rows"]
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, axes = figure(width=10.0, height=0.28 * len(methods) * len(scenarios) + 1.8)
    ax = axes[0, 0]
    height = 0.8 / len(scenarios)
    for i, scenario in enumerate(scenarios):
        by_method = {r["method"]: r for r in rows if r["scenario"] == scenario}
        y = np.arange(len(methods)) + i * height
        median = [by_method[m]["median_us"] if m in by_method else np.nan for m in methods]
        p90 = [by_method[m].get("p90_us", np.nan) if m in by_method else np.nan for m in methods]
        ax.barh(y, median, height=height, color=f"C{i}", label=f"{scenario}: median")
        ax.plot(p90, y, "|", color="k", ms=9, mew=1.5, label="90th percentile" if i == 0 else None)
    ax.set_yticks(np.arange(len(methods)) + height * (len(scenarios) - 1) / 2, methods, fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("time per call [us] (log scale)")
    ax.set_ylabel("method [-]")
    ax.invert_yaxis()
    ax.grid(alpha=0.3, axis="x", which="both")
    ax.set_title("Torque redistribution: time per control step" + _machine(payload), fontsize=10)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    return finish(fig, path)
