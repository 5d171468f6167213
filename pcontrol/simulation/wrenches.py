r"""External wrenches on the plant: disturbances, a payload, a contact with the environment.

An :class:`ExternalWrench` acts on one frame of the robot: a force f [N] at the frame's
origin and a moment m [N m], both in world axes, :math:`w = (f, m)` (6,), constant or a
function of time and the frame's motion (a :class:`FrameMotion`: its placement and
velocity, and the whole (q, v)). Its generalised force is

.. math::

    \tau_{ext} = J_f(q)^Tw,

with :math:`J_f` the frame's Jacobian in Pinocchio's LOCAL_WORLD_ALIGNED convention (6, n):
the linear velocity of the frame's origin and the angular velocity, in world axes. The
plants add it to :math:`S\tau_a` at every Runge-Kutta stage (the closed chain's dynamics
are then :math:`M\ddot\theta + C\dot\theta + N = S\tau_a + J_f^Tw + A^T\lambda`); on the
closed chain it acts on the degrees of freedom as :math:`(J_fJ)^Tw`, which the actuators
balance at rest with :math:`J_a^T\tau_a = \bar N - (J_fJ)^Tw`.

The controller is not told of the wrench: it acts on the plant only, and the closure
forces the controller measures are those of the plant under it.

Imports: numpy, pinocchio, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, NamedTuple, cast

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..model import Robot
from ..validation import LARGEST, as_scalar, as_text, as_vector

__all__ = ["ExternalWrench", "FrameMotion", "SpringDamperWall", "WrenchField", "as_wrenches"]

_LWA = pin.LOCAL_WORLD_ALIGNED


class FrameMotion(NamedTuple):
    """The motion of a frame at one instant: what a wrench function is given.

    Attributes:
        t: Time [s].
        position: The frame's origin in world coordinates (3,) [m].
        rotation: The frame's orientation (3, 3) (world from frame).
        linear_velocity: Velocity of the frame's origin, world axes (3,) [m/s].
        angular_velocity: Angular velocity, world axes (3,) [rad/s].
        q: The robot's configuration (nq,).
        v: Its joint velocities (n,).
    """

    t: float
    position: np.ndarray
    rotation: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    q: np.ndarray
    v: np.ndarray


class ExternalWrench:
    r"""A wrench on one frame of the plant: constant, or a function of time and motion.

    Args:
        frame: The frame's name (``robot.frame_id`` resolves it; unknown names list the
            valid ones).
        wrench: ``[f_x, f_y, f_z, m_x, m_y, m_z]`` (6,): a force [N] at the frame's origin
            and a moment [N m], world axes; or a function ``(motion: FrameMotion) -> (6,)``
            (e.g. a :class:`SpringDamperWall`).
        name: A label (default the frame's name).

    Raises:
        InvalidInputError: A frame name that is not a string, a constant wrench that is not
            (6,), finite and at most 1e150, or a wrench that is neither.
    """

    def __init__(
        self,
        frame: str,
        wrench: Sequence[float] | np.ndarray | Callable[[FrameMotion], Any],
        *,
        name: str | None = None,
    ) -> None:
        self.frame = as_text(frame, "frame")
        self.name = self.frame if name is None else as_text(name, "name")
        if callable(wrench):
            self.function: Callable[[FrameMotion], Any] | None = wrench
            self.constant: np.ndarray | None = None
        else:
            self.function = None
            self.constant = as_vector(wrench, 6, "wrench", magnitude=LARGEST)
            self.constant.setflags(write=False)

    def __call__(self, motion: FrameMotion) -> np.ndarray:
        """The wrench (6,) [N, N m] for the frame's motion.

        Raises:
            InvalidInputError: A function whose value is not (6,), finite, at most 1e150.
        """
        if self.constant is not None:
            return self.constant
        function = cast("Callable[[FrameMotion], Any]", self.function)  # set without constant
        return as_vector(function(motion), 6, "wrench", magnitude=LARGEST)

    def __repr__(self) -> str:
        constant = self.constant
        what = "a function of motion" if constant is None else constant.tolist()
        return f"ExternalWrench(frame={self.frame!r}, wrench={what})"


class SpringDamperWall:
    r"""A wall as a wrench function: a spring-damper pushing the frame out of it.

    The wall is the plane through ``point`` with outward ``normal`` n (unit, world axes);
    the frame's origin is inside when its depth :math:`d = (p_0 - p)\cdot n > 0`, and is
    then pushed by :math:`f = \max(0, kd - c\,\dot p\cdot n)\,n` (a contact only
    pushes), with no moment. Without damping it stores the energy
    :math:`\tfrac12k\max(0, d)^2` (:meth:`energy`). Give it to
    :class:`ExternalWrench` as the wrench.

    Args:
        point: A point of the wall (3,) [m].
        normal: Its outward normal (3,) (normalised here).
        stiffness: k >= 0 [N/m].
        damping: c >= 0 [N s/m].

    Raises:
        InvalidInputError: Values that are not finite, a zero normal, negative gains.
    """

    def __init__(
        self,
        point: Sequence[float],
        normal: Sequence[float],
        stiffness: float,
        damping: float = 0.0,
    ) -> None:
        self.point = as_vector(point, 3, "point", magnitude=LARGEST)
        n = as_vector(normal, 3, "normal", magnitude=LARGEST)
        norm = float(np.linalg.norm(n))
        if not norm > 0:
            raise InvalidInputError(
                "the wall's normal must not be zero", name="normal", expected="|n| > 0", received=n
            )
        self.normal = n / norm
        self.stiffness = as_scalar(stiffness, "stiffness", minimum=0.0, maximum=LARGEST)
        self.damping = as_scalar(damping, "damping", minimum=0.0, maximum=LARGEST)

    def depth(self, position: np.ndarray) -> float:
        """How deep a point (3,) [m] is inside the wall (negative: outside) [m]."""
        return float((self.point - position) @ self.normal)

    def energy(self, position: np.ndarray) -> float:
        """The spring's energy 1/2 k max(0, depth)^2 [J] with the frame at ``position``."""
        return 0.5 * self.stiffness * max(0.0, self.depth(position)) ** 2

    def __call__(self, motion: FrameMotion) -> np.ndarray:
        """The wrench (6,) on the frame in this motion."""
        depth = self.depth(motion.position)
        out = np.zeros(6)
        if depth > 0:
            push = self.stiffness * depth - self.damping * float(
                motion.linear_velocity @ self.normal
            )
            if push > 0:
                out[:3] = push * self.normal
        return out

    def __repr__(self) -> str:
        return (
            f"SpringDamperWall(point={self.point.tolist()}, normal={self.normal.tolist()}, "
            f"stiffness={self.stiffness:g}, damping={self.damping:g})"
        )


def as_wrenches(wrenches: Any) -> tuple[ExternalWrench, ...]:
    """None (no wrench), one :class:`ExternalWrench` or a sequence of them, checked.

    Raises:
        InvalidInputError: Anything else.
    """
    if wrenches is None:
        return ()
    if isinstance(wrenches, ExternalWrench):
        return (wrenches,)
    if isinstance(wrenches, (list, tuple)) and all(isinstance(w, ExternalWrench) for w in wrenches):
        return tuple(wrenches)
    raise InvalidInputError(
        "wrenches must be None, a pcontrol.ExternalWrench or a list of them, got "
        f"{type(wrenches).__name__}",
        name="wrenches",
        expected="ExternalWrench or a list of them",
        received=repr(wrenches)[:60],
    )


class WrenchField:
    """The wrenches of a run, resolved on a robot: their generalised force at a state.

    Args:
        robot: The plant.
        wrenches: The wrenches (frames resolved here: an unknown frame is an
            ``UnknownNameError`` listing the valid ones).

    Attributes:
        tau: The generalised force (n,) of the last evaluation [N m or N].
    """

    def __init__(self, robot: Robot, wrenches: Sequence[ExternalWrench]) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.wrenches = tuple(wrenches)
        self.frames = [robot.frame_id(w.frame) for w in self.wrenches]
        self.tau = np.zeros(robot.n)

    def __bool__(self) -> bool:
        return bool(self.wrenches)

    def at(self, t: float, q: np.ndarray, v: np.ndarray, data: Any = None) -> np.ndarray:
        """tau_ext (n,) at (t, q, v) (a new array).

        Args:
            t: Time [s].
            q: Configuration (nq,).
            v: Joint velocities (n,).
            data: A Pinocchio data whose joint Jacobians and placements are those at q
                (after ``pin.crba`` in the WORLD convention or
                ``pin.computeJointJacobians``); default: computed here.
        """
        model = self.model
        if data is None:
            data = self.data
            pin.computeJointJacobians(model, data, q)
        tau = np.zeros(self.robot.n)
        for wrench, fid in zip(self.wrenches, self.frames, strict=True):
            J = pin.getFrameJacobian(model, data, fid, _LWA)  # also sets data.oMf[fid]
            if wrench.constant is not None:
                w = wrench.constant
            else:
                placement = data.oMf[fid]
                twist = J @ v
                w = wrench(
                    FrameMotion(
                        float(t),
                        np.array(placement.translation),
                        np.array(placement.rotation),
                        twist[:3],
                        twist[3:],
                        np.array(q),
                        np.array(v),
                    )
                )
            tau += J.T @ w
        self.tau = tau
        return tau
