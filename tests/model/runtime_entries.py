"""The entry points of the model-side catalogue (tests/model/test_runtime_inputs_model.py).

One :class:`runtime_catalogue.Entry` per argument of every public function, method and
constructor of the model, distribution, loading, robots, identification and trajectory
layers, each called with the others valid (the seed robot, the paper's trajectory, a small
redistribution problem, a short logged run).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

import pcontrol
import pcontrol.distribution as dist
import pcontrol.robots as robots
from pcontrol.identification import as_run, dynamic_rows, energy_rows, physical_fit
from pcontrol.identification.excitation import FourierTrajectory
from pcontrol.model import ClosureKinematics, physical_steps
from pcontrol.trajectory import check_time

from runtime_catalogue import Entry

ROBOT = pcontrol.load_robot("redundant_2dof")
P = ROBOT.parameters
STATE = ROBOT.reduced_state([1.0, 2.0], [0.1, -0.1])
Q, V = STATE.q, STATE.v
N, M, NA, K, NQ = ROBOT.n, ROBOT.m, ROBOT.n_a, ROBOT.k, ROBOT.nq
TRAJ = pcontrol.paper_trajectory()
TAU_A = np.array([0.1, -0.1, 0.05])
J_A = STATE.J_a
U = np.array([0.1, 0.2])
SOLVER = pcontrol.PinocchioConstraintSolver(ROBOT)
TOLERANCE = pcontrol.ClosureTolerance()
HOME_FRAME = ROBOT.frame_placement(ROBOT.home, "end_effector")
XY = np.array(HOME_FRAME.translation[:2])
FOLDER = Path(tempfile.mkdtemp(prefix="pcontrol-catalogue-"))


def _plain_five_bar() -> Path:
    """The five-bar's URDF without its pcontrol:closed_chain (closures given in code)."""
    text = (pcontrol.robots.robot_directory() / "five_bar.urdf").read_text()
    start = text.index("<pcontrol:closed_chain>")
    end = text.index("</pcontrol:closed_chain>") + len("</pcontrol:closed_chain>")
    path = FOLDER / "plain.urdf"
    path.write_text(text[:start] + text[end:])
    return path


PLAIN = _plain_five_bar()
FIVE_BAR = pcontrol.robots.robot_directory() / "five_bar.urdf"
LOOP = pcontrol.LoopClosure("loop12", "tip1", "tip2", rows=("x", "y"))
CLOSURES = ROBOT.kinematics.selected()


def _in_folder(function: Any, *args: Any) -> Any:
    """``function(*args)`` run in a new temporary folder (relative paths land there)."""
    here = os.getcwd()
    os.chdir(tempfile.mkdtemp(dir=FOLDER))
    try:
        return function(*args)
    finally:
        os.chdir(here)


def _problem(**kw: Any) -> pcontrol.DistributionProblem:
    args = {"J_a": J_A, "u": U, "lower": -np.ones(NA), "upper": np.ones(NA), **kw}
    return pcontrol.DistributionProblem.build(**args)


PROBLEM = _problem()


def _robot(**kw: Any) -> pcontrol.Robot:
    args = {
        "model": ROBOT.model,
        "closures": ROBOT.kinematics.selected(),
        "actuated_joints": ROBOT.actuated_joints,
        "home": ROBOT.home,
        **kw,
    }
    return pcontrol.Robot(
        args.pop("model"), args.pop("closures"), args.pop("actuated_joints"), **args
    )


def _run() -> dict[str, np.ndarray]:
    """A short logged run of the seed robot: 30 samples of the paper's motion."""
    t = np.arange(30) * 0.01
    q, theta_dot = [], []
    for ti in t:
        ref = TRAJ(ti)
        q.append(ROBOT.reduced_state(ref.position, ref.velocity).q)
        theta_dot.append(ref.velocity)
    tau = 0.1 * np.random.default_rng(0).standard_normal((t.size, NA))
    return {"t": t, "q": np.array(q), "theta_dot": np.array(theta_dot), "tau_a": tau}


RUN = _run()
IDENT = pcontrol.identify(RUN, ROBOT, physical=False)


def _identify(**kw: Any) -> Any:
    args = {"results": RUN, "robot": ROBOT, "physical": False, **kw}
    return pcontrol.identify(args.pop("results"), args.pop("robot"), **args)


CHECKED_RUN = as_run(RUN, ROBOT)
# the physical fit's inputs as identify computes them (base map, base parameters, R)
FIT_RANK = IDENT.rank
FIT_R = np.linalg.qr(np.random.default_rng(1).standard_normal((40, FIT_RANK)))[1]


def _physical_fit(**kw: Any) -> Any:
    args = {
        "robot": ROBOT,
        "base_map": IDENT.base_map,
        "base": IDENT.base_parameters,
        "R": FIT_R,
        "prior": P,
        "scales": pcontrol.parameter_scales(ROBOT.model),
        **kw,
    }
    return physical_fit(
        args.pop("robot"),
        args.pop("base_map"),
        args.pop("base"),
        args.pop("R"),
        args.pop("prior"),
        args.pop("scales"),
        **args,
    )


def _run_with(**arrays: Any) -> Any:
    return pcontrol.identify({**RUN, **arrays}, ROBOT, physical=False)


