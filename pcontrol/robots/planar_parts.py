r"""Shared parts of the planar builders: leg geometry, rigid bodies, option checks.

Every link is a uniform rod along its local x axis (centre of mass at mid-length,
Iyy = Izz = m l^2 / 12, Ixx = m rho^2 / 2 for a rod of radius rho); the mechanism lies in
the xy plane of the base, joint axes along z, gravity normal to the plane by default.

**Assembly mode.** The home joint angles are computed by closed-form two-link inverse
kinematics (:func:`two_link_inverse_kinematics`) from the home end-effector (or platform)
pose. Each leg's ``elbow`` sign chooses its branch: ``+1`` puts the elbow on the left of
the directed line from the leg's pivot to its tip (the counterclockwise side), ``-1`` on
the right.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`, :mod:`pcontrol.model`.
"""

from __future__ import annotations

import inspect
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np

from ..errors import InvalidInputError
from ..model.loading import read_robot
from ..model.robot import Robot
from ..validation import (
    as_integer,
    as_real_array,
    as_scalar,
    as_text,
    as_vector,
    check_magnitude,
    check_options,
)

__all__ = ["regular_pivots", "two_link_inverse_kinematics"]


JOINT_RANGE = 2.0 * math.pi  # revolute joint limits +-2 pi: wide, one-DoF (not continuous)
JOINT_VELOCITY = 20.0  # URDF <limit velocity> [rad/s] (informative)
PLATFORM_OFFSET = -5.0 * math.pi / 18.0  # base pivots 50 degrees behind the attachments


def two_link_inverse_kinematics(
    pivot: Sequence[float],
    target: Sequence[float],
    proximal_length: float,
    distal_length: float,
    elbow: int = 1,
) -> tuple[float, float]:
    r"""Closed-form inverse kinematics of a planar two-link RR leg.

    The leg turns by theta about its pivot (proximal link), then by phi at the elbow
    (distal link, relative to the proximal one); its tip is at
    ``pivot + l1 (cos theta, sin theta) + l2 (cos(theta + phi), sin(theta + phi))``.

    Args:
        pivot: Base pivot (2,) [m].
        target: Where the tip must be (2,) [m].
        proximal_length: l1 [m] (> 0).
        distal_length: l2 [m] (> 0).
        elbow: ``+1``: the elbow on the left of the directed line pivot -> target (the
            counterclockwise side; then phi < 0); ``-1``: on the right (phi > 0).

    Returns:
        (theta, phi) [rad], each in (-pi, pi].

    Raises:
        InvalidInputError: Non-positive lengths, an elbow sign other than +-1, or a target
            the leg cannot reach (farther than l1 + l2, closer than |l1 - l2|, the
            boundary included: there the leg is stretched or folded, a singularity; or so
            close to the pivot that the cosine rule underflows).
    """
    l1, l2 = (
        positive_float(proximal_length, "proximal_length"),
        positive_float(distal_length, "distal_length"),
    )
    elbow = as_integer(elbow, "elbow", minimum=-1, maximum=1)
    if elbow not in (1, -1):
        raise InvalidInputError(
            f"elbow must be +1 or -1, got {elbow!r}", name="elbow", expected=(1, -1), received=elbow
        )
    a = point(pivot, "pivot")
    p = point(target, "target")
    dx, dy = p - a
    d = math.hypot(dx, dy)
    with np.errstate(all="ignore"):  # the leg's cosine rule, checked below
        cos_alpha = np.float64(l1 * l1 + d * d - l2 * l2) / np.float64(2.0 * l1 * d)
    if not (abs(l1 - l2) < d < l1 + l2) or not math.isfinite(cos_alpha):
        raise InvalidInputError(
            f"unreachable: a leg with links (proximal_length, distal_length) {l1:g} m and "
            f"{l2:g} m pivoting at "
            f"({a[0]:g}, {a[1]:g}) m cannot place its tip at ({p[0]:g}, {p[1]:g}) m "
            f"(distance {d:.6g} m, reachable strictly between {abs(l1 - l2):g} and "
            f"{l1 + l2:g} m)",
            name="target",
            expected=(abs(l1 - l2), l1 + l2),
            received=d,
            pivot=tuple(a),
            target=tuple(p),
        )
    psi = math.atan2(dy, dx)
    alpha = math.acos(max(-1.0, min(1.0, float(cos_alpha))))
    theta = wrap_angle(psi + elbow * alpha)
    ex, ey = a[0] + l1 * math.cos(theta), a[1] + l1 * math.sin(theta)
    phi = wrap_angle(math.atan2(p[1] - ey, p[0] - ex) - theta)
    return theta, phi


