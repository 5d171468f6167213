"""Simulator speed: simulated seconds per wall second of every plant, side by side.

The paper's scenario on the seed robot (the adaptive hybrid law with every mass and
inertia +10 %, min_norm, 10 ms zero-order hold, 1 ms RK4 plant step) on:

* pcontrol's reduced plant (the default: loops re-assembled at every stage) and its
  ``pin.constraintDynamics`` plant (Baumgarte (400, 40)), compiled and numpy paths;
* a bare loop written directly on ``pin.constraintDynamics`` (RK4 + Baumgarte, numpy
  arithmetic, no force measurement, no logging), with the fused and the numpy step;
* MuJoCo (``mj_step`` with its RK4 integrator at 1 ms, the same MJCF robot), with the
  fused and the numpy step, when ``mujoco`` is installed (``pip install pcontrol[mujoco]``).

Each plant runs once in every block, the blocks repeated (the machine is shared and its
load drifts): the medians and ranges over the blocks are reported, and the ratio to the
bare loop is taken within each block (its median and range). The tracking error of each
run shows that they simulate the same thing.

    python benchmarks/simulation.py [--quick] [--json PATH]
"""

from __future__ import annotations

import importlib.util
import time

import numpy as np
import pinocchio as pin
from _common import parser, table, write_json

import pcontrol


def controller(robot, jit: bool):
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    return pcontrol.AdaptiveHybridController(robot, pcontrol.paper_trajectory(), wrong, jit=jit)


def pcontrol_plant(kind: str, jit: bool):
    def run(duration):
        robot = pcontrol.load_robot("redundant_2dof")
        sim = pcontrol.Simulator(robot, controller(robot, jit), plant_model=kind, jit=jit)
        start = time.perf_counter()
        res = sim.run(duration, check=False)
        wall = time.perf_counter() - start
        return wall, float(np.sqrt(np.mean(res.error**2))), res.closure_residual_max

    return run


def bare_loop(jit: bool):
    """RK4 at 1 ms on pin.constraintDynamics with Baumgarte terms, ZOH control, no force."""

    def run(duration):
        robot = pcontrol.load_robot("redundant_2dof")
        ctrl = controller(robot, jit)
        model = robot.model
        data = model.createData()
        cms = pin.StdVec_RigidConstraintModel()
        for c in robot.kinematics.pinocchio_constraints:
            c = pin.RigidConstraintModel(c)
            gains = c.m_baumgarte_parameters
            gains.Kp, gains.Kd = 400.0, 40.0
            c.setBaumgarteCorrectorParameters(gains)
            cms.append(c)
        cds = pin.StdVec_RigidConstraintData()
        for c in cms:
            cds.append(c.createData())
        pin.initConstraintDynamics(model, data, cms, cds)
        prox = pin.ProximalSettings(1e-13, 1e-9, 20)
        ref = ctrl.cfg.trajectory(0.0)
        start_state = robot.reduced_state(ref.position, ref.velocity)
        q, v = start_state.q.copy(), start_state.v.copy()
        S, h = robot.S, 1e-3
        substeps = round(ctrl.period / h)
        errors = []
        start = time.perf_counter()
        for k in range(round(duration / ctrl.period)):
            out = ctrl.step(k * ctrl.period, q, v, None)
            errors.append(out.e_m)
            tau = S @ out.tau_a
            for _ in range(substeps):
                a1 = pin.constraintDynamics(model, data, q, v, tau, cms, cds, prox)
                v2 = v + 0.5 * h * a1
                a2 = pin.constraintDynamics(
                    model, data, pin.integrate(model, q, 0.5 * h * v), v2, tau, cms, cds, prox
                )
                v3 = v + 0.5 * h * a2
                a3 = pin.constraintDynamics(
                    model, data, pin.integrate(model, q, 0.5 * h * v2), v3, tau, cms, cds, prox
                )
                v4 = v + h * a3
                a4 = pin.constraintDynamics(
                    model, data, pin.integrate(model, q, h * v3), v4, tau, cms, cds, prox
                )
                q = pin.integrate(model, q, h / 6 * (v + 2 * v2 + 2 * v3 + v4))
                v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        wall = time.perf_counter() - start
        return (
            wall,
            float(np.sqrt(np.mean(np.square(errors)))),
            float(np.abs(robot.residual(q)).max()),
        )

    return run


