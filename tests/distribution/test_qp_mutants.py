"""The QP distributors' gaps that mutation testing found (docs/testing.md).

A solver outside the measured set (finite limits as inequality rows), solutions that
must be refused or accepted, the fallback's statuses and names at scale, an overflowing
objective, the attributes and reprs, the settings read from the solvers, and the in-place
OSQP across problems whose numbers change.
"""

from __future__ import annotations

import importlib.metadata
import warnings

import numpy as np
import pytest
import qpsolvers

import pcontrol.distribution.qp as qp_module
from pcontrol.distribution import (
    DistributionProblem,
    DistributionStatus,
    InPlaceOSQP,
    QuadraticProgram,
)
from pcontrol.errors import InvalidInputError, SolverError, SolverNotInstalledError

from distribution_cases import (
    SEED,
    SOLVERS,
    active_cases,
    infeasible_cases,
    jacobian,
    kkt_equality,
    null_basis,
    qp_by_enumeration,
    weights,
)

REAL_SOLVE = qpsolvers.solve_problem


@pytest.fixture
def foreign(monkeypatch):
    """An installed solver pcontrol knows nothing of ("foreign": OSQP underneath, asked
    with no settings of pcontrol's): it gets no defaults and finite-limit rows."""
    calls = []

    def solve(problem, solver, initvals=None, **settings):
        if solver != "foreign":
            return REAL_SOLVE(problem, solver=solver, initvals=initvals, **settings)
        calls.append((problem, settings))
        if settings.get("fail"):
            raise ValueError("foreign refuses this\nsecond line")
        return REAL_SOLVE(problem, solver="osqp", eps_abs=1e-12, eps_rel=1e-12, polishing=True)

    monkeypatch.setattr(qpsolvers, "available_solvers", [*SOLVERS, "foreign"])
    monkeypatch.setattr(qpsolvers, "solve_problem", solve)
    return calls


def test_a_foreign_solver_gets_limits_as_rows(foreign):
    qp = QuadraticProgram("foreign")
    assert qp.settings == {}
    assert qp.tolerance == 1e-6
    assert repr(qp) == "QuadraticProgram(solver='foreign', warm_start=True, tolerance=1e-06)"
    rng = np.random.default_rng(SEED + 60)
    mixed = 0
    for case in active_cases()[:9]:
        problem = case.problem
        built = qp.build(problem)
        d = qp(problem)
        assert d.status is DistributionStatus.OK
        np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-7 * case.scale)
        if np.isfinite(case.lower).all() and np.isfinite(case.upper).all():
            assert built.G is None  # a finite box stays a box
            np.testing.assert_array_equal(built.lb, case.lower)
            continue
        mixed += 1
        assert built.lb is None
        assert built.ub is None
        finite = np.isfinite(case.lower).sum() + np.isfinite(case.upper).sum()
        assert built.G.shape == (finite, problem.n_a)
        assert built.h.shape == (finite,)
        # G tau <= h is the box, point by point
        G = built.G.toarray() if hasattr(built.G, "toarray") else built.G
        for _ in range(20):
            tau = case.reference + rng.normal(scale=0.5, size=problem.n_a)
            inside = np.all(tau >= case.lower) and np.all(tau <= case.upper)
            assert bool(np.all(G @ tau <= built.h)) == inside
    assert mixed >= 2
    # no finite limit at all: no rows
    p = DistributionProblem.build(np.eye(3)[:, :2], [1.0, 2.0], -np.inf, np.inf)
    assert qp.build(p).G is None


def test_a_foreign_solver_gets_rows_when_one_side_is_partly_infinite(foreign):
    """lower partly -inf, upper finite (and the reverse): still rows, never an inf bound."""
    qp = QuadraticProgram("foreign")
    J = np.eye(3)[:, :2]
    for lower, upper in (([-1.0, -np.inf, -1.0], 2.0), (-2.0, [1.0, np.inf, 1.0])):
        built = qp.build(DistributionProblem.build(J, [0.5, 0.5], lower, upper))
        assert built.lb is None
        assert built.ub is None
        assert built.G.shape == (5, 3)  # the five finite limits


def test_measured_solvers_take_infinite_limits_as_bounds():
    qp = QuadraticProgram("osqp")
    assert qp.tolerance == 1e-8
    p = DistributionProblem.build(np.eye(3)[:, :2], [1.0, 2.0], [-1.0, -np.inf, -1.0], None)
    built = qp.build(p)
    assert built.G is None
    assert built.ub is None
    np.testing.assert_array_equal(built.lb, [-1.0, -np.inf, -1.0])
    built = qp.build(DistributionProblem.build(np.eye(3)[:, :2], [1.0, 2.0], None, 5.0))
    assert built.lb is None
    assert built.G is None
    np.testing.assert_array_equal(built.ub, [5.0] * 3)


