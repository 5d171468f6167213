"""The redistribution QP through qpsolvers: every installed solver, checks, fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

from pcontrol.distribution import (
    DistributionStatus,
    ExactBounded,
    MinimumNorm,
    QuadraticProgram,
    make_distributor,
)
from pcontrol.distribution.qp import known_settings
from pcontrol.errors import (
    InvalidInputError,
    PControlError,
    SolverNotInstalledError,
)

from distribution_cases import (
    SEED,
    SIZE_IDS,
    SIZES,
    SOLVER_TOL,
    SOLVERS,
    Case,
    active_cases,
    check_fields,
    check_within,
    infeasible_cases,
    jacobian,
    kkt_equality,
    least_squares_reference,
    null_basis,
    solver_tol,
    unconstrained_case,
)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize(("n_a", "m"), SIZES, ids=SIZE_IDS)
def test_qp_realises_u(solver, n_a, m):
    """J_a^T tau_a = u to the solver's tolerance, limits or not."""
    rng = np.random.default_rng(SEED + 4 + n_a * 10 + m)
    qp = QuadraticProgram(solver)
    for limits in ("none", "wide"):
        case = unconstrained_case(rng, n_a, m, "weighted", limits)
        d = qp(case.problem)
        assert d.status is DistributionStatus.OK
        assert (d.method, d.solver) == ("qp", solver)
        assert np.abs(case.J.T @ d.tau_a - case.u).max() <= solver_tol(solver) * case.scale
        check_fields(d, case)
        check_within(d, case)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("limits", ["none", "wide", "one-sided"])
def test_qp_equals_the_closed_form_when_no_limit_is_active(solver, limits):
    rng = np.random.default_rng(SEED + 8)
    qp = QuadraticProgram(solver)
    for n_a, m in [(2, 2), (3, 2), (4, 2), (5, 2), (6, 3)]:
        for kind in ("plain", "internal"):
            case = unconstrained_case(rng, n_a, m, kind, limits)
            d = qp(case.problem)
            closed = MinimumNorm()(case.problem)
            assert d.status is DistributionStatus.OK
            assert closed.status is DistributionStatus.OK
            np.testing.assert_allclose(d.tau_a, closed.tau_a, atol=solver_tol(solver) * case.scale)


@pytest.mark.parametrize("solver", SOLVERS)
def test_qp_with_active_limits(solver):
    """Within the limits, equal to the exact solution to the solver's tolerance."""
    qp = QuadraticProgram(solver)
    tol = solver_tol(solver)
    for case in active_cases():
        d = qp(case.problem)
        assert d.status is DistributionStatus.OK, case
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual <= tol * case.scale
        np.testing.assert_allclose(d.tau_a, case.reference, atol=tol * case.scale)
        if case.problem.r == 1:  # the spec's bound is 1e-6; the solvers do far better
            exact = ExactBounded()(case.problem).tau_a
            np.testing.assert_allclose(d.tau_a, exact, atol=min(1e-6, tol) * case.scale)


def failing(kind: str):
    """A stand-in for qpsolvers.solve_problem that fails in a given way."""

    def solve_problem(problem, solver, initvals=None, **settings):
        solution = qpsolvers.Solution(problem)
        n = problem.q.size
        A = problem.A.toarray() if hasattr(problem.A, "toarray") else problem.A
        if kind == "raises":
            raise ValueError("the solver crashed")
        solution.found = kind != "not_found"
        solution.x = {
            "not_found": None,
            "nan": np.full(n, np.nan),
            "garbage": np.full(n, 1e30),
            "wrong_shape": np.zeros(n + 1),
            "off_by_1e-3": np.linalg.lstsq(A, problem.b, rcond=None)[0] + 1e-3,
        }[kind]
        return solution

    return solve_problem


FAILURES = ["not_found", "nan", "garbage", "wrong_shape", "off_by_1e-3", "raises"]


