"""The paper's section 5 scenario: every controller on the seed robot, figures and metrics.

``pcontrol reproduce --out DIR`` runs, on the true plant, with the controller sampled every
10 ms and a model with 10 % error in every link's mass and inertia:

* ``adaptive_hybrid`` with each redistribution (``min_norm``, ``qp``, ``exact_bounded``);
* ``non_adaptive``: the same law with adaptation off (augmented PD);
* ``computed_torque_wrong_model``: computed torque with the wrong model;
* ``computed_torque_exact_model``: computed torque with the true model (the reference);

then writes the figures, ``metrics.json`` and each run's time series (``runs/*.npz``), and
prints the metrics as a table.
"""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..control import AdaptiveHybridController, ComputedTorqueController, ForceLaw
from ..model import perturb_parameters
from ..robots import load_robot
from ..simulation import SimulationResult, Simulator
from ..trajectory import paper_trajectory

__all__ = ["CONTROLLER_ROLES", "PaperScenario", "format_table", "reproduce", "run_scenario"]

CONTROLLER_ROLES = (
    "adaptive_hybrid",
    "non_adaptive",
    "computed_torque_wrong_model",
    "computed_torque_exact_model",
)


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
            first one.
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
    distributions: tuple[str, ...] = ("min_norm", "qp", "exact_bounded")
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

    def runs(self) -> list[tuple[str, str]]:
        """(controller role, distribution) of every run, in order."""
        first = self.distributions[0]
        runs = [("adaptive_hybrid", d) for d in self.distributions]
        runs += [(role, first) for role in CONTROLLER_ROLES[1:]]
        return runs


def _robot(scenario: PaperScenario):
    return load_robot(scenario.robot, variant=scenario.variant, torque_limits=scenario.torque_limit)


def _controller(scenario: PaperScenario, role: str, distribution: str, robot):
    gains = scenario.gains
    wrong = perturb_parameters(
        robot.model, relative_error=scenario.parameter_error, seed=scenario.seed
    )
    options: dict[str, Any] = {
        "period": scenario.dt_control,
        "distribution": distribution,
        "force_law": ForceLaw(),
        "name": role,
    }
    if distribution == "qp":
        options["distribution_options"] = {"solver": scenario.qp_solver}
    traj = paper_trajectory()
    if role in ("adaptive_hybrid", "non_adaptive"):
        return AdaptiveHybridController(
            robot,
            traj,
            wrong,
            Lambda1=gains["Lambda1"],
            K_d=gains["K_d"],
            adaptation=gains["adaptation"] if role == "adaptive_hybrid" else 0.0,
            **options,
        )
    params = robot.parameters if role == "computed_torque_exact_model" else wrong
    return ComputedTorqueController(
        robot, traj, params, K_p=gains["K_p"], K_v=gains["K_v"], **options
    )


def _run_one(args: tuple[PaperScenario, str, str, bool]) -> SimulationResult:
    scenario, role, distribution, progress = args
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

    runs = scenario.runs()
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
    """The metrics as a plain-text table."""
    header = (
        f"{'controller':<29}{'distribution':<14}{'rms e1,e2 [mrad]':>18}{'last 1 s [mrad]':>17}"
        f"{'max e [mrad]':>14}{'peak tau [N m]':>20}{'viol.':>7}{'closure':>9}{'lambda rms':>11}"
    )
    lines = [header, "-" * len(header)]
    for m in metrics:
        rms = ", ".join(f"{1e3 * e:.3g}" for e in m["rms_error_rad"])
        last = ", ".join(f"{1e3 * e:.3g}" for e in m["rms_error_last_second_rad"])
        peak_e = f"{1e3 * max(m['max_abs_error_rad']):.3g}"
        peak_t = ", ".join(f"{t:.3f}" for t in m["peak_abs_torque_Nm"])
        lines.append(
            f"{m['controller']:<29}{m['distribution']:<14}{rms:>18}{last:>17}{peak_e:>14}"
            f"{peak_t:>20}{m['limit_violation_Nm']:>7.2g}{m['closure_residual_max']:>9.1e}"
            f"{m['constraint_force_rms_N']:>11.3f}"
        )
    return "\n".join(lines)


def reproduce(
    out: str | Path,
    scenario: PaperScenario | None = None,
    *,
    jobs: int | None = None,
    progress: bool = True,
    gif: bool = False,
) -> dict[str, Any]:
    """Run the scenario and write figures, ``metrics.json`` and the runs into ``out``.

    Returns:
        The content of ``metrics.json``.
    """
    from . import plotting

    scenario = scenario or PaperScenario()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = run_scenario(scenario, jobs=jobs, progress=progress)
    robot = _robot(scenario)
    for res in results:
        res.save(out / "runs" / f"{res.controller}-{res.distribution}.npz")
    main = results[0]
    adaptive = [r for r in results if r.controller == "adaptive_hybrid"]
    compared = [main] + [r for r in results if r.controller != "adaptive_hybrid"]
    plotting.plot_position(
        compared, 0, out / "fig3_theta1.png", title="theta1: desired (dotted) and actual (Fig. 3)"
    )
    plotting.plot_position(
        compared, 1, out / "theta2.png", title="theta2: desired (dotted) and actual"
    )
    plotting.plot_constraint_forces(main, out / "fig4_constraint_force.png")
    plotting.plot_errors(results, out / "tracking_errors.png")
    plotting.plot_torques(adaptive, out / "torques.png")
    plotting.plot_parameters(main, out / "parameter_estimates.png", names=robot.parameter_names)
    plotting.plot_lyapunov(adaptive, out / "lyapunov.png")
    plotting.save_mechanism_snapshots(robot, main, out / "mechanism.png")
    if gif:
        plotting.save_animation(robot, main, out / "mechanism.gif")
    metrics = {
        "scenario": {
            k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(scenario).items()
        },
        "robot": robot.name,
        "runs": [r.metrics() for r in results],
    }
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    return metrics
