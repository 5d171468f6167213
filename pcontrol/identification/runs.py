r"""Logged runs for identification, and the closed chain's equations written on them.

A run is anything with the attributes ``t`` (N,) [s], ``q`` (N, nq), ``tau_a`` (N, n_a)
and either ``theta_dot`` (N, m) or ``v`` (N, n): a :class:`~pcontrol.SimulationResult`,
or a ``dict`` / :class:`Run` of plain arrays. ``tau_a[k]`` is the torque applied from
``t[k]`` to ``t[k + 1]`` (a zero-order hold, as a sampled controller does).

Two ways to write the closed chain's dynamics linearly in p (``docs/formulation.md``,
section 9):

* ``"energy"`` (default): the power balance of the closed chain. The closures do no work
  (:math:`\lambda^TAv = 0`), so :math:`\dot E = \tau^Tv = \tau_a^T\dot q_a`, and with
  :math:`\tau_a` held over a period,

  .. math::

      \big(e(q_{k+1}, v_{k+1}) - e(q_k, v_k)\big)^Tp = \tau_{a,k}^T(q_{a,k+1} - q_{a,k}),

  :math:`E = e(q, v)^Tp` the kinetic plus potential energy (Pinocchio's energy regressors,
  plus :math:`\tfrac12 v_i^2` per armature). Exact under a zero-order hold: no
  acceleration and no filter are needed.
* ``"dynamic"``: the reduced equations of motion :math:`\bar Y(q, v, \dot{\tilde\theta},
  \ddot{\tilde\theta})p = J_a^T\tau_a` (Lemma 2, ``State.regressor``, i.e. :math:`J^T`
  times the open tree's regressor), with :math:`\ddot{\tilde\theta}` the Savitzky-Golay
  derivative of :math:`\dot{\tilde\theta}` and both sides smoothed by the same
  Savitzky-Golay filter (window ``window`` samples, cubic), a linear filter that keeps the
  equation since p is constant. Under a zero-order hold the acceleration jumps at every
  sample, which the filter averages: this form carries a bias that the energy form has not.

Imports: numpy, scipy, pinocchio, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
import scipy.signal

from ..errors import InvalidInputError
from ..model import Robot
from ..validation import as_flag, as_instance, as_integer, as_real_array

__all__ = ["METHODS", "Run", "as_run", "dynamic_rows", "energy_rows"]

METHODS = ("energy", "dynamic")


@dataclass(frozen=True)
class Run:
    """One logged run, checked.

    Attributes:
        t: Sample times (N,) [s], strictly increasing.
        q: Configurations (N, nq) (re-assembled from their independent coordinates).
        theta_dot: Independent velocities (N, m).
        tau_a: Actuator torques (N, n_a), each held until the next sample.
    """

    t: np.ndarray
    q: np.ndarray
    theta_dot: np.ndarray
    tau_a: np.ndarray


def _get(run: Any, name: str) -> Any:
    if isinstance(run, Mapping):
        return run.get(name)
    return getattr(run, name, None)


def as_run(run: Any, robot: Robot) -> Run:
    """A run from a SimulationResult-like object or a mapping of arrays (checked).

    Raises:
        InvalidInputError: Not a robot, not a run (none of its arrays), a missing array,
            arrays that are not finite real numbers, wrong shapes, fewer than 3 samples or
            times not strictly increasing.
    """
    robot = as_instance(robot, Robot, "robot", "a pcontrol.Robot")
    if not isinstance(run, Mapping) and all(
        getattr(run, name, None) is None for name in ("t", "q", "tau_a")
    ):
        raise InvalidInputError(
            "run must be a SimulationResult, a mapping or an object with t, q, tau_a and "
            f"theta_dot or v, got {type(run).__name__}",
            name="run",
            expected="a run (t, q, tau_a, theta_dot or v)",
            received=type(run).__name__,
        )
    arrays = {}
    for name in ("t", "q", "tau_a"):
        value = _get(run, name)
        if value is None:
            raise InvalidInputError(
                f"a run needs '{name}' (t, q, tau_a and theta_dot or v), got {type(run).__name__}",
                name=name,
                expected=("t", "q", "tau_a", "theta_dot or v"),
                received=type(run).__name__,
            )
        arrays[name] = as_real_array(value, name, (1, 2))
    t, q, tau = arrays["t"], arrays["q"], arrays["tau_a"]
    n_s = t.size
    theta_dot = _get(run, "theta_dot")
    if theta_dot is None:
        v = _get(run, "v")
        if v is None:
            raise InvalidInputError(
                "a run needs 'theta_dot' (N, m) or 'v' (N, n)",
                name="theta_dot",
                expected=("theta_dot", "v"),
                received=None,
            )
        v = as_real_array(v, "v", (1, 2))
        if v.shape != (n_s, robot.n):
            raise InvalidInputError(
                f"v must have shape ({n_s}, {robot.n}), got {v.shape}",
                name="v",
                expected=(n_s, robot.n),
                received=v.shape,
            )
        theta_dot = v[:, robot.idx_i]
    theta_dot = as_real_array(theta_dot, "theta_dot", (1, 2))
    expected = {
        "t": (n_s,),
        "q": (n_s, robot.nq),
        "theta_dot": (n_s, robot.m),
        "tau_a": (n_s, robot.n_a),
    }
    values = {"t": t, "q": q, "theta_dot": theta_dot, "tau_a": tau}
    for name, shape in expected.items():
        if values[name].shape != shape:
            raise InvalidInputError(
                f"{name} must have shape {shape}, got {values[name].shape}",
                name=name,
                expected=shape,
                received=values[name].shape,
            )
        if not np.all(np.isfinite(values[name])):
            raise InvalidInputError(
                f"{name} contains NaN or inf", name=name, expected="finite", received=name
            )
    if n_s < 3 or np.any(np.diff(t) <= 0):
        raise InvalidInputError(
            "a run needs at least 3 samples at strictly increasing times",
            name="t",
            expected="strictly increasing, N >= 3",
            received=n_s,
        )
    return Run(t, q, theta_dot, tau)


def _robot_and_run(robot: Any, run: Any) -> tuple[Robot, Run]:
    """A robot and a checked :class:`Run` (:func:`as_run`'s result) (internal)."""
    robot = as_instance(robot, Robot, "robot", "a pcontrol.Robot")
    run = as_instance(run, Run, "run", "a pcontrol.identification.Run (from as_run)")
    return robot, run


def _states(robot: Robot, run: Run) -> list:
    """The closed chain's states at the samples (q re-assembled at its independent part)."""
    return [
        robot.reduced_state(q[robot.qidx_i], theta_dot, guess=q)
        for q, theta_dot in zip(run.q, run.theta_dot, strict=True)
    ]


def energy_rows(
    robot: Robot, run: Run, hold: bool = True, interval: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    r"""The power balance over windows of ``interval`` periods: (H (N - w, n_p), y (N - w,)).

    Row k: :math:`(e_{k+w} - e_k)^Tp = \sum_{j=k}^{k+w-1}\tau_{a,j}^T(q_{a,j+1} - q_{a,j})`
    [J], exact with ``hold`` (a zero-order hold); otherwise each term is the trapezoid
    :math:`\tfrac12(\tau_{a,j} + \tau_{a,j+1})^T(q_{a,j+1} - q_{a,j})` (torques continuous
    in time). Position noise enters the work of one window about as much as that of one
    period while the signal grows with w: longer windows average it out.

    Raises:
        InvalidInputError: Not a robot or a checked :class:`Run` (:func:`as_run`), hold
            not a flag, interval not an integer in 1 .. N - 1.
    """
    robot, run = _robot_and_run(robot, run)
    hold = as_flag(hold, "hold")
    interval = as_integer(interval, "interval", minimum=1)
    if not 1 <= interval < run.t.size:
        raise InvalidInputError(
            f"the energy window must be 1 to {run.t.size - 1} periods, got {interval}",
            name="interval",
            expected=f"1 <= interval < {run.t.size}",
            received=interval,
        )
    model = robot.model
    data = model.createData()
    e, q = [], []
    for state in _states(robot, run):
        kinetic = pin.computeKineticEnergyRegressor(model, data, state.q, state.v)
        potential = pin.computePotentialEnergyRegressor(model, data, state.q)
        e.append(np.concatenate([kinetic + potential, 0.5 * state.v**2]))
        q.append(state.q)
    q_a = np.asarray(q)[:, robot.qidx_a]
    tau = run.tau_a[:-1] if hold else 0.5 * (run.tau_a[:-1] + run.tau_a[1:])
    work = np.concatenate([[0.0], np.cumsum(np.einsum("ki,ki->k", tau, np.diff(q_a, axis=0)))])
    energies = np.asarray(e)
    return energies[interval:] - energies[:-interval], work[interval:] - work[:-interval]


def dynamic_rows(
    robot: Robot, run: Run, window: int = 11, hold: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    r"""The reduced equations of motion at each sample, filtered: (H (N m, n_p), y (N m,)).

    :math:`\ddot{\tilde\theta}` is the Savitzky-Golay derivative (cubic, ``window``
    samples) of :math:`\dot{\tilde\theta}`; the rows :math:`\bar Y_k` and
    :math:`u_k = J_{a,k}^T\bar\tau_{a,k}` are smoothed by the same filter. With ``hold``
    (a zero-order hold) :math:`\bar\tau_{a,k} = \tfrac12(\tau_{a,k-1} + \tau_{a,k})`, the
    torques either side of :math:`t_k` that a centred derivative sees; otherwise
    :math:`\tau_{a,k}` (torques continuous in time).

    Raises:
        InvalidInputError: Not a robot or a checked :class:`Run` (:func:`as_run`), hold
            not a flag, window not an odd integer in 5 .. N, samples not uniform.
    """
    robot, run = _robot_and_run(robot, run)
    window = as_integer(window, "window", minimum=1)
    hold = as_flag(hold, "hold")
    if window % 2 == 0 or window < 5 or window > run.t.size:
        raise InvalidInputError(
            f"the filter window must be odd, >= 5 and at most the run's {run.t.size} samples, "
            f"got {window}",
            name="window",
            expected="odd, 5 <= window <= N",
            received=window,
        )
    dt = np.diff(run.t)
    if np.ptp(dt) > 1e-9 * dt.mean():
        raise InvalidInputError(
            "the dynamic form's filter needs uniformly sampled runs",
            name="t",
            expected="uniform sampling",
            received=(dt.min(), dt.max()),
        )
    accel = scipy.signal.savgol_filter(run.theta_dot, window, 3, deriv=1, delta=dt.mean(), axis=0)
    # a centred derivative at t_k sees the torques held before and after t_k
    held = run.tau_a.copy()
    if hold:
        held[1:] = 0.5 * (run.tau_a[1:] + run.tau_a[:-1])
    rows, forces = [], []
    for state, a, tau in zip(_states(robot, run), accel, held, strict=True):
        rows.append(state.regressor(state.theta_dot, a))
        forces.append(state.J_a.T @ tau)
    rows = scipy.signal.savgol_filter(np.asarray(rows), window, 3, axis=0)
    forces = scipy.signal.savgol_filter(np.asarray(forces), window, 3, axis=0)
    return rows.reshape(-1, rows.shape[-1]), forces.reshape(-1)