def test_a_foreign_solver_refusing_or_raising(foreign):
    """Its reasons are the exception's first line; no settings list to give."""
    with pytest.raises(InvalidInputError) as info:
        QuadraticProgram("foreign", settings={"fail": True})
    err = info.value
    assert "ValueError: foreign refuses this" in str(err)
    assert "second line" not in str(err)
    assert "see the documentation of foreign for its settings" in str(err)
    assert (err.name, err.expected, err.received, err.solver) == (
        "settings", None, ("fail",), "foreign"
    )  # fmt: skip


def test_settings_refused_only_together_are_a_solver_error(monkeypatch):
    def solve(problem, solver, initvals=None, **settings):
        if settings.get("eps_abs") == 1e-5 and settings.get("max_iter") == 17:
            raise ValueError("not these two together")
        return REAL_SOLVE(problem, solver=solver, initvals=initvals, **settings)

    monkeypatch.setattr(qpsolvers, "solve_problem", solve)
    with pytest.raises(SolverError) as info:
        QuadraticProgram("osqp", settings={"eps_abs": 1e-5, "max_iter": 17})
    err = info.value
    assert str(err).startswith("QP solver 'osqp' refused a test problem with the settings {")
    assert err.solver == "osqp"
    assert err.status == "ValueError: not these two together"
    assert err.settings["eps_abs"] == 1e-5
    assert err.settings["polishing"] is True


def test_a_long_reason_is_cut(foreign, monkeypatch):
    def solve(problem, solver, initvals=None, **settings):
        raise RuntimeError("x" * 500)

    monkeypatch.setattr(qpsolvers, "solve_problem", solve)
    with pytest.raises(SolverError) as info:
        QuadraticProgram("foreign")
    assert info.value.status == ("RuntimeError: " + "x" * 500)[:200]


def fake_solution(x, found=True):
    solution = qpsolvers.Solution(qpsolvers.Problem(np.eye(1), np.zeros(1)))
    solution.x, solution.found = x, found
    return solution


def test_solutions_accepted_and_refused(monkeypatch):
    """A right x as a column is taken; a right x not 'found' is not; large scales are relative."""
    qp = QuadraticProgram("osqp")
    case = active_cases()[0]
    answers = {}

    def solve(problem, solver, initvals=None, **settings):
        return answers["next"]

    monkeypatch.setattr(qpsolvers, "solve_problem", solve)
    answers["next"] = fake_solution(case.reference.reshape(-1, 1))
    d = qp(case.problem)
    assert (d.status, d.method, d.solver) == (DistributionStatus.OK, "qp", "osqp")
    assert qp.last_solution is answers["next"]
    answers["next"] = fake_solution(case.reference, found=False)
    assert qp(case.problem).status is DistributionStatus.SOLVER_FAILED
    # at scale 1e4 a residual of 1e-11 (relative 1e-15) is a solution
    J = jacobian(np.random.default_rng(SEED + 61), 3, 2)
    u = np.array([1e4, -2e4])
    tau = kkt_equality(J, u) + 1e-11
    p = DistributionProblem.build(J, u, -1e6, 1e6)
    answers["next"] = fake_solution(tau)
    assert qp(p).status is DistributionStatus.OK


def test_fallback_names_and_scale(monkeypatch):
    """A failing solver: r <= 1 infeasible says qp/osqp; r = 2 at scale 1e4 is SOLVER_FAILED."""
    qp = QuadraticProgram("osqp")
    monkeypatch.setattr(qpsolvers, "solve_problem", lambda *a, **k: None)
    for case in infeasible_cases()[:5]:
        d = qp(case.problem)
        assert d.status is DistributionStatus.INFEASIBLE
        assert (d.method, d.solver) == ("qp", "osqp")
    r0 = DistributionProblem.build(np.diag([1.0, 2.0]), [1.0, 1.0], -5.0, 5.0)
    d = qp(r0)
    assert (d.status, d.method, d.solver) == (DistributionStatus.SOLVER_FAILED, "qp", "osqp")
    rng = np.random.default_rng(SEED + 62)
    J = jacobian(rng, 4, 2)
    u = np.array([2e4, -1e4])
    tau0 = kkt_equality(J, u) + null_basis(J) @ np.array([300.0, -200.0])
    p = DistributionProblem.build(J, u, tau0 - 50.0, tau0 + 50.0)
    d = qp(p)
    assert d.status is DistributionStatus.SOLVER_FAILED
    np.testing.assert_allclose(d.tau_a, qp_by_enumeration(J, u, tau0 - 50, tau0 + 50), atol=1e-8)


