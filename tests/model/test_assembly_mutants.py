"""Assembly's gaps that mutation testing found (docs/testing.md).

The iteration's documented bounds (steps clipped to max_step, at most max_iterations, an
early stop at a least-squares minimum, which scipy's least_squares confirms), the data it
leaves behind, the guess and the assembly mode it selects, and its errors' context.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import scipy.optimize

from pcontrol import LoopClosure, Robot
from pcontrol.errors import (
    AssemblyError,
    InvalidInputError,
    LoopClosureError,
    SingularConfigurationError,
)
from pcontrol.model.assembly import solve_closure

# the second assembly mode of the seed robot at its home independent coordinates
# (its last leg's elbow flipped), found by assembling from a guess near it
ALT_DELTA = np.array([0.0, 0.0, 0.0, -2.5])


def alternative_mode(robot):
    guess = robot.home.copy()
    guess[robot.idx_d] += ALT_DELTA
    q = robot.assemble(robot.home[robot.qidx_i], guess=guess, max_step=0.2, max_iterations=200).q
    assert np.abs(q - robot.home).max() > 1.0  # another mode indeed
    return q


def test_steps_are_clipped_and_iterations_counted(seed):
    """max_step bounds each coordinate's change per iteration; max_iterations the count."""
    data = seed.model.createData()
    start = seed.home.copy()
    start[seed.idx_d] += 0.4
    for max_iterations in (1, 3):
        q, err, it = solve_closure(
            seed.model,
            seed.kinematics,
            start.copy(),
            seed.idx_d,
            tolerance=1e-13,
            max_iterations=max_iterations,
            max_step=0.01,
            data=data,
        )
        assert it == max_iterations
        assert np.abs(q - start).max() <= 0.01 * max_iterations + 1e-15
        assert err > 1e-3
    # a full Newton step from far overshoots: halved steps still converge
    far = seed.home.copy()
    far[seed.idx_d] += np.array([0.6, -0.5, 0.4, -0.6])
    q, err, it = solve_closure(
        seed.model, seed.kinematics, far, seed.idx_d,
        tolerance=1e-13, max_iterations=100, max_step=1e3, data=data,
    )  # fmt: skip
    assert err <= 1e-13
    assert np.abs(q - seed.home).max() < 1e-9 or np.abs(q - seed.home).max() > 0.5
    # already assembled: no iteration
    q, err, it = solve_closure(
        seed.model, seed.kinematics, seed.home.copy(), seed.idx_d,
        tolerance=1e-13, max_iterations=5, max_step=0.5, data=data,
    )  # fmt: skip
    assert it == 0
    assert np.array_equal(q, seed.home)
    assert seed.assemble(seed.home[seed.qidx_i], max_iterations=1).iterations == 0


