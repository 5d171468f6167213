"""The outcome of a simulation: time series, metrics, saving to NPZ / CSV + JSON.

Imports: numpy, :mod:`pcontrol.errors` (and the simulator for type hints only).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidInputError

if TYPE_CHECKING:
    from .simulator import Simulator

__all__ = ["RunLog", "SimulationResult"]


@dataclass
class SimulationResult:
    """Time series of one closed-loop run, sampled at the controller's instants.

    Attributes:
        robot: Robot name.
        controller: Controller name.
        distribution: Redistribution method.
        settings: Run settings (steps, plant model, ...).
        t: Times (N,) [s].
        theta, theta_dot: Independent coordinates and velocities (N, m).
        theta_des, theta_dot_des: Their references (N, m).
        q: Configurations (N, nq).
        tau_a: Actuator torques applied from each instant on (N, n_a) [N m].
        u: Reduced generalised forces asked (N, m).
        gamma: Null-space coordinates (N, r).
        multipliers: Closure forces lambda under tau_a (N, k) [N].
        closure_residual: max |H(q)| at each instant (N,).
        status: Redistribution status at each instant (N,).
        motion_residual: max |J_a^T tau_a - u| (N,).
        p_hat: Parameter estimates (N, n_p).
        lyapunov: The paper's V (29) (N,) (NaN when not defined for the controller).
        lyapunov_motion: 1/2 r^T M_bar r + 1/2 p~^T Gamma p~ (N,).
        torque_lower, torque_upper: Actuator limits (n_a,).
        p_true: The plant's parameters (n_p,).
        closure_residual_max: Max closure residual over every plant evaluation.
    """

    robot: str
    controller: str
    distribution: str
    settings: dict
    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_des: np.ndarray
    theta_dot_des: np.ndarray
    q: np.ndarray
    tau_a: np.ndarray
    u: np.ndarray
    gamma: np.ndarray
    multipliers: np.ndarray
    closure_residual: np.ndarray
    status: np.ndarray
    motion_residual: np.ndarray
    p_hat: np.ndarray
    lyapunov: np.ndarray
    lyapunov_motion: np.ndarray
    torque_lower: np.ndarray
    torque_upper: np.ndarray
    p_true: np.ndarray
    closure_residual_max: float
    label: str = field(default="")

    @property
    def error(self) -> np.ndarray:
        """Tracking error theta~ - theta~_d (N, m) [rad]."""
        return self.theta - self.theta_des

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the run.

        ``rms_error_rad``, ``rms_error_last_second_rad``, ``max_abs_error_rad`` per
        independent coordinate; ``peak_abs_torque_Nm`` per actuator; ``limit_violation_Nm``
        (largest excess over a limit, 0 if none); ``closure_residual_max``;
        ``constraint_force_rms_N`` (root mean square of every closure-force component over
        time); ``saturated_steps`` and ``infeasible_steps`` (steps whose redistribution was
        not ``ok``).
        """
        err = self.error
        last = self.t >= self.t[-1] - 1.0 + 1e-12
        excess = np.maximum(self.tau_a - self.torque_upper, self.torque_lower - self.tau_a)
        status = np.asarray(self.status).astype(str)
        return {
            "controller": self.controller,
            "distribution": self.distribution,
            "rms_error_rad": np.sqrt(np.mean(err**2, axis=0)).tolist(),
            "rms_error_last_second_rad": np.sqrt(np.mean(err[last] ** 2, axis=0)).tolist(),
            "max_abs_error_rad": np.abs(err).max(axis=0).tolist(),
            "peak_abs_torque_Nm": np.abs(self.tau_a).max(axis=0).tolist(),
            "limit_violation_Nm": float(max(0.0, excess.max())),
            "closure_residual_max": float(self.closure_residual_max),
            "constraint_force_rms_N": float(np.sqrt(np.mean(self.multipliers**2))),
            "saturated_steps": int(np.sum(status == "saturated")),
            "infeasible_steps": int(np.sum(status == "infeasible")),
            "solver_failed_steps": int(np.sum(status == "solver_failed")),
            "duration_s": float(self.t[-1] - self.t[0]),
        }

    def _columns(self) -> dict[str, np.ndarray]:
        cols: dict[str, np.ndarray] = {"t": self.t}
        for name in (
            "theta",
            "theta_dot",
            "theta_des",
            "theta_dot_des",
            "tau_a",
            "u",
            "gamma",
            "multipliers",
        ):
            values = getattr(self, name)
            for j in range(values.shape[1]):
                cols[f"{name}_{j + 1}"] = values[:, j]
        cols["closure_residual"] = self.closure_residual
        cols["motion_residual"] = self.motion_residual
        cols["lyapunov"] = self.lyapunov
        cols["lyapunov_motion"] = self.lyapunov_motion
        return cols

    def save(self, path: str | Path) -> Path:
        """Save as ``.npz`` (every array) or ``.csv`` (the time series), plus ``.json`` metrics.

        Returns:
            The path written (the metrics go next to it with the suffix ``.json``).
        """
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix == ".npz":
            arrays = {k: v for k, v in self.__dict__.items() if isinstance(v, np.ndarray)}
            arrays["status"] = np.asarray(self.status).astype(str)
            np.savez_compressed(path, **arrays)
        elif path.suffix == ".csv":
            cols = self._columns()
            with path.open("w", newline="") as fh:
                writer = csv.writer(fh)
                writer.writerow([*cols, "status"])
                status = np.asarray(self.status).astype(str)
                for i in range(self.t.size):
                    writer.writerow([f"{cols[c][i]:.17g}" for c in cols] + [status[i]])
        else:
            raise InvalidInputError(
                f"cannot save as {path.suffix!r}; use .npz or .csv",
                name="path",
                expected=(".npz", ".csv"),
                received=path.suffix,
            )
        meta = {"robot": self.robot, "settings": self.settings, "metrics": self.metrics()}
        path.with_suffix(".json").write_text(json.dumps(meta, indent=2))
        return path


