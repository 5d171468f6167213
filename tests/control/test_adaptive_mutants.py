"""The adaptive controller's options and diagnostics, case by case.

Mutation testing (docs/testing.md): expected values written out from Pinocchio's
parameter layout (m, m c_x, m c_y, m c_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz per body, then the
armatures)."""

from __future__ import annotations

import numpy as np
import pytest

from pcontrol import AdaptiveHybridController, ControlOutput, InvalidInputError
from pcontrol.control import default_parameter_bounds
from pcontrol.trajectory import paper_trajectory


def test_default_bounds_are_the_masses_diagonal_inertias_and_armatures(seed_robot):
    lower, upper = default_parameter_bounds(seed_robot)
    n_b = seed_robot.model.njoints - 1
    expected = np.full(10 * n_b + seed_robot.n, -np.inf)
    for b in range(n_b):
        expected[10 * b + np.array([0, 4, 6, 9])] = 0.0  # m, Ixx, Iyy, Izz
    expected[10 * n_b :] = 0.0
    np.testing.assert_array_equal(lower, expected)
    assert lower[9] == 0.0  # the first body's Izz
    assert lower[10] == 0.0  # the second body's mass
    assert np.isneginf(lower[8])  # Iyz is free
    np.testing.assert_array_equal(upper, np.full(expected.size, np.inf))


def test_lyapunov_needs_an_output_of_this_law(seed_robot):
    ctrl = AdaptiveHybridController(seed_robot, paper_trajectory(), seed_robot.parameters)
    M = np.eye(2)
    with pytest.raises(InvalidInputError, match="got tuple") as info:
        ctrl.lyapunov((1, 2), M, seed_robot.parameters)
    assert (info.value.name, info.value.expected, info.value.received) == (
        "output",
        "ControlOutput",
        "tuple",
    )
    bare = ControlOutput(np.zeros(3))  # a ControlOutput without r, e_m, e_f, p_hat
    with pytest.raises(InvalidInputError, match="got ControlOutput") as info:
        ctrl.lyapunov(bare, M, seed_robot.parameters)
    assert info.value.received == "ControlOutput"


# ---------------------------------------------------------------- options, written out


@pytest.fixture(scope="module")
def heavy_estimate(seed_robot):
    """An estimate other than the robot's: 30 % heavier everywhere (still physical)."""
    return 1.3 * seed_robot.parameters


def test_the_default_damping_is_40_times_the_estimates_home_inertia(seed_robot, heavy_estimate):
    """K_d = "auto": 40 M_bar(home) of the INITIAL ESTIMATE, M_bar column by column from
    Pinocchio's crba on a model carrying the estimate (control_oracles.reduced_dynamics
    at v = 0: M_bar e_i = f(a_r = e_i) - f(0)); any other string is refused by name."""
    from control_oracles import reduced_dynamics

    robot = seed_robot
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), heavy_estimate, jit=False)
    home = robot.state(robot.home)
    zero = np.zeros(robot.m)
    base = reduced_dynamics(robot.model, home, heavy_estimate, zero, zero)
    M_bar = np.column_stack(
        [reduced_dynamics(robot.model, home, heavy_estimate, zero, e) - base for e in np.eye(2)]
    )
    np.testing.assert_allclose(ctrl.K_d, 40.0 * M_bar, rtol=1e-12, atol=0)
    for word in ("fast", "AUTO"):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(robot, paper_trajectory(), heavy_estimate, K_d=word)
        assert (info.value.name, info.value.received) == ("K_d", repr(word))


