"""Monte-Carlo robustness of the adaptive hybrid law: parameter errors x gains x seeds.

Each task is one closed-loop run of the paper's scenario (section 5 trajectory, 10 ms
sampling) with the controllers' model wrong by independent per-body factors drawn
uniformly in [1 - e, 1 + e] (``perturb_parameters(..., seed=s)``) for e = 10 % and 30 %,
for a small grid of gains (Lambda1, and K_d as a rate times M_bar), and for both parameter
geometries of the adaptive law (``box``: estimates clipped into sign bounds; ``physical``:
the natural metric and the pseudo-inertia projection). Statistics per (error, gains,
geometry) cell over the seeds: RMS and max tracking error, RMS error over the last second,
peak torque, fraction of saturated or infeasible steps, the number of steps whose estimate
was not a physical body (``physical_consistency``'s test at every step), and the last-second
error of the law with adaptation off.

Tasks run on any ``concurrent.futures`` executor: local processes by default
(``--executor processes``), or a ``dask.distributed`` cluster (``--executor dask``,
``--address tcp://...`` or a LocalCluster when no address is given; ``pip install
pcontrol[dask]``).

    python benchmarks/sweep.py [--quick] [--json PATH] [--seeds N] [--duration S]
        [--executor processes|dask] [--address ADDR] [--workers N]
        [--geometry box physical] [--gains default|all]
"""

from __future__ import annotations

import itertools
import os
import time
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed

import numpy as np
from _common import parser, table, write_json


def run_one(task: dict) -> dict:
    """One closed-loop run (importable by worker processes)."""
    import pcontrol
    from pcontrol.model.parameters import physical_steps

    robot = pcontrol.load_robot("redundant_2dof")
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(
        robot.model, relative_error=task["error"], seed=task["seed"]
    )
    M_bar = robot.with_parameters(wrong).state(robot.home).M_bar
    ctrl = pcontrol.AdaptiveHybridController(
        robot,
        traj,
        wrong,
        Lambda1=task["Lambda1"],
        K_d=task["damping_rate"] * M_bar,
        adaptation=None if task["adaptive"] else 0.0,
        parameter_geometry=task["geometry"],
    )
    start = time.perf_counter()
    res = pcontrol.Simulator(robot, ctrl).run(task["duration"], check=False)
    m = res.metrics()
    return {
        **task,
        "rms_error_rad": float(np.sqrt(np.mean(res.error**2))),
        "max_error_rad": float(np.abs(res.error).max()),
        "rms_last_second_rad": float(np.sqrt(np.mean(np.square(m["rms_error_last_second_rad"])))),
        "peak_torque_Nm": float(np.abs(res.tau_a).max()),
        "saturated_fraction": (m["saturated_steps"] + m["infeasible_steps"]) / len(res.t),
        "nonphysical_steps": int(np.count_nonzero(~physical_steps(robot.model, res.p_hat))),
        "wall_s": time.perf_counter() - start,
    }


def tasks(
    seeds: int, duration: float, all_gains: bool, geometries: tuple[str, ...] = ("box", "physical")
) -> list[dict]:
    errors = (0.1, 0.3)
    gains = (
        [(10.0, 20.0), (10.0, 40.0), (20.0, 40.0), (20.0, 80.0)] if all_gains else [(20.0, 40.0)]
    )
    out = []
    for error, (lam, rate), seed in itertools.product(errors, gains, range(seeds)):
        base = {"error": error, "Lambda1": lam, "damping_rate": rate, "seed": seed}
        # adaptation off is the same law whatever the geometry: run it once
        out.append({**base, "adaptive": False, "geometry": "box", "duration": duration})
        for geometry in geometries:
            out.append({**base, "adaptive": True, "geometry": geometry, "duration": duration})
    return out


def executor(kind: str, address: str | None, workers: int) -> tuple[Executor, object]:
    if kind == "processes":
        return ProcessPoolExecutor(max_workers=workers), None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SystemExit(
            "--executor dask needs dask.distributed: pip install 'pcontrol[dask]'"
        ) from None
    if address:
        client = Client(address)
    else:
        client = Client(LocalCluster(n_workers=workers, threads_per_worker=1, processes=True))
    return client.get_executor(), client


