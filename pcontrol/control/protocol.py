"""What a controller is to the simulator: the Controller and ContinuousController protocols.

:class:`pcontrol.Simulator` drives any object with these members; pcontrol's own
controllers (:class:`~pcontrol.AdaptiveHybridController`,
:class:`~pcontrol.ComputedTorqueController`, :class:`~pcontrol.OpenLoop`) implement both
protocols, and ``examples/own_controller.py`` writes one of its own in about 30 lines.

Sampled control (the default: zero-order hold at the controller's period) needs
:class:`Controller`:

* ``robot``: the :class:`~pcontrol.Robot` it works on (the plant's kinematics);
* ``period``: its sampling period [s], a whole multiple of the simulator's plant step;
* ``reset()``: back to the initial state, called at the start of every run;
* ``step(t, q, v, force)``: the torques for the measurement at time t [s] (q (nq,), v
  (n,), the closure forces (k,) [N] or None), as a :class:`~pcontrol.ControlOutput`
  (only ``tau_a`` is required; finite, within the robot's limits).

Continuous control (``Simulator(continuous=True)``: the law at every Runge-Kutta stage,
its internal state integrated with the plant) needs :class:`ContinuousController` too:

* ``internal_state``: its internal state x (a float vector, readable and settable);
* ``evaluate(t, state, force, x)``: the law at a :class:`~pcontrol.State` for a given x,
  without side effects, as a :class:`~pcontrol.ControlEvaluation` (the output and
  x_dot);
* ``project(x)``: x projected onto its admissible set after each step (the identity if
  none).

Optional members the simulator uses when present: ``name`` (a str, in results; default
the class name), ``distribution`` (a str, in results) and ``trajectory`` (the reference of
the independent coordinates, a :class:`~pcontrol.Trajectory`: the run starts on it and
checks it stays inside the workspace; without one, ``Simulator.run`` needs ``theta0``).

Imports: numpy, :mod:`pcontrol.model`, :mod:`pcontrol.control.output`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from ..model import Robot, State
from .output import ControlEvaluation, ControlOutput

__all__ = ["ContinuousController", "Controller"]


@runtime_checkable
class Controller(Protocol):
    """What the simulator needs of a sampled controller (see the module docstring)."""

    @property
    def robot(self) -> Robot:
        """The robot the controller works on."""
        ...

    @property
    def period(self) -> float:
        """The sampling period [s]."""
        ...

    def reset(self) -> None:
        """Back to the initial state (called at the start of every run)."""
        ...

    def step(
        self, t: float, q: np.ndarray, v: np.ndarray, force: np.ndarray | None = None
    ) -> ControlOutput:
        """The torques for a measurement: time [s], q (nq,), v (n,), forces (k,) or None."""
        ...


@runtime_checkable
class ContinuousController(Controller, Protocol):
    """What continuous-time control needs of a controller, beyond :class:`Controller`."""

    @property
    def internal_state(self) -> np.ndarray:
        """The internal state x (a copy); settable."""
        ...

    def evaluate(
        self, t: float, state: State, force: np.ndarray | None, x: np.ndarray
    ) -> ControlEvaluation:
        """The law at a state for internal state x, without side effects (output, x_dot)."""
        ...

    def project(self, x: np.ndarray) -> np.ndarray:
        """x projected onto its admissible set (in place or a new array)."""
        ...
