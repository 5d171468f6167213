"""Cost of one controller step, by stage, against its Pinocchio kernel floor; simulator speed.

The step (measured state to torques) of the adaptive hybrid controller on the seed robot,
timed whole and stage by stage (the stages call the same methods, in the same order, as
``AdaptiveHybridController.step``), for each redistribution; its kernel floor is the
Pinocchio calls that the step needs, timed alone in the same run; the ratio step / floor
says how much the Python layers cost. Then the simulator's speed (simulated seconds per
wall second) with the reduced plant and with pcontrol's ``pin.constraintDynamics`` plant,
against a minimal loop written directly on ``pin.constraintDynamics`` with the same RK4
step and the same controller.

    python benchmarks/controller_step.py [--quick] [--json PATH]
"""

from __future__ import annotations

import time

import numpy as np
import pinocchio as pin
from _common import parser, samples, stats, table, write_json

import pcontrol
from pcontrol.distribution import DistributionProblem


def setup(distribution: str = "min_norm", **options):
    robot = pcontrol.load_robot("redundant_2dof")
    traj = pcontrol.paper_trajectory()
    wrong = pcontrol.perturb_parameters(robot.model, relative_error=0.1)
    ctrl = pcontrol.AdaptiveHybridController(
        robot, traj, wrong, distribution=distribution, **options
    )
    # a state on the reference at the time of the steps (t = 0.1 s), 1 mrad off: a tracking
    # step with the limits inactive, as all along the paper's scenario
    ref = traj(0.1)
    state = robot.reduced_state(ref.position + 1e-3, ref.velocity)
    force = pcontrol.forward_dynamics(state, np.zeros(3)).multipliers
    return robot, ctrl, state, force


def kernel_floor(robot, state) -> callable:
    """The Pinocchio calls one step makes, alone (same arguments, no Python around them)."""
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


def stages(robot, ctrl, state0, force, t=0.1):
    """Callables reproducing AdaptiveHybridController.step stage by stage.

    Each stage's callable runs it on a state prepared like the step prepares it; the
    dictionary's order is the step's order.
    """
    cfg = ctrl.cfg
    q, v = state0.q, state0.v
    x = ctrl.internal_state
    n_p = robot.parameters.size
    p_hat, e_f = x[:n_p], x[n_p:]

    def fresh():
        return robot.state(q, v, data=cfg.data)

    s = fresh()
    s.check_singularity(cfg.thresholds)
    ref = ctrl._reference(t)
    lam_d = cfg.force_law.desired_at(t, robot.k)
    basis = s.commandable_forces
    e_f_dot = cfg.A_f @ e_f + basis @ (basis.T @ (force - lam_d))
    u, a_ref, _, _, _ = ctrl._motion(s, ref, p_hat, e_f, e_f_dot)
    problem = ctrl._problem(s, u, a_ref, p_hat, e_f, lam_d)

    def force_filter():
        st = fresh()
        b = st.commandable_forces
        return cfg.A_f @ e_f + b @ (b.T @ (force - lam_d))

    def singularity():
        st = fresh()
        st.check_singularity(cfg.thresholds)

    def problem_build():
        return DistributionProblem.build(
            s.J_a,
            u,
            robot.torque_lower,
            robot.torque_upper,
            cfg.W,
            None,
            None,
            svd=s.J_a_svd,
            trusted=True,
        )

    return {
        "state (kinematics, A, J, Jdot)": fresh,
        "singularity check (+SVD of J_a)": lambda: (singularity(), None)[1],
        "reference sample": lambda: ctrl._reference(t),
        "force filter (commandable forces)": force_filter,
        "motion law (regressor, u, adaptation)": lambda: ctrl._motion(s, ref, p_hat, e_f, e_f_dot),
        "problem build": problem_build,
        "redistribution": lambda: cfg.distributor(problem),
    }, fresh


