"""The ``pcontrol`` command line: list and inspect robots, reproduce the paper's simulation.

``pcontrol robots`` lists the bundled robots; ``pcontrol info NAME_OR_PATH`` prints the
dimensions, joints, actuation, limits, gravity and the assembled home pose of a robot;
``pcontrol reproduce --out DIR`` runs the paper's section 5 scenario (figures, metrics).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

import numpy as np

from ..errors import PControlError
from ..model import Robot
from ..robots import bundled_robots, load_robot

__all__ = ["main"]


def _robot_summary(robot: Robot) -> dict:
    state = robot.state(robot.home)
    cond = state.conditioning
    return {
        "name": robot.name,
        "source": robot.source,
        "n": robot.n,
        "k": robot.k,
        "m": robot.m,
        "n_a": robot.n_a,
        "r": robot.r,
        "joints": list(robot.joint_names),
        "actuated_joints": list(robot.actuated_joints),
        "independent_joints": list(robot.independent_joints),
        "closures": [
            {
                "name": c.name,
                "type": c.kind,
                "frame1": c.frame1,
                "frame2": c.frame2,
                "rows": list(rows),
            }
            for c, rows in zip(robot.closures, robot.closure_rows, strict=True)
        ],
        "torque_lower": robot.torque_lower.tolist(),
        "torque_upper": robot.torque_upper.tolist(),
        "armature": np.asarray(robot.model.armature)[robot.idx_a].tolist(),
        "gravity": robot.gravity.tolist(),
        "home": dict(zip(robot.joint_names, robot.home.tolist(), strict=False)),
        "home_closure_residual": float(np.abs(state.residual).max()),
        "condition_A_d": cond.parametrisation,
        "condition_J_a": cond.actuation,
        "variants": list(robot.variants),
    }


def _print_info(info: dict) -> None:
    def row(label: str, value: object) -> None:
        print(f"{label:<26}{value}")

    row("robot", f"{info['name']}  ({info['source']})")
    row("joints n", info["n"])
    row("loop rows k", info["k"])
    row("degrees of freedom m", info["m"])
    row("actuators n_a", info["n_a"])
    row("redundancy r", info["r"])
    row("joint names", " ".join(info["joints"]))
    row("actuated joints", " ".join(info["actuated_joints"]))
    row("independent joints", " ".join(info["independent_joints"]))
    for c in info["closures"]:
        row(
            f"closure {c['name']}",
            f"{c['type']} {c['frame1']} -> {c['frame2']}, rows {' '.join(c['rows'])}",
        )
    limits = ", ".join(
        f"{j} [{lo:g}, {hi:g}]"
        for j, lo, hi in zip(
            info["actuated_joints"], info["torque_lower"], info["torque_upper"], strict=True
        )
    )
    row("torque limits [N m or N]", limits)
    row("armature [kg m^2 or kg]", " ".join(f"{a:g}" for a in info["armature"]))
    row("gravity [m/s^2]", " ".join(f"{g:g}" for g in info["gravity"]))
    row("home pose [rad]", "  ".join(f"{j}={x:.6f}" for j, x in info["home"].items()))
    row("home closure residual", f"{info['home_closure_residual']:.2e}")
    row("cond(A_d), cond(J_a)", f"{info['condition_A_d']:.3f}, {info['condition_J_a']:.3f}")
    if info["variants"]:
        row("variants", " ".join(info["variants"]))


def _reproduce(args: argparse.Namespace) -> int:
    from .paper import PaperScenario, format_table, reproduce

    scenario = PaperScenario(
        duration=args.duration,
        dt_control=args.dt_control,
        plant_step=args.plant_step,
        parameter_error=args.parameter_error,
        seed=args.seed,
        distributions=tuple(args.distribution or ("min_norm", "qp", "exact_bounded")),
        qp_solver=args.qp_solver,
        variant=args.variant,
        torque_limit=args.torque_limit,
        robot=args.robot,
    )
    metrics = reproduce(
        args.out, scenario, jobs=args.jobs, progress=not args.no_progress, gif=args.gif
    )
    print(format_table(metrics["runs"]))
    print(f"figures, runs and metrics.json written to {args.out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pcontrol`` console script."""
    parser = argparse.ArgumentParser(prog="pcontrol", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("robots", help="list the bundled robots")
    info = sub.add_parser("info", help="describe a robot (bundled name or file)")
    info.add_argument("robot", help="bundled robot name or path to a URDF/MJCF file")
    info.add_argument("--format", choices=("urdf", "mjcf"), help="description to load")
    info.add_argument("--variant", help="variant of the description (e.g. vertical)")
    info.add_argument("--json", action="store_true", help="print JSON")
    rep = sub.add_parser(
        "reproduce", help="run the paper's section 5 simulation (figures, metrics)"
    )
    rep.add_argument("--out", required=True, help="output directory")
    rep.add_argument(
        "--duration", type=float, default=10.0, help="length of each run [s] (default 10)"
    )
    rep.add_argument(
        "--dt-control", type=float, default=0.01, help="controller period [s] (default 0.01)"
    )
    rep.add_argument(
        "--plant-step", type=float, default=0.001, help="RK4 step of the plant [s] (default 0.001)"
    )
    rep.add_argument(
        "--parameter-error", type=float, default=0.1, help="model error (default 0.1: 10 %%)"
    )
    rep.add_argument(
        "--seed", type=int, default=None, help="random per-body errors (default: all +error)"
    )
    rep.add_argument(
        "--distribution",
        action="append",
        choices=("min_norm", "qp", "exact_bounded"),
        help="redistribution(s) of the adaptive law, repeatable (default: all three; "
        "the baselines use the first)",
    )
    rep.add_argument(
        "--qp-solver", default="osqp", help="qpsolvers solver of the QP (default osqp)"
    )
    rep.add_argument(
        "--variant", default=None, help="robot variant, e.g. vertical (in-plane gravity)"
    )
    rep.add_argument(
        "--torque-limit", type=float, default=None, help="actuator limit [N m] for every actuator"
    )
    rep.add_argument(
        "--robot", default="redundant_2dof", help="bundled robot or file (default redundant_2dof)"
    )
    rep.add_argument(
        "--jobs", type=int, default=None, help="parallel processes (default: one per CPU)"
    )
    rep.add_argument(
        "--gif", action="store_true", help="also write an animated GIF of the main run"
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    try:
        if args.command == "robots":
            for name, formats in bundled_robots().items():
                print(f"{name:<24}{' '.join(sorted(formats))}")
            return 0
        if args.command == "reproduce":
            return _reproduce(args)
        robot = load_robot(args.robot, format=args.format, variant=args.variant)
        summary = _robot_summary(robot)
        if args.json:
            print(json.dumps(summary, indent=2))
        else:
            _print_info(summary)
        return 0
    except PControlError as exc:
        print(f"pcontrol: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
