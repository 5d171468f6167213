"""Bad runtime inputs at the model, distribution, loading and trajectory entry points.

Generated catalogue (machinery and rules: ``tests/runtime_catalogue.py``): every case is a
clear :class:`pcontrol.PControlError` naming the argument, or a documented acceptance
(:data:`ACCEPTED`) with finite outputs. :data:`GAPS` are today's known failures (strict
expected failures: the list only shrinks).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pcontrol
from pcontrol import PControlError

from runtime_catalogue import Entry, bad_values, cases, check_case, finite

ROBOT = pcontrol.load_robot("redundant_2dof")
P = ROBOT.parameters
STATE = ROBOT.reduced_state([1.0, 2.0], [0.1, -0.1])
Q, V = STATE.q, STATE.v
N, M, NA, K, NQ = ROBOT.n, ROBOT.m, ROBOT.n_a, ROBOT.k, ROBOT.nq
TRAJ = pcontrol.paper_trajectory()
TAU_A = np.array([0.1, -0.1, 0.05])
J_A = STATE.J_a
U = np.array([0.1, 0.2])


def _problem(**kw):
    args = {"J_a": J_A, "u": U, "lower": -np.ones(NA), "upper": np.ones(NA), **kw}
    return pcontrol.DistributionProblem.build(**args)


ENTRIES: list[Entry] = [
    Entry("load_robot:name_or_path", lambda x: pcontrol.load_robot(x)),
    Entry("load_robot:format", lambda x: pcontrol.load_robot("five_bar", format=x)),
    Entry("load_robot:variant", lambda x: pcontrol.load_robot("redundant_2dof", variant=x)),
    Entry("load_robot:gravity", lambda x: pcontrol.load_robot("five_bar", gravity=x), 3),
    Entry(
        "load_robot:torque_limits", lambda x: pcontrol.load_robot("five_bar", torque_limits=x), 2
    ),
    Entry(
        "load_robot:independent",
        lambda x: pcontrol.load_robot("five_bar", independent=x),
        argument="independent",
    ),
    Entry("Robot.state:q", lambda x: ROBOT.state(x, V), NQ),
    Entry("Robot.state:v", lambda x: ROBOT.state(Q, x), N),
    Entry("Robot.reduced_state:independent", lambda x: ROBOT.reduced_state(x, [0, 0]), M),
    Entry("Robot.reduced_state:independent_velocity", lambda x: ROBOT.reduced_state([1, 2], x), M),
    Entry("Robot.reduced_state:guess", lambda x: ROBOT.reduced_state([1, 2], [0, 0], x), NQ),
    Entry("Robot.assemble:independent", lambda x: ROBOT.assemble(x), M),
    Entry("Robot.assemble:guess", lambda x: ROBOT.assemble([1.0, 2.0], x), NQ),
    Entry("Robot.assemble:tolerance", lambda x: ROBOT.assemble([1.0, 2.0], tolerance=x)),
    Entry("Robot.assemble:max_iterations", lambda x: ROBOT.assemble([1.0, 2.0], max_iterations=x)),
    Entry("Robot.assemble:max_step", lambda x: ROBOT.assemble([1.0, 2.0], max_step=x)),
    Entry("Robot.actuator_compatibility:actuated", lambda x: ROBOT.actuator_compatibility(x), NA),
    Entry("Robot.with_parameters:p", lambda x: ROBOT.with_parameters(x), P.size),
    Entry("Robot.with_gravity:gravity", lambda x: ROBOT.with_gravity(x), 3),
    Entry("Robot.with_torque_limits:limits", lambda x: ROBOT.with_torque_limits(x), NA),
    Entry("Robot.residual:q", lambda x: ROBOT.residual(x), NQ),
    Entry("Robot.frame_placement:frame", lambda x: ROBOT.frame_placement(Q, x)),
    Entry("State:robot", lambda x: pcontrol.State(x, Q, V)),
    Entry("State.damped:damping", lambda x: STATE.damped(x)),
    Entry("State.regressor:v_r", lambda x: STATE.regressor(x, U), M),
    Entry("State.regressor:a_r", lambda x: STATE.regressor(U, x), M),
    Entry("State.multipliers:tau", lambda x: STATE.multipliers(x), N),
    Entry("State.reduced_torque:tau_a", lambda x: STATE.reduced_torque(x), NA),
    Entry("forward_dynamics:state", lambda x: pcontrol.forward_dynamics(x, TAU_A)),
    Entry("forward_dynamics:tau_a", lambda x: pcontrol.forward_dynamics(STATE, x), NA),
    Entry("constraint_dynamics:q", lambda x: pcontrol.constraint_dynamics(ROBOT, x, V, 0 * V), NQ),
    Entry("constraint_dynamics:mu", lambda x: pcontrol.constraint_dynamics(ROBOT, Q, V, V, mu=x)),
    Entry(
        "PinocchioConstraintSolver:baumgarte",
        lambda x: pcontrol.PinocchioConstraintSolver(ROBOT, baumgarte=x),
        2,
    ),
    Entry("perturb_parameters:p", lambda x: pcontrol.perturb_parameters(ROBOT.model, x), P.size),
    Entry(
        "perturb_parameters:relative_error",
        lambda x: pcontrol.perturb_parameters(ROBOT.model, relative_error=x),
    ),
    Entry("perturb_parameters:seed", lambda x: pcontrol.perturb_parameters(ROBOT.model, seed=x)),
    Entry("parameter_scales:p", lambda x: pcontrol.parameter_scales(ROBOT.model, x), P.size),
    Entry("DistributionProblem.build:J_a", lambda x: _problem(J_a=x)),
    Entry("DistributionProblem.build:u", lambda x: _problem(u=x), M),
    Entry("DistributionProblem.build:lower", lambda x: _problem(lower=x), NA),
    Entry("DistributionProblem.build:W", lambda x: _problem(W=x), NA),
    Entry("make_distributor:name", lambda x: pcontrol.make_distributor(x)),
    Entry("QuadraticProgram:solver", lambda x: pcontrol.QuadraticProgram(solver=x)),
    Entry("QuadraticProgram:tolerance", lambda x: pcontrol.QuadraticProgram(tolerance=x)),
    Entry("QuadraticProgram:settings", lambda x: pcontrol.QuadraticProgram(settings=x)),
    Entry("Sinusoid:offset", lambda x: pcontrol.Sinusoid(x, [0.1, 0.1], [1, 2]), M),
    Entry("Sinusoid:frequency", lambda x: pcontrol.Sinusoid([1, 2], [0.1, 0.1], x), M),
    Entry("Sinusoid.__call__:t", lambda x: TRAJ(x)),
    Entry("SingularityThresholds:warn", lambda x: pcontrol.SingularityThresholds(warn=x)),
    Entry("LoopClosure:kind", lambda x: pcontrol.LoopClosure("c", "a", "b", kind=x)),
]

LINEAR = (
    "1e200 enters linearly (torques, forces, accelerations, weights are not bounded, "
    "README 'Errors'): the outputs are finite, and checked"
)

# (entry, bad value) pairs that are valid inputs, with the reason (the docstrings say so)
ACCEPTED: dict[tuple[str, str], str] = {
    ("load_robot:format", "None"): "None: URDF when the robot ships in both formats",
    ("load_robot:variant", "None"): "None: the description as written",
    ("load_robot:gravity", "None"): "None: the description's gravity",
    ("load_robot:torque_limits", "None"): "None: the description's limits",
    ("load_robot:torque_limits", "zero"): "0: actuators that can give no torque",
    ("load_robot:torque_limits", "inf"): "inf: unlimited actuators",
    ("load_robot:torque_limits", "huge"): "a large symmetric limit",
    ("load_robot:torque_limits", "inf-vector"): "unlimited actuators",
    ("load_robot:torque_limits", "huge-vector"): "large symmetric limits",
    ("load_robot:independent", "None"): "None: chosen by the robot",
    ("Robot.state:v", "None"): "None: zero velocity (documented)",
    ("Robot.reduced_state:guess", "None"): "None: the home pose",
    ("Robot.assemble:guess", "None"): "None: the home pose",
    ("Robot.with_torque_limits:limits", "None"): "None: the model's effort limits",
    ("Robot.with_torque_limits:limits", "zero"): "0: actuators that can give no torque",
    ("Robot.with_torque_limits:limits", "inf"): "unlimited actuators",
    ("Robot.with_torque_limits:limits", "huge"): "a large symmetric limit",
    ("Robot.with_torque_limits:limits", "inf-vector"): "unlimited actuators",
    ("Robot.with_torque_limits:limits", "huge-vector"): "large symmetric limits",
    ("perturb_parameters:p", "None"): "None: the model's own parameters",
    ("perturb_parameters:relative_error", "zero"): "0: the exact model",
    ("perturb_parameters:seed", "None"): "None: every body +relative_error",
    ("perturb_parameters:seed", "zero"): "seed 0",
    ("parameter_scales:p", "None"): "None: the model's own parameters",
    ("DistributionProblem.build:lower", "None"): "None: no lower limits",
    ("DistributionProblem.build:lower", "-inf"): "no lower limits",
    ("DistributionProblem.build:lower", "negative"): "a scalar limit for every actuator",
    ("DistributionProblem.build:lower", "zero"): "a scalar limit for every actuator",
    ("DistributionProblem.build:W", "None"): "None: the identity",
    ("DistributionProblem.build:W", "huge"): "a scalar weight times the identity",
    ("QuadraticProgram:tolerance", "None"): "None: the solver's default",
    ("QuadraticProgram:tolerance", "huge"): "a (useless but valid) loose tolerance",
    ("QuadraticProgram:settings", "None"): "None: the default settings",
    ("Sinusoid:frequency", "matrix"): "",
    ("Sinusoid.__call__:t", "zero"): "t = 0",
    ("Sinusoid.__call__:t", "negative"): "t < 0 is a time",
    ("Sinusoid.__call__:t", "huge"): "a late time",
    ("SingularityThresholds:warn", "huge"): "",
    ("PinocchioConstraintSolver:baumgarte", "None"): "None: no Baumgarte correction (default)",
    ("State.regressor:a_r", "huge-vector"): LINEAR,
    ("State.multipliers:tau", "huge-vector"): LINEAR,
    ("State.reduced_torque:tau_a", "huge-vector"): LINEAR,
    ("forward_dynamics:tau_a", "huge-vector"): LINEAR,
    ("DistributionProblem.build:u", "huge-vector"): LINEAR,
    ("DistributionProblem.build:W", "huge-vector"): LINEAR,
}

GAPS: set[tuple[str, str]] = set()

CASES = cases(ENTRIES, GAPS)


def test_the_catalogue_is_large_enough():
    assert len(ENTRIES) >= 45
    assert len(CASES) >= 300
    names = {(e.name, label) for e in ENTRIES for label in bad_values(e.size)}
    assert not set(ACCEPTED) - names, set(ACCEPTED) - names
    assert not GAPS - names, GAPS - names


@pytest.mark.parametrize(("entry", "label", "value"), CASES)
def test_bad_input(entry, label, value):
    check_case(entry, label, value, ACCEPTED)


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    scale=st.floats(min_value=-300, max_value=300),
    shape=st.sampled_from([(3,), (2,), (4,), (3, 1), (1, 3), ()]),
)
def test_random_actuator_torques(scale, shape):
    """forward_dynamics with torques of any magnitude and shape: finite, or a clear error."""
    tau = np.full(shape, math.copysign(10.0 ** abs(scale / 10), scale))
    try:
        fd = pcontrol.forward_dynamics(STATE, tau)
    except PControlError:
        return
    assert finite(tuple(fd))
