"""Bad runtime inputs at the control and simulation entry points.

Generated catalogue (machinery and rules: ``tests/runtime_catalogue.py``): every case is a
clear :class:`pcontrol.PControlError` naming the argument, or a documented acceptance
(:data:`ACCEPTED`) with finite outputs. :data:`GAPS` are today's known failures (strict
expected failures: the list only shrinks).
"""

from __future__ import annotations

import importlib.util
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pcontrol
from pcontrol import PControlError

from runtime_catalogue import Entry, bad_values, cases, check_case, finite

ROBOT = pcontrol.load_robot("redundant_2dof")
TRAJ = pcontrol.paper_trajectory()
P = ROBOT.parameters
STATE = ROBOT.reduced_state([1.0, 2.0], [0.1, -0.1])
Q, V = STATE.q, STATE.v
N, M, NA, K, NQ = ROBOT.n, ROBOT.m, ROBOT.n_a, ROBOT.k, ROBOT.nq


def _ctrl(**kw: Any) -> pcontrol.AdaptiveHybridController:
    return pcontrol.AdaptiveHybridController(ROBOT, TRAJ, P, **kw)


CONTROLLER = _ctrl()


def _step(**kw: Any) -> Any:
    args = {"t": 0.0, "q": Q, "v": V, "force": None, **kw}
    return CONTROLLER.step(args["t"], args["q"], args["v"], args["force"])


def _force_law(desired: Any) -> Any:
    ctrl = _ctrl(force_law=pcontrol.ForceLaw(desired=desired, weight=1.0))
    return ctrl.step(0.0, Q, V, np.zeros(K))


def _sim(**kw: Any) -> Any:
    return pcontrol.Simulator(ROBOT, _ctrl(period=0.01), **kw)


def _run(**kw: Any) -> Any:
    sim = pcontrol.Simulator(ROBOT, _ctrl(period=0.01))
    args = {"duration": 0.02, **kw}
    return sim.run(args.pop("duration"), **args)


ENTRIES: list[Entry] = [
    Entry("ForceLaw:weight", lambda x: _ctrl(force_law=pcontrol.ForceLaw(weight=x))),
    Entry("ForceLaw:A_f", lambda x: _ctrl(force_law=pcontrol.ForceLaw(A_f=x))),
    Entry("ForceLaw:gain", lambda x: _ctrl(force_law=pcontrol.ForceLaw(gain=x))),
    Entry("ForceLaw:desired", lambda x: _force_law(x), K),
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
]

WORKER = _ctrl()  # for the entry points that change a controller's state
X0 = CONTROLLER.internal_state
OUT = CONTROLLER.step(0.0, Q, V)
TAU = np.array([0.1, -0.1, 0.05])
RESULT = pcontrol.Simulator(ROBOT, _ctrl(period=0.01)).run(0.02)
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None


def _evaluate(**kw: Any) -> Any:
    args = {"t": 0.0, "state": STATE, "force": None, "x": X0, **kw}
    return CONTROLLER.evaluate(args["t"], args["state"], args["force"], args["x"])


def _set_internal_state(x: Any) -> Any:
    WORKER.internal_state = x
    return WORKER.internal_state


def _open_loop(**kw: Any) -> Any:
    ctrl = pcontrol.OpenLoop(ROBOT, **kw)
    return ctrl.step(0.0, Q, V)


def _wrench_run(wrench: Any) -> Any:
    """A run with ``wrench``: a wrench refused when the run starts stops it at t = 0 with
    the refusal as its termination (a run returns, it does not raise), raised here as the
    error the catalogue checks."""
    sim = pcontrol.Simulator(ROBOT, _ctrl(period=0.01), wrenches=wrench)
    result = sim.run(0.02)
    stop = result.termination
    if stop.reason == "plant_error":
        assert (stop.time, result.t.size, stop.error) == (0.0, 0, "InvalidInputError"), stop
        raise pcontrol.InvalidInputError(stop.message)
    return result


def _inverse(**kw: Any) -> Any:
    args = {"state": STATE, "theta_ddot": [0.1, -0.2], **kw}
    return pcontrol.inverse_dynamics(args.pop("state"), args.pop("theta_ddot"), **args)


