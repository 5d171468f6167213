"""The paper's section 5 scenario: every controller on a robot, figures and metrics.

``pcontrol reproduce --out DIR`` runs, on the true plant, with the controller sampled every
10 ms and a model with 10 % error in every link's mass and inertia:

* ``adaptive_hybrid`` with each redistribution (``min_norm``, ``qp``, ``exact_bounded``);
* ``non_adaptive``: the same law with adaptation off (augmented PD);
* ``computed_torque_wrong_model``: computed torque with the wrong model;
* ``computed_torque_exact_model``: computed torque with the true model (the reference);

then writes the figures, ``metrics.json`` and each run's time series (``runs/*.npz``), and
prints the metrics as a table. A run that stops early (it left the workspace, its
controller failed) is kept with the samples it has: its termination is in the table's last
column and in ``metrics.json`` (``runs[i]["termination"]``), and the other runs go on.
The robot is the paper's by default; any bundled robot or description file (``--robot``)
follows its own reference trajectory (:meth:`pcontrol.Robot.reference_trajectory`: for
the seed robot, the paper's), with the redistributions valid for its redundancy r
(``exact_bounded`` only where r <= 1). The results are written into a temporary folder
next to ``DIR`` and moved into place (:mod:`pcontrol.apps.output`).
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..control import AdaptiveHybridController, ComputedTorqueController, ForceLaw
from ..errors import AssemblyModeWarning, InvalidInputError
from ..model import perturb_parameters
from ..provenance import provenance
from ..robots import load_robot
from ..simulation import SimulationResult, Simulator
from .output import results_folder

__all__ = [
    "CONTROLLER_ROLES",
    "DISTRIBUTIONS",
    "FORCE_TRACKING",
    "PaperScenario",
    "force_tracking_law",
    "format_table",
    "reproduce",
    "run_scenario",
]

CONTROLLER_ROLES = (
    "adaptive_hybrid",
    "non_adaptive",
    "computed_torque_wrong_model",
    "computed_torque_exact_model",
)
FORCE_TRACKING = "force_tracking"
"""The extra run of robots with redundancy r >= 1: the adaptive law tracking a non-zero
desired closure force (the third panel of the Fig. 4 analogue)."""
DISTRIBUTIONS = ("min_norm", "qp", "exact_bounded")
"""The redistributions of the scenario (``exact_bounded`` needs r <= 1)."""


@dataclass(frozen=True)
class PaperScenario:
    """Settings of the paper's scenario (section 5), with pcontrol's gains.

    Attributes:
        duration: Length of each run [s].
        dt_control: Controller sampling period [s] (the paper's 10 ms).
        plant_step: Plant integration step [s] (RK4).
        parameter_error: Relative error of the controllers' model (0.1: 10 %).
        seed: ``None``: every mass and inertia +error; an integer: independent random
            factors in [1 - error, 1 + error] per body.
        distributions: Redistributions run with the adaptive law; the baselines use the
            first one. ``None``: all of :data:`DISTRIBUTIONS` valid for the robot
            (``exact_bounded`` only where r <= 1).
        qp_solver: qpsolvers solver of the ``qp`` redistribution.
        variant: Robot variant (``"vertical"``: gravity in the plane).
        torque_limit: Symmetric actuator limit [N m] overriding the robot's.
        robot: Bundled robot name or path.
        gains: Controller gains (see :class:`AdaptiveHybridController`).
    """

    duration: float = 10.0
    dt_control: float = 0.01
    plant_step: float = 0.001
    parameter_error: float = 0.1
    seed: int | None = None
    distributions: tuple[str, ...] | None = None
    qp_solver: str = "osqp"
    variant: str | None = None
    torque_limit: float | None = None
    robot: str = "redundant_2dof"
    gains: dict[str, Any] = field(
        default_factory=lambda: {
            "Lambda1": 20.0,
            "K_d": "auto",  # DEFAULT_DAMPING_RATE x M_bar(home) of the controller's model
            "adaptation": None,  # DEFAULT_ADAPTATION x parameter_scales**2
            "K_p": 400.0,
            "K_v": 40.0,
        }
    )

    def runs(self, redundancy: int = 1) -> list[tuple[str, str]]:
        """(controller role, distribution) of every run, in order.

        Args:
            redundancy: The robot's r; with r >= 1 the force-tracking run
                (:data:`FORCE_TRACKING`) comes last.
        """
        distributions = self.distributions or DISTRIBUTIONS
        runs = [("adaptive_hybrid", d) for d in distributions]
        runs += [(role, distributions[0]) for role in CONTROLLER_ROLES[1:]]
        if redundancy >= 1:
            runs.append((FORCE_TRACKING, distributions[0]))
        return runs

    def for_robot(self, robot) -> PaperScenario:
        """The scenario with its redistributions resolved for a robot's redundancy r.

        Raises:
            InvalidInputError: ``exact_bounded`` asked for a robot with r > 1, or an
                unknown redistribution.
        """
        if self.distributions is None:
            chosen = tuple(d for d in DISTRIBUTIONS if d != "exact_bounded" or robot.r <= 1)
            return replace(self, distributions=chosen)
        unknown = [d for d in self.distributions if d not in DISTRIBUTIONS]
        if unknown or not self.distributions:
            raise InvalidInputError(
                f"unknown redistribution {unknown[0] if unknown else None!r}; valid: "
                f"{', '.join(DISTRIBUTIONS)}",
                name="distributions",
                expected=DISTRIBUTIONS,
                received=self.distributions,
            )
        if "exact_bounded" in self.distributions and robot.r > 1:
            raise InvalidInputError(
                f"exact_bounded handles r <= 1, and {robot.name} has r = {robot.r}; use "
                "min_norm or qp",
                name="distributions",
                expected="min_norm or qp",
                received=self.distributions,
            )
        return self


def _robot(scenario: PaperScenario):
    return load_robot(scenario.robot, variant=scenario.variant, torque_limits=scenario.torque_limit)


def force_tracking_law(robot) -> ForceLaw:
    """The force-tracking run's law: a desired closure force, tracked.

    0.8 (1 + 0.5 sin 2t) N along the first commandable closure-force direction at home,
    weight 100 [m^2] (the force error then dominates the torque norm;
    ``docs/formulation.md``, section 6).
    """
    basis = robot.state(robot.home).commandable_forces[:, 0].copy()
    return ForceLaw(desired=lambda t: 0.8 * basis * (1.0 + 0.5 * np.sin(2.0 * t)), weight=100.0)


def _controller(scenario: PaperScenario, role: str, distribution: str, robot):
    gains = scenario.gains
    wrong = perturb_parameters(
        robot.model, relative_error=scenario.parameter_error, seed=scenario.seed
    )
    options: dict[str, Any] = {
        "period": scenario.dt_control,
        "distribution": distribution,
        "force_law": force_tracking_law(robot) if role == FORCE_TRACKING else ForceLaw(),
        "name": role,
    }
    if distribution == "qp":
        options["distribution_options"] = {"solver": scenario.qp_solver}
    traj = robot.reference_trajectory()  # the seed robot's is the paper's (section 5)
    if role in ("adaptive_hybrid", "non_adaptive", FORCE_TRACKING):
        return AdaptiveHybridController(
            robot,
            traj,
            wrong,
            Lambda1=gains["Lambda1"],
            K_d=gains["K_d"],
            adaptation=0.0 if role == "non_adaptive" else gains["adaptation"],
            **options,
        )
    params = robot.parameters if role == "computed_torque_exact_model" else wrong
    return ComputedTorqueController(
        robot, traj, params, K_p=gains["K_p"], K_v=gains["K_v"], **options
    )


def _run_one(args: tuple[PaperScenario, str, str, bool]) -> SimulationResult:
    scenario, role, distribution, progress = args
    with warnings.catch_warnings():  # the main process has said it once
        warnings.simplefilter("ignore", AssemblyModeWarning)
        robot = _robot(scenario)
    controller = _controller(scenario, role, distribution, robot)
    sim = Simulator(robot, controller, plant_step=scenario.plant_step)
    return sim.run(scenario.duration, progress=progress)


def run_scenario(
    scenario: PaperScenario, *, jobs: int | None = None, progress: bool = True
) -> list[SimulationResult]:
    """Run every (controller, distribution) of the scenario.

    Args:
        scenario: The settings.
        jobs: Parallel processes (default: one per CPU, at most one per run); 1 runs in
            this process with a progress bar per run.
        progress: Show progress bars.
    """
    from tqdm.auto import tqdm

    robot = _robot(scenario)
    scenario = scenario.for_robot(robot)  # fails here, with the real error
    runs = scenario.runs(robot.r)
    jobs = min(len(runs), os.cpu_count() or 1) if jobs is None else max(1, int(jobs))
    tasks = [(scenario, role, dist, progress and jobs == 1) for role, dist in runs]
    if jobs == 1:
        return [_run_one(task) for task in tasks]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(_run_one, task) for task in tasks]
        with tqdm(total=len(futures), disable=not progress, desc="runs", unit="run") as bar:
            for future in as_completed(futures):
                future.result()
                bar.update()
        return [f.result() for f in futures]


def format_table(metrics: Sequence[dict[str, Any]]) -> str:
    """The metrics as a plain-text table, its columns aligned for any m and n_a."""

    def join(values, scale=1.0, spec=".3g") -> str:
        return ", ".join(f"{scale * v:{spec}}" for v in values)

    def end(m) -> str:
        termination = m.get("termination") or {"reason": "completed"}
        if termination["reason"] == "completed":
            return "completed"
        time = termination.get("time_s")
        return termination["reason"] + ("" if time is None else f" at {time:.3g} s")

    def errors(values, scale=1e3) -> str:
        return "-" if values is None else join(values, scale)

    header = (
        "controller",
        "distribution",
        "rms e [mrad|mm]",
        "last 1 s [mrad|mm]",
        "max e [mrad|mm]",
        "peak tau [N m|N]",
        "viol.",
        "closure",
        "lambda rms",
        "run",
    )
    rows = [
        (
            m["controller"],
            m["distribution"],
            errors(m["rms_error_rad"]),
            errors(m["rms_error_last_second_rad"]),
            "-" if m["max_abs_error_rad"] is None else f"{1e3 * max(m['max_abs_error_rad']):.3g}",
            join(m["peak_abs_torque_Nm"], spec=".3f"),
            f"{m['limit_violation_Nm']:.2g}",
            f"{m['closure_residual_max']:.1e}",
            f"{m['constraint_force_rms_N']:.3f}",
            end(m),
        )
        for m in metrics
    ]
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(len(header))]

    def line(row) -> str:
        left = [f"{row[i]:<{widths[i]}}" for i in range(2)]
        right = [f"{row[i]:>{widths[i]}}" for i in range(2, len(row))]
        return "  ".join(left + right)

    lines = [line(header)]
    lines.append("-" * len(lines[0]))
    lines += [line(row) for row in rows]
    return "\n".join(lines)


def _figures(robot, results: list[SimulationResult], folder: Path, gif: bool) -> None:
    """The scenario's figures (internal)."""
    from . import plotting

    main = results[0]
    adaptive = [r for r in results if r.controller == "adaptive_hybrid"]
    tracking = next((r for r in results if r.controller == FORCE_TRACKING), None)
    compared = [main] + [
        r for r in results if r.controller not in ("adaptive_hybrid", FORCE_TRACKING)
    ]
    plotting.plot_position(
        compared, 0, folder / "fig3_theta1.png", title="theta1: desired and actual (Fig. 3)"
    )
    if robot.m > 1:
        plotting.plot_position(
            compared, 1, folder / "theta2.png", title="theta2: desired and actual"
        )
    plotting.plot_constraint_forces(
        main,
        folder / "fig4_constraint_force.png",
        robot=robot,
        tracking=tracking,
        tracking_desired=None if tracking is None else force_tracking_law(robot),
    )
    plotting.plot_errors(
        [r for r in results if r.controller != FORCE_TRACKING], folder / "tracking_errors.png"
    )
    plotting.plot_torques(adaptive, folder / "torques.png")
    plotting.plot_parameters(main, folder / "parameter_estimates.png", names=robot.parameter_names)
    plotting.plot_lyapunov(adaptive, folder / "lyapunov.png")
    plotting.save_mechanism_snapshots(robot, main, folder / "mechanism.png")
    if gif:
        plotting.save_animation(robot, main, folder / "mechanism.gif")


def reproduce(
    out: str | Path,
    scenario: PaperScenario | None = None,
    *,
    jobs: int | None = None,
    progress: bool = True,
    gif: bool = False,
    overwrite: bool = False,
    figures: bool = True,
) -> dict[str, Any]:
    """Run the scenario and write figures, ``metrics.json`` and the runs into ``out``.

    Everything is written into a temporary folder next to ``out`` and moved into place at
    the end: a run that fails leaves nothing behind.

    Args:
        out: The results folder; it must not exist, or be empty, unless ``overwrite``.
        scenario: The settings (default: the paper's).
        jobs: Parallel processes (see :func:`run_scenario`).
        progress: Show progress bars.
        gif: Also write an animated GIF of the main run.
        overwrite: Replace an existing results folder.
        figures: Write the figures (``False``: only ``metrics.json`` and the runs).

    Returns:
        The content of ``metrics.json``.

    Raises:
        OutputError: ``out`` exists (without ``overwrite``), is a file or cannot be written.
        PControlError: The robot does not load, a redistribution does not suit it, a run
            fails.
    """
    scenario = scenario or PaperScenario()
    with results_folder(out, overwrite=overwrite) as folder:
        robot = _robot(scenario)
        scenario = scenario.for_robot(robot)
        results = run_scenario(scenario, jobs=jobs, progress=progress)
        for res in results:
            res.save(folder / "runs" / f"{res.controller}-{res.distribution}.npz")
        drawn = [r for r in results if r.t.size >= 2]  # a run stopped at once has no curve
        if figures and drawn:
            with warnings.catch_warnings():  # many parameter names: a crowded legend
                warnings.filterwarnings("ignore", "Tight layout not applied")
                _figures(robot, drawn, folder, gif)
        metrics = {
            "scenario": {
                k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(scenario).items()
            },
            "robot": robot.name,
            "runs": [r.metrics() for r in results],
            "provenance": provenance(seed=scenario.seed),
        }
        (folder / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics
