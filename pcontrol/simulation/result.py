"""The outcome of a simulation: time series, metrics, saving to NPZ / CSV + JSON and back.

A run that stopped early (:class:`~pcontrol.simulation.termination.Termination`) keeps the
samples up to that point; its termination is in the result, in
:meth:`SimulationResult.metrics` and in the saved JSON, with the provenance of the code
that produced it (:func:`pcontrol.provenance.provenance`).

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`, :mod:`pcontrol.provenance`,
:mod:`pcontrol.simulation.termination` (and the simulator for type hints only).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import os
import tempfile
from dataclasses import MISSING, asdict, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InvalidInputError, OutputError
from ..provenance import provenance as current_provenance
from ..validation import as_flag
from .termination import Termination

if TYPE_CHECKING:
    from ..model import Robot
    from .simulator import Simulator

__all__ = ["RunLog", "SimulationResult", "sidecar_path"]


@dataclass(repr=False)
class SimulationResult:
    """Time series of one closed-loop run, sampled at the controller's instants.

    A run that stopped early holds the N instants logged before it stopped (N may be 0);
    ``termination`` says why. Where the controller gives no value (a controller of one's
    own may give only the torques) the series are NaN: ``theta_des`` without a
    reference, ``u`` and ``gamma`` when not given; ``p_hat`` then has no column.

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
        label: A free label.
        termination: How the run ended (:class:`~pcontrol.simulation.termination.
            Termination`: ``completed``, ``left_workspace``, ``controller_error``, ...).
        provenance: What produced the run (versions, commit, command, machine), recorded
            by :meth:`save` (:func:`pcontrol.provenance.provenance`); None until then.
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
    termination: Termination = field(default_factory=Termination)
    provenance: dict | None = None

    def __post_init__(self) -> None:
        self.termination = Termination.from_dict(self.termination)

    def __repr__(self) -> str:
        n = int(self.t.shape[0])
        span = f"{n} samples" + (f" over {float(self.t[-1] - self.t[0]):.4g} s" if n else "")
        parts = [repr(self.robot), repr(self.controller), repr(self.distribution), span]
        parts.append(f"termination={self.termination.reason!r}")
        if not self.termination.completed and self.termination.time is not None:
            parts[-1] += f" at {self.termination.time:.4g} s"
        if n and np.all(np.isfinite(self.theta_des)):
            rms = np.sqrt(np.mean(self.error**2, axis=0))
            parts.append("rms error [" + ", ".join(f"{x:.3g}" for x in rms) + "]")
        return f"SimulationResult({', '.join(parts)})"

    @property
    def error(self) -> np.ndarray:
        """Tracking error theta~ - theta~_d (N, m) [rad] (NaN without a reference)."""
        return self.theta - self.theta_des

    def metrics(self) -> dict[str, Any]:
        """Summary numbers of the run.

        ``rms_error_rad``, ``rms_error_last_second_rad``, ``max_abs_error_rad`` per
        independent coordinate (None without a reference or without samples);
        ``peak_abs_torque_Nm`` per actuator; ``limit_violation_Nm`` (largest excess over a
        limit, 0 if none); ``closure_residual_max``; ``constraint_force_rms_N`` (root mean
        square of every closure-force component over time); ``saturated_steps`` and
        ``infeasible_steps`` (steps whose redistribution was not ``ok``); ``duration_s``
        (simulated); ``samples``; ``termination`` (``reason``, ``message``, ``time_s``,
        ``error``).
        """
        n = int(self.t.shape[0])
        err = self.error
        tracked = n > 0 and bool(np.all(np.isfinite(err)))
        status = np.asarray(self.status).astype(str)

        def per_column(values: np.ndarray) -> list[float] | None:
            return values.tolist() if tracked else None

        if tracked:
            last = self.t >= self.t[-1] - 1.0 + 1e-12
            rms = np.sqrt(np.mean(err**2, axis=0))
            rms_last = np.sqrt(np.mean(err[last] ** 2, axis=0))
            peak_error = np.abs(err).max(axis=0)
        else:
            rms = rms_last = peak_error = np.zeros(0)
        if n:
            excess = np.maximum(self.tau_a - self.torque_upper, self.torque_lower - self.tau_a)
            violation = float(max(0.0, excess.max(initial=0.0)))
            peak = np.abs(self.tau_a).max(axis=0).tolist() if self.tau_a.shape[1] else []
            force_rms = (
                float(np.sqrt(np.mean(self.multipliers**2))) if self.multipliers.size else 0.0
            )
        else:
            violation, peak, force_rms = 0.0, [0.0] * self.tau_a.shape[1], 0.0
        return {
            "controller": self.controller,
            "distribution": self.distribution,
            "rms_error_rad": per_column(rms),
            "rms_error_last_second_rad": per_column(rms_last),
            "max_abs_error_rad": per_column(peak_error),
            "peak_abs_torque_Nm": peak,
            "limit_violation_Nm": violation,
            "closure_residual_max": float(self.closure_residual_max),
            "constraint_force_rms_N": force_rms,
            "saturated_steps": int(np.sum(status == "saturated")),
            "infeasible_steps": int(np.sum(status == "infeasible")),
            "solver_failed_steps": int(np.sum(status == "solver_failed")),
            "duration_s": float(self.t[-1] - self.t[0]) if n else 0.0,
            "samples": n,
            "termination": self.termination.as_dict(),
        }

    def _series(self) -> dict[str, np.ndarray]:
        """The time series (arrays with one row per instant), in field order (internal)."""
        n = self.t.shape[0]
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _CONSTANTS or not isinstance(value, np.ndarray):
                continue
            if value.ndim >= 1 and value.shape[0] == n:
                out[f.name] = value
        return out

    def save(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Save the run: ``.npz`` (every array) or ``.csv`` (every time series), plus metadata.

        The metadata (names, settings, the other fields, the shapes of the CSV columns, and
        ``metrics()``) go to a JSON sidecar named after the whole file name: ``run.npz`` ->
        ``run.npz.json``, ``data.csv`` -> ``data.csv.json``, so that it never clashes with
        another file of the folder (e.g. a ``data.json`` of the user's). :meth:`load` reads
        both back. Each file is written to a temporary file next to it and moved into place:
        a failure leaves no half-written file.

        Args:
            path: The data file, ending in ``.npz`` or ``.csv`` (folders are created).
            overwrite: Replace the data file and its sidecar if they exist; without it an
                existing one is an error (``save`` never overwrites a file it was not asked
                to).

        Returns:
            The path of the data file.

        Raises:
            InvalidInputError: Another suffix.
            OutputError: A file exists (without ``overwrite``), or the place cannot be
                written (with the operating system's reason).
        """
        path = _as_path(path)
        overwrite = as_flag(overwrite, "overwrite")
        if path.suffix not in (".npz", ".csv"):
            raise InvalidInputError(
                f"cannot save as {path.suffix!r}; use .npz or .csv",
                name="path",
                expected=(".npz", ".csv"),
                received=path.suffix,
            )
        sidecar = sidecar_path(path)
        for target in (path, sidecar):
            if target.is_dir():
                raise OutputError(
                    f"cannot save the run to {target}: it is a folder",
                    path=str(target),
                    reason="is a folder",
                )
            if target.exists() and not overwrite:
                raise OutputError(
                    f"cannot save the run to {path}: {target} exists (pass overwrite=True to "
                    "replace it)",
                    path=str(target),
                    reason="exists",
                )
        record = self.provenance if self.provenance is not None else current_provenance()
        meta: dict[str, Any] = {
            "format": _FORMAT,
            "version": 1,
            "data": path.name,
            "robot": self.robot,
            "settings": self.settings,
            "fields": {},
            "metrics": self.metrics(),
            "termination": self.termination.as_dict(),
            "provenance": record,
        }
        arrays: dict[str, np.ndarray] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                arrays[f.name] = value.astype(str) if value.dtype == object else value
            elif f.name == "termination":
                meta["fields"][f.name] = self.termination.as_dict()
            elif f.name == "provenance":
                meta["fields"][f.name] = record
            else:
                meta["fields"][f.name] = value
        if path.suffix == ".csv":
            series = self._series()
            meta["columns"] = {name: list(v.shape[1:]) for name, v in series.items()}
            meta["constants"] = {k: v.tolist() for k, v in arrays.items() if k not in series}
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            _write_atomically(path, lambda fh: self._write_data(fh, path.suffix, arrays))
            text = json.dumps(meta, indent=2, default=_jsonable)
            _write_atomically(sidecar, lambda fh: fh.write(text.encode()))
        except OSError as exc:
            raise OutputError(
                f"cannot save the run to {path}: {exc.strerror or exc}",
                path=str(path),
                reason=exc.strerror or str(exc),
            ) from None
        return path

    def _write_data(self, fh, suffix: str, arrays: dict[str, np.ndarray]) -> None:
        if suffix == ".npz":
            np.savez_compressed(fh, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
            return
        series = self._series()
        header, columns = [], []
        for name, values in series.items():
            if name == "status":
                continue
            width = int(np.prod(values.shape[1:]))
            flat = values.reshape(values.shape[0], width) if values.ndim > 1 else values[:, None]
            names = (
                [name] if values.ndim == 1 else [f"{name}_{j + 1}" for j in range(flat.shape[1])]
            )
            header += names
            columns.append(flat.astype(float))
        table = np.hstack(columns) if columns else np.zeros((self.t.size, 0))
        status = np.asarray(self.status).astype(str)
        text = io.StringIO()
        writer = csv.writer(text)
        writer.writerow([*header, "status"])
        for i in range(self.t.size):
            writer.writerow([f"{x:.17g}" for x in table[i]] + [status[i]])
        fh.write(text.getvalue().encode())

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read back a run written by :meth:`save` (``.npz`` or ``.csv`` and its sidecar).

        Fields that are not arrays come back as their JSON form (a tuple as a list); the
        termination as a :class:`~pcontrol.simulation.termination.Termination`, the
        provenance as the dict ``save`` recorded.

        Raises:
            OutputError: A missing, unreadable or foreign file (not written by ``save``).
        """
        path = _as_path(path)
        sidecar = sidecar_path(path)

        def fail(reason: str) -> OutputError:
            return OutputError(
                f"cannot load a run from {path}: {reason}",
                path=str(path),
                reason=reason,
                name="path",
            )

        try:
            meta = json.loads(sidecar.read_text())
        except FileNotFoundError:
            raise fail(f"its metadata {sidecar.name} is missing") from None
        except (OSError, ValueError) as exc:
            raise fail(f"its metadata {sidecar.name} cannot be read ({exc})") from None
        if not isinstance(meta, dict) or meta.get("format") != _FORMAT:
            raise fail(f"{sidecar.name} was not written by SimulationResult.save")
        try:
            if path.suffix == ".npz":
                with np.load(path, allow_pickle=False) as data:
                    arrays = {k: data[k] for k in data.files}
            elif path.suffix == ".csv":
                arrays = cls._read_csv(path, meta)
            else:
                raise fail("the data file must end in .npz or .csv")
        except OutputError:
            raise
        except (OSError, ValueError, KeyError) as exc:
            raise fail(f"the data cannot be read ({exc})") from None
        kwargs: dict[str, Any] = {}
        for f in fields(cls):
            if f.name == "provenance":
                kwargs[f.name] = meta["fields"].get("provenance", meta.get("provenance"))
            elif f.name in arrays:
                kwargs[f.name] = arrays[f.name]
            elif f.name in meta["fields"]:
                kwargs[f.name] = meta["fields"][f.name]
            elif f.default is MISSING and f.default_factory is MISSING:
                raise fail(f"the field {f.name!r} is missing")
        return cls(**kwargs)

    @staticmethod
    def _read_csv(path: Path, meta: dict) -> dict[str, np.ndarray]:
        with path.open(newline="") as fh:
            rows = list(csv.reader(fh))
        header, body = rows[0], rows[1:]
        index = {name: i for i, name in enumerate(header)}
        arrays: dict[str, np.ndarray] = {}
        for name, shape in meta["columns"].items():
            if name == "status":
                arrays[name] = np.array([row[index["status"]] for row in body])
                continue
            names = [name] if not shape else [f"{name}_{j + 1}" for j in range(int(np.prod(shape)))]
            values = np.array([[float(row[index[c]]) for c in names] for row in body])
            values = values.reshape(len(body), *shape) if shape else values.reshape(len(body))
            arrays[name] = values
        for name, value in meta["constants"].items():
            arrays[name] = np.asarray(value, dtype=float)
        return arrays


_FORMAT = "pcontrol.SimulationResult"
_CONSTANTS = ("torque_lower", "torque_upper", "p_true")  # arrays that are not time series


def _as_path(path: Any) -> Path:
    """A file name (str or path-like, not empty), or an InvalidInputError naming ``path``."""
    if not isinstance(path, (str, os.PathLike)) or not str(path):
        raise InvalidInputError(
            f"path must be a file name (a str or a path), got {type(path).__name__} {path!r:.60}",
            name="path",
            expected="a str or os.PathLike ending in .npz or .csv",
            received=repr(path)[:60],
        )
    return Path(path)


def sidecar_path(path: str | Path) -> Path:
    """The JSON sidecar of a saved run: the data file's whole name + ``.json``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def _jsonable(value: Any) -> Any:
    """JSON form of numpy values, dataclasses and named tuples (internal)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if is_dataclass(value) and not isinstance(value, type):
        return asdict(value)
    if hasattr(value, "_asdict"):
        return value._asdict()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def _write_atomically(path: Path, write) -> None:
    """Write a file through a temporary file in its folder, moved into place (internal)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


class RunLog:
    """Rows of the time series, one per control instant (internal).

    Args:
        plant: The plant (the widths of the series when no row is logged, and of the
            values a controller does not give).
        parameters: The controller's parameter estimate, if it has one (its size).
    """

    def __init__(self, plant: Robot, parameters: Any = None) -> None:
        self.rows: list[tuple] = []
        m, r = plant.m, max(plant.r, 0)
        self.widths = {
            "m": m,
            "nq": plant.nq,
            "n_a": plant.n_a,
            "r": r,
            "k": plant.k,
            "n_p": 0 if parameters is None else int(np.size(parameters)),
        }
        self._nan_m = np.full(m, np.nan)
        self._nan_r = np.full(r, np.nan)
        self._no_p = np.zeros(self.widths["n_p"])

    def add(
        self, t, theta, theta_dot, q, closure_residual, out, multipliers, v_total, v_motion
    ) -> None:
        """Log one control instant (the plant's theta, theta_dot, q, max |H(q)|)."""
        ref = out.reference
        self.rows.append(
            (
                t,
                np.array(theta),
                np.array(theta_dot),
                self._nan_m if ref is None else ref.position,
                self._nan_m if ref is None else ref.velocity,
                np.array(q),
                out.tau_a,
                self._nan_m if out.u is None else out.u,
                self._nan_r if out.gamma is None else out.gamma,
                multipliers,
                float(closure_residual),
                str(getattr(out.status, "_value_", out.status)),  # an enum's value, fast
                float(out.motion_residual),
                self._no_p if out.p_hat is None else out.p_hat,
                v_total,
                v_motion,
            )
        )

    def _columns(self) -> list[np.ndarray]:
        """The rows as arrays (empty arrays of the right widths when there is none)."""
        if self.rows:
            n = len(self.rows)
            cols = [np.array(c) for c in zip(*self.rows, strict=True)]
            cols[8] = cols[8].reshape(n, -1) if cols[8].size else np.zeros((n, self.widths["r"]))
            cols[13] = (
                cols[13].reshape(n, -1) if cols[13].size else np.zeros((n, self.widths["n_p"]))
            )
            cols[6] = cols[6].reshape(n, -1)
            return cols
        w = self.widths
        shapes = [
            (0,),
            (0, w["m"]),
            (0, w["m"]),
            (0, w["m"]),
            (0, w["m"]),
            (0, w["nq"]),
            (0, w["n_a"]),
            (0, w["m"]),
            (0, w["r"]),
            (0, w["k"]),
            (0,),
            None,
            (0,),
            (0, w["n_p"]),
            (0,),
            (0,),
        ]
        return [np.array([], dtype=str) if s is None else np.zeros(s) for s in shapes]

    def result(self, sim: Simulator, settings: dict, termination: Termination) -> SimulationResult:
        """The logged rows as a :class:`SimulationResult`."""
        arr = self._columns()
        plant, ctrl = sim.plant, sim.controller
        residual_max = float(arr[10].max()) if arr[10].size else 0.0
        return SimulationResult(
            robot=plant.name,
            controller=str(getattr(ctrl, "name", type(ctrl).__name__)),
            distribution=str(getattr(ctrl, "distribution", "none")),
            settings=settings,
            t=arr[0],
            theta=arr[1],
            theta_dot=arr[2],
            theta_des=arr[3],
            theta_dot_des=arr[4],
            q=arr[5],
            tau_a=arr[6],
            u=arr[7],
            gamma=arr[8],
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
            closure_residual_max=max(sim._closure_max, residual_max),
            termination=termination,
        )
