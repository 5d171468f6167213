"""Provenance of results: which pcontrol, which dependencies, which command, which machine.

Every file of results pcontrol writes (``metrics.json`` of ``pcontrol reproduce``, the JSON
of saved runs, the benchmarks' JSON) records :func:`provenance`, so that a number can be
traced to the code and the machine that produced it.

Imports: :mod:`pcontrol._version` only.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from ._version import __version__

__all__ = ["DEPENDENCIES", "provenance"]

DEPENDENCIES = (
    "pin",
    "numpy",
    "scipy",
    "numba",
    "qpsolvers",
    "osqp",
    "mujoco",
    "cvxpy-base",
    "clarabel",
)
"""Distributions whose versions :func:`provenance` records (``None`` when not installed)."""


def _version(distribution: str) -> str | None:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return None


def _git(*args: str) -> str | None:
    """The output of a git command in pcontrol's source checkout (None if not one)."""
    root = Path(__file__).resolve().parent.parent
    if not (root / ".git").exists():
        return None
    try:
        out = subprocess.run(
            ["git", *args], cwd=root, capture_output=True, text=True, timeout=5, check=True
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def provenance(*, seed: int | None = None, command: list[str] | None = None) -> dict[str, Any]:
    """What produced a result: versions, git commit, command line, seed, machine, time.

    Args:
        seed: The seed of the run, if any.
        command: The command line (default ``sys.argv``).

    Returns:
        A JSON-serialisable dict: ``pcontrol`` (version), ``git_commit`` and ``git_dirty``
        (None outside a git checkout), ``dependencies`` (name -> version or None),
        ``python``, ``command``, ``seed``, ``machine`` (platform, processor, CPUs),
        ``environment`` (PCONTROL_NO_JIT), ``time`` (UTC, ISO 8601).
    """
    status = _git("status", "--porcelain", "--untracked-files=no")
    commit = _git("rev-parse", "HEAD")
    return {
        "pcontrol": __version__,
        "git_commit": commit,
        "git_dirty": None if commit is None else bool(status),
        "dependencies": {name: _version(name) for name in DEPENDENCIES},
        "python": platform.python_version(),
        "command": list(sys.argv if command is None else command),
        "seed": seed,
        "machine": {
            "platform": platform.platform(),
            "processor": platform.machine(),
            "cpus": os.cpu_count(),
        },
        "environment": {"PCONTROL_NO_JIT": os.environ.get("PCONTROL_NO_JIT")},
        "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
