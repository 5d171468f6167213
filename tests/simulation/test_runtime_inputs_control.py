"""Bad runtime inputs at the control and simulation entry points.

Generated catalogue (machinery and rules: ``tests/runtime_catalogue.py``): every case is a
clear :class:`pcontrol.PControlError` naming the argument, or a documented acceptance
(:data:`ACCEPTED`) with finite outputs. :data:`GAPS` are today's known failures (strict
expected failures: the list only shrinks).
"""

from __future__ import annotations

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

# (entry, bad value) pairs that are valid inputs, with the reason (the docstrings say so)
ACCEPTED: dict[tuple[str, str], str] = {
    ("ForceLaw:weight", "zero"): "0: the paper's minimum-norm torques",
    ("ForceLaw:weight", "None"): "None: 0 without a desired force, DEFAULT_FORCE_WEIGHT with",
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
}

GAPS: set[tuple[str, str]] = {
    ("AdaptiveHybridController:K_d", "huge"),
    ("AdaptiveHybridController:K_d", "huge-vector"),
    ("AdaptiveHybridController:Lambda1", "huge"),
    ("AdaptiveHybridController:Lambda1", "huge-vector"),
    ("AdaptiveHybridController:adaptation", "bool"),
    ("AdaptiveHybridController:adaptation", "complex"),
    ("AdaptiveHybridController:adaptation", "complex-vector"),
    ("AdaptiveHybridController:adaptation", "dict"),
    ("AdaptiveHybridController:adaptation", "empty"),
    ("AdaptiveHybridController:adaptation", "huge"),
    ("AdaptiveHybridController:adaptation", "huge-vector"),
    ("AdaptiveHybridController:adaptation", "long"),
    ("AdaptiveHybridController:adaptation", "object"),
    ("AdaptiveHybridController:adaptation", "short"),
    ("AdaptiveHybridController:adaptation", "text"),
    ("AdaptiveHybridController:adaptation", "text-vector"),
    ("AdaptiveHybridController:distribution", "text"),
    ("AdaptiveHybridController:force_law", "-inf"),
    ("AdaptiveHybridController:force_law", "bool"),
    ("AdaptiveHybridController:force_law", "complex"),
    ("AdaptiveHybridController:force_law", "dict"),
    ("AdaptiveHybridController:force_law", "empty"),
    ("AdaptiveHybridController:force_law", "huge"),
    ("AdaptiveHybridController:force_law", "inf"),
    ("AdaptiveHybridController:force_law", "nan"),
    ("AdaptiveHybridController:force_law", "negative"),
    ("AdaptiveHybridController:force_law", "object"),
    ("AdaptiveHybridController:force_law", "text"),
    ("AdaptiveHybridController:force_law", "zero"),
    ("AdaptiveHybridController:parameter_bounds", "-inf"),
    ("AdaptiveHybridController:parameter_bounds", "bool"),
    ("AdaptiveHybridController:parameter_bounds", "complex"),
    ("AdaptiveHybridController:parameter_bounds", "dict"),
    ("AdaptiveHybridController:parameter_bounds", "empty"),
    ("AdaptiveHybridController:parameter_bounds", "huge"),
    ("AdaptiveHybridController:parameter_bounds", "inf"),
    ("AdaptiveHybridController:parameter_bounds", "nan"),
    ("AdaptiveHybridController:parameter_bounds", "negative"),
    ("AdaptiveHybridController:parameter_bounds", "object"),
    ("AdaptiveHybridController:parameter_bounds", "zero"),
    ("AdaptiveHybridController:period", "None"),
    ("AdaptiveHybridController:period", "bool"),
    ("AdaptiveHybridController:period", "complex"),
    ("AdaptiveHybridController:period", "dict"),
    ("AdaptiveHybridController:period", "empty"),
    ("AdaptiveHybridController:period", "huge"),
    ("AdaptiveHybridController:period", "object"),
    ("AdaptiveHybridController:period", "text"),
    ("AdaptiveHybridController:torque_weight", "huge-vector"),
    ("ComputedTorqueController:K_p", "huge"),
    ("ComputedTorqueController:K_p", "huge-vector"),
    ("Faults:delay_steps", "-inf"),
    ("Faults:delay_steps", "None"),
    ("Faults:delay_steps", "bool"),
    ("Faults:delay_steps", "complex"),
    ("Faults:delay_steps", "dict"),
    ("Faults:delay_steps", "empty"),
    ("Faults:delay_steps", "huge"),
    ("Faults:delay_steps", "inf"),
    ("Faults:delay_steps", "nan"),
    ("Faults:delay_steps", "object"),
    ("Faults:delay_steps", "text"),
    ("Faults:drop_probability", "None"),
    ("Faults:drop_probability", "complex"),
    ("Faults:drop_probability", "dict"),
    ("Faults:drop_probability", "empty"),
    ("Faults:drop_probability", "object"),
    ("Faults:drop_probability", "text"),
    ("Faults:position_noise", "None"),
    ("Faults:position_noise", "bool"),
    ("Faults:position_noise", "complex"),
    ("Faults:position_noise", "dict"),
    ("Faults:position_noise", "empty"),
    ("Faults:position_noise", "huge"),
    ("Faults:position_noise", "object"),
    ("Faults:position_noise", "text"),
    ("Faults:seed", "-inf"),
    ("Faults:seed", "None"),
    ("Faults:seed", "complex"),
    ("Faults:seed", "dict"),
    ("Faults:seed", "empty"),
    ("Faults:seed", "huge"),
    ("Faults:seed", "inf"),
    ("Faults:seed", "nan"),
    ("Faults:seed", "negative"),
    ("Faults:seed", "object"),
    ("Faults:seed", "text"),
    ("ForceLaw:A_f", "negative"),
    ("ForceLaw:desired", "huge-vector"),
    ("ForceLaw:gain", "huge"),
    ("ForceLaw:weight", "bool"),
    ("ForceLaw:weight", "complex"),
    ("ForceLaw:weight", "dict"),
    ("ForceLaw:weight", "empty"),
    ("ForceLaw:weight", "huge"),
    ("ForceLaw:weight", "object"),
    ("ForceLaw:weight", "text"),
    ("Simulator.run:duration", "None"),
    ("Simulator.run:duration", "bool"),
    ("Simulator.run:duration", "complex"),
    ("Simulator.run:duration", "dict"),
    ("Simulator.run:duration", "empty"),
    ("Simulator.run:duration", "huge"),
    ("Simulator.run:duration", "object"),
    ("Simulator.run:duration", "text"),
    ("Simulator.run:theta0", "huge-vector"),
    ("Simulator:baumgarte", "-inf"),
    ("Simulator:baumgarte", "bool"),
    ("Simulator:baumgarte", "complex"),
    ("Simulator:baumgarte", "complex-vector"),
    ("Simulator:baumgarte", "dict"),
    ("Simulator:baumgarte", "empty"),
    ("Simulator:baumgarte", "huge"),
    ("Simulator:baumgarte", "huge-vector"),
    ("Simulator:baumgarte", "inf"),
    ("Simulator:baumgarte", "inf-vector"),
    ("Simulator:baumgarte", "long"),
    ("Simulator:baumgarte", "matrix"),
    ("Simulator:baumgarte", "nan"),
    ("Simulator:baumgarte", "nan-vector"),
    ("Simulator:baumgarte", "negative"),
    ("Simulator:baumgarte", "object"),
    ("Simulator:baumgarte", "short"),
    ("Simulator:baumgarte", "text"),
    ("Simulator:baumgarte", "text-vector"),
    ("Simulator:baumgarte", "zero"),
    ("Simulator:controller", "-inf"),
    ("Simulator:controller", "None"),
    ("Simulator:controller", "bool"),
    ("Simulator:controller", "complex"),
    ("Simulator:controller", "dict"),
    ("Simulator:controller", "empty"),
    ("Simulator:controller", "huge"),
    ("Simulator:controller", "inf"),
    ("Simulator:controller", "nan"),
    ("Simulator:controller", "negative"),
    ("Simulator:controller", "object"),
    ("Simulator:controller", "text"),
    ("Simulator:controller", "zero"),
    ("Simulator:plant", "-inf"),
    ("Simulator:plant", "None"),
    ("Simulator:plant", "bool"),
    ("Simulator:plant", "complex"),
    ("Simulator:plant", "dict"),
    ("Simulator:plant", "empty"),
    ("Simulator:plant", "huge"),
    ("Simulator:plant", "inf"),
    ("Simulator:plant", "nan"),
    ("Simulator:plant", "negative"),
    ("Simulator:plant", "object"),
    ("Simulator:plant", "text"),
    ("Simulator:plant", "zero"),
    ("Simulator:plant_step", "None"),
    ("Simulator:plant_step", "complex"),
    ("Simulator:plant_step", "dict"),
    ("Simulator:plant_step", "empty"),
    ("Simulator:plant_step", "object"),
    ("Simulator:plant_step", "text"),
    ("controller.step:force", "None"),
    ("controller.step:force", "huge-vector"),
    ("controller.step:q", "huge-vector"),
    ("controller.step:t", "None"),
    ("controller.step:t", "bool"),
    ("controller.step:t", "complex"),
    ("controller.step:t", "dict"),
    ("controller.step:t", "empty"),
    ("controller.step:t", "object"),
    ("controller.step:t", "text"),
    ("controller.step:v", "huge-vector"),
}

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
@pytest.mark.xfail(
    strict=True,
    reason="known gap: a step at a huge velocity corrupts the estimates (p_hat -> inf), "
    "and later steps return NaN torques",
)
def test_random_velocities_in_a_step(exponent, sign):
    """controller.step at velocities of any magnitude: finite torques within the limits."""
    v = STATE.J @ (sign * 10.0**exponent * np.array([1.0, -0.5]))
    try:
        out = CONTROLLER.step(0.0, Q, v)
    except PControlError:
        return
    assert finite(out.tau_a)
    assert np.all(out.tau_a <= ROBOT.torque_upper + 1e-12)
    assert np.all(out.tau_a >= ROBOT.torque_lower - 1e-12)