def step_costs(quick: bool) -> tuple[list[dict], dict]:
    repeat, number = (30, 20) if quick else (200, 50)
    rows, raw = [], {}
    robot, ctrl, state, force = setup()
    floor = samples(kernel_floor(robot, state), repeat=repeat, number=number)
    floor_us = stats(floor)["median_us"]
    raw["kernel_floor"] = floor
    rows.append({"what": "kernel floor (Pinocchio calls alone)", **stats(floor), "ratio": 1.0})
    stage_funcs, _ = stages(robot, ctrl, state, force)
    state_us = None
    for name, func in stage_funcs.items():
        t = samples(func, repeat=repeat, number=number)
        st = stats(t)
        if name.startswith("state"):
            state_us = st["median_us"]
        elif name.startswith(("singularity", "force filter")):  # they include a fresh state
            t = t - state_us * 1e-6
            st = stats(t)
        raw[f"stage: {name}"] = t
        rows.append({"what": f"  stage: {name}", **st, "ratio": st["median_us"] / floor_us})
    for label, dist, opts in (
        ("step, min_norm", "min_norm", {}),
        ("step, exact_bounded", "exact_bounded", {}),
        ("step, qp osqp in place", "qp", {"distribution_options": {"in_place": True}}),
        ("step, qp osqp (qpsolvers)", "qp", {}),
        ("step, qp daqp (qpsolvers)", "qp", {"distribution_options": {"solver": "daqp"}}),
    ):
        _, c, s, f = setup(dist, **opts)
        x0 = c.internal_state

        def one_step(c=c, s=s, f=f, x0=x0):
            # the same step every time: the estimates are put back (repeated at a frozen
            # state the law would keep adapting until the limits bind)
            c._x = x0
            c.step(0.1, s.q, s.v, f)

        t = samples(one_step, repeat=repeat, number=max(1, number // 5))
        raw[label] = t
        rows.append({"what": label, **stats(t), "ratio": stats(t)["median_us"] / floor_us})
    closed = next(r for r in rows if r["what"] == "step, min_norm")["median_us"]
    for r in rows:
        if r["what"].startswith("step"):
            r["vs_closed_form"] = r["median_us"] / closed
    return rows, raw


def direct_pinocchio_loop(robot, ctrl, duration, h):
    """A minimal simulation written directly on pin.constraintDynamics: RK4 at h, ZOH control."""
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
    start = robot.reduced_state(
        ctrl.cfg.trajectory(0.0).position, ctrl.cfg.trajectory(0.0).velocity
    )
    q, v = start.q.copy(), start.v.copy()
    S = robot.S
    substeps = round(ctrl.period / h)
    ctrl.reset()

    def acc(qq, vv, tau):
        return pin.constraintDynamics(model, data, qq, vv, tau, cms, cds, prox)

    for k in range(round(duration / ctrl.period)):
        out = ctrl.step(k * ctrl.period, q, v, None)
        tau = S @ out.tau_a
        for _ in range(substeps):
            a1 = acc(q, v, tau)
            v2 = v + 0.5 * h * a1
            a2 = acc(pin.integrate(model, q, 0.5 * h * v), v2, tau)
            v3 = v + 0.5 * h * a2
            a3 = acc(pin.integrate(model, q, 0.5 * h * v2), v3, tau)
            v4 = v + h * a3
            a4 = acc(pin.integrate(model, q, h * v3), v4, tau)
            q = pin.integrate(model, q, h / 6 * (v + 2 * v2 + 2 * v3 + v4))
            v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q


def simulator_speed(quick: bool) -> list[dict]:
    duration = 0.5 if quick else 5.0
    rows = []
    for label, kind in (
        ("pcontrol Simulator, reduced plant (RK4 1 ms, re-assembly)", "reduced"),
        ("pcontrol Simulator, pin.constraintDynamics plant", "constraint_dynamics"),
        ("direct loop on pin.constraintDynamics (RK4 1 ms)", "direct"),
    ):
        robot, ctrl, _, _ = setup()
        start = time.perf_counter()
        if kind == "direct":
            direct_pinocchio_loop(robot, ctrl, duration, 1e-3)
        else:
            pcontrol.Simulator(robot, ctrl, plant_model=kind).run(duration, check=False)
        wall = time.perf_counter() - start
        rows.append({"what": label, "wall_s": wall, "sim_per_wall": duration / wall})
    base = rows[-1]["sim_per_wall"]
    for r in rows:
        r["vs_direct"] = r["sim_per_wall"] / base
    return rows


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    rows, raw = step_costs(args.quick)
    print(
        table(
            rows,
            [
                ("what", "controller step (redundant_2dof)", "s"),
                ("median_us", "median us", ".1f"),
                ("p90_us", "p90 us", ".1f"),
                ("max_us", "max us", ".1f"),
                ("ratio", "x floor", ".1f"),
                ("vs_closed_form", "x min_norm step", ".2f"),
            ],
        )
    )
    sim = simulator_speed(args.quick)
    print()
    print(
        table(
            sim,
            [
                ("what", "simulator", "s"),
                ("wall_s", "wall s", ".2f"),
                ("sim_per_wall", "sim s / wall s", ".3f"),
                ("vs_direct", "x direct loop", ".2f"),
            ],
        )
    )
    write_json(
        args.json,
        {
            "benchmark": "controller_step",
            "quick": args.quick,
            "step": rows,
            "simulator": sim,
            "raw_samples_s": raw,
        },
    )


if __name__ == "__main__":
    main()