def regular_pivots(
    n: int, radius: float, centre: np.ndarray | Sequence[float] = (0.0, 0.0), phase: float = 0.0
) -> np.ndarray:
    """N points evenly on a circle: ``centre + radius (cos a_i, sin a_i)``.

    Args:
        n: Number of points.
        radius: Circle radius [m].
        centre: Circle centre (2,) [m].
        phase: Angle of the first point a_1 [rad]; a_i = phase + 2 pi (i - 1) / n.

    Returns:
        (n, 2) array [m].

    Raises:
        InvalidInputError: n not an integer >= 1, a radius not > 0, malformed centre or
            phase.
    """
    n = as_integer(n, "n", minimum=1, maximum=10_000)
    radius = positive_float(radius, "radius")
    middle = point(centre, "centre")
    phase = as_scalar(phase, "phase", minimum=-1e6, maximum=1e6)
    angles = phase + 2.0 * np.pi * np.arange(n) / n
    unit = np.column_stack([np.cos(angles), np.sin(angles)])
    unit[np.abs(unit) < 1e-15] = 0.0  # cos(pi / 2) is 6e-17: keep the files readable
    return middle + radius * unit


def wrap_angle(angle: float) -> float:
    """Angle in (-pi, pi]."""
    wrapped = math.remainder(angle, 2.0 * math.pi)
    return math.pi if wrapped == -math.pi else wrapped


def positive_float(value: float, name: str) -> float:
    """A finite real number in (0, 1e6] (a length, a mass, a radius)."""
    return as_scalar(value, name, minimum=0.0, strict=True, maximum=1e6)


def point(value: Any, name: str) -> np.ndarray:
    """A planar point (2,) [m], finite, of magnitude <= 1e6."""
    return check_magnitude(as_vector(value, 2, name), name, unit="m")


def per_leg(
    value: Any, n: int, name: str, *, positive: bool = True, per: str = "leg"
) -> np.ndarray:
    """A scalar or (n,) value as an (n,) float array, checked finite (and > 0 or >= 0)."""
    if isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim):
        arr = as_vector(value, n, name)
    else:
        arr = np.full(n, as_scalar(value, name))
    check_magnitude(arr, name)
    bad = (arr <= 0) if positive else (arr < 0)
    if np.any(bad):
        raise InvalidInputError(
            f"{name} must be finite and {'> 0' if positive else '>= 0'}, got {arr}",
            name=name,
            expected="> 0" if positive else ">= 0",
            received=arr,
        )
    return arr


def points_array(value: Any, name: str, minimum: int) -> np.ndarray:
    """An (N, 2) array of planar points [m], N >= minimum, finite, magnitudes <= 1e6."""
    arr = check_magnitude(as_real_array(value, name, (0, 1, 2)), name, unit="m")
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise InvalidInputError(
            f"{name} must be an (N, 2) array of finite planar points [m], got shape "
            f"{np.shape(arr)}",
            name=name,
            expected=("N", 2),
            received=np.shape(arr),
        )
    if arr.shape[0] < minimum:
        raise InvalidInputError(
            f"{name}: at least {minimum} legs are needed, got {arr.shape[0]}",
            name=name,
            expected=f">= {minimum} legs",
            received=arr.shape[0],
        )
    return arr


def _integers(value: Any, name: str) -> tuple[int, ...]:
    """A list or tuple of integers (internal)."""
    vector = isinstance(value, (list, tuple)) or (isinstance(value, np.ndarray) and value.ndim == 1)
    if not vector:
        raise InvalidInputError(
            f"{name} must be a list of integers, got {type(value).__name__} {value!r:.60}",
            name=name,
            expected="a list of integers",
            received=type(value).__name__,
        )
    return tuple(as_integer(v, name) for v in value)


def elbow_signs(elbows: Sequence[int] | None, n: int) -> tuple[int, ...]:
    """The elbow signs, +1 or -1 per leg (default +1 each, or (+1, -1) for two legs)."""
    if elbows is None:
        return (1, -1) if n == 2 else (1,) * n
    out = _integers(elbows, "elbows")
    if len(out) != n or any(e not in (1, -1) for e in out):
        raise InvalidInputError(
            f"elbows must be {n} values among +1 and -1 (one per leg), got {tuple(elbows)!r}",
            name="elbows",
            expected=(n, "+1 or -1"),
            received=out,
        )
    return out


def legs_index(value: Sequence[int], n: int, count: int, name: str) -> tuple[int, ...]:
    """``count`` distinct leg indices in 0 .. n - 1."""
    out = _integers(value, name)
    if len(out) != count or len(set(out)) != count or any(not 0 <= i < n for i in out):
        raise InvalidInputError(
            f"{name} must be {count} distinct leg indices in 0 .. {n - 1}, got {tuple(value)!r}",
            name=name,
            expected=(count, f"0 .. {n - 1}"),
            received=tuple(value),
        )
    return out


def reference_arrays(
    amplitude: Sequence[float] | float, frequency: Sequence[float] | float, m: int
) -> tuple[np.ndarray, np.ndarray]:
    a = per_leg(amplitude, m, "reference_amplitude", positive=False, per="coordinate")
    f = per_leg(frequency, m, "reference_frequency", positive=False, per="coordinate")
    return a, f


@dataclass(frozen=True)
class Body:
    """Mass properties of one body in its own frame (internal)."""

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float]  # principal moments about the com (diagonal)