TASK = pcontrol.TaskSpace(ROBOT, "end_effector", plane="xy")
XY_TRAJ = pcontrol.Sinusoid(XY, [0.005, 0.005], [3.0, 4.0])
TASK_TRAJ = pcontrol.TaskSpaceTrajectory(ROBOT, TASK, XY_TRAJ)
POSES = pcontrol.PoseTrajectory.sinusoid(HOME_FRAME, [0.01] * 6, [1.0] * 6)


def _task_traj(**kw: Any) -> Any:
    args = {"robot": ROBOT, "task": TASK, "target": XY_TRAJ, **kw}
    return pcontrol.TaskSpaceTrajectory(
        args.pop("robot"), args.pop("task"), args.pop("target"), **args
    )


def _task_samples(**kw: Any) -> Any:
    args = {"times": [0.0, 0.5, 1.0], "poses": [XY, XY + 0.001, XY], **kw}
    return pcontrol.TaskSpaceTrajectory.from_samples(
        ROBOT, "end_effector", args.pop("times"), args.pop("poses"), plane="xy", **args
    )


LEGS_PIVOTS = robots.regular_pivots(3, 0.3, (0.0, 0.0), np.pi)
PLATFORM_PIVOTS = robots.regular_pivots(3, 0.35, (0.0, 0.0), -np.pi / 2 - 5 * np.pi / 18)
PLATFORM_POINTS = robots.regular_pivots(3, 0.1, (0.0, 0.0), -np.pi / 2)


def _legs_urdf(**kw: Any) -> str:
    return robots.planar_legs_urdf(kw.pop("pivots", LEGS_PIVOTS), **kw)


def _platform_urdf(**kw: Any) -> str:
    return robots.planar_platform_urdf(
        kw.pop("pivots", PLATFORM_PIVOTS), kw.pop("platform_points", PLATFORM_POINTS), **kw
    )


def _entries(prefix: str, call: Any, arguments: dict[str, int | None]) -> list[Entry]:
    """One entry per keyword argument of ``call`` (size: the valid vector length)."""
    return [
        Entry(f"{prefix}:{arg}", lambda x, arg=arg: call(**{arg: x}), size)
        for arg, size in arguments.items()
    ]


# ---------------------------------------------------------------------- trajectories
TRAJECTORY_ENTRIES = [
    Entry("Sinusoid:offset", lambda x: pcontrol.Sinusoid(x, [0.1, 0.1], [1, 2]), M),
    Entry("Sinusoid:amplitude", lambda x: pcontrol.Sinusoid([1, 2], x, [1, 2]), M),
    Entry("Sinusoid:frequency", lambda x: pcontrol.Sinusoid([1, 2], [0.1, 0.1], x), M),
    Entry("Sinusoid:phase", lambda x: pcontrol.Sinusoid([1, 2], [0.1, 0.1], [1, 2], x), M),
    Entry("Sinusoid.__call__:t", lambda x: TRAJ(x)),
    Entry("check_time:t", lambda x: check_time(x)),
    Entry("Polynomial:coefficients", lambda x: pcontrol.Polynomial(x)),
    Entry("Polynomial:t0", lambda x: pcontrol.Polynomial([[0.0], [1.0]], t0=x)),
    Entry("Polynomial:t_end", lambda x: pcontrol.Polynomial([[0.0], [1.0]], t_end=x)),
    Entry("Polynomial.__call__:t", lambda x: pcontrol.Polynomial([[0.0], [1.0]])(x)),
    Entry("Polynomial.quintic:start", lambda x: pcontrol.Polynomial.quintic(x, [1, 2], 1.0), M),
    Entry("Polynomial.quintic:goal", lambda x: pcontrol.Polynomial.quintic([1, 2], x, 1.0), M),
    Entry("Polynomial.quintic:duration", lambda x: pcontrol.Polynomial.quintic([1], [2], x)),
    Entry("Polynomial.quintic:t0", lambda x: pcontrol.Polynomial.quintic([1], [2], 1.0, x)),
    Entry("SampledTrajectory:times", lambda x: pcontrol.SampledTrajectory(x, [[0.0], [1.0]]), 2),
    Entry("SampledTrajectory:positions", lambda x: pcontrol.SampledTrajectory([0, 1], x)),
    Entry(
        "SampledTrajectory:boundary",
        lambda x: pcontrol.SampledTrajectory([0, 1], [[0.0], [1.0]], boundary=x),
    ),
    Entry(
        "SampledTrajectory.__call__:t",
        lambda x: pcontrol.SampledTrajectory([0, 1], [[0.0], [1.0]])(x),
    ),
]

