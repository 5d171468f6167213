"""Identification accuracy: how excitation, noise and the formulation change the error.

Runs of the seed robot (10 s, 10 ms zero-order hold, the true plant via
pin.constraintDynamics, computed torque with the exact model) under two references: the
paper's (two sines, 5 and 8 rad/s, 0.2 rad) and a Fourier excitation (5 harmonics of
2 rad/s, 0.2 rad peak). Position noise (Gaussian, on the independent coordinates, q
re-assembled) of 0, 1e-5 and 1e-4 rad, several seeds. For each: the base parameters'
relative error ||beta_hat - T p|| / ||T p||, the conditioning, and whether the physical
fit passes the physical check.

    python benchmarks/identification.py [--quick] [--json PATH] [--seeds N]
"""

from __future__ import annotations

import itertools
import time

import numpy as np
from _common import parser, table, write_json


def main() -> None:
    import pcontrol
    from pcontrol.identification import fourier_excitation, identify

    p = parser(__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None, help="noise seeds (default 4, quick 1)")
    args = p.parse_args()
    seeds = args.seeds or (1 if args.quick else 4)
    duration = 2.0 if args.quick else 10.0
    robot = pcontrol.load_robot("redundant_2dof")
    theta0 = robot.state(robot.home).theta
    references = {"paper (5, 8 rad/s)": pcontrol.paper_trajectory()}
    if not args.quick:
        references["Fourier (5 x 2 rad/s)"] = fourier_excitation(
            theta0, 0.2, harmonics=5, base_frequency=2.0
        )
    noises = (0.0, 1e-4) if args.quick else (0.0, 1e-5, 1e-4)
    forms = [("energy", 10), ("energy", 1), ("dynamic", None)]
    truth = robot.parameters
    rows, raw = [], []
    start = time.perf_counter()
    for (name, traj), sigma in itertools.product(references.items(), noises):
        ctrl = pcontrol.ComputedTorqueController(robot, traj, truth)
        res = pcontrol.Simulator(robot, ctrl, plant_model="constraint_dynamics").run(duration)
        for (method, interval), seed in itertools.product(forms, range(seeds if sigma else 1)):
            rng = np.random.default_rng(seed)
            q = res.q.copy()
            q[:, robot.qidx_i] += sigma * rng.standard_normal((q.shape[0], robot.m))
            run = {"t": res.t, "q": q, "theta_dot": res.theta_dot, "tau_a": res.tau_a}
            kw = {"interval": interval} if interval else {}
            out = identify(run, robot, method=method, physical=seed == 0, **kw)
            raw.append(
                {
                    "reference": name,
                    "noise_rad": sigma,
                    "method": method,
                    "interval": interval,
                    "seed": seed,
                    "base_error": out.base_error(truth),
                    "rank": out.rank,
                    "condition": out.condition_number,
                    "physical": None if out.parameters is None else not out.physical_problems,
                }
            )
    key = lambda r: (r["reference"], r["noise_rad"], r["method"], r["interval"])  # noqa: E731
    for k in dict.fromkeys(key(r) for r in raw):
        cell = [r for r in raw if key(r) == k]
        rows.append(
            {
                "reference": k[0],
                "noise": f"{k[1]:.0e}" if k[1] else "0",
                "form": k[2] + (f", {k[3]} periods" if k[3] else ", SG 11"),
                "rank": cell[0]["rank"],
                "condition": cell[0]["condition"],
                "error_median": float(np.median([r["base_error"] for r in cell])),
                "error_max": float(max(r["base_error"] for r in cell)),
                "physical_fit_ok": "passes" if cell[0]["physical"] else "fails",
            }
        )
    print(
        table(
            rows,
            [
                ("reference", "reference", "s"),
                ("noise", "noise rad", "s"),
                ("form", "form", "s"),
                ("rank", "rank", "d"),
                ("condition", "cond", ".3g"),
                ("error_median", "base error med", ".2e"),
                ("error_max", "base error max", ".2e"),
                ("physical_fit_ok", "physical fit", "s"),
            ],
        )
    )
    wall = time.perf_counter() - start
    print(f"{len(raw)} identifications in {wall:.1f} s")
    write_json(
        args.json,
        {
            "benchmark": "identification",
            "quick": args.quick,
            "settings": {"seeds": seeds, "duration_s": duration, "noises_rad": list(noises)},
            "wall_s": wall,
            "rows": rows,
            "runs": raw,
        },
    )


if __name__ == "__main__":
    main()
