"""Model-side entry points on their main and error paths: pcontrol.constraint_dynamics
against a dense KKT solve, parameter_scales against its definition computed from the
parameters' names, parameters_from_links' errors, perturb_parameters(armature=False)."""

from __future__ import annotations

import numpy as np
import pytest

import pcontrol
from pcontrol import (
    InvalidInputError,
    LinkParameters,
    link_parameters,
    parameter_scales,
    parameters_from_links,
    perturb_parameters,
)
from pcontrol.model.parameters import parameter_names

from conftest import reachable_states


def kkt(state, tau):
    """[M -A^T; A 0] [qdd; lambda] = [tau - C v - N; -Adot v]: (10) with A qdd + Adot v = 0,
    solved densely (a second formula to pin.constraintDynamics' proximal solver)."""
    n, k = state.robot.n, state.robot.k
    K = np.block([[state.M, -state.A.T], [state.A, np.zeros((k, k))]])
    x = np.linalg.solve(K, np.concatenate([tau - state.nonlinear_effects, -state.drift]))
    return x[:n], x[n:]


def test_constraint_dynamics_against_a_dense_kkt_solve(robot, rng):
    """q_ddot and lambda (pcontrol's rows and sign) of pin.constraintDynamics equal the
    KKT solution (1e-12 relative; measured 3.4e-15 at most over every robot: the
    proximal mu = 1e-9 only regularises the dropped zero rows), the constraint force is
    A^T lambda, Baumgarte terms change nothing on the manifold; an unknown setting is
    refused with the valid ones."""
    for s in reachable_states(robot, rng, count=2):
        tau = rng.normal(size=robot.n)
        out = pcontrol.constraint_dynamics(robot, s.q, s.v, tau)
        qdd, lam = kkt(s, tau)
        scale = max(1.0, float(np.abs(qdd).max()), float(np.abs(lam).max()))
        assert np.abs(out.q_ddot - qdd).max() < 1e-12 * scale
        assert np.abs(out.multipliers - lam).max() < 1e-12 * scale
        assert np.abs(out.constraint_force - s.A.T @ lam).max() < 1e-12 * scale
        same = pcontrol.constraint_dynamics(robot, s.q, s.v, tau, baumgarte=(400.0, 40.0))
        assert np.abs(same.q_ddot - qdd).max() < 1e-12 * scale  # on the manifold: no gap
    with pytest.raises(InvalidInputError, match="valid options: mu, accuracy") as info:
        pcontrol.constraint_dynamics(robot, robot.home, np.zeros(robot.n), np.zeros(robot.n), m=1)
    assert info.value.name == "m"


def test_a_larger_proximal_mu_changes_the_answer(seed_robot, rng):
    s = reachable_states(seed_robot, rng, count=1)[0]
    tau = rng.normal(size=seed_robot.n)
    qdd, _ = kkt(s, tau)
    exact = pcontrol.constraint_dynamics(seed_robot, s.q, s.v, tau)
    loose = pcontrol.constraint_dynamics(seed_robot, s.q, s.v, tau, mu=0.5, max_iterations=1)
    assert np.abs(exact.q_ddot - qdd).max() < 1e-12 * max(1.0, np.abs(qdd).max())
    assert np.abs(loose.q_ddot - qdd).max() > 1e-6


def test_parameter_scales(robot):
    """s_i = max(|p_i|, floor RMS(group of p_i)), groups by the parameters' names (mass,
    first moments mc*, inertias I*, armatures), exact; floor 0 gives |p|; errors."""
    model = robot.model
    p = perturb_parameters(model, relative_error=0.3, seed=3)
    names = parameter_names(model)
    kind = [n.rsplit(".", 1)[1] for n in names]
    group = [
        "m" if k == "m" else "mc" if k.startswith("mc") else "I" if k.startswith("I") else k
        for k in kind
    ]
    assert set(group) == {"m", "mc", "I", "armature"}
    for floor in (0.1, 0.5):
        expected = np.empty(p.size)
        for g in set(group):
            idx = [i for i, h in enumerate(group) if h == g]
            rms = np.sqrt(np.mean(p[idx] ** 2))
            expected[idx] = np.maximum(np.abs(p[idx]), floor * rms)
        assert np.array_equal(parameter_scales(model, p, floor=floor), expected)
    assert np.array_equal(parameter_scales(model, p, floor=0.0), np.abs(p))
    assert np.array_equal(parameter_scales(model), parameter_scales(model, robot.parameters))
    with pytest.raises(InvalidInputError, match="floor"):
        parameter_scales(model, p, floor=-1.0)
    with pytest.raises(InvalidInputError, match="shape"):
        parameter_scales(model, p[:-1])
    with pytest.raises(InvalidInputError, match="overflow"):
        parameter_scales(model, np.full(p.size, 1e151))


def test_parameters_from_links_main_and_error_paths(seed_robot):
    model = seed_robot.model
    links = link_parameters(model)
    arm = np.linspace(0.001, 0.006, model.nv)
    p = parameters_from_links(model, links, armature=arm)
    assert np.array_equal(p[-model.nv :], arm)
    assert np.abs(p[: -model.nv] - seed_robot.parameters[: -model.nv]).max() < 1e-16
    with pytest.raises(InvalidInputError, match="need a list of 6 LinkParameters") as info:
        parameters_from_links(model, links[:-1])
    assert info.value.name == "links"
    with pytest.raises(InvalidInputError) as info:
        parameters_from_links(model, "links")
    assert info.value.name == "links"
    with pytest.raises(InvalidInputError) as info:
        parameters_from_links(model, [*links[:-1], "body"])
    assert info.value.name == "links[5]"
    bad = [
        (LinkParameters("x", np.nan, links[0].com, links[0].inertia), "links[0].mass"),
        (LinkParameters("x", 0.3, np.zeros(2), links[0].inertia), "links[0].com"),
        (LinkParameters("x", 0.3, links[0].com, np.eye(2)), "links[0].inertia"),
    ]
    for link, name in bad:
        with pytest.raises(InvalidInputError) as info:
            parameters_from_links(model, [link, *links[1:]])
        assert info.value.name == name
    with pytest.raises(InvalidInputError) as info:
        parameters_from_links(model, links, armature=np.ones(3))
    assert info.value.name == "armature"
    with pytest.raises(InvalidInputError):
        parameters_from_links("model", links)


def test_perturb_parameters_without_the_armatures(seed_robot):
    """armature=False: the bodies scaled (by 1.1, or by seeded factors), the armatures
    kept exactly; a non-boolean flag is refused."""
    model, p = seed_robot.model, seed_robot.parameters
    nb = 10 * (model.njoints - 1)
    wrong = perturb_parameters(model, relative_error=0.1, armature=False)
    assert np.array_equal(wrong[nb:], p[nb:])
    assert np.allclose(wrong[:nb], 1.1 * p[:nb], rtol=1e-15, atol=0)
    with_arm = perturb_parameters(model, relative_error=0.1)
    assert np.allclose(with_arm[nb:], 1.1 * p[nb:], rtol=1e-15, atol=0)
    seeded = perturb_parameters(model, relative_error=0.3, seed=5, armature=False)
    assert np.array_equal(seeded[nb:], p[nb:])
    same_bodies = perturb_parameters(model, relative_error=0.3, seed=5)
    assert np.array_equal(seeded[:nb], same_bodies[:nb])  # the same body factors
    with pytest.raises(InvalidInputError):
        perturb_parameters(model, armature="no")