# ---------------------------------------------------------------------- description
ROBOT_ENTRIES = [
    Entry("Robot:model", lambda x: _robot(model=x)),
    Entry("Robot:closures", lambda x: _robot(closures=x)),
    Entry("Robot:actuated_joints", lambda x: _robot(actuated_joints=x)),
    *_entries(
        "Robot",
        _robot,
        {
            "independent_joints": None,
            "torque_limits": NA,
            "armature": NA,
            "home": NQ,
            "gravity": 3,
            "name": None,
            "singularity": None,
            "source": None,
            "variants": None,
            "reference": None,
            "closure_tolerance": None,
        },
    ),
    Entry("Robot:options", lambda x: _robot(bogus=x), argument="bogus"),
    Entry("LoopClosure:name", lambda x: pcontrol.LoopClosure(x, "a", "b")),
    Entry("LoopClosure:frame1", lambda x: pcontrol.LoopClosure("c", x, "b")),
    Entry("LoopClosure:frame2", lambda x: pcontrol.LoopClosure("c", "a", x)),
    Entry("LoopClosure:kind", lambda x: pcontrol.LoopClosure("c", "a", "b", kind=x)),
    Entry("LoopClosure:rows", lambda x: pcontrol.LoopClosure("c", "a", "b", rows=x)),
    Entry("SingularityThresholds:warn", lambda x: pcontrol.SingularityThresholds(warn=x)),
    Entry("SingularityThresholds:error", lambda x: pcontrol.SingularityThresholds(error=x)),
    Entry("SingularityThresholds.check:kind", lambda x: ROBOT.singularity.check(x, 1.0)),
    Entry(
        "SingularityThresholds.check:condition",
        lambda x: ROBOT.singularity.check("actuation", x),
    ),
    *_entries(
        "ClosureTolerance",
        pcontrol.ClosureTolerance,
        {"warn": None, "error": None, "velocity_warn": None, "velocity_error": None},
    ),
    Entry("ClosureTolerance.check:residual", lambda x: TOLERANCE.check(x, 0.0)),
    # named velocity_residual when malformed, and as the velocity ("velocity residual
    # max |A v|", v) when above the tolerance
    Entry(
        "ClosureTolerance.check:velocity_residual",
        lambda x: TOLERANCE.check(0.0, x),
        argument="velocity",
    ),
    Entry("ClosureTolerance.check:where", lambda x: TOLERANCE.check(0.0, 0.0, x)),
    Entry(
        "ClosureTolerance.check:stacklevel",
        lambda x: TOLERANCE.check(0.0, 0.0, stacklevel=x),
    ),
    Entry("ClosureKinematics:model", lambda x: ClosureKinematics(x, CLOSURES, "here")),
    Entry("ClosureKinematics:closures", lambda x: ClosureKinematics(ROBOT.model, x, "here")),
    Entry("ClosureKinematics:where", lambda x: ClosureKinematics(ROBOT.model, CLOSURES, x)),
    Entry(
        "ClosureKinematics.constraint_models:kind",
        lambda x: ROBOT.kinematics.constraint_models(x),
    ),
    Entry("check_closure:robot", lambda x: pcontrol.check_closure(x, Q, V)),
    Entry("check_closure:q", lambda x: pcontrol.check_closure(ROBOT, x, V), NQ),
    Entry("check_closure:v", lambda x: pcontrol.check_closure(ROBOT, Q, x), N),
    Entry("check_closure:tolerance", lambda x: pcontrol.check_closure(ROBOT, Q, V, tolerance=x)),
    Entry("check_closure:data", lambda x: pcontrol.check_closure(ROBOT, Q, V, data=x)),
    Entry("Robot.with_parameters:p", lambda x: ROBOT.with_parameters(x), P.size),
    Entry("Robot.with_gravity:gravity", lambda x: ROBOT.with_gravity(x), 3),
    Entry("Robot.with_torque_limits:limits", lambda x: ROBOT.with_torque_limits(x), NA),
    Entry("Robot.with_independent_joints:joints", lambda x: ROBOT.with_independent_joints(x)),
    Entry("Robot.with_closure_tolerance:tolerance", lambda x: ROBOT.with_closure_tolerance(x)),
    Entry("Robot.q_index:joint", lambda x: ROBOT.q_index(x)),
    Entry("Robot.v_index:joint", lambda x: ROBOT.v_index(x)),
    Entry("Robot.frame_id:frame", lambda x: ROBOT.frame_id(x)),
    Entry("Robot.residual:q", lambda x: ROBOT.residual(x), NQ),
    Entry("Robot.frame_placement:q", lambda x: ROBOT.frame_placement(x, "end_effector"), NQ),
    Entry("Robot.frame_placement:frame", lambda x: ROBOT.frame_placement(Q, x)),
]