@pytest.mark.parametrize("kind", FAILURES)
def test_failing_solver_falls_back(kind, monkeypatch):
    """SOLVER_FAILED with the exact bounded solution (r = 1 and r >= 2), never NaN."""
    qp = QuadraticProgram("osqp")  # before the patch: construction solves a test problem
    monkeypatch.setattr(qpsolvers, "solve_problem", failing(kind))
    for case in active_cases()[:7]:  # r = 1, 1, 2, 2, 2, 3, 3
        d = qp(case.problem)
        assert d.status is DistributionStatus.SOLVER_FAILED, case
        assert (d.method, d.solver) == ("qp", "osqp")
        check_within(d, case)
        check_fields(d, case)
        assert d.motion_residual <= 1e-12 * case.scale
        np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-10 * case.scale)
    for case in infeasible_cases()[:7]:
        d = qp(case.problem)
        assert d.status is DistributionStatus.INFEASIBLE
        check_within(d, case)
        best = least_squares_reference(case.J, case.u, case.lower, case.upper)
        assert np.linalg.norm(case.J.T @ d.tau_a - case.u) <= best + 1e-9 * case.scale
    # r = 0 feasible
    rng = np.random.default_rng(SEED + 10)
    case = unconstrained_case(rng, 3, 3, "plain", "wide")
    d = qp(case.problem)
    assert d.status is DistributionStatus.SOLVER_FAILED
    np.testing.assert_allclose(d.tau_a, case.reference, atol=1e-12 * case.scale)


@pytest.mark.parametrize("solver", SOLVERS)
def test_every_solver_with_infinite_limits(solver):
    """Each installed solver takes +-inf limits (all, one side, mixed) and is accurate."""
    rng = np.random.default_rng(SEED + 11)
    qp = QuadraticProgram(solver, warm_start=False)
    tol = solver_tol(solver)
    for n_a, m in [(3, 2), (4, 2), (5, 3)]:
        J = jacobian(rng, n_a, m)
        u = 5.0 * rng.normal(size=m)
        feasible = kkt_equality(J, u) + null_basis(J) @ (3.0 * rng.normal(size=n_a - m))
        upper = feasible + 0.3  # the minimum norm is (very likely) outside
        cases = [
            Case(J, u, np.full(n_a, -np.inf), np.full(n_a, np.inf)),
            Case(J, u, None, upper),
            Case(J, u, np.where(np.arange(n_a) % 2, -np.inf, feasible - 0.3), upper),
        ]
        for case in cases:
            assert case.reference is not None
            d = qp(case.problem)
            assert d.status is DistributionStatus.OK
            check_within(d, case)
            np.testing.assert_allclose(d.tau_a, case.reference, atol=tol * case.scale)
    assert qp.build(cases[0].problem).lb is None  # an all-infinite side is omitted


def test_solver_tolerance_table_covers_the_installed_solvers():
    assert set(SOLVERS) <= set(SOLVER_TOL), "measure the new solver and add it to SOLVER_TOL"


@pytest.mark.parametrize("solver", SOLVERS)
def test_warm_start_passes_the_previous_solution(solver, monkeypatch):
    calls = []
    real = qpsolvers.solve_problem

    def recording(problem, solver, initvals=None, **settings):
        calls.append(None if initvals is None else np.array(initvals))
        return real(problem, solver, initvals=initvals, **settings)

    case = active_cases()[3]
    moved = Case(case.J, case.u + 1e-3, case.lower, case.upper, case.W, case.G, case.g)
    qp = QuadraticProgram(solver)
    cold = QuadraticProgram(solver, warm_start=False)
    monkeypatch.setattr(qpsolvers, "solve_problem", recording)
    first = qp(case.problem)
    second = qp(moved.problem)
    assert calls[0] is None
    np.testing.assert_array_equal(calls[1], first.tau_a)
    assert second.status is DistributionStatus.OK
    np.testing.assert_allclose(second.tau_a, moved.reference, atol=solver_tol(solver) * moved.scale)
    # the same answer as a cold solve
    np.testing.assert_allclose(
        second.tau_a, cold(moved.problem).tau_a, atol=solver_tol(solver) * moved.scale
    )
    assert calls[2] is None  # warm_start=False
    qp.reset()
    qp(moved.problem)
    assert calls[3] is None  # reset forgets