def _save(path: Any) -> Any:
    return RESULT.save(path)


def _mujoco(**kw: Any) -> Any:
    if not HAS_MUJOCO:  # the entry is about the arguments: the same checks come first
        pytest.skip("needs mujoco")
    return pcontrol.MujocoPlant(ROBOT, **kw)


ENTRIES += [
    Entry("AdaptiveHybridController:Q1", lambda x: _ctrl(Q1=x), M),
    Entry("AdaptiveHybridController:Q2", lambda x: _ctrl(Q2=x), K),
    Entry("AdaptiveHybridController:parameter_geometry", lambda x: _ctrl(parameter_geometry=x)),
    Entry("AdaptiveHybridController:singularity", lambda x: _ctrl(singularity=x)),
    Entry("AdaptiveHybridController:closure", lambda x: _ctrl(closure=x)),
    Entry("AdaptiveHybridController:name", lambda x: _ctrl(name=x)),
    Entry("AdaptiveHybridController:jit", lambda x: _ctrl(jit=x)),
    Entry(
        "AdaptiveHybridController:distribution_options",
        lambda x: _ctrl(distribution="qp", distribution_options=x),
    ),
    Entry(
        "ComputedTorqueController:K_v",
        lambda x: pcontrol.ComputedTorqueController(ROBOT, TRAJ, P, K_v=x),
        M,
    ),
    Entry(
        "ComputedTorqueController:period",
        lambda x: pcontrol.ComputedTorqueController(ROBOT, TRAJ, P, period=x),
    ),
    Entry("PhysicalGeometry:frequency", lambda x: pcontrol.PhysicalGeometry(frequency=x)),
    Entry("PhysicalGeometry:margin", lambda x: pcontrol.PhysicalGeometry(margin=x)),
    Entry("controller.evaluate:t", lambda x: _evaluate(t=x)),
    Entry("controller.evaluate:state", lambda x: _evaluate(state=x)),
    Entry("controller.evaluate:force", lambda x: _evaluate(force=x), K),
    Entry("controller.evaluate:x", lambda x: _evaluate(x=x), X0.size),
    Entry("controller.internal_state", _set_internal_state, X0.size, "internal_state"),
    Entry("controller.lyapunov:output", lambda x: CONTROLLER.lyapunov(x, STATE.M_bar, P)),
    Entry("controller.lyapunov:M_bar", lambda x: CONTROLLER.lyapunov(OUT, x, P), M),
    Entry("controller.lyapunov:p_true", lambda x: CONTROLLER.lyapunov(OUT, STATE.M_bar, x), P.size),
    Entry("OpenLoop:robot", lambda x: pcontrol.OpenLoop(x)),
    Entry("OpenLoop:torques", lambda x: _open_loop(torques=x), NA),
    Entry("OpenLoop:times", lambda x: _open_loop(torques=np.zeros((2, NA)), times=x), 2),
    Entry("OpenLoop:hold", lambda x: _open_loop(hold=x)),
    Entry("OpenLoop:period", lambda x: _open_loop(period=x)),
    Entry("OpenLoop:trajectory", lambda x: _open_loop(trajectory=x)),
    Entry("OpenLoop:name", lambda x: _open_loop(name=x)),
    Entry("OpenLoop.step:t", lambda x: pcontrol.OpenLoop(ROBOT).step(x, Q, V)),
    Entry("OpenLoop.step:v", lambda x: pcontrol.OpenLoop(ROBOT).step(0.0, Q, x), N),
    Entry("Faults:velocity_noise", lambda x: pcontrol.Faults(velocity_noise=x)),
    Entry("Faults:force_noise", lambda x: pcontrol.Faults(force_noise=x)),
    Entry("Simulator:faults", lambda x: _sim(faults=x)),
    Entry("Simulator:wrenches", lambda x: _sim(wrenches=x)),
    Entry("Simulator:continuous", lambda x: _sim(continuous=x)),
    Entry("Simulator:measure_force", lambda x: _sim(measure_force=x)),
    Entry("Simulator:jit", lambda x: _sim(jit=x)),
    Entry("Simulator.run:theta_dot0", lambda x: _run(theta_dot0=x), M),
    Entry("Simulator.run:progress", lambda x: _run(progress=x)),
    Entry("Simulator.run:check", lambda x: _run(check=x)),
    Entry("ExternalWrench:frame", lambda x: _sim(wrenches=pcontrol.ExternalWrench(x, np.zeros(6)))),
    Entry("ExternalWrench:wrench", lambda x: _wrench_run(pcontrol.ExternalWrench("tip1", x)), 6),
    Entry(
        "ExternalWrench:wrench (function)",
        lambda x: _wrench_run(pcontrol.ExternalWrench("tip1", lambda motion: x)),
        6,
        "wrench",
    ),
    Entry("SpringDamperWall:point", lambda x: pcontrol.SpringDamperWall(x, [0, 1, 0], 1.0), 3),
    Entry("SpringDamperWall:normal", lambda x: pcontrol.SpringDamperWall([0, 0, 0], x, 1.0), 3),
    Entry(
        "SpringDamperWall:stiffness", lambda x: pcontrol.SpringDamperWall([0, 0, 0], [0, 1, 0], x)
    ),
    Entry(
        "SpringDamperWall:damping",
        lambda x: pcontrol.SpringDamperWall([0, 0, 0], [0, 1, 0], 1.0, x),
    ),
    Entry("SimulationResult.save:path", _save),
    Entry("SimulationResult.load:path", lambda x: pcontrol.SimulationResult.load(x)),
    Entry("inverse_dynamics:state", lambda x: _inverse(state=x)),
    Entry("inverse_dynamics:theta_ddot", lambda x: _inverse(theta_ddot=x), M),
    Entry("inverse_dynamics:distribution", lambda x: _inverse(distribution=x)),
    Entry("inverse_dynamics:force", lambda x: _inverse(force=x), K),
    Entry("inverse_dynamics:force_weight", lambda x: _inverse(force=np.zeros(K), force_weight=x)),
    Entry("inverse_dynamics:parameters", lambda x: _inverse(parameters=x), P.size),
    Entry("inverse_dynamics:torque_weight", lambda x: _inverse(torque_weight=x), NA),
    Entry("check_reference:robot", lambda x: pcontrol.check_reference(x, TRAJ, 0.1, 0.01)),
    Entry("check_reference:trajectory", lambda x: pcontrol.check_reference(ROBOT, x, 0.1, 0.01)),
    Entry("check_reference:duration", lambda x: pcontrol.check_reference(ROBOT, TRAJ, x, 0.01)),
    Entry("check_reference:dt", lambda x: pcontrol.check_reference(ROBOT, TRAJ, 0.1, x)),
    Entry("MujocoPlant:robot", lambda x: pcontrol.MujocoPlant(x)),
    Entry("MujocoPlant:timestep", lambda x: _mujoco(timestep=x)),
]

