"""Controller step cost against robot size, fused and numpy paths; fitted exponents.

Generated planar mechanisms with 3 to 8 and 16 two-link legs meeting at an end effector
(``pcontrol.robots.planar_legs``: n = 2 x legs joints, k = n - 2, r = legs - 2) and the
bundled spatial robots (Stewart platforms with 21 and 27 joints, the dual arm). For each
robot: one adaptive hybrid controller step with the closed-form redistribution, on the
fused path and on the numpy path, and the State construction (the numpy path's
kinematics), medians of repeated calls at the home pose. The costs are fitted as c n^p by
least squares on log-log (n = joints) over the planar family; the target for the fused
step is p <= 1.1.

    python benchmarks/scaling.py [--quick] [--json PATH] [--plot PATH]
"""

from __future__ import annotations

import numpy as np
from _common import machine, parser, samples, stats, table, write_json

import pcontrol
from pcontrol.apps.plotting import plot_benchmark_scaling


def robots(quick: bool) -> list[tuple[str, pcontrol.Robot]]:
    from pcontrol.robots import planar_legs

    legs = (3, 5, 8) if quick else (3, 4, 5, 6, 7, 8, 16)
    out = [(f"planar {k} legs", planar_legs(k)) for k in legs]
    for name in ("stewart", "stewart_redundant", "dual_arm"):
        if name in pcontrol.bundled_robots():
            out.append((name, pcontrol.load_robot(name)))
    return out


def measure(robot: pcontrol.Robot, repeat: int, number: int) -> dict:
    traj = robot.reference_trajectory()
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ref = traj(0.0)
    state = robot.reduced_state(ref.position, ref.velocity)
    force = pcontrol.forward_dynamics(state, np.zeros(robot.n_a)).multipliers
    q, v = state.q, state.v

    def stepper(jit):
        ctrl = pcontrol.AdaptiveHybridController(robot, traj, wrong, jit=jit)
        x0 = ctrl.internal_state

        def one_step():
            ctrl._x = x0  # the same step every time (see controller_step.py)
            ctrl.step(0.0, q, v, force)

        return one_step

    state_samples = samples(lambda: robot.state(q, v), repeat=repeat, number=number)
    step_samples = samples(stepper(True), repeat=repeat, number=number)
    numpy_samples = samples(stepper(False), repeat=max(5, repeat // 2), number=max(2, number // 8))
    st, step, numpy = stats(state_samples), stats(step_samples), stats(numpy_samples)
    return {
        "n": robot.n,
        "k": robot.k,
        "m": robot.m,
        "n_a": robot.n_a,
        "r": robot.r,
        "state_us": st["median_us"],
        "step_us": step["median_us"],
        "step_p90_us": step["p90_us"],
        "numpy_step_us": numpy["median_us"],
        "raw_state_s": state_samples.tolist(),
        "raw_step_s": step_samples.tolist(),
        "raw_numpy_step_s": numpy_samples.tolist(),
    }


def fit(ns, costs) -> dict:
    """Least-squares fit of log(cost) = log(c) + p log(n)."""
    x, y = np.log(np.asarray(ns, float)), np.log(np.asarray(costs, float))
    p, logc = np.polyfit(x, y, 1)
    return {"exponent": float(p), "coefficient_us": float(np.exp(logc))}


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--plot", default=None, help="write a log-log plot (PNG) here")
    args = p.parse_args()
    repeat, number = (10, 10) if args.quick else (60, 40)
    rows = []
    for name, robot in robots(args.quick):
        rows.append({"robot": name, **measure(robot, repeat, number)})
        print(f"  {name:20s} n={rows[-1]['n']:3d} step {rows[-1]['step_us']:8.1f} us", flush=True)
    planar = [r for r in rows if r["robot"].startswith("planar")]
    fits = {
        "planar_state": fit([r["n"] for r in planar], [r["state_us"] for r in planar]),
        "planar_step": fit([r["n"] for r in planar], [r["step_us"] for r in planar]),
        "planar_numpy_step": fit([r["n"] for r in planar], [r["numpy_step_us"] for r in planar]),
        "all_step": fit([r["n"] for r in rows], [r["step_us"] for r in rows]),
    }
    print(
        table(
            rows,
            [
                ("robot", "robot", "s"),
                ("n", "n", "d"),
                ("k", "k", "d"),
                ("m", "m", "d"),
                ("n_a", "n_a", "d"),
                ("r", "r", "d"),
                ("state_us", "State us", ".1f"),
                ("step_us", "fused step us", ".1f"),
                ("step_p90_us", "p90 us", ".1f"),
                ("numpy_step_us", "numpy step us", ".1f"),
            ],
        )
    )
    for key, f in fits.items():
        print(f"fit {key:14s}: cost ~ {f['coefficient_us']:.1f} us x n^{f['exponent']:.2f}")
    if args.plot:
        plot_benchmark_scaling({"rows": rows, "fits": fits, "machine": machine()}, args.plot)
    write_json(
        args.json,
        {
            "benchmark": "scaling",
            "quick": args.quick,
            "rows": rows,
            "fits": fits,
            "repeat": repeat,
            "number": number,
        },
    )


if __name__ == "__main__":
    main()
