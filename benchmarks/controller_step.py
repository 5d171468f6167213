"""Cost of one controller step: the fused step, the numpy path and the kernel floor.

The step (measured state to torques) of the adaptive hybrid controller on the seed robot,
for each redistribution, on the fused (compiled) path and on the plain-numpy reference
path (``jit=False``), side by side with:

* the kernel floor: the Pinocchio calls of the numpy step, alone (as in earlier
  versions: the joint Jacobians with their time variation, six frame Jacobians, three
  regressor calls);
* the fused floor: the Pinocchio calls the fused step makes (the joint Jacobians with
  their time variation, two regressor calls), alone;
* the stages of the fused step (its two kernels, the regressor calls, the rest);
* MuJoCo's ``mj_step`` (RK4, 1 ms) and ``mj_forward`` on the same robot (its MJCF), when
  ``mujoco`` is installed, and PlaCo's whole step when ``placo`` is (it is not here).

Timings are medians of repeated calls, measured in interleaved blocks (every row in
every block, so that they see the same machine load); ranges over the blocks are given.

    python benchmarks/controller_step.py [--quick] [--json PATH]
"""

from __future__ import annotations

import importlib.util

import numpy as np
import pinocchio as pin
from _common import parser, samples, stats, table, write_json

import pcontrol


def setup(distribution: str = "min_norm", jit: bool = True, **options):
    robot = pcontrol.load_robot("redundant_2dof")
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(
        robot, traj, wrong, distribution=distribution, jit=jit, **options
    )
    # a state on the reference at the time of the steps (t = 0.1 s), 1 mrad off: a tracking
    # step with the limits inactive, as all along the paper's scenario
    ref = traj(0.1)
    state = robot.reduced_state(ref.position + 1e-3, ref.velocity)
    force = pcontrol.forward_dynamics(state, np.zeros(3)).multipliers
    return robot, ctrl, state, force


def kernel_floor(robot, state):
    """The Pinocchio calls of the numpy step, alone (same arguments, no Python around)."""
    model, data = robot.model, robot.model.createData()
    q, v = state.q, state.v
    frames = robot.kinematics.frame_ids
    lwa = pin.LOCAL_WORLD_ALIGNED
    zero = np.zeros(robot.n)
    w, a = np.ones(robot.n), np.ones(robot.n)

    def floor():
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.updateFramePlacements(model, data)
        for f in frames:
            pin.getFrameJacobian(model, data, f, lwa)
            pin.getFrameJacobianTimeVariation(model, data, f, lwa)
        pin.computeJointTorqueRegressor(model, data, q, zero, a)
        pin.computeJointTorqueRegressor(model, data, q, v + w, zero)
        pin.computeJointTorqueRegressor(model, data, q, v - w, zero)

    return floor


def fused_floor(robot, state):
    """The Pinocchio calls of the fused step, alone."""
    model, data = robot.model, robot.model.createData()
    q, v = state.q, state.v
    zero, x1, a = np.zeros(robot.n), 0.5 * state.v, np.ones(robot.n)

    def floor():
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        pin.computeJointTorqueRegressor(model, data, q, x1, a)
        pin.computeJointTorqueRegressor(model, data, q, x1, zero)

    return floor


def one_step(ctrl, state, force):
    x0 = ctrl.internal_state

    def step():
        # the same step every time: the estimates are put back (repeated at a frozen
        # state the law would keep adapting until the limits bind)
        ctrl._x = x0
        ctrl.step(0.1, state.q, state.v, force)

    step()
    return step


def fused_stages(ctrl, state, force):
    """The fused step's parts, each alone (the kernels through their entry points)."""
    fs = ctrl._fused
    model, data, rec = fs.model, fs.data, fs.record
    q, v = state.q, state.v
    ref = ctrl.cfg.trajectory(0.1)
    x = ctrl.internal_state
    lam_d = np.zeros(ctrl.robot.k)
    Y1 = pin.computeJointTorqueRegressor(model, data, q, fs.x1, fs.a_half)
    x_next, out = np.empty_like(x), np.empty(fs._size)

    sample = (fs._no_force,) * 3 if fs.sinusoid else tuple(ref)

    def prepare():
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        fs._prepare(rec, 0.1, q, v, *sample, x, force, lam_d)

    def regressors():
        pin.computeJointTorqueRegressor(model, data, q, fs.x1, fs.a_half)
        pin.computeJointTorqueRegressor(model, data, q, fs.x2, fs._zero_n)

    prepare()
    return {
        "(the reference sample by Sinusoid.__call__, not used)": lambda: ctrl.cfg.trajectory(0.1),
        "fused stage: joint Jacobians + prepare kernel (+ the sinusoid)": prepare,
        "fused stage: two regressor calls": regressors,
        "fused stage: finish kernel": lambda: fs._finish(rec, Y1, Y1, Y1, x, lam_d, x_next, out),
        "fused stage: projection (project())": lambda: ctrl.project(x_next),
    }