# ---------------------------------------------------------------------- assembly, states
ASSEMBLY_ENTRIES = [
    Entry("Robot.assemble:independent", lambda x: ROBOT.assemble(x), M),
    Entry("Robot.assemble:guess", lambda x: ROBOT.assemble([1.0, 2.0], x), NQ),
    Entry("Robot.assemble:tolerance", lambda x: ROBOT.assemble([1.0, 2.0], tolerance=x)),
    Entry("Robot.assemble:max_iterations", lambda x: ROBOT.assemble([1.0, 2.0], max_iterations=x)),
    Entry("Robot.assemble:max_step", lambda x: ROBOT.assemble([1.0, 2.0], max_step=x)),
    Entry("Robot.assemble:data", lambda x: ROBOT.assemble([1.0, 2.0], data=x)),
    Entry("Robot.actuator_compatibility:actuated", lambda x: ROBOT.actuator_compatibility(x), NA),
    Entry(
        "Robot.actuator_compatibility:guess",
        lambda x: ROBOT.actuator_compatibility(Q[ROBOT.qidx_a], x),
        NQ,
    ),
    Entry(
        "Robot.actuator_compatibility:tolerance",
        lambda x: ROBOT.actuator_compatibility(Q[ROBOT.qidx_a], tolerance=x),
    ),
    Entry(
        "Robot.actuator_compatibility:max_iterations",
        lambda x: ROBOT.actuator_compatibility(Q[ROBOT.qidx_a], max_iterations=x),
    ),
    Entry("Robot.assemble_actuated:actuated", lambda x: ROBOT.assemble_actuated(x), NA),
    Entry(
        "Robot.assemble_actuated:guess", lambda x: ROBOT.assemble_actuated(Q[ROBOT.qidx_a], x), NQ
    ),
    Entry(
        "Robot.assemble_actuated:tolerance",
        lambda x: ROBOT.assemble_actuated(Q[ROBOT.qidx_a], tolerance=x),
    ),
    Entry("Robot.state:q", lambda x: ROBOT.state(x, V), NQ),
    Entry("Robot.state:v", lambda x: ROBOT.state(Q, x), N),
    Entry("Robot.state:data", lambda x: ROBOT.state(Q, V, data=x)),
    Entry("Robot.state:closure_tolerance", lambda x: ROBOT.state(Q, V, closure_tolerance=x)),
    Entry("Robot.reduced_state:independent", lambda x: ROBOT.reduced_state(x, [0, 0]), M),
    Entry("Robot.reduced_state:independent_velocity", lambda x: ROBOT.reduced_state([1, 2], x), M),
    Entry("Robot.reduced_state:guess", lambda x: ROBOT.reduced_state([1, 2], [0, 0], x), NQ),
    Entry("Robot.reduced_state:data", lambda x: ROBOT.reduced_state([1, 2], [0, 0], data=x)),
    Entry("State:robot", lambda x: pcontrol.State(x, Q, V)),
    Entry("State:q", lambda x: pcontrol.State(ROBOT, x, V), NQ),
    Entry("State:v", lambda x: pcontrol.State(ROBOT, Q, x), N),
    Entry("State:data", lambda x: pcontrol.State(ROBOT, Q, V, data=x)),
    Entry("State:closure_tolerance", lambda x: pcontrol.State(ROBOT, Q, V, closure_tolerance=x)),
    Entry("State.check_closure:tolerance", lambda x: STATE.check_closure(x)),
    Entry("State.check_closure:stacklevel", lambda x: STATE.check_closure(stacklevel=x)),
    Entry("State.check_singularity:thresholds", lambda x: STATE.check_singularity(x)),
    Entry("State.damped:damping", lambda x: STATE.damped(x)),
    Entry("State.J_dot_times:w", lambda x: STATE.J_dot_times(x), M),
    Entry("State.generalized_torque:tau_a", lambda x: STATE.generalized_torque(x), NA),
    Entry("State.reduced_torque:tau_a", lambda x: STATE.reduced_torque(x), NA),
    Entry("State.multipliers:tau", lambda x: STATE.multipliers(x), N),
    Entry("State.constraint_force:tau", lambda x: STATE.constraint_force(x), N),
    Entry("State.regressor:v_r", lambda x: STATE.regressor(x, U), M),
    Entry("State.regressor:a_r", lambda x: STATE.regressor(U, x), M),
    Entry("State.regressor_full:w", lambda x: STATE.regressor_full(x, V), N),
    Entry("State.regressor_full:a", lambda x: STATE.regressor_full(V, x), N),
    Entry("State.reduced_inertia:p", lambda x: STATE.reduced_inertia(x), P.size),
]

# ---------------------------------------------------------------------- dynamics, parameters
DYNAMICS_ENTRIES = [
    Entry("forward_dynamics:state", lambda x: pcontrol.forward_dynamics(x, TAU_A)),
    Entry("forward_dynamics:tau_a", lambda x: pcontrol.forward_dynamics(STATE, x), NA),
    Entry("forward_dynamics:tau", lambda x: pcontrol.forward_dynamics(STATE, tau=x), N),
    Entry("constraint_dynamics:robot", lambda x: pcontrol.constraint_dynamics(x, Q, V, 0 * V)),
    Entry("constraint_dynamics:q", lambda x: pcontrol.constraint_dynamics(ROBOT, x, V, 0 * V), NQ),
    Entry("constraint_dynamics:v", lambda x: pcontrol.constraint_dynamics(ROBOT, Q, x, 0 * V), N),
    Entry("constraint_dynamics:tau", lambda x: pcontrol.constraint_dynamics(ROBOT, Q, V, x), N),
    Entry("constraint_dynamics:mu", lambda x: pcontrol.constraint_dynamics(ROBOT, Q, V, V, mu=x)),
    Entry(
        "constraint_dynamics:settings",
        lambda x: pcontrol.constraint_dynamics(ROBOT, Q, V, V, bogus=x),
        argument="bogus",
    ),
    Entry("PinocchioConstraintSolver:robot", lambda x: pcontrol.PinocchioConstraintSolver(x)),
    *_entries(
        "PinocchioConstraintSolver",
        lambda **kw: pcontrol.PinocchioConstraintSolver(ROBOT, **kw),
        {"mu": None, "accuracy": None, "max_iterations": None, "baumgarte": 2},
    ),
    Entry("PinocchioConstraintSolver.__call__:q", lambda x: SOLVER(x, V, 0 * V), NQ),
    Entry("PinocchioConstraintSolver.__call__:v", lambda x: SOLVER(Q, x, 0 * V), N),
    Entry("PinocchioConstraintSolver.__call__:tau", lambda x: SOLVER(Q, V, x), N),
    Entry("perturb_parameters:model", lambda x: pcontrol.perturb_parameters(x)),
    Entry("perturb_parameters:p", lambda x: pcontrol.perturb_parameters(ROBOT.model, x), P.size),
    *_entries(
        "perturb_parameters",
        lambda **kw: pcontrol.perturb_parameters(ROBOT.model, **kw),
        {"relative_error": None, "seed": None, "armature": None},
    ),
    Entry("parameter_scales:model", lambda x: pcontrol.parameter_scales(x)),
    Entry("parameter_scales:p", lambda x: pcontrol.parameter_scales(ROBOT.model, x), P.size),
    Entry("parameter_scales:floor", lambda x: pcontrol.parameter_scales(ROBOT.model, floor=x)),
    Entry("physical_consistency:model", lambda x: pcontrol.physical_consistency(x, P)),
    Entry(
        "physical_consistency:p", lambda x: pcontrol.physical_consistency(ROBOT.model, x), P.size
    ),
    Entry(
        "physical_consistency:tolerance",
        lambda x: pcontrol.physical_consistency(ROBOT.model, P, tolerance=x),
    ),
    Entry("physical_steps:model", lambda x: physical_steps(x, P[None])),
    Entry("physical_steps:P", lambda x: physical_steps(ROBOT.model, x), P.size),
    Entry("physical_steps:tolerance", lambda x: physical_steps(ROBOT.model, P[None], x)),
    Entry("link_parameters:model", lambda x: pcontrol.link_parameters(x)),
    Entry("link_parameters:p", lambda x: pcontrol.link_parameters(ROBOT.model, x), P.size),
    Entry("parameters_from_links:model", lambda x: pcontrol.parameters_from_links(x, LINKS)),
    Entry("parameters_from_links:links", lambda x: pcontrol.parameters_from_links(ROBOT.model, x)),
    Entry(
        "parameters_from_links:armature",
        lambda x: pcontrol.parameters_from_links(ROBOT.model, LINKS, x),
        N,
    ),
]
LINKS = pcontrol.link_parameters(ROBOT.model)

