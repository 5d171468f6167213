"""A robot's demonstration trajectory: joint-space sinusoids or a frame's pose sinusoids.

A description gives ``(amplitude, frequency)``, m values each, for sinusoids of the
independent coordinates about the home pose, or ``(amplitude, frequency, frame)``, six
values each [m, m, m, rad, rad, rad; rad/s], for sinusoids of that frame's pose about its
home pose (position offsets in world axes, rotation vector in the frame's home axes),
turned into the independent coordinates by the closed chain's inverse kinematics
(:class:`~pcontrol.model.task_space.TaskSpaceTrajectory`). The URDF form is the
``pcontrol:reference`` element (:mod:`pcontrol.model.urdf`).

Imports: numpy, :mod:`pcontrol.validation`, :mod:`pcontrol.trajectory`,
:mod:`pcontrol.model.coordinates`, :mod:`pcontrol.model.pose_trajectory`,
:mod:`pcontrol.model.task_space` (and :class:`pcontrol.Robot` for type hints only).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..errors import InvalidInputError
from ..trajectory import Sinusoid
from ..validation import as_vector, check_magnitude
from .coordinates import frame_id
from .pose_trajectory import PoseTrajectory
from .task_space import TaskSpaceTrajectory

if TYPE_CHECKING:
    import pinocchio as pin

    from .robot import Robot

__all__ = ["DemonstrationReference", "demonstration_trajectory", "resolve_reference"]

_FREQUENCIES = (2.0, 3.0, 5.0, 7.0, 11.0, 13.0, 17.0, 19.0, 23.0, 29.0, 31.0, 37.0)


class DemonstrationReference(NamedTuple):
    """The description of a robot's demonstration trajectory.

    Attributes:
        amplitude: (m,) [rad or m] (joint space) or (6,) [m, rad] (a frame's pose).
        frequency: The same size [rad/s].
        frame: ``None`` (joint space) or the frame whose pose moves.
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    frame: str | None = None


def resolve_reference(
    model: pin.Model, reference: Any, m: int, where: str
) -> DemonstrationReference:
    """Check a description's reference: None (defaults), (a, f) or (a, f, frame).

    Default: amplitude 0.05 and frequencies 2, 3, 5, 7, ... rad/s, joint space.

    Raises:
        InvalidInputError: Not such a tuple, wrong sizes, non-finite values, magnitudes
            above 1e6.
        UnknownNameError: An unknown frame.
    """
    if reference is None:
        return DemonstrationReference(np.full(m, 0.05), np.resize(np.array(_FREQUENCIES), m))
    if not isinstance(reference, (tuple, list)) or len(reference) not in (2, 3):
        raise InvalidInputError(
            "reference must be (amplitude, frequency) or (amplitude, frequency, frame), got "
            f"{type(reference).__name__} {reference!r:.60}",
            name="reference",
            expected="(amplitude, frequency[, frame])",
            received=type(reference).__name__,
        )
    frame = reference[2] if len(reference) > 2 else None
    size = m if frame is None else 6
    if frame is not None:
        frame_id(model, frame, where)
    amplitude, frequency = (
        check_magnitude(as_vector(value, size, f"reference {what}"), f"reference {what}")
        for value, what in zip(reference[:2], ("amplitude", "frequency"), strict=True)
    )
    return DemonstrationReference(amplitude, frequency, frame)


def demonstration_trajectory(
    robot: Robot, reference: DemonstrationReference
) -> Sinusoid | TaskSpaceTrajectory:
    """The trajectory a :class:`DemonstrationReference` describes, starting at the home pose."""
    if reference.frame is None:
        return Sinusoid(robot.home[robot.qidx_i], reference.amplitude, reference.frequency)
    home = robot.frame_placement(robot.home, reference.frame)
    poses = PoseTrajectory.sinusoid(home, reference.amplitude, reference.frequency)
    return TaskSpaceTrajectory(robot, reference.frame, poses)
