"""PlaCo's whole control step on the seed robot, timed in blocks (run by PlaCo's Python).

``controller_step.py --placo-python PATH`` starts this script with ``PATH`` (an interpreter
with ``placo`` installed: PlaCo pins a Pinocchio 3 that cannot live beside pcontrol's
Pinocchio 4, so it has its own environment) and talks to it over stdin/stdout, one JSON
object per line:

1. the parent sends the setup: the URDF, the actuation, the closures, the measured state in
   pcontrol's joint order, the end-effector target (and a sampled target trajectory for
   the check), the gains and the block sizes;
2. the worker builds the problem, checks it and answers ``{"kind": "ready", ...}``;
3. each ``{"kind": "block"}`` is answered with ``{"kind": "samples", "seconds": [...]}``
   (per-call times, each the mean of ``number`` calls), so that the parent can interleave
   these blocks with its own; ``{"kind": "quit"}`` or the end of stdin ends the worker.

The problem (PlaCo's way of closing chains, its documentation's "Handling loop closures"):
a ``DynamicsSolver`` with the floating base masked, one hard relative position task per
loop (masked to the loop's rows) with a task contact (its closure force), a hard zero-torque
task on the passive joints, the torque limits, and a soft position task on the end
effector (masked to the plane) with feed-forward velocity and acceleration. One step is
what a torque-producing control period needs: set the measured state, update the
kinematics, set the targets, solve the QP (no integration) and read the torques.

Only ``numpy`` and ``placo`` are imported here (not pcontrol, not the benchmarks' helpers).
"""

from __future__ import annotations

import importlib.metadata
import json
import sys
import time

import numpy as np
import placo


def send(payload: dict) -> None:
    """One JSON line to the parent (the only output of this script on stdout)."""
    sys.stdout.write(json.dumps(payload) + "\n")
    sys.stdout.flush()