def test_a_least_squares_minimum_stops_early_and_is_the_minimum(seed):
    """Incompatible actuated positions: Gauss-Newton stops at scipy's least-squares minimum."""
    actuated = seed.home[seed.qidx_a] + np.array([0.0, 0.0, 0.3])
    passive = np.array([i for i in range(seed.n) if i not in set(seed.idx_a.tolist())])
    start = seed.home.copy()
    start[seed.qidx_a] = actuated
    data = seed.model.createData()
    q, err, it = solve_closure(
        seed.model, seed.kinematics, start, passive,
        tolerance=1e-14, max_iterations=300, max_step=0.5, data=data,
    )  # fmt: skip
    assert it < 300
    assert err > 1e-3
    # the data hold the Jacobians at the returned q
    fresh = seed.model.createData()
    pin.computeJointJacobians(seed.model, fresh, q)
    pin.updateFramePlacements(seed.model, fresh)
    np.testing.assert_allclose(
        seed.kinematics.jacobian(data), seed.kinematics.jacobian(fresh), atol=1e-15
    )

    def residual(x):
        qq = start.copy()
        qq[passive] = x
        pin.framesForwardKinematics(seed.model, fresh, qq)
        return seed.kinematics.residual(fresh)

    def jacobian(x):
        qq = start.copy()
        qq[passive] = x
        pin.computeJointJacobians(seed.model, fresh, qq)
        pin.updateFramePlacements(seed.model, fresh)
        return seed.kinematics.jacobian(fresh)[:, passive]

    best = scipy.optimize.least_squares(
        residual, start[passive], jac=jacobian, xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    h = residual(q[passive])
    assert np.linalg.norm(h) == pytest.approx(np.linalg.norm(best.fun), rel=1e-12)
    assert np.abs(jacobian(q[passive]).T @ h).max() < 1e-8  # stationary
    fit = seed.actuator_compatibility(actuated, max_iterations=300)
    assert not fit.compatible
    assert fit.residual == pytest.approx(err, rel=1e-9)
    with pytest.raises(AssemblyError, match="mutually inconsistent") as info:
        seed.assemble_actuated(actuated)
    e = info.value
    assert e.iterations == 0
    assert e.residual == pytest.approx(err, rel=1e-4)
    text = np.array2string(np.asarray(actuated, dtype=float), precision=6)
    assert text in str(e)


def test_the_guess_selects_the_mode(seed):
    alt = alternative_mode(seed)
    # assemble, actuator_compatibility and assemble_actuated stay in the guess's mode
    assert np.abs(seed.assemble(seed.home[seed.qidx_i], guess=alt).q - alt).max() < 1e-9
    fit = seed.actuator_compatibility(alt[seed.qidx_a], guess=alt)
    assert fit.compatible
    assert np.array_equal(fit.q, alt)
    polished = seed.assemble_actuated(alt[seed.qidx_a], guess=alt)
    assert np.abs(polished.q - alt).max() < 1e-9
    shifted = alt.copy()
    shifted[seed.idx_d] += 0.05
    near = seed.assemble_actuated(alt[seed.qidx_a], guess=shifted)
    assert np.abs(near.q - alt).max() < 1e-9
    # the guess also picks the turn of a passive angle: phi3 - 2 pi, not phi3
    wound = seed.home.copy()
    wound[5] -= 2 * np.pi - 0.3
    result = seed.assemble_actuated(seed.home[seed.qidx_a], guess=wound)
    assert result.q[5] == pytest.approx(seed.home[5] - 2 * np.pi, abs=1e-9)


def test_assembly_works_in_the_data_it_is_given(seed):
    data = seed.model.createData()
    theta = seed.home[seed.qidx_i] + 0.05
    result = seed.assemble(theta, data=data)
    fresh = seed.model.createData()
    pin.framesForwardKinematics(seed.model, fresh, result.q)
    f = seed.model.getFrameId(seed.closures[0].frame2)
    np.testing.assert_allclose(data.oMf[f].translation, fresh.oMf[f].translation, atol=1e-15)
    with pytest.raises(InvalidInputError) as info:
        seed.assemble(theta, data="data")
    assert (info.value.name, info.value.expected) == ("data", "a Data")


def test_settings_bounds(seed):
    theta = seed.home[seed.qidx_i]
    for kwargs, name in [
        ({"tolerance": 1.5}, "tolerance"),
        ({"max_iterations": 0}, "max_iterations"),
    ]:
        with pytest.raises(InvalidInputError) as info:
            seed.assemble(theta, **kwargs)
        assert info.value.name == name
    seed.assemble(theta, tolerance=1.0, max_iterations=1)
    with pytest.raises(InvalidInputError, match=r"rad or m") as info:
        seed.assemble(theta, guess=np.full(seed.nq, 1e7))
    assert info.value.name == "guess"


def test_unreachable_and_singular_assembly_messages(seed, monkeypatch):
    theta = np.array([1.0512345678, 1.95])
    with pytest.raises(AssemblyError) as info:
        seed.assemble(theta + 3.0)
    assert np.array2string(theta + 3.0, precision=6) in str(info.value)

    def singular(*_args, **_kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(np.linalg, "solve", singular)
    guess = seed.home.copy()
    guess[seed.idx_d] += 0.1
    with pytest.raises(SingularConfigurationError) as info:
        seed.assemble(theta, guess=guess)
    err = info.value
    assert (err.kind, err.condition, err.threshold) == (
        "parametrisation", np.inf, seed.singularity.error
    )  # fmt: skip
    assert str(err) == (
        "redundant_2dof: A_d is singular during assembly at independent coordinates "
        + np.array2string(theta, precision=6)
    )


def test_loops_that_cannot_close_or_have_dependent_rows(seed):
    model = seed.model
    act = list(seed.actuated_joints)
    # z rows of a planar loop are identically zero: dependent at home
    first, second = seed.closures
    closures = [LoopClosure(first.name, first.frame1, first.frame2, "point", "x y z"), second]
    with pytest.raises(LoopClosureError, match="dependent at the home pose") as info:
        Robot(model, closures, act[:2], home=seed.home)
    err = info.value
    assert (err.rank, err.k) == (4, 5)
    assert "(rank 4 of 5)" in str(err)
    # a loop between a tip and a frame it can never reach
    model = pin.Model(model)
    model.addFrame(
        pin.Frame("far", 0, 0, pin.SE3(np.eye(3), np.array([1.3, 0, 0])), pin.FrameType.OP_FRAME)
    )
    closures = [*seed.closures[:1], LoopClosure("far", "tip3", "far", "point", "x y")]
    with pytest.raises(LoopClosureError, match="cannot close near the home guess") as info:
        Robot(model, closures, act, home=seed.home)
    err = info.value
    assert 1e-3 < err.residual < 1.0
    np.testing.assert_array_equal(err.q, seed.home)


def test_inconsistent_actuated_positions_are_reported_as_floats(seed):
    # integer positions name the same positions as their floats: the same message
    texts = []
    for actuated in ([0, 3, 1], [0.0, 3.0, 1.0]):
        with pytest.raises(AssemblyError, match="mutually inconsistent") as info:
            seed.assemble_actuated(actuated)
        texts.append(str(info.value))
    assert texts[0] == texts[1]
    assert "the actuated positions [0. 3. 1.] are mutually inconsistent" in texts[0]