def aggregate(results: list[dict]) -> list[dict]:
    rows = []
    key = lambda r: (r["error"], r["Lambda1"], r["damping_rate"])  # noqa: E731
    geometries = sorted({r["geometry"] for r in results if r["adaptive"]})
    for (error, lam, rate), geometry in itertools.product(
        sorted({key(r) for r in results}), geometries
    ):
        cell = [r for r in results if key(r) == (error, lam, rate)]
        ada = [r for r in cell if r["adaptive"] and r["geometry"] == geometry]
        fixed = [r for r in cell if not r["adaptive"]]
        rows.append(
            {
                "error": f"+-{100 * error:.0f} %",
                "gains": f"L1={lam:g} Kd={rate:g}Mb",
                "geometry": geometry,
                "seeds": len(ada),
                "rms_median_mrad": 1e3 * np.median([r["rms_error_rad"] for r in ada]),
                "rms_max_mrad": 1e3 * max(r["rms_error_rad"] for r in ada),
                "last_median_mrad": 1e3 * np.median([r["rms_last_second_rad"] for r in ada]),
                "fixed_last_median_mrad": 1e3
                * np.median([r["rms_last_second_rad"] for r in fixed]),
                "max_err_mrad": 1e3 * max(r["max_error_rad"] for r in ada),
                "peak_torque_Nm": max(r["peak_torque_Nm"] for r in ada),
                "saturated_pct": 100 * float(np.mean([r["saturated_fraction"] for r in ada])),
                "nonphysical_steps": int(sum(r["nonphysical_steps"] for r in ada)),
            }
        )
    return rows


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, default=None, help="seeds per cell (default 16, quick 2)")
    p.add_argument(
        "--duration", type=float, default=None, help="run length [s] (default 5, quick 0.2)"
    )
    p.add_argument("--executor", choices=("processes", "dask"), default="processes")
    p.add_argument(
        "--address", default=None, help="dask scheduler address (default: a LocalCluster)"
    )
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local workers")
    p.add_argument(
        "--geometry",
        nargs="+",
        choices=("box", "physical"),
        default=["box", "physical"],
        help="parameter geometries of the adaptive law (default both)",
    )
    p.add_argument(
        "--gains",
        choices=("default", "all"),
        default=None,
        help="the default gains only, or the grid of four (default: all, quick: default)",
    )
    args = p.parse_args()
    seeds = args.seeds or (2 if args.quick else 16)
    duration = args.duration or (0.2 if args.quick else 5.0)
    all_gains = (args.gains or ("default" if args.quick else "all")) == "all"
    todo = tasks(seeds, duration, all_gains, tuple(args.geometry))
    from tqdm.auto import tqdm

    pool, client = executor(args.executor, args.address, args.workers)
    start = time.perf_counter()
    results = []
    try:
        futures = [pool.submit(run_one, t) for t in todo]
        for future in tqdm(as_completed(futures), total=len(futures), desc="runs", unit="run"):
            results.append(future.result())
    finally:
        pool.shutdown()
        if client is not None:
            client.close()
    wall = time.perf_counter() - start
    rows = aggregate(results)
    print(
        table(
            rows,
            [
                ("error", "model error", "s"),
                ("gains", "gains", "s"),
                ("geometry", "geometry", "s"),
                ("seeds", "seeds", "d"),
                ("rms_median_mrad", "rms med mrad", ".3f"),
                ("rms_max_mrad", "rms max mrad", ".3f"),
                ("last_median_mrad", "last 1 s med", ".3f"),
                ("fixed_last_median_mrad", "no adapt. last 1 s", ".3f"),
                ("max_err_mrad", "max err mrad", ".3f"),
                ("peak_torque_Nm", "peak tau N m", ".3f"),
                ("saturated_pct", "saturated %", ".1f"),
                ("nonphysical_steps", "non-physical steps", "d"),
            ],
        )
    )
    print(f"{len(results)} runs of {duration:g} s on '{args.executor}' in {wall:.1f} s")
    write_json(
        args.json,
        {
            "benchmark": "sweep",
            "quick": args.quick,
            "settings": {
                "seeds": seeds,
                "duration_s": duration,
                "executor": args.executor,
                "workers": args.workers,
                "geometries": list(args.geometry),
                "all_gains": all_gains,
            },
            "wall_s": wall,
            "cells": rows,
            "runs": results,
        },
    )


if __name__ == "__main__":
    main()
