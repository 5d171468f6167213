"""Bad runtime inputs at every public entry point: a clear error, or a documented acceptance.

The catalogue is generated: for each entry point (:data:`ENTRIES`), one argument at a time
is replaced by each value of :func:`bad_values` (wrong types, wrong shapes, NaN, inf,
complex, huge and negative magnitudes, None), the others kept valid. Every case must end
in one of two ways:

* a :class:`pcontrol.PControlError` whose ``name`` attribute (or message) names the
  argument (an :class:`~pcontrol.InvalidInputError` also says what was expected and what
  came: ``expected`` and ``received``);
* a documented acceptance (:data:`ACCEPTED`: the value is valid for that argument, e.g.
  ``None`` where the docstring says what it means), whose outputs must be finite.

Any other exception, a NaN or inf in an output, or an undocumented acceptance fails.
A hypothesis test adds random magnitudes and shapes on the most used entry points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pcontrol
from pcontrol import PControlError

NAN, INF = float("nan"), float("inf")


def bad_values(size: int | None = None) -> dict[str, Any]:
    """Values that are wrong for most arguments (``size``: the valid vector length)."""
    values: dict[str, Any] = {
        "None": None,
        "text": "abc",
        "nan": NAN,
        "inf": INF,
        "-inf": -INF,
        "negative": -1.0,
        "zero": 0.0,
        "complex": 1.0 + 2.0j,
        "bool": True,
        "dict": {"a": 1.0},
        "huge": 1e200,
        "empty": [],
        "object": object(),
    }
    if size is not None:
        values.update(
            {
                "nan-vector": [NAN] * size,
                "inf-vector": [INF] * size,
                "complex-vector": [1.0 + 1.0j] * size,
                "short": [0.1] * max(size - 1, 0),
                "long": [0.1] * (size + 1),
                "matrix": np.full((size, size), 0.1),
                "huge-vector": [1e200] * size,
                "text-vector": ["a"] * size,
            }
        )
    return values


@dataclass(frozen=True)
class Entry:
    """One argument of one public entry point.

    Attributes:
        name: ``"function:argument"``, e.g. ``"Robot.state:v"``.
        call: Calls the entry point with the argument set to a given value.
        size: The argument's valid vector length (None for scalars and objects).
        argument: The argument's name as the errors report it (``name`` attribute).
    """

    name: str
    call: Callable[[Any], Any]
    size: int | None = None
    argument: str = ""

    @property
    def arg(self) -> str:
        return self.argument or self.name.split(":")[1]


# ---------------------------------------------------------------------- the entry points
ROBOT = pcontrol.load_robot("redundant_2dof")
TRAJ = pcontrol.paper_trajectory()
P = ROBOT.parameters
STATE = ROBOT.reduced_state([1.0, 2.0], [0.1, -0.1])
Q, V = STATE.q, STATE.v
N, M, NA, K, NQ = ROBOT.n, ROBOT.m, ROBOT.n_a, ROBOT.k, ROBOT.nq
TAU_A = np.array([0.1, -0.1, 0.05])
J_A = STATE.J_a
U = np.array([0.1, 0.2])


def _ctrl(**kw: Any) -> pcontrol.AdaptiveHybridController:
    return pcontrol.AdaptiveHybridController(ROBOT, TRAJ, P, **kw)


CONTROLLER = _ctrl()


def _step(**kw: Any) -> Any:
    args = {"t": 0.0, "q": Q, "v": V, "force": None, **kw}
    return CONTROLLER.step(args["t"], args["q"], args["v"], args["force"])


def _problem(**kw: Any) -> Any:
    args = {"J_a": J_A, "u": U, "lower": -np.ones(NA), "upper": np.ones(NA), **kw}
    return pcontrol.DistributionProblem.build(**args)


def _sim(**kw: Any) -> Any:
    ctrl = _ctrl(period=0.01)
    return pcontrol.Simulator(ROBOT, ctrl, **kw)


def _run(**kw: Any) -> Any:
    sim = pcontrol.Simulator(ROBOT, _ctrl(period=0.01))
    args = {"duration": 0.02, **kw}
    return sim.run(args.pop("duration"), **args)


ENTRIES: list[Entry] = [
    # loading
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
    # the robot
    Entry("Robot.state:q", lambda x: ROBOT.state(x, V), NQ),
    Entry("Robot.state:v", lambda x: ROBOT.state(Q, x), N),
    Entry("Robot.reduced_state:independent", lambda x: ROBOT.reduced_state(x, [0, 0]), M),
    Entry(
        "Robot.reduced_state:independent_velocity",
        lambda x: ROBOT.reduced_state([1, 2], x),
        M,
        "independent velocity",
    ),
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
    # the state
    Entry("State:robot", lambda x: pcontrol.State(x, Q, V)),
    Entry("State.damped:damping", lambda x: STATE.damped(x)),
    Entry("State.regressor:v_r", lambda x: STATE.regressor(x, U), M),
    Entry("State.regressor:a_r", lambda x: STATE.regressor(U, x), M),
    Entry("State.multipliers:tau", lambda x: STATE.multipliers(x), N),
    Entry("State.reduced_torque:tau_a", lambda x: STATE.reduced_torque(x), NA),
    # dynamics
    Entry("forward_dynamics:state", lambda x: pcontrol.forward_dynamics(x, TAU_A)),
    Entry("forward_dynamics:tau_a", lambda x: pcontrol.forward_dynamics(STATE, x), NA),
    Entry("constraint_dynamics:q", lambda x: pcontrol.constraint_dynamics(ROBOT, x, V, 0 * V), NQ),
    Entry("constraint_dynamics:mu", lambda x: pcontrol.constraint_dynamics(ROBOT, Q, V, V, mu=x)),
    Entry(
        "PinocchioConstraintSolver:baumgarte",
        lambda x: pcontrol.PinocchioConstraintSolver(ROBOT, baumgarte=x),
        2,
    ),
    # parameters
    Entry("perturb_parameters:p", lambda x: pcontrol.perturb_parameters(ROBOT.model, x), P.size),
    Entry(
        "perturb_parameters:relative_error",
        lambda x: pcontrol.perturb_parameters(ROBOT.model, relative_error=x),
    ),
    Entry("perturb_parameters:seed", lambda x: pcontrol.perturb_parameters(ROBOT.model, seed=x)),
    Entry("parameter_scales:p", lambda x: pcontrol.parameter_scales(ROBOT.model, x), P.size),
    # redistribution
    Entry("DistributionProblem.build:J_a", lambda x: _problem(J_a=x)),
    Entry("DistributionProblem.build:u", lambda x: _problem(u=x), M),
    Entry("DistributionProblem.build:lower", lambda x: _problem(lower=x), NA),
    Entry("DistributionProblem.build:W", lambda x: _problem(W=x), NA),
    Entry("make_distributor:name", lambda x: pcontrol.make_distributor(x)),
    Entry("QuadraticProgram:solver", lambda x: pcontrol.QuadraticProgram(solver=x)),
    Entry("QuadraticProgram:tolerance", lambda x: pcontrol.QuadraticProgram(tolerance=x)),
    Entry("QuadraticProgram:settings", lambda x: pcontrol.QuadraticProgram(settings=x)),
    # trajectories
    Entry("Sinusoid:offset", lambda x: pcontrol.Sinusoid(x, [0.1, 0.1], [1, 2]), M),
    Entry("Sinusoid:frequency", lambda x: pcontrol.Sinusoid([1, 2], [0.1, 0.1], x), M),
    Entry("Sinusoid.__call__:t", lambda x: TRAJ(x)),
    # control
    Entry("ForceLaw:weight", lambda x: _ctrl(force_law=pcontrol.ForceLaw(weight=x))),
    Entry("ForceLaw:A_f", lambda x: _ctrl(force_law=pcontrol.ForceLaw(A_f=x))),
    Entry("ForceLaw:gain", lambda x: _ctrl(force_law=pcontrol.ForceLaw(gain=x))),
    Entry("ForceLaw:desired", lambda x: _step(force=np.zeros(K)) if False else _force_law(x), K),
    Entry(
        "AdaptiveHybridController:robot", lambda x: pcontrol.AdaptiveHybridController(x, TRAJ, P)
    ),
    Entry(
        "AdaptiveHybridController:trajectory",
        lambda x: pcontrol.AdaptiveHybridController(ROBOT, x, P),
    ),
    Entry(
        "AdaptiveHybridController:parameters",
        lambda x: pcontrol.AdaptiveHybridController(ROBOT, TRAJ, x),
        P.size,
    ),
    Entry("AdaptiveHybridController:period", lambda x: _ctrl(period=x)),
    Entry("AdaptiveHybridController:distribution", lambda x: _ctrl(distribution=x)),
    Entry("AdaptiveHybridController:Lambda1", lambda x: _ctrl(Lambda1=x), M),
    Entry("AdaptiveHybridController:K_d", lambda x: _ctrl(K_d=x), M),
    Entry("AdaptiveHybridController:adaptation", lambda x: _ctrl(adaptation=x), P.size),
    Entry("AdaptiveHybridController:Lambda2", lambda x: _ctrl(Lambda2=x)),
    Entry("AdaptiveHybridController:parameter_bounds", lambda x: _ctrl(parameter_bounds=x)),
    Entry("AdaptiveHybridController:torque_weight", lambda x: _ctrl(torque_weight=x), NA),
    Entry("AdaptiveHybridController:singularity_policy", lambda x: _ctrl(singularity_policy=x)),
    Entry("AdaptiveHybridController:force_law", lambda x: _ctrl(force_law=x)),
    Entry(
        "ComputedTorqueController:K_p",
        lambda x: pcontrol.ComputedTorqueController(ROBOT, TRAJ, P, K_p=x),
        M,
    ),
    Entry("controller.step:t", lambda x: _step(t=x)),
    Entry("controller.step:q", lambda x: _step(q=x), NQ),
    Entry("controller.step:v", lambda x: _step(v=x), N),
    Entry("controller.step:force", lambda x: _step(force=x), K),
    # simulation
    Entry("Faults:position_noise", lambda x: pcontrol.Faults(position_noise=x)),
    Entry("Faults:drop_probability", lambda x: pcontrol.Faults(drop_probability=x)),
    Entry("Faults:delay_steps", lambda x: pcontrol.Faults(delay_steps=x)),
    Entry("Faults:seed", lambda x: pcontrol.Faults(seed=x)),
    Entry("Simulator:plant", lambda x: pcontrol.Simulator(x, CONTROLLER)),
    Entry("Simulator:controller", lambda x: pcontrol.Simulator(ROBOT, x)),
    Entry("Simulator:plant_step", lambda x: _sim(plant_step=x)),
    Entry("Simulator:plant_model", lambda x: _sim(plant_model=x)),
    Entry("Simulator:baumgarte", lambda x: _sim(baumgarte=x), 2),
    Entry("Simulator.run:duration", lambda x: _run(duration=x)),
    Entry("Simulator.run:theta0", lambda x: _run(theta0=x), M),
    Entry("SingularityThresholds:warn", lambda x: pcontrol.SingularityThresholds(warn=x)),
    Entry("LoopClosure:kind", lambda x: pcontrol.LoopClosure("c", "a", "b", kind=x)),
]


def _force_law(desired: Any) -> Any:
    ctrl = _ctrl(force_law=pcontrol.ForceLaw(desired=desired, weight=1.0))
    return ctrl.step(0.0, Q, V, np.zeros(K))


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
    ("ForceLaw:weight", "zero"): "0: the paper's minimum-norm torques",
    ("ForceLaw:gain", "zero"): "0: feed-forward only",
    ("ForceLaw:gain", "negative"): "",
    ("ForceLaw:desired", "None"): "None: zero desired force",
    ("ForceLaw:desired", "zero"): "",
    ("AdaptiveHybridController:adaptation", "None"): "None: the scaled default",
    ("AdaptiveHybridController:adaptation", "zero"): "0: adaptation off",
    ("AdaptiveHybridController:Lambda2", "None"): "None: no force-to-motion coupling",
    ("AdaptiveHybridController:Lambda2", "zero"): "0: no coupling",
    ("AdaptiveHybridController:Lambda2", "negative"): "a coupling of either sign",
    ("AdaptiveHybridController:parameter_bounds", "None"): "None: no bounds",
    ("AdaptiveHybridController:torque_weight", "None"): "None: the identity",
    ("AdaptiveHybridController:torque_weight", "huge"): "a scalar weight times I",
    ("AdaptiveHybridController:force_law", "None"): "None: the default ForceLaw()",
    ("controller.step:force", "None"): "None: no force sensor (the filter holds)",
    ("controller.step:t", "zero"): "t = 0",
    ("controller.step:t", "negative"): "a time before 0 is a time",
    ("controller.step:t", "huge"): "",
    ("Faults:position_noise", "zero"): "0: no noise",
    ("Faults:drop_probability", "zero"): "0: no drops",
    ("Faults:delay_steps", "zero"): "0: no delay",
    ("Faults:seed", "zero"): "seed 0",
    ("Faults:seed", "bool"): "",
    ("Simulator:baumgarte", "None"): "",
    ("Simulator.run:theta0", "None"): "None: the reference at t = 0",
    ("Sinusoid.__call__:t", "zero"): "t = 0",
    ("Sinusoid.__call__:t", "negative"): "t < 0 is a time",
    ("Sinusoid.__call__:t", "huge"): "a late time",
    ("SingularityThresholds:warn", "huge"): "",
}


def _cases() -> list[tuple[Entry, str, Any]]:
    cases = []
    for entry in ENTRIES:
        for label, value in bad_values(entry.size).items():
            cases.append((entry, label, value))
    return cases


CASES = _cases()


def _finite(value: Any) -> bool:
    """No NaN or inf anywhere in a returned value (arrays, tuples, numbers)."""
    if isinstance(value, (np.ndarray, float, int, np.floating)) and not isinstance(value, bool):
        arr = np.asarray(value)
        return not np.issubdtype(arr.dtype, np.number) or bool(np.isfinite(arr).all())
    if isinstance(value, tuple):
        return all(_finite(v) for v in value)
    return True


def test_the_catalogue_is_large_enough():
    assert len(ENTRIES) >= 80
    assert len(CASES) >= 300
    unknown = set(ACCEPTED) - {(e.name, label) for e, label, _ in CASES}
    assert not unknown, f"accepted cases that are not in the catalogue: {unknown}"


@pytest.mark.parametrize(
    ("entry", "label", "value"), CASES, ids=[f"{e.name}={label}" for e, label, _ in CASES]
)
def test_bad_input(entry: Entry, label: str, value: Any):
    try:
        result = entry.call(value)
    except PControlError as exc:
        named = getattr(exc, "name", None)
        text = str(exc)
        assert named == entry.arg or entry.arg in text, (
            f"{entry.name}={label}: the error does not name {entry.arg!r}: {text}"
        )
        return
    except Exception as exc:
        pytest.fail(f"{entry.name}={label}: {type(exc).__name__} leaked: {exc}")
    assert (entry.name, label) in ACCEPTED, f"{entry.name}={label} was silently accepted"
    assert _finite(result), f"{entry.name}={label} returned non-finite values"


# ---------------------------------------------------------------------- random magnitudes
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
    assert _finite(tuple(fd))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(exponent=st.floats(min_value=-20, max_value=200), sign=st.sampled_from([1.0, -1.0]))
def test_random_velocities_in_a_step(exponent, sign):
    """controller.step at velocities of any magnitude: finite torques within the limits."""
    v = STATE.J @ (sign * 10.0**exponent * np.array([1.0, -0.5]))
    try:
        out = CONTROLLER.step(0.0, Q, v)
    except PControlError:
        return
    assert _finite(out.tau_a)
    assert np.all(out.tau_a <= ROBOT.torque_upper + 1e-12)
    assert np.all(out.tau_a >= ROBOT.torque_lower - 1e-12)
