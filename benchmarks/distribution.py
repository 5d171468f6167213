"""Closed-form vs QP torque redistribution along the paper's trajectory.

Two scenarios: the paper's section 5 (limits 1 N m, never reached) and a torque-limited
variant whose limits are 60 % of the minimum-norm run's peak torque, so that bounds are
active. Methods: the minimum-norm closed form; the exact bounded r = 1 solution; a plain
``qpsolvers.solve_qp`` call rebuilt every step with default settings (what a user writes
first); pcontrol's QP through qpsolvers with checked solutions and warm start (OSQP and
every other installed solver); OSQP set up once and updated in place.

Per method and scenario: per-call time (median, p90, max) replaying the same recorded
problems side by side; from a closed-loop run using the method: torque 2-norm (RMS over
time), peak torque per actuator, worst limit violation, steps where u could not be
realised, worst |J_a^T tau_a - u| over the steps that realised it, RMS tracking error;
and the largest difference to the exact bounded solution on the recorded problems.

    python benchmarks/distribution.py [--quick] [--json PATH] [--plot PATH]
"""

from __future__ import annotations

import warnings

import numpy as np
import qpsolvers
from _common import machine, parser, samples, stats, table, write_json

import pcontrol
from pcontrol.apps.plotting import plot_benchmark_distribution
from pcontrol.distribution import (
    Distribution,
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    InPlaceOSQP,
    MinimumNorm,
    QuadraticProgram,
)


class PlainSolveQP:
    """What a user writes first: ``qpsolvers.solve_qp`` rebuilt every step, default settings.

    No checks; when the solver returns nothing the loop needs torques anyway, so the
    clipped minimum-norm solution is used and the step counted as failed.
    """

    name = "qp"

    def __init__(self, solver: str = "osqp") -> None:
        self.solver = solver
        self.failures = 0

    def __call__(self, problem: DistributionProblem) -> Distribution:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            x = qpsolvers.solve_qp(
                problem.hessian.copy(),
                problem.gradient.copy(),
                A=problem.J_a.T.copy(),
                b=problem.u.copy(),
                lb=problem.lower.copy(),
                ub=problem.upper.copy(),
                solver=self.solver,
            )
        if x is None:
            self.failures += 1
            fallback = MinimumNorm()(problem)
            return fallback._replace(status=DistributionStatus.SOLVER_FAILED, method=self.name)
        residual = float(np.abs(problem.J_a.T @ x - problem.u).max())
        violation = float(max(0.0, (x - problem.upper).max(), (problem.lower - x).max()))
        return Distribution(
            x,
            problem.null_space.T @ x,
            DistributionStatus.OK,
            residual,
            violation,
            self.name,
            self.solver,
        )


class Recorder:
    """Wraps a distributor: records every problem it is given (for the replays)."""

    def __init__(self, inner) -> None:
        self.inner = inner
        self.name = inner.name
        self.problems: list[DistributionProblem] = []

    def __call__(self, problem: DistributionProblem) -> Distribution:
        self.problems.append(problem)
        return self.inner(problem)

    def reset(self) -> None:
        if hasattr(self.inner, "reset"):
            self.inner.reset()


def methods() -> list[tuple[str, callable]]:
    """(label, factory) of every method compared."""
    out = [
        ("min_norm (closed form)", MinimumNorm),
        ("exact_bounded (r = 1)", ExactBounded),
        ("solve_qp rebuilt, osqp defaults", lambda: PlainSolveQP("osqp")),
        ("qp osqp (qpsolvers, warm start)", lambda: QuadraticProgram("osqp")),
        ("qp osqp in place (warm start)", InPlaceOSQP),
    ]
    for solver in qpsolvers.available_solvers:
        if solver != "osqp":
            out.append((f"qp {solver} (qpsolvers)", lambda s=solver: QuadraticProgram(s)))
    return out


def closed_loop(robot, distributor, duration):
    """The adaptive hybrid law with 10 % model error, 10 ms sampling, using ``distributor``."""
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(robot, traj, wrong, distribution=distributor)
    return pcontrol.Simulator(robot, ctrl).run(duration, check=False)