@pytest.mark.parametrize("n_a", [3, 4])
@pytest.mark.parametrize("make", [QuadraticProgram, InPlaceOSQP], ids=["qp", "in_place"])
def test_an_overflowing_objective_is_not_solved(make, n_a):
    """H not finite: no solver call, the plain bounded solution, SOLVER_FAILED."""
    rng = np.random.default_rng(SEED + 63)
    J = jacobian(rng, n_a, 2)
    u = rng.normal(size=2)
    p = DistributionProblem.build(J, u, -10.0, 10.0, G=np.full((1, n_a), 1e155))
    qp = make()
    qp(DistributionProblem.build(J, u, -10.0, 10.0))  # a solution before
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = qp(p)
    assert qp.last_solution is None or make is InPlaceOSQP
    assert (d.status, d.method, d.solver) == (DistributionStatus.SOLVER_FAILED, "qp", "osqp")
    reference = qp_by_enumeration(J, u, -10.0 * np.ones(n_a), 10.0 * np.ones(n_a))
    np.testing.assert_allclose(d.tau_a, reference, atol=1e-10)


def test_attributes_and_reprs():
    qp = QuadraticProgram("osqp")
    assert qp.last_solution is None
    qp(active_cases()[0].problem)
    assert isinstance(qp.last_solution, qpsolvers.Solution)
    qp.reset()
    assert qp.last_solution is None
    with pytest.raises(InvalidInputError) as info:
        QuadraticProgram(3)
    assert info.value.name == "solver"
    with pytest.raises(InvalidInputError) as info:
        QuadraticProgram("osqp", warm_start="yes")
    assert info.value.name == "warm_start"
    for settings, key in [({"solver": "x"}, ("solver",)), ({"eps_abs": float("nan")}, None)]:
        with pytest.raises(InvalidInputError) as info:
            QuadraticProgram("osqp", settings=settings)
        err = info.value
        assert err.name == "settings"
        if key:
            assert (err.expected, err.received) == ("solver settings", key)
        else:
            assert err.expected == "a real number, a boolean or a string"
            assert err.received == {"eps_abs": "nan"}
    inplace = InPlaceOSQP(settings={"max_iter": 7777}, tolerance=1e-5)
    assert (inplace.settings["max_iter"], inplace.tolerance) == (7777, 1e-5)
    assert inplace.warm_start is True
    assert repr(inplace) == "InPlaceOSQP(warm_start=True, tolerance=1e-05)"


def test_not_installed_messages(monkeypatch):
    monkeypatch.setattr(qpsolvers, "available_solvers", [])
    with pytest.raises(SolverNotInstalledError) as info:
        QuadraticProgram("osqp")
    assert str(info.value).endswith("installed solvers: none")
    assert info.value.status == "not installed"
    with pytest.raises(SolverNotInstalledError) as info:
        QuadraticProgram("magic")
    assert "qpsolvers does not know it (known solvers: clarabel, " in str(info.value)
    monkeypatch.setattr(qpsolvers, "available_solvers", list(SOLVERS))
    with pytest.raises(SolverNotInstalledError) as info:
        QuadraticProgram("magic")
    assert str(info.value).endswith(f"installed solvers: {', '.join(SOLVERS)}")
    no_wheel = [s for s, install in qp_module._INSTALL.items() if not install]
    if no_wheel:
        with pytest.raises(SolverNotInstalledError, match="no wheel on PyPI"):
            QuadraticProgram(no_wheel[0])


@pytest.mark.parametrize("solver", SOLVERS)
def test_known_settings_include_pcontrols_defaults(solver):
    """What pcontrol sets is among what the solver says it takes (read from the solver)."""
    known = qp_module.known_settings(solver)
    defaults = set(qp_module._DEFAULT_SETTINGS[solver])
    if solver == "quadprog":
        assert known == ()
        return
    assert known, solver
    assert defaults <= set(known), defaults - set(known)
    assert not any(name.startswith("_") or name in "HgACblux" for name in known)
    if solver == "proxqp":
        assert {"backend", "eps_abs", "max_iter", "check_duality_gap"} <= set(known)
        assert not {"l_box", "u_box"} & set(known)  # bounds of another overload, not settings
        assert len(known) < 40
    if solver == "daqp":
        assert len(known) < 20
    if solver == "clarabel":
        assert "default" not in known