class PlacoStep:
    """The seed robot in PlaCo, its control problem and one step (see the module)."""

    def __init__(self, setup: dict) -> None:
        robot = placo.RobotWrapper(setup["urdf"], placo.Flags.ignore_collisions)
        robot.set_gravity(np.asarray(setup["gravity"], dtype=float))
        for joint, inertia in setup["rotor_inertia"].items():
            robot.set_rotor_inertia(joint, float(inertia))
        names = list(robot.model.names)[2:]  # universe, the floating base, then the joints
        if names != setup["joints"]:
            raise ValueError(f"PlaCo's joints {names} are not pcontrol's {setup['joints']}")
        solver = placo.DynamicsSolver(robot)
        solver.mask_fbase(True)
        solver.dt = float(setup["period"])
        solver.enable_torque_limits(True)
        for joint, limit in setup["torque_limits"].items():
            solver.set_torque_limit(joint, float(limit))
        # the passive joints' torques are zeroed by a hard task below; their URDF effort
        # (0) would add the box 0 <= tau <= 0 to the QP, with which PlaCo's solution is
        # not its optimum (and infeasible once the closures are corrected): a box that
        # never binds instead
        for joint in setup["passive"]:
            solver.set_torque_limit(joint, max(setup["torque_limits"].values()))
        self.closures, self.frames = [], []
        for frame1, frame2, axes in setup["closures"]:
            task = solver.add_relative_position_task(frame1, frame2, np.zeros(3))
            task.mask.set_axises(axes)
            task.configure(f"closure {frame1}-{frame2}", "hard")
            solver.add_task_contact(task)
            self.closures.append(task)
            self.frames.append((frame1, frame2))
        passive = solver.add_torque_task()
        for joint in setup["passive"]:
            passive.set_torque(joint, 0.0)
        passive.configure("passive joints", "hard")
        frame = setup["frame"]
        self.effector = solver.add_position_task(frame, np.zeros(3))
        self.effector.mask.set_axises(setup["frame_axes"])
        self.effector.configure(frame, "soft", 1.0)
        self.effector.kp = float(setup["kp"])
        self.effector.kd = float(setup["kd"])
        self.robot, self.solver = robot, solver
        # the measured state in PlaCo's layout (floating base at the identity, then the
        # joints): the arrays a driver would fill in place
        base_q, base_v = np.array([0, 0, 0, 0, 0, 0, 1.0]), np.zeros(6)
        self.q = np.concatenate([base_q, setup["q"]])
        self.qd = np.concatenate([base_v, setup["v"]])
        self.target = tuple(np.asarray(x, dtype=float) for x in setup["target"])
        self.actuated = [6 + names.index(j) for j in setup["actuated"]]

    def step(self):
        """One control period: state, kinematics, targets, QP; the result and its torques."""
        robot, task = self.robot, self.effector
        robot.state.q = self.q
        robot.state.qd = self.qd
        robot.update_kinematics()
        task.target_world, task.dtarget_world, task.ddtarget_world = self.target
        result = self.solver.solve(False)
        if not result.success:
            raise RuntimeError("PlaCo's QP failed")
        self.tau = result.tau  # the torques, as a numpy array: what the period produces
        return result

    def fix_closures(self, on: bool) -> None:
        """Correct (or not) the velocity-product term of PlaCo's loop-closing tasks.

        PlaCo (0.10.2) takes, in the relative position task's acceleration
        ``J qdd + e``, the angular rows of the frames' Jacobian time variations where the
        relative linear acceleration needs their linear rows (so its loops are closed at
        the acceleration level only at rest). The task's ``ddtarget`` enters the same
        right-hand side: setting it to the difference of the two makes the constraint
        exact. Only the checks use this (the timed step is PlaCo's own, unchanged).
        """
        robot = self.robot
        for task, (frame1, frame2) in zip(self.closures, self.frames, strict=True):
            if not on:
                task.ddtarget = np.zeros(3)
                continue
            lwa = "local_world_aligned"
            dj = robot.frame_jacobian_time_variation(frame2, lwa)
            dj -= robot.frame_jacobian_time_variation(frame1, lwa)
            rotation = robot.get_T_world_frame(frame1)[:3, :3]
            task.ddtarget = rotation.T @ ((dj[3:] - dj[:3]) @ robot.state.qd)

    def solution(self, corrected: bool) -> dict:
        """The solution at the measured state."""
        robot, task = self.robot, self.effector
        robot.state.q, robot.state.qd = self.q.copy(), self.qd.copy()
        robot.update_kinematics()
        self.fix_closures(corrected)
        task.target_world, task.dtarget_world, task.ddtarget_world = self.target
        result = self.solver.solve(False)
        self.fix_closures(False)
        return {
            "success": bool(result.success),
            "qdd": result.qdd.tolist(),
            "tau_actuated": result.tau[self.actuated].tolist(),
            "torques_finite": bool(np.all(np.isfinite(result.tau))),
            "effector_error_m": float(np.linalg.norm(task.error)),
            "closure_error_m": max(float(np.abs(c.error).max()) for c in self.closures),
        }

    def tracking(self, track: dict, corrected: bool) -> dict:
        """Tracking from the measured state, PlaCo integrating its accelerations."""
        robot, task, solver = self.robot, self.effector, self.solver
        robot.state.q, robot.state.qd = self.q.copy(), self.qd.copy()
        period, solver.dt = solver.dt, float(track["dt"])
        errors, closure, finite = [], 0.0, True
        for p, dp, ddp in zip(track["p"], track["dp"], track["ddp"], strict=True):
            robot.update_kinematics()
            self.fix_closures(corrected)
            task.target_world = np.asarray(p)
            task.dtarget_world = np.asarray(dp)
            task.ddtarget_world = np.asarray(ddp)
            result = solver.solve(True)  # integrates the accelerations over dt
            finite = finite and bool(result.success) and bool(np.all(np.isfinite(result.tau)))
            errors.append(float(np.linalg.norm(task.error)))
            closure = max(closure, *(float(np.abs(c.error).max()) for c in self.closures))
        solver.dt = period
        self.fix_closures(False)
        return {
            "steps": len(errors),
            "dt_s": float(track["dt"]),
            "first_error_m": errors[0],
            "last_error_m": errors[-1],
            "max_error_m": max(errors),
            "max_closure_error_m": closure,
            "error_every_10_steps_m": errors[::10],
            "all_solved_finite": finite,
        }

    def check(self, track: dict) -> dict:
        """Solution and tracking, PlaCo as it is and with its closures corrected."""
        self.step()
        problem = self.solver.problem
        out: dict = {
            "qp": {
                # 12 accelerations (a floating base, masked, and the joints) and 4
                # closure forces; PlaCo fixes the masked ones, eliminates its other hard
                # equalities (a QR), and solves a QP in the free variables
                "variables": problem.n_variables,
                "fixed_variables": problem.fixed_variables,
                "determined_variables": problem.determined_variables,
                "free_variables": problem.free_variables,
                "inequalities": problem.n_inequalities,
                "regularization": problem.regularization,
                "torque_cost": self.solver.torque_cost,
            }
        }
        for name, corrected in (("as_is", False), ("closures_corrected", True)):
            out[name] = {
                **self.solution(corrected),
                "tracking": self.tracking(track, corrected),
            }
        return out


def samples(func, repeat: int, number: int, warmup: int = 3) -> list[float]:
    """Per-call times [s]: ``repeat`` samples, each the mean of ``number`` calls."""
    for _ in range(warmup):
        func()
    out, clock = [], time.perf_counter
    for _ in range(repeat):
        start = clock()
        for _ in range(number):
            func()
        out.append((clock() - start) / number)
    return out


def main() -> None:
    setup = json.loads(sys.stdin.readline())
    step = PlacoStep(setup)
    check = step.check(setup["track"])
    send(
        {
            "kind": "ready",
            "placo": importlib.metadata.version("placo"),
            "pin": importlib.metadata.version("pin"),
            "python": sys.version.split()[0],
            "check": check,
        }
    )
    for line in sys.stdin:
        message = json.loads(line)
        if message["kind"] == "quit":
            break
        send({"kind": "samples", "seconds": samples(step.step, setup["repeat"], setup["number"])})


if __name__ == "__main__":
    main()
