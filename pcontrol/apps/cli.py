"""The ``pcontrol`` command line: list and inspect robots, reproduce the paper's simulation.

``pcontrol robots`` lists the bundled robots; ``pcontrol info NAME_OR_PATH`` prints the
dimensions, joints, actuation, limits, gravity and the assembled home pose of a robot;
``pcontrol reproduce --out DIR`` runs the paper's section 5 scenario (figures, metrics).

Every expected error is one line on stderr, ``pcontrol: error: ...`` (``--debug`` adds the
traceback). Exit status: 0 success; 1 the command could not do its work (a robot that does
not load, a results folder that exists, lies under a file or cannot be written, a run that
fails); 2 the command line itself is wrong (an unknown command or option, a malformed or
out-of-range value such as ``--duration 0``, ``--seed -1`` or ``--out ""``); 130
interrupted.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import sys
import traceback
from collections.abc import Sequence

import numpy as np

from ..errors import PControlError
from ..model import Robot
from ..robots import bundled_robots, load_robot

__all__ = ["EXIT_FAILURE", "EXIT_USAGE", "main"]

EXIT_FAILURE = 1
"""Exit status when the command could not do its work."""
EXIT_USAGE = 2
"""Exit status when the command line is wrong (argparse's own)."""
EXIT_INTERRUPTED = 130


def _version() -> str:
    try:
        return importlib.metadata.version("pcontrol")
    except importlib.metadata.PackageNotFoundError:  # a source tree that is not installed
        return "unknown"


class _Parser(argparse.ArgumentParser):
    """argparse, its errors on one line (``pcontrol: error: ...``), exit status 2."""

    def error(self, message: str):
        hint = f" (see '{self.prog} --help')"
        self.exit(EXIT_USAGE, f"pcontrol: error: {_one_line(message)}{hint}\n")


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _number(
    kind: type,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
):
    """An argparse type: a finite number within a range."""

    def convert(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not {'an integer' if kind is int else 'a number'}"
            ) from None
        if isinstance(value, float) and not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{text!r} is not finite")
        if low is not None and (value < low or (low_open and value == low)):
            raise argparse.ArgumentTypeError(f"{text} must be {'>' if low_open else '>='} {low:g}")
        if high is not None and (value > high or (high_open and value == high)):
            raise argparse.ArgumentTypeError(
                f"{text} must be {'<' if high_open else '<='} {high:g}"
            )
        return value

    convert.__name__ = kind.__name__  # argparse names the type in its messages
    return convert


def _folder_name(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError(
            "an empty name (it would write into the current folder); name a folder"
        )
    return text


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
    from .output import check_results_folder
    from .paper import PaperScenario, format_table, reproduce

    check_results_folder(args.out, overwrite=args.overwrite)  # before anything runs
    scenario = PaperScenario(
        duration=args.duration,
        dt_control=args.dt_control,
        plant_step=args.plant_step,
        parameter_error=args.parameter_error,
        seed=args.seed,
        distributions=tuple(args.distribution) if args.distribution else None,
        qp_solver=args.qp_solver,
        variant=args.variant,
        torque_limit=args.torque_limit,
        robot=args.robot,
    )
    metrics = reproduce(
        args.out,
        scenario,
        jobs=args.jobs,
        progress=not args.no_progress,
        gif=args.gif,
        overwrite=args.overwrite,
        figures=not args.no_figures,
    )
    print(format_table(metrics["runs"]))
    print(f"figures, runs and metrics.json written to {args.out}")
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="pcontrol", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"pcontrol {_version()}")
    parser.add_argument(
        "--debug", action="store_true", help="show the traceback of an error (for bug reports)"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    sub.add_parser("robots", help="list the bundled robots")
    info = sub.add_parser("info", help="describe a robot (bundled name or file)")
    info.add_argument("robot", help="bundled robot name or path to a URDF/MJCF file")
    info.add_argument("--format", choices=("urdf", "mjcf"), help="description to load")
    info.add_argument("--variant", help="variant of the description (e.g. vertical)")
    info.add_argument("--json", action="store_true", help="print JSON")
    rep = sub.add_parser(
        "reproduce", help="run the paper's section 5 simulation (figures, metrics)"
    )
    positive = _number(float, low=0.0, low_open=True)
    rep.add_argument("--out", required=True, type=_folder_name, help="results folder")
    rep.add_argument(
        "--overwrite", action="store_true", help="replace an existing, non-empty results folder"
    )
    rep.add_argument(
        "--duration", type=positive, default=10.0, help="length of each run [s] (default 10)"
    )
    rep.add_argument(
        "--dt-control", type=positive, default=0.01, help="controller period [s] (default 0.01)"
    )
    rep.add_argument(
        "--plant-step",
        type=positive,
        default=0.001,
        help="RK4 step of the plant [s] (default 0.001)",
    )
    rep.add_argument(
        "--parameter-error",
        type=_number(float, low=0.0, high=1.0, high_open=True),
        default=0.1,
        help="model error in [0, 1) (default 0.1: 10 %%)",
    )
    rep.add_argument(
        "--seed",
        type=_number(int, low=0),
        default=None,
        help="seed (>= 0) of random per-body errors (default: all +error)",
    )
    rep.add_argument(
        "--distribution",
        action="append",
        choices=("min_norm", "qp", "exact_bounded"),
        help="redistribution(s) of the adaptive law, repeatable (default: those valid for the "
        "robot: all three, exact_bounded only where r <= 1; the baselines use the first)",
    )
    rep.add_argument(
        "--qp-solver", default="osqp", help="qpsolvers solver of the QP (default osqp)"
    )
    rep.add_argument(
        "--variant", default=None, help="robot variant, e.g. vertical (in-plane gravity)"
    )
    rep.add_argument(
        "--torque-limit",
        type=positive,
        default=None,
        help="actuator limit [N m] for every actuator",
    )
    rep.add_argument(
        "--robot",
        default="redundant_2dof",
        help="bundled robot or URDF/MJCF file (default redundant_2dof, the paper's); another "
        "robot follows its own reference trajectory",
    )
    rep.add_argument(
        "--jobs",
        type=_number(int, low=1),
        default=None,
        help="parallel processes (default: one per CPU)",
    )
    rep.add_argument(
        "--gif", action="store_true", help="also write an animated GIF of the main run"
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bars")
    rep.add_argument(
        "--no-figures", action="store_true", help="write only metrics.json and the runs"
    )
    return parser


def _run(args: argparse.Namespace) -> int:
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pcontrol`` console script; returns the exit status.

    Usage errors exit through argparse (``SystemExit(2)``) when called as the script; when
    called with ``argv`` from Python they are returned as 2 as well.
    """
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help, --version (0) or a usage error (2)
        if argv is None:
            raise
        return int(exc.code or 0)
    try:
        return _run(args)
    except PControlError as exc:
        if args.debug:
            traceback.print_exc()
        print(f"pcontrol: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        if args.debug:
            traceback.print_exc()
        print("pcontrol: error: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