def summarise(result) -> dict:
    status = np.asarray(result.status).astype(str)
    ok = status == "ok"
    tau = result.tau_a
    excess = np.maximum(tau - result.torque_upper, result.torque_lower - tau)
    return {
        "torque_norm_rms_Nm": float(np.sqrt(np.mean(np.sum(tau**2, axis=1)))),
        "peak_abs_torque_Nm": np.abs(tau).max(axis=0).tolist(),
        "limit_violation_Nm": float(max(0.0, excess.max())),
        "unrealised_steps": int(np.sum(~ok)),
        "worst_motion_residual": float(result.motion_residual[ok].max()) if ok.any() else None,
        "rms_error_rad": float(np.sqrt(np.mean(result.error**2))),
    }


def run(quick: bool) -> dict:
    duration = 0.3 if quick else 10.0
    repeat = 1 if quick else 5
    base = pcontrol.load_robot("redundant_2dof")
    reference = closed_loop(base, MinimumNorm(), duration)
    peak = float(np.abs(reference.tau_a).max())
    limited = f"limited (limits {0.6 * peak:.3f} N m = 60 % of the min-norm peak)"
    scenarios = {
        "paper (limits 1 N m, inactive)": base,
        limited: base.with_torque_limits(0.6 * peak),
    }
    rows, raw = [], {}
    for scenario, robot in scenarios.items():
        recorder = Recorder(ExactBounded())
        closed_loop(robot, recorder, duration)
        problems = recorder.problems
        exact = [ExactBounded()(p).tau_a for p in problems]
        for label, factory in methods():
            distributor = factory()
            result = closed_loop(robot, distributor, duration)
            row = {"scenario": scenario, "method": label, **summarise(result)}
            replay = factory()
            times = []
            for _ in range(repeat):
                if hasattr(replay, "reset"):
                    replay.reset()
                for p in problems:
                    times.append(samples(lambda p=p, d=replay: d(p), repeat=1, warmup=0)[0])
            if hasattr(replay, "reset"):
                replay.reset()
            diff = max(
                float(np.abs(replay(p).tau_a - e).max())
                for p, e in zip(problems, exact, strict=True)
            )
            row.update(stats(times))
            row["max_diff_to_exact_Nm"] = diff
            rows.append(row)
            raw[f"{scenario} | {label}"] = times
            print(f"  {scenario[:7]:8s} {label:34s} {row['median_us']:9.1f} us", flush=True)
    return {
        "rows": rows,
        "raw_call_times_s": raw,
        "settings": {"duration_s": duration, "replays": repeat, "min_norm_peak_Nm": peak},
    }


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--plot", default=None, help="write a bar chart (PNG) here")
    args = p.parse_args()
    results = run(args.quick)
    rows = results["rows"]
    columns = [
        ("method", "method", "s"),
        ("median_us", "median us", ".1f"),
        ("p90_us", "p90 us", ".1f"),
        ("max_us", "max us", ".1f"),
        ("torque_norm_rms_Nm", "|tau| rms", ".4f"),
        ("peak", "peak tau1..3 N m", "s"),
        ("limit_violation_Nm", "violation", ".2g"),
        ("unrealised_steps", "unrealised", "d"),
        ("worst_motion_residual", "|J^T tau-u|", ".1e"),
        ("max_diff_to_exact_Nm", "vs exact", ".1e"),
        ("rms_error_rad", "rms err rad", ".2e"),
    ]
    for scenario in dict.fromkeys(r["scenario"] for r in rows):
        chosen = [
            {**r, "peak": " ".join(f"{x:.3f}" for x in r["peak_abs_torque_Nm"])}
            for r in rows
            if r["scenario"] == scenario
        ]
        print(f"\n{scenario}")
        print(table(chosen, columns))
    if args.plot:
        plot_benchmark_distribution({"rows": rows, "machine": machine()}, args.plot)
    write_json(args.json, {"benchmark": "distribution", "quick": args.quick, **results})


if __name__ == "__main__":
    main()
