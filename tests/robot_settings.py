"""Per-robot test settings: how far from home random states go, and the tolerances that
conditioning requires (state why when a robot needs more than the defaults)."""

from __future__ import annotations

from typing import Any

DEFAULTS: dict[str, Any] = {
    # half-width of the uniform offsets of the independent coordinates from the home pose
    # [rad or m] for random reachable states (walked to by continuation)
    "spread": 0.2,
    # standard deviation of the random independent velocities [rad/s or m/s]
    "speed": 1.0,
    # duration [s] of the closed-loop tracking test (tests/robots/test_family.py)
    "tracking_duration": 4.0,
}

ROBOTS: dict[str, dict[str, Any]] = {
    "redundant_2dof": {},
    # the planar family (pcontrol/builders.py): the defaults hold; cond(A_d) at +-0.2 rad
    # from home stays below 2.3 (five_bar), 3.7 (3rrr), 9.7 (redundant_4leg), 28 (4rrr)
    "five_bar": {},
    "redundant_4leg": {},
    "3rrr": {},
    "4rrr": {},
    # spatial robots (pcontrol/spatial.py, urdf/dual_arm.urdf). Stewart platforms: the
    # independent coordinates are leg lengths [m] with a +-0.15 m stroke, so random states
    # stay within +-3 cm. Speed: N(0, 1) m/s leg rates turn the passive joints at up to
    # 12 rad/s, and the 4th-order finite differences' truncation error (h^4 |v|^5) then
    # exceeds 1e-9 (measured: it falls 16x per halving of h, so it is truncation, not an
    # error of A, Adot, J or Jdot); 0.2 m/s is a real leg speed. Their 21- and 27-joint
    # tracking runs cost 1.2-1.5 s per simulated second: 2 s.
    "stewart": {"spread": 0.03, "speed": 0.2, "tracking_duration": 2.0},
    "stewart_redundant": {"spread": 0.03, "speed": 0.2, "tracking_duration": 2.0},
    # the UR5 pair: N(0, 1) rad/s of arm 1 turns arm 2's pan at up to 6 rad/s, above the UR5's
    # 3.15 rad/s limit (same truncation issue); 0.5 rad/s keeps arm 2 within it
    "dual_arm": {"speed": 0.5, "tracking_duration": 2.0},
}


def settings_for(name: str) -> dict[str, Any]:
    """The settings of a robot (defaults overridden by its entry)."""
    return {**DEFAULTS, **ROBOTS.get(name, {})}