def test_osqp_defaults_are_the_documented_ones():
    """Polishing with 10 refinement iterations, and no exception from OSQP 1.x itself."""
    assert qp_module._osqp_settings() == {
        "polishing": True, "polish_refine_iter": 10, "raise_error": False
    }  # fmt: skip
    assert qp_module._DEFAULT_SETTINGS["osqp"]["polishing"] is True


@pytest.mark.parametrize(
    ("version", "expected"),
    [
        # OSQP 1.x renamed polish to polishing and warns unless raise_error is set
        ("1.0.0", {"polishing": True, "polish_refine_iter": 10, "raise_error": False}),
        ("2.3.1", {"polishing": True, "polish_refine_iter": 10, "raise_error": False}),
        ("0.6.7", {"polish": True, "polish_refine_iter": 10}),  # OSQP 0.6's names
        (None, {"polishing": True, "polish_refine_iter": 10, "raise_error": False}),
    ],
)
def test_osqp_settings_follow_its_major_version(monkeypatch, version, expected):
    """The settings' names follow OSQP's major version; an unknown version is taken as 1.x."""

    def fake_version(name):
        if name != "osqp" or version is None:
            raise importlib.metadata.PackageNotFoundError(name)
        return version

    monkeypatch.setattr(importlib.metadata, "version", fake_version)
    assert qp_module._osqp_settings() == expected


def test_in_place_follows_changing_weights_targets_and_limits():
    """One InPlaceOSQP over problems whose H, c, J_a and (infinite) limits change."""
    rng = np.random.default_rng(SEED + 64)
    qp = InPlaceOSQP()
    n_a, m = 4, 2
    J0 = jacobian(rng, n_a, m)
    for k in range(8):
        J = J0 + 0.05 * k * rng.normal(size=J0.shape)
        u = 3.0 * rng.normal(size=m)
        W, G, g = weights(rng, n_a, ("plain", "weighted", "internal")[k % 3])
        tau = kkt_equality(J, u, W, G, g)
        shift = 0.5 * rng.normal(size=n_a) if k % 2 else 0.0  # limits active or not
        lower = tau - rng.uniform(0.1, 1.0, n_a) + shift
        upper = tau + rng.uniform(0.1, 1.0, n_a) + shift
        if k % 4 == 3:
            lower[0], upper[1] = -np.inf, np.inf
        p = DistributionProblem.build(J, u, lower, upper, W, G, g)
        reference = qp_by_enumeration(J, u, lower, upper, W, G, g)
        d = qp(p)
        assert (d.method, d.solver) == ("qp", "osqp")
        assert qp.last_solution is not None
        if reference is None:
            assert d.status is DistributionStatus.INFEASIBLE
        else:
            assert d.status is DistributionStatus.OK, k
            np.testing.assert_allclose(d.tau_a, reference, atol=1e-9 * p.scale)


def test_in_place_is_silent_and_survives_a_raising_solve(capfd):
    qp = InPlaceOSQP()
    case = active_cases()[0]
    qp(case.problem)
    qp(case.problem)
    assert capfd.readouterr().out == ""

    def raising(**_kwargs):
        raise RuntimeError("boom")

    qp._osqp.solve = raising
    d = qp(case.problem)
    assert d.status is DistributionStatus.SOLVER_FAILED
    assert qp.last_solution is None
    np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-10 * case.scale)


def test_a_fallback_whose_least_squares_refuse_the_numbers(monkeypatch):
    """r = 2, the solver failing, L u overflowing: scipy refuses, the result stays finite."""
    qp = QuadraticProgram("osqp")
    monkeypatch.setattr(qpsolvers, "solve_problem", lambda *a, **k: None)
    J = jacobian(np.random.default_rng(SEED + 65), 4, 2)
    p = DistributionProblem.build(J, [1e300, -1e300], -1.0, 1.0, motion_weight=1e10 * np.eye(2))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = qp(p)
    assert np.isfinite(d.tau_a).all()
    assert np.all(np.abs(d.tau_a) <= 1.0)
    assert d.status is DistributionStatus.INFEASIBLE


@pytest.mark.parametrize("error", [OSError, AttributeError])
def test_flushing_c_streams_without_a_c_library(monkeypatch, error):
    """A platform without a C library to ask (CDLL(None) fails, or has no fflush): the
    Python streams are flushed and nothing is raised."""

    def no_library(_name):
        raise error("no C library")

    monkeypatch.setattr(qp_module.ctypes, "CDLL", no_library)
    qp_module._flush_c_streams()
