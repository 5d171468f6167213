"""Draw the README's figures of the paper's scenario into ``docs/figures/``.

The same runs as ``pcontrol reproduce`` (10 s, every controller), plus the force-tracking
run of the Fig. 4 analogue's third panel (a :class:`pcontrol.ForceLaw` with weight 100 and
a desired force 0.8 (1 + 0.5 sin 2t) N along the commandable direction at home). About two
minutes on 2 cores::

    python docs/figures/generate.py

The benchmark figures come from the benchmarks' JSON instead
(:func:`pcontrol.apps.plotting.plot_benchmark_scaling`, ``plot_benchmark_distribution``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import pcontrol
from pcontrol.apps import paper, plotting

HERE = Path(__file__).resolve().parent


def force_tracking_run(robot: pcontrol.Robot, scenario: paper.PaperScenario):
    """The paper's scenario with a non-zero desired closure force, tracked (weight 100)."""
    basis = robot.state(robot.home).commandable_forces[:, 0]
    law = pcontrol.ForceLaw(
        desired=lambda t: 0.8 * basis * (1.0 + 0.5 * np.sin(2.0 * t)), weight=100.0
    )
    wrong = pcontrol.perturb_parameters(
        robot.model, relative_error=scenario.parameter_error, seed=scenario.seed
    )
    controller = pcontrol.AdaptiveHybridController(
        robot,
        pcontrol.paper_trajectory(),
        wrong,
        period=scenario.dt_control,
        force_law=law,
        name="force_tracking",
    )
    sim = pcontrol.Simulator(robot, controller, plant_step=scenario.plant_step)
    return sim.run(scenario.duration), law


def main() -> None:
    """Run and draw."""
    scenario = paper.PaperScenario()
    results = paper.run_scenario(scenario, progress=False)
    robot = pcontrol.load_robot(scenario.robot)
    tracking, law = force_tracking_run(robot, scenario)
    main_run = results[0]
    compared = [main_run] + [r for r in results if r.controller != "adaptive_hybrid"]
    plotting.plot_position(
        compared, 0, HERE / "fig3_theta1.png", title="theta1: desired and actual (Fig. 3)"
    )
    plotting.plot_constraint_forces(
        main_run,
        HERE / "fig4_constraint_force.png",
        robot=robot,
        tracking=tracking,
        tracking_desired=law,
    )
    plotting.plot_errors(results, HERE / "tracking_errors.png")
    plotting.save_mechanism_snapshots(robot, main_run, HERE / "mechanism.png")
    print(f"figures written to {HERE}")


if __name__ == "__main__":
    main()