# (entry, bad value) pairs that are valid inputs, with the reason (the docstrings say so)
ACCEPTED: dict[tuple[str, str], str] = {
    ("ForceLaw:weight", "zero"): "0: the paper's minimum-norm torques",
    ("ForceLaw:weight", "None"): "None: 0 without a desired force, DEFAULT_FORCE_WEIGHT with",
    ("ForceLaw:gain", "zero"): "0: feed-forward only",
    ("ForceLaw:gain", "negative"): "K_f of any sign: the docstring sets no sign (a matrix)",
    ("ForceLaw:A_f", "negative"): "-1: a scalar A_f is -1 I, Hurwitz",
    ("ForceLaw:desired", "None"): "None: zero desired force",
    ("ForceLaw:desired", "zero"): "0: a zero desired force",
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
    ("controller.step:t", "huge"): "1e200 s is a time (the reference is finite there)",
    ("Faults:position_noise", "zero"): "0: no noise",
    ("Faults:drop_probability", "zero"): "0: no drops",
    ("Faults:delay_steps", "zero"): "0: no delay",
    ("Faults:seed", "zero"): "seed 0",
    ("Simulator:baumgarte", "None"): "None: no Baumgarte stabilisation (documented)",
    ("Simulator.run:theta0", "None"): "None: the reference at t = 0",
    ("AdaptiveHybridController:Q1", "None"): "None: the identity",
    ("AdaptiveHybridController:Q2", "None"): "None: the identity",
    ("AdaptiveHybridController:singularity", "None"): "None: the robot's thresholds",
    ("AdaptiveHybridController:closure", "None"): "None: the robot's closure tolerance",
    ("AdaptiveHybridController:name", "None"): "None: the class's name",
    ("AdaptiveHybridController:name", "text"): "any non-empty string names the controller",
    ("AdaptiveHybridController:jit", "None"): "None: compiled unless PCONTROL_NO_JIT=1",
    ("AdaptiveHybridController:jit", "bool"): "True: the compiled step",
    ("AdaptiveHybridController:distribution_options", "None"): "None: the QP's defaults",
    ("PhysicalGeometry:frequency", "None"): "None: half the damping rate",
    ("PhysicalGeometry:margin", "zero"): "0: the margin may be 0 (in [0, 1))",
    ("controller.evaluate:t", "negative"): "a time before 0 is a time",
    ("controller.evaluate:t", "zero"): "t = 0",
    ("controller.evaluate:force", "None"): "None: no force sensor",
    ("OpenLoop:torques", "None"): "None: zero torques",
    ("OpenLoop:torques", "matrix"): "(3, 3): three samples of the three torques",
    ("OpenLoop:times", "None"): "None: k x period",
    ("OpenLoop:trajectory", "None"): "None: no reference",
    ("OpenLoop:name", "None"): "None: 'open_loop'",
    ("OpenLoop:name", "text"): "any non-empty string names the controller",
    ("OpenLoop.step:t", "negative"): "a time before 0 is a time",
    ("OpenLoop.step:t", "zero"): "t = 0",
    ("Faults:velocity_noise", "zero"): "0: no noise",
    ("Faults:force_noise", "zero"): "0: no noise",
    ("Simulator:faults", "None"): "None: exact measurements",
    ("Simulator:wrenches", "None"): "None: no wrench",
    ("Simulator:wrenches", "empty"): "[]: no wrench",
    ("Simulator:continuous", "bool"): "True: continuous control (the controller can)",
    ("Simulator:measure_force", "bool"): "True: the default",
    ("Simulator:jit", "None"): "None: compiled unless PCONTROL_NO_JIT=1",
    ("Simulator:jit", "bool"): "True: the compiled plants",
    ("Simulator.run:theta_dot0", "None"): "None: the reference's velocity",
    ("Simulator.run:progress", "bool"): "True: a progress bar",
    ("Simulator.run:check", "bool"): "True: the default",
    ("SpringDamperWall:stiffness", "zero"): "0: no spring (a valid wall of no force)",
    ("SpringDamperWall:damping", "zero"): "0: no damping, the default",
    ("inverse_dynamics:force", "None"): "None: the minimum-norm torques",
    ("inverse_dynamics:force_weight", "zero"): "0: the force term has no weight",
    ("inverse_dynamics:parameters", "None"): "None: the state's robot",
    ("inverse_dynamics:torque_weight", "None"): "None: the identity",
    ("check_reference:duration", "zero"): "0: the instant t = 0 alone",
}

GAPS: set[tuple[str, str]] = set()
CASES = cases(ENTRIES, GAPS)


def test_the_catalogue_is_large_enough():
    assert len(ENTRIES) >= 30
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
@given(exponent=st.floats(min_value=-20, max_value=200), sign=st.sampled_from([1.0, -1.0]))
def test_random_velocities_in_a_step(exponent, sign):
    """controller.step at velocities of any magnitude: finite torques within the limits.

    One controller for every example: a step at a velocity where the law overflows raises
    and leaves the internal state as it was, so that the next steps are finite (the bug
    this caught: the estimates went to inf, and later steps returned NaN torques).
    """
    v = STATE.J @ (sign * 10.0**exponent * np.array([1.0, -0.5]))
    try:
        out = CONTROLLER.step(0.0, Q, v)
    except PControlError:
        return
    assert finite(out.tau_a)
    assert np.all(out.tau_a <= ROBOT.torque_upper + 1e-12)
    assert np.all(out.tau_a >= ROBOT.torque_lower - 1e-12)