# ---------------------------------------------------------------------- task space, MJCF
TASK_ENTRIES = [
    Entry("TaskSpace:robot", lambda x: pcontrol.TaskSpace(x, "end_effector", plane="xy")),
    Entry("TaskSpace:frame", lambda x: pcontrol.TaskSpace(ROBOT, x, plane="xy")),
    Entry("TaskSpace:plane", lambda x: pcontrol.TaskSpace(ROBOT, "end_effector", plane=x)),
    Entry(
        "TaskSpace:components",
        lambda x: pcontrol.TaskSpace(ROBOT, "end_effector", plane="xy", components=x),
    ),
    Entry("TaskSpace.pose:placement", lambda x: TASK.pose(x)),
    Entry("TaskSpace.target:value", lambda x: TASK.target(x), M, argument="target pose"),
    Entry("TaskSpace.rates:value", lambda x: TASK.rates(x, "rates"), M, argument="rates"),
    Entry("TaskSpace.rates:name", lambda x: TASK.rates([0.1, 0.2], x)),
    Entry("TaskSpaceTrajectory:robot", lambda x: _task_traj(robot=x)),
    Entry("TaskSpaceTrajectory:task", lambda x: _task_traj(task=x)),
    Entry("TaskSpaceTrajectory:target", lambda x: _task_traj(target=x)(0.1)),
    *_entries(
        "TaskSpaceTrajectory",
        _task_traj,
        {
            "guess": NQ,
            "start_time": None,
            "max_time_step": None,
            "tolerance": None,
            "max_iterations": None,
        },
    ),
    Entry(
        "TaskSpaceTrajectory:plane",
        lambda x: pcontrol.TaskSpaceTrajectory(ROBOT, "end_effector", XY_TRAJ, plane=x),
    ),
    Entry(
        "TaskSpaceTrajectory:components",
        lambda x: pcontrol.TaskSpaceTrajectory(
            ROBOT, "end_effector", XY_TRAJ, plane="xy", components=x
        ),
    ),
    Entry("TaskSpaceTrajectory.__call__:t", lambda x: TASK_TRAJ(x)),
    Entry("TaskSpaceTrajectory.solve:t", lambda x: TASK_TRAJ.solve(x)),
    Entry(
        "TaskSpaceTrajectory.from_samples:robot",
        lambda x: pcontrol.TaskSpaceTrajectory.from_samples(
            x, "end_effector", [0.0, 1.0], [XY, XY], plane="xy"
        ),
    ),
    Entry(
        "TaskSpaceTrajectory.from_samples:task",
        lambda x: pcontrol.TaskSpaceTrajectory.from_samples(
            ROBOT, x, [0.0, 1.0], [XY, XY], plane="xy"
        ),
    ),
    Entry("TaskSpaceTrajectory.from_samples:times", lambda x: _task_samples(times=x), 3),
    Entry("TaskSpaceTrajectory.from_samples:poses", lambda x: _task_samples(poses=x)),
    Entry("TaskSpaceTrajectory.from_samples:boundary", lambda x: _task_samples(boundary=x)),
    Entry(
        "TaskSpaceTrajectory.from_samples:options",
        lambda x: _task_samples(bogus=x),
        argument="bogus",
    ),
    Entry("PoseTrajectory:base", lambda x: pcontrol.PoseTrajectory(x, POSES.coordinates)),
    Entry("PoseTrajectory:coordinates", lambda x: pcontrol.PoseTrajectory(HOME_FRAME, x)),
    Entry("PoseTrajectory.__call__:t", lambda x: POSES(x)),
    Entry(
        "PoseTrajectory.sinusoid:base",
        lambda x: pcontrol.PoseTrajectory.sinusoid(x, [0.01] * 6, [1.0] * 6),
    ),
    Entry(
        "PoseTrajectory.sinusoid:amplitude",
        lambda x: pcontrol.PoseTrajectory.sinusoid(HOME_FRAME, x, [1.0] * 6),
        6,
    ),
    Entry(
        "PoseTrajectory.sinusoid:frequency",
        lambda x: pcontrol.PoseTrajectory.sinusoid(HOME_FRAME, [0.01] * 6, x),
        6,
    ),
    Entry(
        "PoseTrajectory.sinusoid:phase",
        lambda x: pcontrol.PoseTrajectory.sinusoid(HOME_FRAME, [0.01] * 6, [1.0] * 6, x),
        6,
    ),
    Entry(
        "PoseTrajectory.from_samples:times",
        lambda x: pcontrol.PoseTrajectory.from_samples(x, [HOME_FRAME, HOME_FRAME]),
        2,
    ),
    Entry(
        "PoseTrajectory.from_samples:poses",
        lambda x: pcontrol.PoseTrajectory.from_samples([0, 1], x),
    ),
    Entry(
        "PoseTrajectory.from_samples:boundary",
        lambda x: pcontrol.PoseTrajectory.from_samples([0, 1], [HOME_FRAME] * 2, x),
    ),
    Entry("mjcf_string:robot", lambda x: pcontrol.model.mjcf_string(x)),
    *_entries(
        "mjcf_string",
        lambda **kw: pcontrol.model.mjcf_string(ROBOT, **kw),
        {
            "timestep": None,
            "integrator": None,
            "solref": 2,
            "solimp": 5,
            "joint_limits": None,
            "solver_tolerance": None,
        },
    ),
    Entry("write_mjcf:robot", lambda x: pcontrol.model.write_mjcf(x, FOLDER / "r.xml")),
    Entry("write_mjcf:path", lambda x: _in_folder(pcontrol.model.write_mjcf, ROBOT, x)),
    Entry(
        "write_mjcf:options",
        lambda x: pcontrol.model.write_mjcf(ROBOT, FOLDER / "r.xml", bogus=x),
        argument="bogus",
    ),
]