def mujoco_calls():
    import mujoco

    robot = pcontrol.load_robot("redundant_2dof", format="mjcf")
    m = mujoco.MjModel.from_xml_path(str(robot.source))
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    d = mujoco.MjData(m)
    return {
        "MuJoCo mj_step (RK4, 1 ms), same robot": lambda: mujoco.mj_step(m, d),
        "MuJoCo mj_forward, same robot": lambda: mujoco.mj_forward(m, d),
    }


STEPS = (
    ("min_norm", "min_norm", {}),
    ("exact_bounded", "exact_bounded", {}),
    ("qp osqp in place", "qp", {"distribution_options": {"in_place": True}}),
    ("qp osqp (qpsolvers)", "qp", {}),
    ("qp daqp (qpsolvers)", "qp", {"distribution_options": {"solver": "daqp"}}),
)


def measure(quick: bool) -> tuple[list[dict], dict]:
    repeat, number, blocks = (15, 10, 2) if quick else (60, 40, 5)
    robot, _, state, _ = setup()
    calls: dict[str, object] = {
        "kernel floor (the numpy step's Pinocchio calls)": kernel_floor(robot, state),
        "fused floor (the fused step's Pinocchio calls)": fused_floor(robot, state),
    }
    for label, dist, opts in STEPS:
        for jit in (True, False):
            _, c, s, f = setup(dist, jit=jit, **opts)
            calls[f"step, {label}, {'fused' if jit else 'numpy path'}"] = one_step(c, s, f)
    _, c, s, f = setup()
    one_step(c, s, f)
    calls.update(fused_stages(c, s, f))
    if importlib.util.find_spec("mujoco") is not None:
        calls.update(mujoco_calls())
    else:
        print("mujoco is not installed: its rows are skipped (pip install pcontrol[mujoco])")
    if importlib.util.find_spec("placo") is None:
        print("placo is not installed: its row is skipped")
    raw: dict[str, list[np.ndarray]] = {name: [] for name in calls}
    for _ in range(blocks):
        for name, func in calls.items():
            slow = "qpsolvers" in name or "numpy path" in name
            raw[name].append(
                samples(func, repeat=repeat, number=max(1, number // (10 if slow else 1)))
            )
    rows = []
    for name in calls:
        medians = [float(np.median(t)) * 1e6 for t in raw[name]]
        st = stats(np.concatenate(raw[name]))
        rows.append(
            {"what": name, **st, "block_min_us": min(medians), "block_max_us": max(medians)}
        )
    by = {r["what"]: r for r in rows}
    floor = by["kernel floor (the numpy step's Pinocchio calls)"]["median_us"]
    fused_floor_us = by["fused floor (the fused step's Pinocchio calls)"]["median_us"]
    closed = by["step, min_norm, fused"]["median_us"]
    for r in rows:
        r["x_kernel_floor"] = r["median_us"] / floor
        r["x_fused_floor"] = r["median_us"] / fused_floor_us
        if r["what"].startswith("step"):
            r["x_fused_min_norm"] = r["median_us"] / closed
    # ratios per block (the targets: fused step <= 2 x floor, QP <= 3 x min_norm)
    block_ratios = {
        "fused min_norm / kernel floor": _ratio(raw, "step, min_norm, fused", floor_key()),
        "fused exact_bounded / kernel floor": _ratio(
            raw, "step, exact_bounded, fused", floor_key()
        ),
        "fused qp in place / fused min_norm": _ratio(
            raw, "step, qp osqp in place, fused", "step, min_norm, fused"
        ),
        "numpy min_norm / fused min_norm": _ratio(
            raw, "step, min_norm, numpy path", "step, min_norm, fused"
        ),
    }
    return rows, {"raw_samples_s": raw, "block_ratios": block_ratios}


def floor_key() -> str:
    return "kernel floor (the numpy step's Pinocchio calls)"


def _ratio(raw, a, b) -> list[float]:
    return [float(np.median(x) / np.median(y)) for x, y in zip(raw[a], raw[b], strict=True)]


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    rows, extra = measure(args.quick)
    print(
        table(
            rows,
            [
                ("what", "controller step (redundant_2dof)", "s"),
                ("median_us", "median us", ".1f"),
                ("block_min_us", "blocks: min", ".1f"),
                ("block_max_us", "max", ".1f"),
                ("p90_us", "p90 us", ".1f"),
                ("x_kernel_floor", "x kernel floor", ".2f"),
                ("x_fused_floor", "x fused floor", ".2f"),
                ("x_fused_min_norm", "x fused min_norm", ".2f"),
            ],
        )
    )
    for name, ratios in extra["block_ratios"].items():
        print(f"{name}: blocks {min(ratios):.2f} .. {max(ratios):.2f}")
    write_json(
        args.json,
        {"benchmark": "controller_step", "quick": args.quick, "step": rows, **extra},
    )


if __name__ == "__main__":
    main()
