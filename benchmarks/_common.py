"""Shared pieces of the benchmark scripts: timing statistics, machine facts, tables, JSON.

Every script prints a table and, with ``--json PATH``, writes a JSON file with the machine
(CPU, cores), the package versions, the settings and the raw samples. ``--quick`` runs a
few-second version (the test suite runs each quick mode once, so scripts cannot rot).
Timings are medians over repeated calls, measured side by side in one run: the machine is
shared and noisy, so ratios within a run mean more than absolute numbers across runs.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pcontrol.provenance import provenance


def parser(description: str) -> argparse.ArgumentParser:
    """An argument parser with the options every benchmark has."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--quick", action="store_true", help="a few-second run (used by the tests)")
    p.add_argument("--json", type=Path, default=None, help="write the results as JSON here")
    return p


def machine() -> dict[str, Any]:
    """CPU model, core counts, platform and Python."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "logical_cores": os.cpu_count(),
        "usable_cores": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "platform": platform.platform(),
        "python": platform.python_version(),
    }


def versions(extra: Sequence[str] = ()) -> dict[str, str]:
    """Versions of the packages that matter for the timings."""
    names = ["pcontrol", "pin", "numpy", "scipy", "numba", "qpsolvers", "osqp", "mujoco", *extra]
    out = {}
    for name in names:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def samples(
    func: Callable[[], Any], *, repeat: int, number: int = 1, warmup: int = 3
) -> np.ndarray:
    """Per-call times [s] of ``func``: ``repeat`` samples, each the mean of ``number`` calls."""
    for _ in range(warmup):
        func()
    out = np.empty(repeat)
    clock = time.perf_counter
    for i in range(repeat):
        start = clock()
        for _ in range(number):
            func()
        out[i] = (clock() - start) / number
    return out


def stats(times: np.ndarray | Sequence[float]) -> dict[str, float]:
    """Median, 90th percentile and max of per-call times, in microseconds."""
    t = np.asarray(times, dtype=float) * 1e6
    return {
        "median_us": float(np.median(t)),
        "p90_us": float(np.percentile(t, 90)),
        "max_us": float(t.max()),
    }


def table(rows: Sequence[dict[str, Any]], columns: Sequence[tuple[str, str, str]]) -> str:
    """A plain-text table: columns are (key, header, format spec)."""
    cells = [
        [
            format(row.get(key, ""), fmt) if row.get(key) is not None else ""
            for key, _, fmt in columns
        ]
        for row in rows
    ]
    headers = [h for _, h, _ in columns]
    widths = [
        max(len(h), *(len(c[i]) for c in cells)) if cells else len(h) for i, h in enumerate(headers)
    ]
    lines = [
        "  ".join(
            h.ljust(w) if i == 0 else h.rjust(w)
            for i, (h, w) in enumerate(zip(headers, widths, strict=True))
        )
    ]
    lines.append("  ".join("-" * w for w in widths))
    for c in cells:
        lines.append(
            "  ".join(
                x.ljust(w) if i == 0 else x.rjust(w)
                for i, (x, w) in enumerate(zip(c, widths, strict=True))
            )
        )
    return "\n".join(lines)


def write_json(path: Path | None, payload: dict[str, Any]) -> None:
    """Write ``payload`` with the machine and versions to ``path`` (if given)."""
    if path is None:
        return
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    full = {
        "machine": machine(),
        "versions": versions(),
        "provenance": provenance(),
        **payload,
    }
    path.write_text(json.dumps(full, indent=2, default=_jsonable))
    print(f"wrote {path}")


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return str(value)
