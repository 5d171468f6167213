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
  ``mujoco`` is installed;
* with ``--placo-python PATH``, PlaCo's whole step on the same robot, as an optional
  comparison: PlaCo pins a Pinocchio 3 that cannot be installed beside pcontrol's
  Pinocchio 4, so PATH is the interpreter of an environment of its own
  (``python -m venv V && V/bin/pip install placo``); the worker ``_placo_step.py`` runs
  there, builds the robot with PlaCo's loop closures (``DynamicsSolver``: relative position
  tasks with task contacts, zero torque on the passive joints, an end-effector position
  task on pcontrol's reference, the torque limits) and times, block by block between this
  script's blocks, one period: set the state, kinematics, targets, the QP, the torques.
  Its solution is checked here (the loops' acceleration, pcontrol's minimum-norm inverse
  dynamics of its accelerations, a tracking run), as PlaCo computes it and with the
  velocity-product term of its loop-closing tasks corrected (PlaCo 0.10.2 takes the
  angular rows of the Jacobians' time variation there: its loops are closed at the
  acceleration level only at rest; the timed step is PlaCo's own). Without the option,
  not measured.

Timings are medians of repeated calls, measured in interleaved blocks (every row in
every block, so that they see the same machine load); ranges over the blocks are given.

    python benchmarks/controller_step.py [--quick] [--json PATH] [--placo-python PATH]
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
from pathlib import Path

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


PLACO_ROW = "PlaCo whole step (DynamicsSolver QP), same robot"
PLACO_WORKER = Path(__file__).resolve().parent / "_placo_step.py"
# pcontrol's default gains, Lambda1 = 20 1/s and K_d = 40 M_bar: s = e_dot + 20 e decays
# at 40 1/s, (d/dt + 20)(d/dt + 40) e = 0; PlaCo's task e_ddot + kd e_dot + kp e = 0 with
# the same poles
PLACO_KP, PLACO_KD = 20.0 * 40.0, 20.0 + 40.0


def effector_motion(robot, traj, t: float, frame: str = "end_effector") -> list[list[float]]:
    """Position, velocity and acceleration [m, m/s, m/s^2] of a frame on the reference."""
    ref = traj(t)
    rs = robot.reduced_state(ref.position, ref.velocity)
    a = rs.J @ ref.acceleration + rs.J_dot @ ref.velocity
    model, data, f = robot.model, robot.model.createData(), robot.frame_id(frame)
    pin.forwardKinematics(model, data, rs.q, rs.v, a)
    pin.updateFramePlacements(model, data)
    lwa = pin.LOCAL_WORLD_ALIGNED
    return [
        data.oMf[f].translation.tolist(),
        pin.getFrameVelocity(model, data, f, lwa).linear.tolist(),
        pin.getFrameClassicalAcceleration(model, data, f, lwa).linear.tolist(),
    ]


class PlacoWorker:
    """PlaCo's step timed by ``_placo_step.py`` under another interpreter (see the module)."""

    def __init__(self, python: str, repeat: int, number: int, track_steps: int) -> None:
        robot, ctrl, state, _ = setup()
        traj = ctrl.cfg.trajectory
        motion = [effector_motion(robot, traj, 0.1 + 1e-3 * i) for i in range(track_steps)]
        passive = [j for j in robot.joint_names if j not in robot.actuated_joints]
        limits = np.minimum(-robot.torque_lower, robot.torque_upper)  # PlaCo's are symmetric
        payload = {
            "urdf": str(robot.source),
            "joints": list(robot.joint_names),
            "actuated": list(robot.actuated_joints),
            "passive": passive,
            "rotor_inertia": {
                j: float(robot.model.armature[robot.v_index(j)]) for j in robot.actuated_joints
            },
            "torque_limits": dict(zip(robot.actuated_joints, limits.tolist(), strict=True)),
            "gravity": robot.gravity.tolist(),
            "closures": [[c.frame1, c.frame2, "".join(c.rows)] for c in robot.closures],
            "frame": "end_effector",
            "frame_axes": "xy",  # the plane of the mechanism (z cannot move)
            "kp": PLACO_KP,
            "kd": PLACO_KD,
            "period": ctrl.cfg.period,
            "q": state.q.tolist(),
            "v": state.v.tolist(),
            "target": motion[0],
            "track": {
                "dt": 1e-3,
                **{k: [m[i] for m in motion] for i, k in enumerate(("p", "dp", "ddp"))},
            },
            "repeat": repeat,
            "number": number,
        }
        self._proc = subprocess.Popen(
            [python, str(PLACO_WORKER)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            # its stderr is this script's (an error there is printed above ours)
            text=True,
        )
        ready = self._send(payload, "ready")
        self.info = {k: v for k, v in ready.items() if k != "kind"}
        self.info["interpreter"] = python
        self.info["oracle"] = {
            name: placo_oracle(state, ready["check"][name])
            for name in ("as_is", "closures_corrected")
        }

    def _send(self, message: dict, kind: str) -> dict:
        self._proc.stdin.write(json.dumps(message) + "\n")
        self._proc.stdin.flush()
        while True:
            line = self._proc.stdout.readline()
            if not line:
                code = self._proc.wait(timeout=30)
                raise RuntimeError(f"the PlaCo worker ended (exit code {code}; its error above)")
            if line.startswith("{"):  # PlaCo's own prints (if any) are not JSON lines
                answer = json.loads(line)
                if answer.get("kind") == kind:
                    return answer

    def __call__(self) -> np.ndarray:
        """One block of per-call times [s]."""
        return np.asarray(self._send({"kind": "block"}, "samples")["seconds"])

    def close(self) -> None:
        if self._proc.poll() is None:
            self._proc.stdin.write(json.dumps({"kind": "quit"}) + "\n")
            self._proc.stdin.close()
            self._proc.wait(timeout=30)


def placo_oracle(state, check: dict) -> dict:
    """PlaCo's solution at the measured state against pcontrol's model of the robot.

    How far its joint accelerations are from the loops' acceleration A qdd + Adot v = 0,
    and its actuator torques (for its accelerations, the minimum of its torque
    regularisation) from pcontrol's minimum-norm inverse dynamics of its independent
    accelerations. Both vanish, to PlaCo's QP regularisation (1e-8 on every variable
    against a torque cost of 1e-3), once its closures' velocity-product term is corrected
    (``_placo_step.PlacoStep.fix_closures``): the two libraries model the same robot.
    """
    qdd = np.asarray(check["qdd"])[6:]  # after the (masked) floating base
    robot = state.robot
    ref = pcontrol.inverse_dynamics(state, qdd[robot.idx_i])
    tau = np.asarray(check["tau_actuated"])
    return {
        "closure_acceleration_residual": float(np.abs(state.A @ qdd + state.drift).max()),
        "pcontrol_min_norm_torques_Nm": ref.tau_a.tolist(),
        "placo_torques_Nm": tau.tolist(),
        "max_torque_difference_Nm": float(np.abs(tau - ref.tau_a).max()),
        "relative_torque_difference": float(
            np.abs(tau - ref.tau_a).max() / np.abs(ref.tau_a).max()
        ),
    }


STEPS = (
    ("min_norm", "min_norm", {}),
    ("exact_bounded", "exact_bounded", {}),
    ("qp osqp in place", "qp", {"distribution_options": {"in_place": True}}),
    ("qp osqp (qpsolvers)", "qp", {}),
    ("qp daqp (qpsolvers)", "qp", {"distribution_options": {"solver": "daqp"}}),
)


def measure(quick: bool, placo_python: str | None = None) -> tuple[list[dict], dict]:
    repeat, number, blocks = (15, 10, 2) if quick else (60, 40, 5)
    robot, _, state, _ = setup()
    calls: dict[str, object] = {
        "kernel floor (the numpy step's Pinocchio calls)": kernel_floor(robot, state),
        "fused floor (the fused step's Pinocchio calls)": fused_floor(robot, state),
    }
    placo = None
    if placo_python is not None:
        placo = PlacoWorker(placo_python, repeat, number, 100 if quick else 300)
    for label, dist, opts in STEPS:
        for jit in (True, False):
            _, c, s, f = setup(dist, jit=jit, **opts)
            calls[f"step, {label}, {'fused' if jit else 'numpy path'}"] = one_step(c, s, f)
            if placo is not None and label == "min_norm" and jit:
                calls[PLACO_ROW] = placo  # its blocks right after those of the fused step
    _, c, s, f = setup()
    one_step(c, s, f)
    calls.update(fused_stages(c, s, f))
    if importlib.util.find_spec("mujoco") is not None:
        calls.update(mujoco_calls())
    else:
        print("mujoco is not installed: its rows are skipped (pip install pcontrol[mujoco])")
    raw: dict[str, list[np.ndarray]] = {name: [] for name in calls}
    try:
        for _ in range(blocks):
            for name, func in calls.items():
                if func is placo:
                    raw[name].append(placo())
                    continue
                slow = "qpsolvers" in name or "numpy path" in name
                raw[name].append(
                    samples(func, repeat=repeat, number=max(1, number // (10 if slow else 1)))
                )
    finally:
        if placo is not None:
            placo.close()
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
        if r["what"].startswith("step") or r["what"] == PLACO_ROW:
            r["x_fused_min_norm"] = r["median_us"] / closed
    # ratios per block (the targets: fused step <= 2 x floor, QP <= 3 x min_norm, fused
    # min_norm <= 1 x PlaCo's whole step)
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
    if placo is None:
        placo_info = {"measured": False, "reason": "no --placo-python given"}
    else:
        block_ratios["fused min_norm / PlaCo"] = _ratio(raw, "step, min_norm, fused", PLACO_ROW)
        placo_info = {
            "measured": True,
            "ratio_fused_min_norm_over_placo": closed / by[PLACO_ROW]["median_us"],
            **placo.info,
        }
    return rows, {"raw_samples_s": raw, "block_ratios": block_ratios, "placo": placo_info}


def floor_key() -> str:
    return "kernel floor (the numpy step's Pinocchio calls)"


def _ratio(raw, a, b) -> list[float]:
    return [float(np.median(x) / np.median(y)) for x, y in zip(raw[a], raw[b], strict=True)]


def print_placo(info: dict) -> None:
    """PlaCo's versions and the checks of its solution."""
    qp = info["check"]["qp"]
    print(
        f"PlaCo {info['placo']} (pin {info['pin']}, Python {info['python']}): fused min_norm "
        f"/ PlaCo = {info['ratio_fused_min_norm_over_placo']:.2f}; its QP: "
        f"{qp['variables']} variables, {qp['fixed_variables']} fixed and "
        f"{qp['determined_variables']} eliminated by its hard equalities, "
        f"{qp['free_variables']} free, {qp['inequalities']} inequalities"
    )
    for name in ("as_is", "closures_corrected"):
        check, oracle = info["check"][name], info["oracle"][name]
        track = check["tracking"]
        print(
            f"  PlaCo {name.replace('_', ' ')}: solved {check['success']}, torques finite "
            f"{check['torques_finite']}; loops' acceleration residual "
            f"{oracle['closure_acceleration_residual']:.1e} m/s^2; torques "
            f"{np.round(oracle['placo_torques_Nm'], 4)} Nm, pcontrol's minimum-norm inverse "
            f"dynamics of its accelerations {np.round(oracle['pcontrol_min_norm_torques_Nm'], 4)}"
            f" (max difference {oracle['max_torque_difference_Nm']:.1e}); tracking "
            f"{track['steps']} x {track['dt_s'] * 1e3:g} ms: end-effector error "
            f"{track['first_error_m'] * 1e3:.3f} -> {track['last_error_m'] * 1e3:.4f} mm, loops "
            f"within {track['max_closure_error_m'] * 1e3:.3f} mm, all solved and finite "
            f"{track['all_solved_finite']}"
        )


def main() -> None:
    p = parser(__doc__.splitlines()[0])
    p.add_argument(
        "--placo-python",
        default=None,
        metavar="PATH",
        help="the Python of an environment with placo installed: adds PlaCo's whole step",
    )
    args = p.parse_args()
    rows, extra = measure(args.quick, args.placo_python)
    shown = rows
    if not extra["placo"]["measured"]:
        shown = [*rows, {"what": f"{PLACO_ROW}: not measured (--placo-python PATH)"}]
    print(
        table(
            shown,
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
    if extra["placo"]["measured"]:
        print_placo(extra["placo"])
    write_json(
        args.json,
        {"benchmark": "controller_step", "quick": args.quick, "step": rows, **extra},
    )


if __name__ == "__main__":
    main()