# ---------------------------------------------------------------------- loading, robots
LOADING_ENTRIES = [
    Entry("load_robot:name_or_path", lambda x: pcontrol.load_robot(x)),
    Entry("load_robot:format", lambda x: pcontrol.load_robot("five_bar", format=x)),
    Entry("load_robot:variant", lambda x: pcontrol.load_robot("redundant_2dof", variant=x)),
    Entry("load_robot:gravity", lambda x: pcontrol.load_robot("five_bar", gravity=x), 3),
    Entry(
        "load_robot:torque_limits", lambda x: pcontrol.load_robot("five_bar", torque_limits=x), 2
    ),
    Entry("load_robot:independent", lambda x: pcontrol.load_robot("five_bar", independent=x)),
    Entry(
        "load_robot:closures",
        lambda x: pcontrol.load_robot(PLAIN, closures=x, actuated=["theta1", "theta2"]),
    ),
    Entry("load_robot:actuated", lambda x: pcontrol.load_robot(PLAIN, closures=[LOOP], actuated=x)),
    Entry("load_robot:include_roots", lambda x: pcontrol.load_robot("five_bar", include_roots=x)),
    Entry(
        "load_robot:allow_nonphysical",
        lambda x: pcontrol.load_robot("five_bar", allow_nonphysical=x),
    ),
    Entry(
        "load_robot:options", lambda x: pcontrol.load_robot("five_bar", bogus=x), argument="bogus"
    ),
    Entry("load_robot:home", lambda x: pcontrol.load_robot("five_bar", home=x), 4),
    Entry("read_robot:path", lambda x: pcontrol.model.read_robot(x)),
    *_entries(
        "read_robot",
        lambda **kw: pcontrol.model.read_robot(FIVE_BAR, **kw),
        {
            "format": None,
            "variant": None,
            "gravity": 3,
            "torque_limits": 2,
            "independent": None,
            "include_roots": None,
            "allow_nonphysical": None,
        },
    ),
    Entry(
        "read_robot:closures",
        lambda x: pcontrol.model.read_robot(PLAIN, closures=x, actuated=["theta1", "theta2"]),
    ),
    Entry(
        "read_robot:actuated",
        lambda x: pcontrol.model.read_robot(PLAIN, closures=[LOOP], actuated=x),
    ),
    Entry(
        "read_robot:options",
        lambda x: pcontrol.model.read_robot(FIVE_BAR, bogus=x),
        argument="bogus",
    ),
    Entry("composed_urdf:name_or_path", lambda x: robots.composed_urdf(x)),
    Entry(
        "composed_urdf:include_roots", lambda x: robots.composed_urdf("dual_arm", include_roots=x)
    ),
    Entry("bundled_description:name", lambda x: robots.bundled_description(x)),
    Entry("bundled_description:format", lambda x: robots.bundled_description("five_bar", x)),
    Entry("write_bundled:directory", lambda x: _in_folder(robots.write_bundled, x)),
    Entry("regular_pivots:n", lambda x: robots.regular_pivots(x, 0.3)),
    Entry("regular_pivots:radius", lambda x: robots.regular_pivots(3, x)),
    Entry("regular_pivots:centre", lambda x: robots.regular_pivots(3, 0.3, x), 2),
    Entry("regular_pivots:phase", lambda x: robots.regular_pivots(3, 0.3, (0, 0), x)),
    *_entries(
        "two_link_inverse_kinematics",
        lambda **kw: robots.two_link_inverse_kinematics(
            **{
                "pivot": (0.0, 0.0),
                "target": (0.3, 0.1),
                "proximal_length": 0.25,
                "distal_length": 0.25,
                **kw,
            }
        ),
        {
            "pivot": 2,
            "target": 2,
            "proximal_length": None,
            "distal_length": None,
            "elbow": None,
        },
    ),
    Entry("planar_legs:n_legs", lambda x: robots.planar_legs(x)),
    *_entries(
        "planar_legs",
        lambda **kw: robots.planar_legs(3, **kw),
        {"radius": None, "end_effector": 2, "phase": None},
    ),
    Entry("planar_legs:options", lambda x: robots.planar_legs(3, bogus=x), argument="bogus"),
    *_entries(
        "planar_legs_urdf",
        _legs_urdf,
        {
            "pivots": None,
            "end_effector": 2,
            "proximal_length": 3,
            "distal_length": 3,
            "proximal_mass": 3,
            "distal_mass": 3,
            "end_effector_mass": None,
            "rod_radius": None,
            "armature": 3,
            "effort": 3,
            "elbows": 3,
            "independent": 2,
            "reference_amplitude": 2,
            "reference_frequency": 2,
            "gravity": 3,
            "name": None,
            "description": None,
        },
    ),
    Entry("planar_legs_mjcf:pivots", lambda x: robots.planar_legs_mjcf(x)),
    Entry(
        "planar_legs_mjcf:options",
        lambda x: robots.planar_legs_mjcf(LEGS_PIVOTS, bogus=x),
        argument="bogus",
    ),
    Entry("planar_platform:n_legs", lambda x: robots.planar_platform(x)),
    *_entries(
        "planar_platform",
        lambda **kw: robots.planar_platform(3, **kw),
        {"base_radius": None, "platform_radius": None, "offset": None, "phase": None},
    ),
    *_entries(
        "planar_platform_urdf",
        _platform_urdf,
        {
            "pivots": None,
            "platform_points": None,
            "platform_position": 2,
            "platform_orientation": None,
            "platform_mass": None,
            "platform_inertia": None,
            "proximal_length": 3,
            "distal_length": 3,
            "proximal_mass": 3,
            "distal_mass": 3,
            "rod_radius": None,
            "armature": 3,
            "effort": 3,
            "elbows": 3,
            "independent": 3,
            "reference_amplitude": 3,
            "reference_frequency": 3,
            "gravity": 3,
            "name": None,
            "description": None,
        },
    ),
    Entry(
        "planar_platform:options", lambda x: robots.planar_platform(3, bogus=x), argument="bogus"
    ),
    Entry(
        "planar_platform_mjcf:options",
        lambda x: robots.planar_platform_mjcf(PLATFORM_PIVOTS, PLATFORM_POINTS, bogus=x),
        argument="bogus",
    ),
    Entry("planar_platform_mjcf:pivots", lambda x: robots.planar_platform_mjcf(x, PLATFORM_POINTS)),
    Entry(
        "planar_platform_mjcf:platform_points",
        lambda x: robots.planar_platform_mjcf(PLATFORM_PIVOTS, x),
    ),
    *_entries(
        "stewart_geometry",
        robots.stewart_geometry,
        {
            "n_legs": None,
            "base_radius": None,
            "platform_radius": None,
            "base_separation": None,
            "platform_separation": None,
            "leg_length": None,
        },
    ),
    *_entries(
        "stewart_urdf",
        robots.stewart_urdf,
        {
            "n_legs": None,
            "name": None,
            "base_radius": None,
            "platform_radius": None,
            "base_separation": None,
            "platform_separation": None,
            "leg_length": None,
            "stroke": None,
            "platform_mass": None,
            "platform_thickness": None,
            "cylinder_mass": None,
            "cylinder_length": None,
            "cylinder_radius": None,
            "rod_mass": None,
            "rod_length": None,
            "rod_radius": None,
            "joint_mass": None,
            "joint_radius": None,
            "force_limit": None,
            "armature": None,
            "independent": 6,
            "reference_amplitude": 6,
            "reference_frequencies": 6,
        },
    ),
]