def mujoco_loop(jit: bool):
    """MuJoCo's mj_step (RK4, 1 ms) on the seed robot's MJCF, ZOH control, no force."""
    import mujoco

    def run(duration):
        # MuJoCo's loops are soft (gaps of 5e-3 m, |A v| up to 0.1 m/s): the controller
        # takes the measured states as they are
        robot = pcontrol.load_robot(
            "redundant_2dof", format="mjcf", closure_tolerance=pcontrol.ClosureTolerance.ignore()
        )
        ctrl = controller(robot, jit)
        m = mujoco.MjModel.from_xml_path(str(robot.source))
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        m.opt.timestep = 1e-3
        d = mujoco.MjData(m)
        names = [m.joint(i).name for i in range(m.njnt)]
        assert names == list(robot.joint_names), (names, robot.joint_names)
        motors = [m.actuator(i).trnid[0] for i in range(m.nu)]
        order = [motors.index(names.index(j)) for j in robot.actuated_joints]
        ref = ctrl.cfg.trajectory(0.0)
        start_state = robot.reduced_state(ref.position, ref.velocity)
        d.qpos[:] = start_state.q
        d.qvel[:] = start_state.v
        substeps = round(ctrl.period / m.opt.timestep)
        errors = []
        ctrl_vec = np.zeros(m.nu)
        start = time.perf_counter()
        for k in range(round(duration / ctrl.period)):
            out = ctrl.step(k * ctrl.period, d.qpos.copy(), d.qvel.copy(), None)
            errors.append(out.e_m)
            ctrl_vec[order] = out.tau_a
            d.ctrl[:] = ctrl_vec
            for _ in range(substeps):
                mujoco.mj_step(m, d)
        wall = time.perf_counter() - start
        return (
            wall,
            float(np.sqrt(np.mean(np.square(errors)))),
            float(np.abs(robot.residual(d.qpos)).max()),
        )

    return run


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    duration, blocks = (0.2, 2) if args.quick else (2.0, 11)
    slow = 0.2 if args.quick else 0.5  # the numpy paths are run shorter
    plants = [
        ("pcontrol reduced plant (default), compiled", pcontrol_plant("reduced", True), duration),
        ("pcontrol reduced plant, numpy path", pcontrol_plant("reduced", False), slow),
        (
            "pcontrol constraintDynamics plant, compiled",
            pcontrol_plant("constraint_dynamics", True),
            duration,
        ),
        (
            "pcontrol constraintDynamics plant, numpy path",
            pcontrol_plant("constraint_dynamics", False),
            slow,
        ),
        ("bare pin.constraintDynamics loop, fused step", bare_loop(True), duration),
        ("bare pin.constraintDynamics loop, numpy step", bare_loop(False), slow),
    ]
    if importlib.util.find_spec("mujoco") is not None:
        plants += [
            ("MuJoCo mj_step (RK4), fused step", mujoco_loop(True), duration),
            ("MuJoCo mj_step (RK4), numpy step", mujoco_loop(False), slow),
        ]
    else:
        print("mujoco is not installed: its rows are skipped (pip install pcontrol[mujoco])")
    for _, run, _ in plants:  # warm-up: kernels loaded, models built
        run(0.02)
    raw: dict[str, list[float]] = {name: [] for name, _, _ in plants}
    extra: dict[str, tuple[float, float]] = {}
    for _ in range(blocks):  # interleaved blocks: every plant sees the same machine load
        for name, run, length in plants:
            wall, rms, closure = run(length)
            raw[name].append(length / wall)
            extra[name] = (rms, closure)
    rows = []
    for name, _, length in plants:
        speeds = np.array(raw[name])
        rows.append(
            {
                "plant": name,
                "sim_per_wall": float(np.median(speeds)),
                "min": float(speeds.min()),
                "max": float(speeds.max()),
                "duration_s": length,
                "rms_error_mrad": 1e3 * extra[name][0],
                "closure_residual": extra[name][1],
            }
        )
    base = next(r["plant"] for r in rows if r["plant"].startswith("bare") and "fused" in r["plant"])
    for r in rows:
        ratios = np.array(raw[r["plant"]]) / np.array(raw[base])
        r["vs_bare_fused"] = float(np.median(ratios))
        r["vs_bare_min"] = float(ratios.min())
        r["vs_bare_max"] = float(ratios.max())
    print(
        table(
            rows,
            [
                ("plant", "plant (seed robot, 1 ms RK4, 10 ms control)", "s"),
                ("sim_per_wall", "sim s / wall s", ".1f"),
                ("min", "min", ".1f"),
                ("max", "max", ".1f"),
                ("vs_bare_fused", "x bare loop (per block)", ".2f"),
                ("vs_bare_min", "min", ".2f"),
                ("vs_bare_max", "max", ".2f"),
                ("rms_error_mrad", "RMS error [mrad]", ".3f"),
                ("closure_residual", "loop gap", ".1e"),
            ],
        )
    )
    write_json(
        args.json,
        {
            "benchmark": "simulation",
            "quick": args.quick,
            "settings": {"duration_s": duration, "numpy_duration_s": slow, "blocks": blocks},
            "rows": rows,
            "raw_sim_per_wall": raw,
        },
    )


if __name__ == "__main__":
    main()