def test_p1_p2_solve_the_lyapunov_equations_30_31(seed_robot):
    """(30) P1 Lambda1 + Lambda1^T P1 = Q1 and (31) P2 A_f + A_f^T P2 = -Q2, for diagonal
    gains: P1 = Q1 / (2 Lambda1), P2 = Q2 / (2 * 5) (the default A_f = -5 I)."""
    ctrl = AdaptiveHybridController(
        seed_robot, paper_trajectory(), seed_robot.parameters, Lambda1=[4.0, 5.0],
        Q1=[2.0, 3.0], Q2=[1.0, 2.0, 3.0, 4.0], jit=False,
    )  # fmt: skip
    np.testing.assert_allclose(ctrl.P1, np.diag([2.0 / 8.0, 3.0 / 10.0]), rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(
        ctrl.P2, np.diag([1.0, 2.0, 3.0, 4.0]) / 10.0, rtol=1e-14, atol=1e-16
    )
    default = AdaptiveHybridController(
        seed_robot, paper_trajectory(), seed_robot.parameters, jit=False
    )
    np.testing.assert_allclose(default.P1, np.eye(2) / 40.0, rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(default.P2, np.eye(4) / 10.0, rtol=1e-14, atol=1e-16)
    for name, value in (("Q1", -np.eye(2)), ("Q2", "x")):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(
                seed_robot, paper_trajectory(), seed_robot.parameters, **{name: value}
            )
        assert info.value.name == name
    with pytest.raises(InvalidInputError) as info:
        AdaptiveHybridController(
            seed_robot, paper_trajectory(), seed_robot.parameters, Lambda2=np.ones((2, 3))
        )
    assert (info.value.name, info.value.expected, info.value.received) == (
        "Lambda2",
        (2, 4),
        (2, 3),
    )
    with pytest.raises(InvalidInputError) as info:
        AdaptiveHybridController(
            seed_robot, paper_trajectory(), seed_robot.parameters, Lambda2=np.full((2, 4), 1e151)
        )
    assert info.value.name == "Lambda2"


def test_parameter_bounds_errors_name_the_argument_and_the_indices(seed_robot):
    robot = seed_robot
    p0 = robot.parameters
    n_p = p0.size
    traj = paper_trajectory()
    lo, hi = default_parameter_bounds(robot)

    def refused(bounds):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(robot, traj, p0, parameter_bounds=bounds, jit=False)
        return info.value

    err = refused("box")
    assert (err.expected, err.received) == (("physical", None, "(lower, upper)"), "box")
    for bounds, kind in (((lo,), "tuple"), ([lo, hi, hi], "list"), ({"a": 1}, "dict")):
        err = refused(bounds)
        assert str(err).startswith(
            "parameter_bounds must be 'physical' (the default), None or a pair (lower, "
            f"upper) of ({n_p},) arrays, got {kind} "
        )
        assert err.name == "parameter_bounds"
        assert err.expected == ("physical", None, "(lower, upper)")
        assert err.received == repr(bounds)[:60]
        assert len(str(err).split(f"got {kind} ")[1]) == min(60, len(repr(bounds)))
    # lower above upper: the indices listed, the pair received
    up = hi.copy()
    up[[3, 12]] = -1e3
    low = lo.copy()
    low[[3, 12]] = 0.0
    err = refused((low, up))
    assert str(err) == "parameter lower bounds above the upper ones at [3, 12]"
    assert (err.name, err.expected) == ("parameter_bounds", "lower <= upper")
    assert np.array_equal(err.received[0], low)
    assert np.array_equal(err.received[1], up)
    # an initial estimate outside: its indices (below at 0, above at 12), the estimate
    low, up = lo.copy(), hi.copy()
    low[0] = p0[0] + 1.0
    up[12] = p0[12] - 1.0
    err = refused((low, up))
    assert str(err) == "the initial estimate lies outside the parameter bounds at [0, 12]"
    assert (err.name, err.expected) == ("parameters", "within bounds")
    np.testing.assert_array_equal(err.received, p0)
    # each side named; infinities allowed, values beyond 1e150 not
    assert refused((lo[:-1], hi)).name == "parameter_bounds (lower)"
    assert refused((lo, hi[:-1])).name == "parameter_bounds (upper)"
    assert refused((np.full(n_p, -1e151), hi)).name == "parameter_bounds (lower)"
    assert refused((lo, np.full(n_p, 1e151))).name == "parameter_bounds (upper)"
    assert refused((np.full(n_p, np.nan), hi)).name == "parameter_bounds (lower)"
    assert refused((lo, np.full(n_p, np.nan))).name == "parameter_bounds (upper)"
    everything = (np.full(n_p, -np.inf), np.full(n_p, np.inf))
    AdaptiveHybridController(robot, traj, p0, parameter_bounds=everything, jit=False)
    AdaptiveHybridController(robot, traj, p0, parameter_bounds=[lo, hi], jit=False)


@pytest.mark.parametrize("jit", [False, True])
def test_project_clips_the_estimates_only(seed_robot, jit):
    """The box projection: the n_p estimates clipped into the bounds (written out), the
    k filter states left alone, in place; for contiguous, strided and float32 vectors
    (with jit the first projection compiles its clip: seconds)."""
    robot = seed_robot
    p0 = robot.parameters
    n_p, k = p0.size, robot.k
    lo, hi = p0 - 1.0, p0 + 2.0
    ctrl = AdaptiveHybridController(
        robot, paper_trajectory(), p0, parameter_bounds=(lo, hi), jit=jit
    )
    x = np.concatenate([p0, np.zeros(k)])
    x[[0, 5]] -= 3.0  # below: to lo
    x[[1, 20]] += 5.0  # above: to hi
    x[n_p:] = [-7.0, 9.0, 1e3, -1e3]  # filter states: never clipped
    expected = x.copy()
    expected[[0, 5]] = lo[[0, 5]]
    expected[[1, 20]] = hi[[1, 20]]
    y = x.copy()
    assert ctrl.project(y) is y
    np.testing.assert_array_equal(y, expected)
    wide = np.zeros(2 * x.size)
    wide[::2] = x
    strided = wide[::2]
    ctrl.project(strided)
    np.testing.assert_array_equal(strided, expected)
    narrow = x.astype(np.float32)
    ctrl.project(narrow)
    np.testing.assert_array_equal(narrow, expected.astype(np.float32))
    # no bounds: the identity
    free = AdaptiveHybridController(robot, paper_trajectory(), p0, parameter_bounds=None, jit=jit)
    z = x.copy()
    free.project(z)
    np.testing.assert_array_equal(z, x)


def test_adaptation_gain_errors_and_a_semi_definite_matrix(seed_robot):
    robot = seed_robot
    p0 = robot.parameters
    n_p = p0.size
    traj = paper_trajectory()

    def refused(adaptation, **kw):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(robot, traj, p0, adaptation=adaptation, jit=False, **kw)
        assert info.value.name == "adaptation"
        return info.value

    scalar = "a real number >= 0 and <= 1e+150"
    assert (refused(-1.0).expected, refused(-1.0).received) == (scalar, -1.0)
    assert refused(1e151).expected == scalar
    assert refused("abc").expected == scalar
    assert refused({"a": 1}).expected == scalar
    ragged = refused([[1.0], [1.0, 2.0]])  # read as a matrix (n_p, n_p)
    assert "could not read" in str(ragged)
    assert ragged.expected == f"a real matrix of shape ({n_p}, {n_p})"
    diag = np.ones(n_p)
    diag[[2, 7]] = -1.0
    err = refused(diag)
    assert str(err) == "adaptation: a diagonal Gamma^-1 must be >= 0, negative at [2, 7]"
    assert err.expected == ">= 0"
    np.testing.assert_array_equal(err.received, diag)
    err = refused(-np.ones(n_p))
    assert str(err).endswith("negative at [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]")  # the first 10
    assert refused(np.ones(n_p - 1)).received == (n_p - 1,)
    assert refused(np.full(n_p, 1e151)).name == "adaptation"
    assert refused(-np.eye(n_p)).expected == "positive semi-definite"
    # a semi-definite matrix is a valid Gamma^-1 (frozen directions), zero: no adaptation
    semi = np.zeros((n_p, n_p))
    semi[0, 0] = 2.0
    ctrl = AdaptiveHybridController(robot, traj, p0, adaptation=semi, jit=False)
    assert ctrl.adapting
    off = AdaptiveHybridController(robot, traj, p0, adaptation=np.zeros((n_p, n_p)), jit=False)
    assert not off.adapting


def test_a_partly_zero_diagonal_freezes_those_estimates_and_their_energy(seed_robot, rng):
    """Gamma^-1 = diag(g) with zeros: those estimates never move, and the Lyapunov
    parameter term is 1/2 sum over g_i > 0 of p~_i^2 / g_i (Gamma infinite where g = 0,
    p~ frozen there: left out), written out; all zero: no adaptation, a NaN term and
    motion = kinetic."""
    from conftest import reachable_states
    from control_oracles import Fixed

    robot = seed_robot
    s = reachable_states(robot, rng, count=1)[0]
    ref = Fixed(s.theta + 0.05, s.theta_dot - 0.2, np.zeros(2))
    p0 = 1.1 * robot.parameters
    n_p = p0.size
    g = np.zeros(n_p)
    g[[0, 10, 21]] = [0.5, 2.0, 4.0]
    ctrl = AdaptiveHybridController(robot, ref, p0, adaptation=g, parameter_bounds=None, jit=False)
    out = ctrl.step(0.0, s.q, s.v)
    moved = np.flatnonzero(ctrl.parameters != p0)
    assert set(moved) <= {0, 10, 21}
    assert moved.size > 0
    V = ctrl.lyapunov(out, s.M_bar, robot.parameters)
    np.testing.assert_array_equal(out.p_hat, p0)  # the estimate the step used
    p_err = p0 - robot.parameters
    expected = 0.5 * (p_err[0] ** 2 / 0.5 + p_err[10] ** 2 / 2.0 + p_err[21] ** 2 / 4.0)
    assert V.parameter == pytest.approx(expected, rel=1e-12)
    assert V.motion == pytest.approx(V.kinetic + expected, rel=1e-12)
    off = AdaptiveHybridController(robot, ref, p0, adaptation=0.0, parameter_bounds=None, jit=False)
    out_off = off.step(0.0, s.q, s.v)
    assert np.array_equal(off.parameters, p0)  # r != 0, yet nothing moves
    assert np.abs(out_off.r).max() > 1e-3
    V_off = off.lyapunov(out_off, s.M_bar, robot.parameters)
    assert np.isnan(V_off.parameter)
    assert V_off.motion == V_off.kinetic
    assert V_off.total == pytest.approx(V_off.kinetic + V_off.position + V_off.force, rel=1e-14)
    ev = off.evaluate(0.0, s, None, off.internal_state)
    np.testing.assert_array_equal(ev.x_dot[:n_p], np.zeros(n_p))


def test_lyapunov_checks_its_inertia_and_parameters(seed_robot):
    robot = seed_robot
    ctrl = AdaptiveHybridController(robot, paper_trajectory(), robot.parameters, jit=False)
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    out = ctrl.step(0.0, s.q, s.v)
    for M_bar in (-np.eye(2), np.eye(3), np.full((2, 2), np.nan)):
        with pytest.raises(InvalidInputError) as info:
            ctrl.lyapunov(out, M_bar, robot.parameters)
        assert info.value.name == "M_bar"
    for p in (robot.parameters[:-1], np.full(robot.parameters.size, 1e151)):
        with pytest.raises(InvalidInputError) as info:
            ctrl.lyapunov(out, s.M_bar, p)
        assert info.value.name == "p_true"
    # the kinetic term with M_bar = 2 I and the position term with P1 = I / 40: by hand
    V = ctrl.lyapunov(out, 2.0 * np.eye(2), robot.parameters)
    assert V.kinetic == pytest.approx(float(out.r @ out.r), rel=1e-14)
    assert V.position == pytest.approx(0.5 * float(out.e_m @ out.e_m) / 40.0, rel=1e-14)


def test_the_physical_geometrys_factor_and_its_checks(seed_robot):
    """adaptation = c with the physical geometry: Gamma^-1 = c times the geometry's, so the
    Lyapunov parameter term of the same output is 1/c of it; 0 turns it off (NaN term);
    anything but None or a real scalar in [0, 1e150] is refused, naming adaptation."""
    from pcontrol.control import PhysicalGeometry

    robot = seed_robot
    p0 = 1.2 * robot.parameters
    traj = paper_trajectory()
    base = AdaptiveHybridController(robot, traj, p0, parameter_geometry="physical", jit=False)
    twice = AdaptiveHybridController(
        robot, traj, p0, parameter_geometry=PhysicalGeometry(), adaptation=2, jit=False
    )
    s = robot.reduced_state([1.05, 1.95], [0.3, -0.2])
    out = base.step(0.0, s.q, s.v)
    V1 = base.lyapunov(out, s.M_bar, robot.parameters)
    V2 = twice.lyapunov(out, s.M_bar, robot.parameters)
    assert V1.parameter > 0
    assert V2.parameter == pytest.approx(V1.parameter / 2.0, rel=1e-12)
    assert repr(twice).endswith("geometry='physical', adapting=True)")
    off = AdaptiveHybridController(
        robot, traj, p0, parameter_geometry="physical", adaptation=np.float64(0.0), jit=False
    )
    assert not off.adapting
    assert np.isnan(off.lyapunov(out, s.M_bar, robot.parameters).parameter)
    for bad in (True, "1", {"a": 1}, 1 + 0j, -1.0, 1e151, [1.0], np.ones(2)):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(
                robot, traj, p0, parameter_geometry="physical", adaptation=bad, jit=False
            )
        assert (info.value.name, info.value.expected) == ("adaptation", "None or a scalar >= 0")
        assert info.value.received is bad
    for bounds in (None, default_parameter_bounds(robot)):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(
                robot, traj, p0, parameter_geometry="physical", parameter_bounds=bounds
            )
        assert info.value.name == "parameter_bounds"
        assert info.value.expected == "left at its default with parameter_geometry='physical'"
        assert info.value.received is bounds
    for geometry in ("Box", 3, None):
        with pytest.raises(InvalidInputError) as info:
            AdaptiveHybridController(robot, traj, p0, parameter_geometry=geometry)
        assert info.value.name == "parameter_geometry"
        assert info.value.expected == ("box", "physical", "PhysicalGeometry")
        assert info.value.received is geometry
        assert str(info.value) == (
            f"parameter_geometry must be 'box', 'physical' or a PhysicalGeometry, got {geometry!r}"
        )