class RunLog:
    """Rows of the time series, one per control instant (internal)."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(
        self, t, theta, theta_dot, q, closure_residual, out, multipliers, v_total, v_motion
    ) -> None:
        """Log one control instant (the plant's theta, theta_dot, q, max |H(q)|)."""
        self.rows.append(
            (
                t,
                np.array(theta),
                np.array(theta_dot),
                out.reference.position,
                out.reference.velocity,
                np.array(q),
                out.tau_a,
                out.u,
                out.gamma,
                multipliers,
                float(closure_residual),
                str(getattr(out.status, "_value_", out.status)),  # an enum's value, fast
                out.motion_residual,
                out.p_hat,
                v_total,
                v_motion,
            )
        )

    def result(self, sim: Simulator, settings: dict) -> SimulationResult:
        """The logged rows as a :class:`SimulationResult`."""
        cols = list(zip(*self.rows, strict=True))
        arr = [np.array(c) for c in cols]
        plant, ctrl = sim.plant, sim.controller
        return SimulationResult(
            robot=plant.name,
            controller=ctrl.name,
            distribution=ctrl.distribution,
            settings=settings,
            t=arr[0],
            theta=arr[1],
            theta_dot=arr[2],
            theta_des=arr[3],
            theta_dot_des=arr[4],
            q=arr[5],
            tau_a=arr[6],
            u=arr[7],
            gamma=arr[8].reshape(len(self.rows), -1),
            multipliers=arr[9],
            closure_residual=arr[10],
            status=arr[11],
            motion_residual=arr[12],
            p_hat=arr[13],
            lyapunov=arr[14],
            lyapunov_motion=arr[15],
            torque_lower=plant.torque_lower.copy(),
            torque_upper=plant.torque_upper.copy(),
            p_true=plant.parameters,
            closure_residual_max=max(sim._closure_max, float(arr[10].max())),
        )