def rod_body(length: float, mass: float, radius: float) -> Body:
    transverse = mass * length * length / 12.0
    return Body(
        mass, (length / 2.0, 0.0, 0.0), (mass * radius * radius / 2.0, transverse, transverse)
    )


def plate_inertia(points: np.ndarray, mass: float) -> tuple[float, float, float]:
    """Principal moments of a thin regular polygon plate through ``points`` about its centre.

    Izz = m R^2 (1 + 2 cos^2(pi / N)) / 6 for circumradius R (R = the largest distance of a
    point from the centre); Ixx = Iyy = Izz / 2 (perpendicular axis theorem).
    """
    n = points.shape[0]
    radius = float(np.max(np.hypot(points[:, 0], points[:, 1])))
    izz = mass * radius * radius * (1.0 + 2.0 * math.cos(math.pi / n) ** 2) / 6.0
    return (izz / 2.0, izz / 2.0, izz)


def merge_bodies(a: Body, b: Body) -> Body:
    """Two bodies rigidly joined, in the same frame, principal axes along x, y, z (internal).

    Only used for a rod and a point mass on its x axis, so the result stays diagonal.
    """
    mass = a.mass + b.mass
    com = tuple((a.mass * ca + b.mass * cb) / mass for ca, cb in zip(a.com, b.com, strict=True))
    inertia = []
    for axis in range(3):
        others = [i for i in range(3) if i != axis]
        inertia.append(
            a.inertia[axis]
            + b.inertia[axis]
            + sum(a.mass * (a.com[i] - com[i]) ** 2 for i in others)
            + sum(b.mass * (b.com[i] - com[i]) ** 2 for i in others)
        )
    return Body(mass, com, tuple(inertia))  # type: ignore[arg-type]


@dataclass(frozen=True)
class Leg:
    """One RR leg at its home pose (internal)."""

    index: int  # 1-based
    pivot: np.ndarray
    proximal: float
    distal: float
    proximal_mass: float
    distal_mass: float
    effort: float
    armature: float
    elbow: int
    theta: float
    phi: float


def make_legs(
    pivots: np.ndarray,
    targets: np.ndarray,
    proximal_length: Any,
    distal_length: Any,
    proximal_mass: Any,
    distal_mass: Any,
    effort: Any,
    armature: Any,
    elbows: Sequence[int] | None,
) -> list[Leg]:
    n = pivots.shape[0]
    l1 = per_leg(proximal_length, n, "proximal_length")
    l2 = per_leg(distal_length, n, "distal_length")
    m1 = per_leg(proximal_mass, n, "proximal_mass")
    m2 = per_leg(distal_mass, n, "distal_mass")
    eff = per_leg(effort, n, "effort")
    arm = per_leg(armature, n, "armature", positive=False)
    signs = elbow_signs(elbows, n)
    legs = []
    for i in range(n):
        try:
            theta, phi = two_link_inverse_kinematics(pivots[i], targets[i], l1[i], l2[i], signs[i])
        except InvalidInputError as exc:
            raise InvalidInputError(
                f"leg {i + 1}: {exc.message}", leg=i + 1, **exc.context
            ) from None
        legs.append(
            Leg(i + 1, pivots[i], l1[i], l2[i], m1[i], m2[i], eff[i], arm[i], signs[i], theta, phi)
        )
    return legs


def bind_options(function: Any, args: tuple[Any, ...], options: dict[str, Any]) -> dict[str, Any]:
    """The full keyword arguments of ``function(*args, **options)``, defaults included.

    Raises:
        InvalidInputError: An unknown option (listing the valid ones).
    """
    signature = inspect.signature(function)
    check_options(options, list(signature.parameters)[len(args) :], function.__name__)
    bound = signature.bind(*args, **options)
    bound.apply_defaults()
    return dict(bound.arguments)


def leg_count(n_legs: Any, minimum: int) -> int:
    """A number of legs: an integer in minimum .. 64."""
    return as_integer(n_legs, "n_legs", minimum=minimum, maximum=64)


@overload
def text_option(value: Any, name: str, *, optional: Literal[False] = False) -> str: ...


@overload
def text_option(value: Any, name: str, *, optional: bool) -> str | None: ...


def text_option(value: Any, name: str, *, optional: bool = False) -> str | None:
    """A name or description: a non-empty string (or None when optional)."""
    return None if value is None and optional else as_text(value, name)


def gravity_option(value: Any) -> tuple[float, float, float]:
    """A gravity vector (3,) [m/s^2], magnitudes <= 1e6, as floats."""
    g = check_magnitude(as_vector(value, 3, "gravity"), "gravity")
    return float(g[0]), float(g[1]), float(g[2])


def load_urdf_text(text: str, name: str, source: str, **robot_options: Any) -> Robot:
    """Load URDF text through a temporary file (the path is not kept)."""
    with tempfile.TemporaryDirectory(prefix="pcontrol-") as directory:
        path = Path(directory) / f"{name}.urdf"
        path.write_text(text)
        return read_robot(path, source=source, **robot_options)
