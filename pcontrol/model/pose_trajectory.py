r"""Trajectories of a frame's pose in SE(3), with exact velocities and accelerations.

A :class:`PoseTrajectory` moves a frame about a base pose :math:`(p_0, R_0)` by six
coordinates :math:`x(t) = (\delta p, \varphi)`, any :class:`pcontrol.Trajectory` of size 6
(a :class:`~pcontrol.Sinusoid`, a :class:`~pcontrol.Polynomial`, a
:class:`~pcontrol.SampledTrajectory` spline):

.. math::

    p(t) = p_0 + \delta p(t), \qquad R(t) = R_0\exp_3(\varphi(t)),

with the velocity and the acceleration in LOCAL_WORLD_ALIGNED form (the linear velocity of
the frame's origin and the angular velocity, world axes, and their time derivatives),
exact through the right Jacobian :math:`J_r` of :math:`\exp_3` and its time derivative:

.. math::

    \omega = R\,J_r(\varphi)\dot\varphi, \qquad
    \dot\omega = R\,\big(J_r(\varphi)\ddot\varphi + \dot J_r(\varphi, \dot\varphi)\dot\varphi\big)

(:math:`\tfrac{d}{dt}(R\,\omega_{\text{local}}) = R\,\dot\omega_{\text{local}}` because
:math:`\omega\times\omega = 0`). :meth:`PoseTrajectory.from_samples` puts a C2 cubic spline
through SE(3) samples (positions and rotation vectors relative to the first sample, so the
samples must stay within a rotation of less than :math:`\pi` of it);
:meth:`PoseTrajectory.sinusoid` moves every coordinate sinusoidally about the base pose
(the bundled robots' demonstration trajectories). Any function of time returning
``(pose, velocity, acceleration)`` in these conventions serves the same purpose
(:class:`pcontrol.TaskSpaceTrajectory`).

Imports: pinocchio, numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..trajectory import SampledTrajectory, Sinusoid, Trajectory, check_time
from ..validation import as_real_array, as_vector, brief, check_magnitude

__all__ = [
    "PoseSample",
    "PoseTrajectory",
    "as_se3",
    "right_jacobian",
    "right_jacobian_derivative",
]

# below this rotation angle [rad] the coefficients use their series (truncated after the
# theta^4 terms: error < 1e-17 here; the closed forms lose 60 eps / theta^2 to cancellation)
_SMALL_ANGLE = 0.02
_MAX_SAMPLE_ANGLE = 3.0  # samples further from the first one [rad] are refused


class PoseSample(NamedTuple):
    """A frame's desired pose, velocity and acceleration at one time.

    Attributes:
        pose: The frame's placement in the world (``pin.SE3``).
        velocity: (6,) [m/s, rad/s]: the linear velocity of the frame's origin and the
            angular velocity, world axes (Pinocchio's LOCAL_WORLD_ALIGNED).
        acceleration: (6,) [m/s^2, rad/s^2]: their time derivatives.
    """

    pose: pin.SE3
    velocity: np.ndarray
    acceleration: np.ndarray


def as_se3(value: Any, name: str = "pose") -> pin.SE3:
    """A ``pin.SE3`` from a ``pin.SE3``, a (4, 4) homogeneous matrix or ``(position, rotation)``.

    Raises:
        InvalidInputError: Not real numbers (booleans, text, complex), another shape,
            non-finite values, a position above 1e6 m, or a rotation that is not one.
    """
    if isinstance(value, pin.SE3):
        return pin.SE3(value)
    what = "a pin.SE3, a (4, 4) homogeneous matrix or (position (3,), rotation (3, 3))"
    try:  # real finite numbers only: no booleans, text or complex (pcontrol.validation)
        if isinstance(value, tuple) and len(value) == 2:
            p = as_real_array(value[0], name, 1)
            R = as_real_array(value[1], name, 2)
            shape = f"shapes {p.shape} and {R.shape}"
        else:
            h = as_real_array(value, name, 2)
            shape = f"shape {h.shape}"
            p, R = (h[:3, 3], h[:3, :3]) if h.shape == (4, 4) else (np.zeros(0), np.zeros(0))
    except InvalidInputError as exc:
        raise exc.relocate(suffix=f" ({name}: {what})") from None
    if p.shape != (3,) or R.shape != (3, 3):
        raise InvalidInputError(
            f"{name} must be {what}, got {shape}",
            name=name,
            expected="SE3",
            received=shape,
        )
    check_magnitude(p, name, unit="m")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise InvalidInputError(
            f"{name}: the rotation part is not a rotation matrix (R^T R != I or det < 0)",
            name=name,
            expected="R^T R = I, det R = 1",
            received=R,
        )
    return pin.SE3(R, p)


def _coefficients(theta: float) -> tuple[float, float, float, float]:
    r"""a, b and a'/theta, b'/theta of :math:`J_r = I - a[\varphi]_\times + b[\varphi]_\times^2`."""
    if theta < _SMALL_ANGLE:
        t2 = theta * theta
        return (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0,
            -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0,
            -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60480.0,
        )
    s = np.sin(theta)
    one_minus_cos = 2.0 * np.sin(0.5 * theta) ** 2  # 1 - cos(theta) without cancellation
    t2 = theta * theta
    a = one_minus_cos / t2
    b = (theta - s) / (t2 * theta)
    da = (theta * s - 2.0 * one_minus_cos) / (t2 * t2)
    db = (theta * one_minus_cos - 3.0 * (theta - s)) / (t2 * t2 * theta)
    return a, b, da, db


def right_jacobian(phi: np.ndarray) -> np.ndarray:
    r"""Right Jacobian of :math:`\exp_3` at the rotation vector phi (3,): (3, 3).

    :math:`J_r(\varphi) = I - a[\varphi]_\times + b[\varphi]_\times^2`,
    :math:`a = (1 - \cos\theta)/\theta^2`, :math:`b = (\theta - \sin\theta)/\theta^3`,
    :math:`\theta = |\varphi|`: if :math:`R = \exp_3(\varphi(t))`, its angular velocity in
    its own axes is :math:`J_r\dot\varphi` (``pin.Jexp3``).
    """
    a, b, _, _ = _coefficients(float(np.linalg.norm(phi)))
    K = pin.skew(phi)
    return np.eye(3) - a * K + b * (K @ K)


def right_jacobian_derivative(phi: np.ndarray, phi_dot: np.ndarray) -> np.ndarray:
    r"""Time derivative of :math:`J_r(\varphi(t))` (3, 3) for the rate phi_dot (3,).

    .. math::

        \dot J_r = -\dot a[\varphi]_\times - a[\dot\varphi]_\times + \dot b[\varphi]_\times^2
        + b([\dot\varphi]_\times[\varphi]_\times + [\varphi]_\times[\dot\varphi]_\times),
        \qquad \dot a = \frac{a'(\theta)}{\theta}\,\varphi\cdot\dot\varphi,

    and the same for b (series below 0.02 rad).
    """
    a, b, da, db = _coefficients(float(np.linalg.norm(phi)))
    K, Kd = pin.skew(phi), pin.skew(phi_dot)
    rate = float(phi @ phi_dot)
    return -da * rate * K - a * Kd + db * rate * (K @ K) + b * (Kd @ K + K @ Kd)


class PoseTrajectory:
    r"""A frame's pose trajectory: a base pose moved by six coordinates (module docstring).

    Args:
        base: The base pose :math:`(p_0, R_0)` (``pin.SE3``, (4, 4) or (p, R)).
        coordinates: A trajectory of size 6 of :math:`x = (\delta p\ [m], \varphi\ [rad])`:
            the position offset in world axes and the rotation vector in the base's axes.

    Called with a time [s], it returns a :class:`PoseSample`.
    """

    def __init__(self, base: Any, coordinates: Trajectory) -> None:
        self.base = as_se3(base, "base")
        if not callable(coordinates) or getattr(coordinates, "size", None) != 6:
            raise InvalidInputError(
                "the pose coordinates must be a trajectory of size 6 (position offset [m], "
                f"rotation vector [rad]), got {coordinates!r}",
                name="coordinates",
                expected=6,
                received=getattr(coordinates, "size", None),
            )
        self.coordinates = coordinates

    @classmethod
    def sinusoid(
        cls,
        base: Any,
        amplitude: np.ndarray | Sequence[float],
        frequency: np.ndarray | Sequence[float],
        phase: np.ndarray | Sequence[float] | None = None,
    ) -> PoseTrajectory:
        """Sinusoids of the six coordinates about the base pose.

        Args:
            base: The centre pose.
            amplitude: (6,) [m, m, m, rad, rad, rad]: position offsets (world axes) and
                rotation vector (base axes).
            frequency: (6,) [rad/s].
            phase: (6,) [rad]; default 0 (the trajectory starts at the base pose).
        """
        return cls(base, Sinusoid(np.zeros(6), amplitude, frequency, phase))

    @classmethod
    def from_samples(
        cls,
        times: Sequence[float],
        poses: Sequence[Any],
        boundary: str = "clamped",
    ) -> PoseTrajectory:
        """A C2 cubic spline through SE(3) samples.

        Positions and rotation vectors relative to the first sample are splined
        (:class:`pcontrol.SampledTrajectory`): every rotation must be within 3 rad of the
        first one. Outside the sample times the end poses are held.

        Args:
            times: Strictly increasing times (N,) [s], N >= 2.
            poses: N poses (``pin.SE3``, (4, 4) or (p, R) each).
            boundary: The spline's end conditions (``"clamped"``: at rest at both ends).

        Raises:
            InvalidInputError: Mismatched sizes, bad poses, rotations too far apart.
        """
        if isinstance(poses, pin.SE3) or not (
            isinstance(poses, (list, tuple)) or (isinstance(poses, np.ndarray) and poses.ndim)
        ):
            raise InvalidInputError(
                f"poses must be a list of N poses, got {type(poses).__name__} {brief(poses)}",
                name="poses",
                expected="a list of poses",
                received=type(poses).__name__,
            )
        placements = [as_se3(p, f"poses[{i}]") for i, p in enumerate(poses)]
        if not placements:
            raise InvalidInputError(
                "no pose samples given", name="poses", expected="N >= 2", received=0
            )
        base = placements[0]
        coords = np.empty((len(placements), 6))
        for i, pose in enumerate(placements):
            coords[i, :3] = pose.translation - base.translation
            coords[i, 3:] = pin.log3(base.rotation.T @ pose.rotation)
        angles = np.linalg.norm(coords[:, 3:], axis=1)
        if angles.max() > _MAX_SAMPLE_ANGLE:
            i = int(np.argmax(angles))
            raise InvalidInputError(
                f"pose sample {i} is rotated by {angles[i]:.3g} rad from the first one; the "
                f"spline needs rotations within {_MAX_SAMPLE_ANGLE} rad of it (give a "
                "function of time for larger rotations)",
                name="poses",
                expected=f"<= {_MAX_SAMPLE_ANGLE} rad",
                received=float(angles[i]),
            )
        return cls(base, SampledTrajectory(times, coords, boundary))

    def __call__(self, t: float) -> PoseSample:
        """The desired pose, velocity and acceleration at time t [s].

        Raises:
            InvalidInputError: t not a finite real number, or coordinates that do not give
                three finite (6,) arrays.
        """
        sample = self.coordinates(check_time(t))
        if not isinstance(sample, tuple) or len(sample) != 3:
            raise InvalidInputError(
                f"the pose coordinates at t = {t} s must give (position, velocity, "
                f"acceleration), got {type(sample).__name__}",
                name="coordinates",
                expected="a ReferenceSample of size 6",
                received=type(sample).__name__,
            )
        x, xd, xdd = (as_vector(a, 6, "pose coordinates") for a in sample)
        check_magnitude(x, "pose coordinates")
        phi, phi_dot = x[3:], xd[3:]
        R = self.base.rotation @ pin.exp3(phi)
        Jr = right_jacobian(phi)
        omega = R @ (Jr @ phi_dot)
        omega_dot = R @ (Jr @ xdd[3:] + right_jacobian_derivative(phi, phi_dot) @ phi_dot)
        return PoseSample(
            pin.SE3(R, self.base.translation + x[:3]),
            np.concatenate([xd[:3], omega]),
            np.concatenate([xdd[:3], omega_dot]),
        )

    def __repr__(self) -> str:
        return f"PoseTrajectory(base={brief(self.base.translation)} m, {self.coordinates!r})"