def test_unknown_and_missing_solvers():
    with pytest.raises(SolverNotInstalledError, match="installed solvers") as info:
        QuadraticProgram("no_such_solver")
    err = info.value
    assert isinstance(err, PControlError)
    assert err.solver == "no_such_solver"
    assert err.installed == SOLVERS
    assert err.install == ""
    for name in SOLVERS:
        assert name in str(err)
    missing = [s for s in ("piqp", "highs", "cvxopt", "ecos", "scs", "qpalm") if s not in SOLVERS]
    if missing:
        with pytest.raises(SolverNotInstalledError, match="pip install") as info:
            make_distributor("qp", solver=missing[0])
        assert info.value.solver == missing[0]
        assert info.value.install.startswith("pip install ")
        assert info.value.install in str(info.value)


@pytest.mark.parametrize(
    ("solver", "install"),
    [
        ("proxqp", "pip install proxsuite"),
        ("daqp", "pip install daqp"),
        ("quadprog", "pip install quadprog"),
        ("clarabel", "pip install clarabel"),
        ("osqp", "pip install osqp"),
        ("highs", "pip install highspy"),
        ("piqp", "pip install piqp"),
        ("cvxopt", "pip install cvxopt"),
    ],
)
def test_install_hints(solver, install, monkeypatch):
    """As if the solver were not installed: the hint names the pip package."""
    monkeypatch.setattr(qpsolvers, "available_solvers", [s for s in SOLVERS if s != solver])
    with pytest.raises(SolverNotInstalledError) as info:
        QuadraticProgram(solver)
    assert info.value.install == install
    assert f"`{install}`" in str(info.value)
    assert solver not in info.value.installed


@pytest.mark.parametrize("solver", SOLVERS)
def test_refused_settings_fail_at_construction_listing_the_valid_ones(solver, capfd):
    with pytest.raises(InvalidInputError, match="refuses 'no_such_setting'") as info:
        QuadraticProgram(solver, settings={"no_such_setting": 1.0, "verbose": False})
    error = info.value
    assert error.name == "settings"
    assert error.solver == solver
    assert error.received == ("no_such_setting",)  # verbose alone is accepted
    valid = known_settings(solver)
    if valid:
        assert "verbose" in valid or solver == "daqp"
        assert f"valid settings of {solver}: " in str(error)
        assert error.expected == valid
    else:
        assert valid == ()
        assert "takes no settings" in str(error)
    assert "\n" not in str(error)  # one line
    assert capfd.readouterr().out == ""  # what the solver printed is in the message


def test_a_refused_setting_value_is_named_with_the_solvers_reason(capfd):
    with pytest.raises(InvalidInputError, match="max_iter must be positive") as info:
        QuadraticProgram("osqp", settings={"max_iter": -5})
    assert info.value.received == ("max_iter",)
    out = capfd.readouterr()
    assert out.out == out.err == ""


@pytest.mark.parametrize(
    ("settings", "words"),
    [
        ("eps_abs", "must be a mapping"),
        ([("eps_abs", 1e-6)], "must be a mapping"),
        ({1: 2}, "must be a mapping"),
        ({"eps_abs": float("nan")}, "not a valid setting value"),
        ({"eps_abs": 1j}, "not a valid setting value"),
        ({"eps_abs": None}, "not a valid setting value"),
        ({"initvals": [0.0]}, "cannot be a setting"),
        ({"solver": "daqp"}, "cannot be a setting"),
    ],
)
def test_malformed_settings_are_refused_before_any_solve(settings, words):
    with pytest.raises(InvalidInputError, match=words) as info:
        QuadraticProgram("osqp", settings=settings)
    assert info.value.name == "settings"


def test_known_settings_are_accepted():
    for solver in SOLVERS:
        valid = known_settings(solver)
        assert valid is None or isinstance(valid, tuple)
    assert {"eps_abs", "max_iter", "polishing"} <= set(known_settings("osqp"))
    assert known_settings("quadprog") == ()
    assert known_settings("no_such_solver") is None
    qp = QuadraticProgram("osqp", settings={"eps_abs": 1e-9, "max_iter": 1000})
    assert qp.settings["eps_abs"] == 1e-9