# ---------------------------------------------------------------------- distribution
DISTRIBUTION_ENTRIES = [
    Entry("DistributionProblem.build:J_a", lambda x: _problem(J_a=x)),
    Entry("DistributionProblem.build:u", lambda x: _problem(u=x), M),
    Entry("DistributionProblem.build:lower", lambda x: _problem(lower=x), NA),
    Entry("DistributionProblem.build:upper", lambda x: _problem(upper=x), NA),
    Entry("DistributionProblem.build:W", lambda x: _problem(W=x), NA),
    Entry("DistributionProblem.build:G", lambda x: _problem(G=x), NA),
    Entry("DistributionProblem.build:g", lambda x: _problem(G=np.ones((2, NA)), g=x), 2),
    Entry("DistributionProblem.build:motion_weight", lambda x: _problem(motion_weight=x), M),
    Entry("DistributionProblem.build:svd", lambda x: _problem(svd=x)),
    Entry("DistributionProblem.build:trusted", lambda x: _problem(trusted=x)),
    Entry("DistributionProblem.objective:tau", lambda x: PROBLEM.objective(x), NA),
    Entry("make_distributor:name", lambda x: pcontrol.make_distributor(x)),
    Entry(
        "make_distributor:options",
        lambda x: pcontrol.make_distributor("qp", bogus=x),
        argument="bogus",
    ),
    Entry("make_distributor:in_place", lambda x: pcontrol.make_distributor("qp", in_place=x)),
    *_entries(
        "QuadraticProgram",
        pcontrol.QuadraticProgram,
        {"solver": None, "settings": None, "warm_start": None, "tolerance": None},
    ),
    *_entries("InPlaceOSQP", pcontrol.InPlaceOSQP, {"settings": None, "tolerance": None}),
    Entry("MinimumNorm.__call__:problem", lambda x: pcontrol.MinimumNorm()(x)),
    Entry("ExactBounded.__call__:problem", lambda x: pcontrol.ExactBounded()(x)),
    Entry("QuadraticProgram.__call__:problem", lambda x: QP(x)),
    Entry("QuadraticProgram.build:problem", lambda x: QP.build(x)),
    Entry("InPlaceOSQP.__call__:problem", lambda x: IN_PLACE(x)),
    Entry("paper_gamma:tau_1", lambda x: dist.paper_gamma(x, PROBLEM.null_space[:, 0]), NA),
    Entry("paper_gamma:tau_0", lambda x: dist.paper_gamma(PROBLEM.particular, x), NA),
    Entry("least_motion_error:problem", lambda x: dist.least_motion_error(x)),
    *_entries(
        "damped_distribution",
        lambda **kw: dist.damped_distribution(
            **{
                "J_a": J_A,
                "u": U,
                "lower": -np.ones(NA),
                "upper": np.ones(NA),
                "damping": 0.1,
                **kw,
            }
        ),
        {"J_a": None, "u": M, "lower": NA, "upper": NA, "damping": None, "motion_weight": M},
    ),
]
QP = pcontrol.QuadraticProgram()
IN_PLACE = pcontrol.InPlaceOSQP()

