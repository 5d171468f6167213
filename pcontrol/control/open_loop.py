"""Open-loop torques: a function of time, constant torques, or samples with a hold rule.

:class:`OpenLoop` is a :class:`~pcontrol.Controller` that ignores the measurement: it
plays actuator torques (n_a,) given as a function of time, a constant vector, or samples
at given times held by a rule (``"previous"``: zero-order hold; ``"linear"``:
interpolated). It simulates any robot, passive and under-actuated ones included (n_a <
m, or n_a = 0: ``OpenLoop(robot)`` applies no torque). Torques outside the robot's
limits are clipped into them and the step's status says ``saturated``: never a silent
violation.

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`, :mod:`pcontrol.model`, :mod:`pcontrol.distribution`,
:mod:`pcontrol.control` (output, options, measurement).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ..distribution import DistributionStatus
from ..errors import InvalidInputError
from ..model import Robot, State
from ..trajectory import Trajectory
from ..validation import LARGEST, as_choice, as_scalar, as_vector
from .measurement import reference_sample
from .options import as_period, check_robot, optional_name
from .output import ControlEvaluation, ControlOutput

__all__ = ["HOLD_RULES", "OpenLoop"]

HOLD_RULES = ("previous", "linear")
"""How samples are held between their times: the last sample at or before t (a
zero-order hold), or the linear interpolation of the two around t."""


class OpenLoop:
    """Actuator torques played open loop: a function of time, constant, or held samples.

    Args:
        robot: The robot (any actuation: n_a < m and n_a = 0 are valid).
        torques: ``None`` (zero torques), a constant (n_a,) vector, a function of time
            t [s] -> (n_a,), or samples (N, n_a) [N m or N] at ``times``.
        times: The samples' times (N,) [s], increasing; default ``k * period``. Before
            the first time the first sample holds, after the last the last.
        hold: ``"previous"`` (zero-order hold, default) or ``"linear"`` (:data:`HOLD_RULES`).
        period: The sampling period [s] at which the simulator asks for torques.
        trajectory: An optional reference of the independent coordinates (size m): the
            simulator's default start, and the error logged against it.
        name: Name reported in results (default ``"open_loop"``).

    Raises:
        InvalidInputError: A robot that is not one, torques of the wrong shape, not finite
            or beyond 1e150, times not increasing, an unknown hold rule, a bad period.
    """

    name = "open_loop"
    distribution = "none"

    def __init__(
        self,
        robot: Robot,
        torques: Any = None,
        *,
        times: Any = None,
        hold: str = "previous",
        period: float = 0.01,
        trajectory: Trajectory | None = None,
        name: str | None = None,
    ) -> None:
        self._robot = check_robot(robot, "OpenLoop", full_actuation=False)
        self._period = as_period(period)
        self.hold = as_choice(hold, "hold", HOLD_RULES)
        name = optional_name(name)
        if name is not None:
            self.name = name
        n_a = robot.n_a
        if trajectory is not None:
            size = getattr(trajectory, "size", None)
            if not callable(trajectory) or size != robot.m:
                raise InvalidInputError(
                    f"trajectory must be a reference of the {robot.m} independent coordinates "
                    f"(or None), got {type(trajectory).__name__} of size {size}",
                    name="trajectory",
                    expected=robot.m,
                    received=size,
                )
        self.trajectory = trajectory
        self._function: Callable[[float], Any] | None = None
        # samples at times (one constant sample when not given; unused with a function)
        self._times: np.ndarray = np.zeros(1)
        self._samples: np.ndarray = np.zeros((1, n_a))
        if callable(torques):
            self._function = torques
            if times is not None:
                raise InvalidInputError(
                    "times go with torque samples, not with a function of time",
                    name="times",
                    expected=None,
                    received=times,
                )
            return
        if torques is None:
            torques = np.zeros(n_a)
        try:
            ndim = np.ndim(torques)
        except (TypeError, ValueError):
            ndim = -1
        if ndim == 2:
            samples = np.asarray(torques)
            count = samples.shape[0]
            flat = as_vector(samples.reshape(-1), count * n_a, "torques", magnitude=LARGEST)
            samples = flat.reshape(count, n_a)
            if count == 0 or samples.shape[1:] != (n_a,):
                raise InvalidInputError(
                    f"torque samples must have shape (N, {n_a}), N >= 1, got {np.shape(torques)}",
                    name="torques",
                    expected=(None, n_a),
                    received=np.shape(torques),
                )
            if times is None:
                times = self._period * np.arange(count)
            times = as_vector(times, count, "times", magnitude=LARGEST)
            if count > 1 and not np.all(np.diff(times) > 0):
                raise InvalidInputError(
                    "times must be strictly increasing",
                    name="times",
                    expected="increasing",
                    received=times,
                )
            self._times, self._samples = times, samples
        else:
            if times is not None:
                raise InvalidInputError(
                    "times go with torque samples (N, n_a), not with constant torques",
                    name="times",
                    expected=None,
                    received=times,
                )
            constant = as_vector(torques, n_a, "torques", magnitude=LARGEST)
            self._times, self._samples = np.zeros(1), constant[None, :]

    # ------------------------------------------------------------------ the protocol
    @property
    def robot(self) -> Robot:
        """The robot the torques are for."""
        return self._robot

    @property
    def period(self) -> float:
        """Sampling period [s]."""
        return self._period

    @property
    def internal_state(self) -> np.ndarray:
        """No internal state: an empty vector (settable to an empty vector)."""
        return np.zeros(0)

    @internal_state.setter
    def internal_state(self, x: Any) -> None:
        as_vector(x, 0, "internal_state")

    def reset(self) -> None:
        """Nothing to reset (the torques depend on time only)."""

    def project(self, x: np.ndarray) -> np.ndarray:
        """The identity (no internal state)."""
        return x

    def torques_at(self, t: float) -> np.ndarray:
        """The torques (n_a,) at time t [s] before clipping into the limits.

        Raises:
            InvalidInputError: A function whose value is not (n_a,), finite, at most 1e150.
        """
        t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        if self._function is not None:
            return as_vector(self._function(t), self._robot.n_a, "torques", magnitude=LARGEST)
        times, samples = self._times, self._samples
        if t <= times[0] or samples.shape[0] == 1:
            return samples[0].copy()
        if t >= times[-1]:
            return samples[-1].copy()
        i = int(np.searchsorted(times, t, side="right")) - 1
        if self.hold == "previous":
            return samples[i].copy()
        w = (t - times[i]) / (times[i + 1] - times[i])
        return (1.0 - w) * samples[i] + w * samples[i + 1]

    def step(
        self, t: float, q: np.ndarray, v: np.ndarray, force: np.ndarray | None = None
    ) -> ControlOutput:
        """The torques at t (the measurement is checked, not used).

        Returns:
            The torques within the limits (status ``saturated`` when they were clipped),
            and the reference sample when the controller has a trajectory.
        """
        robot = self._robot
        t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        as_vector(q, robot.nq, "q", magnitude=LARGEST)
        as_vector(v, robot.n, "v", magnitude=LARGEST)
        if force is not None:
            as_vector(force, robot.k, "force", magnitude=LARGEST)
        return self._output(t)

    def _output(self, t: float) -> ControlOutput:
        robot = self._robot
        wanted = self.torques_at(t)
        tau = np.clip(wanted, robot.torque_lower, robot.torque_upper)
        status = DistributionStatus.OK
        if np.any(tau != wanted):
            status = DistributionStatus.SATURATED
        reference = None
        if self.trajectory is not None:
            reference = reference_sample(self.trajectory, t, robot.m)
        return ControlOutput(tau, status=status, reference=reference)

    def evaluate(
        self, t: float, state: State, force: np.ndarray | None, x: np.ndarray
    ) -> ControlEvaluation:
        """The torques at t as an evaluation (no internal state: x_dot is empty)."""
        t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        return ControlEvaluation(self._output(t), np.zeros(0))

    def __repr__(self) -> str:
        if self._function is not None:
            source = "a function of time"
        elif self._samples.shape[0] == 1:
            source = "constant"
        else:
            source = (
                f"{self._samples.shape[0]} samples over [{self._times[0]:g}, "
                f"{self._times[-1]:g}] s, hold {self.hold!r}"
            )
        return (
            f"OpenLoop(robot={self._robot.name!r}, n_a={self._robot.n_a}, {source}, "
            f"period={self._period:g})"
        )
