"""Robot's and the reference's gaps that mutation testing found (docs/testing.md).

The constructor's refusals say which robot and which argument, its name and source, the
copies (with_*) keep everything else, the home is read-only, states use the data given,
and the demonstration reference's refusals.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import ClosureTolerance, Robot
from pcontrol.errors import InvalidInputError, RobotDescriptionError, UnknownNameError
from pcontrol.model.reference import resolve_reference
from pcontrol.model.singularity import SingularityThresholds


def build(seed, **changes):
    args = {
        "model": seed.model,
        "closures": seed.closures,
        "actuated_joints": seed.actuated_joints,
        "home": seed.home,
        "name": "demo",
        "source": "demo.urdf",
    }
    args.update(changes)
    return Robot(args.pop("model"), args.pop("closures"), args.pop("actuated_joints"), **args)


@pytest.mark.parametrize(
    ("changes", "name", "words"),
    [
        ({"model": "model"}, "model", "model must be a pinocchio.Model"),
        ({"speed": 1.0}, None, "Robot"),
        ({"name": 3}, "name", None),
        ({"source": 3}, "source", None),
        ({"variants": [3]}, "variants", None),
        ({"singularity": 3}, "singularity", None),
        ({"closure_tolerance": 3}, "closure_tolerance", None),
        ({"gravity": [0.0, 0.0]}, "gravity", None),
        ({"gravity": [0.0, 0.0, 1e7]}, "gravity", "[m/s^2]"),
        ({"actuated_joints": [3]}, "actuated_joints", None),
        ({"armature": [-1.0, 0.0, 0.0]}, "armature", "robot 'demo' (demo.urdf): armature"),
        (
            {"torque_limits": [-1.0, 1.0, 1.0]},
            "torque_limits",
            "robot 'demo' (demo.urdf): torque_limits",
        ),
        ({"home": np.zeros(3)}, "home", None),
        ({"reference": 3}, "reference", None),
    ],
)
def test_constructor_refusals(seed, changes, name, words):
    with pytest.raises(InvalidInputError) as info:
        build(seed, **changes)
    if name is not None:
        assert info.value.name == name
    if words is not None:
        assert words in str(info.value)


def test_constructor_refusals_of_the_mechanism(seed):
    with pytest.raises(UnknownNameError, match=r"in robot 'demo' \(demo.urdf\)"):
        build(seed, actuated_joints=["theta1", "nothing", "theta3"])
    under = build(seed, actuated_joints=["theta1"])  # under-actuated: a valid description
    assert (under.n_a, under.m, under.r) == (1, 2, -1)
    loops = [*seed.closures, pcontrol.LoopClosure("loop23", "tip2", "tip3", "point", "x y")]
    with pytest.raises(RobotDescriptionError, match="over-constrained") as info:
        build(seed, closures=loops)
    assert (info.value.k, info.value.n) == (6, 6)
    assert str(info.value).startswith("robot 'demo' (demo.urdf): the closures have 6")


def test_names_sources_and_copies(seed):
    robot = build(seed)
    assert (robot.name, robot.source) == ("demo", "demo.urdf")
    model = pin.Model(seed.model)
    model.name = ""
    unnamed = build(seed, model=model, name=None, source=None)
    assert (unnamed.name, unnamed.source) == ("robot", None)
    assert build(seed, name=None).name == seed.model.name
    assert build(seed, variants=("a", "b")).variants == ("a", "b")
    with pytest.raises(ValueError, match="read-only"):
        robot.home[0] = 0.0
    np.testing.assert_array_equal(robot.qidx_a, [seed.q_index(j) for j in seed.actuated_joints])
    thresholds = SingularityThresholds(warn=10.0, error=1e6)
    assert build(seed, singularity=thresholds).singularity == thresholds
    tight = ClosureTolerance(warn=1e-9, error=1e-6)
    copy = robot.with_closure_tolerance(tight)
    assert copy.closure_tolerance == tight
    assert copy.name == "demo"
    with pytest.raises(InvalidInputError) as info:
        robot.with_closure_tolerance(3)
    assert info.value.name == "tolerance"
    limited = robot.with_torque_limits(([-1.0, -2.0, -3.0], [1.0, 2.0, 3.0]))
    gravity = limited.with_gravity([0.0, -1.0, 0.0])
    np.testing.assert_array_equal(gravity.torque_lower, [-1.0, -2.0, -3.0])  # kept
    np.testing.assert_array_equal(gravity.gravity, [0.0, -1.0, 0.0])
    assert gravity.actuated_joints == seed.actuated_joints
    with pytest.raises(InvalidInputError, match=r"\[m/s\^2\]") as info:
        robot.with_gravity([0.0, 0.0, 1e7])
    assert info.value.name == "gravity"
    with pytest.raises(InvalidInputError) as info:
        robot.with_independent_joints("theta1")
    assert info.value.name == "joints"


def test_states_and_kinematics_use_the_data_given(seed):
    data = seed.model.createData()
    state = seed.state(seed.home, data=data)
    M = np.array(state.M)
    np.testing.assert_array_equal(np.triu(data.M), np.triu(M))  # computed in data
    other = seed.model.createData()
    reduced = seed.reduced_state(seed.home[seed.qidx_i] + 0.1, [0.1, -0.2], data=other)
    np.testing.assert_array_equal(np.triu(other.M), 0.0)
    M = np.array(reduced.M)
    np.testing.assert_array_equal(np.triu(other.M), np.triu(M))
    fresh = seed.model.createData()
    pin.computeJointJacobians(seed.model, fresh, reduced.q)
    np.testing.assert_allclose(seed.kinematics.jacobian(fresh) @ reduced.v, 0.0, atol=1e-12)
    with pytest.raises(InvalidInputError, match=r"\[rad/s or m/s\]") as info:
        seed.reduced_state(seed.home[seed.qidx_i], [1e7, 0.0])
    for call in (seed.residual, lambda q: seed.frame_placement(q, "tip1")):
        with pytest.raises(InvalidInputError) as info:
            call(np.zeros(3))
        assert info.value.name == "q"


def test_the_reference_refusals(seed):
    model = seed.model
    default = resolve_reference(model, None, 3, "w")
    np.testing.assert_array_equal(default.amplitude, [0.05] * 3)
    for bad in (3, (1.0,), (1.0, 2.0, "tip1", 4)):
        with pytest.raises(InvalidInputError) as info:
            resolve_reference(model, bad, 2, "w")
        err = info.value
        assert (err.name, err.expected, err.received) == (
            "reference", "(amplitude, frequency[, frame])", type(bad).__name__
        )  # fmt: skip
        words = "reference must be (amplitude, frequency) or (amplitude, frequency, frame)"
        assert str(err).startswith(f"{words}, got {type(bad).__name__}")
    with pytest.raises(UnknownNameError, match="in robot 'w'"):
        resolve_reference(model, ([0.1] * 6, [1.0] * 6, "nowhere"), 2, "robot 'w'")
    with pytest.raises(InvalidInputError, match="reference amplitude") as info:
        resolve_reference(model, ([1e7, 0.1], [1.0, 2.0]), 2, "w")
    assert info.value.name == "reference amplitude"
    ok = resolve_reference(model, [[0.1] * 6, [1.0] * 6, "tip1"], 2, "w")
    assert ok.frame == "tip1"
    assert ok.amplitude.shape == (6,)


def test_a_robot_without_source_and_a_passive_one(seed):
    with pytest.raises(RobotDescriptionError) as info:
        build(seed, source=None, independent_joints=("theta1", "theta1"))
    assert str(info.value).startswith("robot 'demo': independent_joints gives 2 coordinates")
    passive = build(seed, actuated_joints=())
    assert passive.qidx_a.dtype.kind == "i"
    assert passive.home[passive.qidx_a].shape == (0,)
