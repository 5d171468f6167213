"""Per-robot test settings: how far from home random states go, and the tolerances that
conditioning requires (state why when a robot needs more than the defaults)."""

from __future__ import annotations

from typing import Any

DEFAULTS: dict[str, Any] = {
    # half-width of the uniform offsets of the independent coordinates from the home pose
    # [rad or m] for random reachable states (walked to by continuation)
    "spread": 0.2,
    # scale of the finite-difference tolerance (conftest.FD_TOL x this)
    "fd_scale": 1.0,
    # duration [s] of the closed-loop tracking test (tests/test_family.py)
    "tracking_duration": 4.0,
}

ROBOTS: dict[str, dict[str, Any]] = {
    "redundant_2dof": {},
}


def settings_for(name: str) -> dict[str, Any]:
    """The settings of a robot (defaults overridden by its entry)."""
    return {**DEFAULTS, **ROBOTS.get(name, {})}