# ---------------------------------------------------------------------- identification
IDENTIFICATION_ENTRIES = [
    Entry("identify:results", lambda x: _identify(results=x)),
    Entry("identify:robot", lambda x: _identify(robot=x)),
    *_entries(
        "identify",
        _identify,
        {
            "method": None,
            "window": None,
            "hold": None,
            "interval": None,
            "rcond": None,
            "prior": P.size,
            "physical": None,
        },
    ),
    Entry("identify:solver", lambda x: _identify(physical=True, solver=x)),
    Entry("identify:t", lambda x: _run_with(t=x), 30),
    Entry("identify:q", lambda x: _run_with(q=x)),
    Entry("identify:tau_a", lambda x: _run_with(tau_a=x)),
    Entry("identify:theta_dot", lambda x: _run_with(theta_dot=x)),
    Entry("as_run:run", lambda x: as_run(x, ROBOT)),
    Entry("as_run:robot", lambda x: as_run(RUN, x)),
    Entry("energy_rows:robot", lambda x: energy_rows(x, CHECKED_RUN)),
    Entry("energy_rows:run", lambda x: energy_rows(ROBOT, x)),
    Entry("energy_rows:hold", lambda x: energy_rows(ROBOT, CHECKED_RUN, hold=x)),
    Entry("energy_rows:interval", lambda x: energy_rows(ROBOT, CHECKED_RUN, interval=x)),
    Entry("dynamic_rows:robot", lambda x: dynamic_rows(x, CHECKED_RUN)),
    Entry("dynamic_rows:run", lambda x: dynamic_rows(ROBOT, x)),
    Entry("dynamic_rows:window", lambda x: dynamic_rows(ROBOT, CHECKED_RUN, window=x)),
    Entry("dynamic_rows:hold", lambda x: dynamic_rows(ROBOT, CHECKED_RUN, hold=x)),
    *_entries(
        "physical_fit",
        _physical_fit,
        {
            "robot": None,
            "base_map": None,
            "base": FIT_RANK,
            "R": None,
            "prior": P.size,
            "scales": P.size,
            "solver": None,
        },
    ),
    Entry("IdentificationResult.base_of:p", lambda x: IDENT.base_of(x), P.size),
    Entry("IdentificationResult.base_error:p_true", lambda x: IDENT.base_error(x), P.size),
    Entry("fourier_excitation:offset", lambda x: pcontrol.fourier_excitation(x, [0.1, 0.1]), M),
    Entry("fourier_excitation:amplitude", lambda x: pcontrol.fourier_excitation([1, 2], x), M),
    *_entries(
        "fourier_excitation",
        lambda **kw: pcontrol.fourier_excitation([1.0, 2.0], 0.1, **kw),
        {"harmonics": None, "base_frequency": None, "seed": None},
    ),
    Entry(
        "FourierTrajectory:offset",
        lambda x: FourierTrajectory(x, [[0.1], [0.1]], [[0], [0]], 1.0),
        M,
    ),
    Entry("FourierTrajectory:amplitudes", lambda x: FourierTrajectory([1, 2], x, [[0], [0]], 1.0)),
    Entry("FourierTrajectory:phases", lambda x: FourierTrajectory([1, 2], [[0.1], [0.1]], x, 1.0)),
    Entry(
        "FourierTrajectory:base_frequency",
        lambda x: FourierTrajectory([1, 2], [[0.1], [0.1]], [[0], [0]], x),
    ),
    Entry("FourierTrajectory.__call__:t", lambda x: pcontrol.fourier_excitation([1, 2], 0.1)(x)),
]

ENTRIES: list[Entry] = [
    *TRAJECTORY_ENTRIES,
    *ROBOT_ENTRIES,
    *ASSEMBLY_ENTRIES,
    *DYNAMICS_ENTRIES,
    *TASK_ENTRIES,
    *LOADING_ENTRIES,
    *DISTRIBUTION_ENTRIES,
    *IDENTIFICATION_ENTRIES,
]
