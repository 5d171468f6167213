"""Kinematic and dynamic quantities of State against finite differences and second formulas."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pcontrol
from pcontrol import InvalidInputError

from conftest import along_manifold, assert_fd_close, central_difference, reachable_states

OFF = pcontrol.ClosureTolerance.ignore()  # finite-difference steps leave the manifold


@pytest.fixture
def states(robot, rng):
    return reachable_states(robot, rng, count=4)


def test_closure_jacobian_is_the_derivative_of_the_residual(robot, states, rng):
    """A = dH/dq by finite differences along random directions, also off the manifold."""
    for s in states:
        for q0 in (s.q, s.q + 0.1 * rng.normal(size=robot.nq)):  # on and off the manifold
            d = rng.normal(size=robot.n)
            fd = central_difference(
                lambda t, q0=q0, d=d: robot.residual(pin.integrate(robot.model, q0, t * d))
            )
            off = pcontrol.ClosureTolerance.ignore()  # off the manifold on purpose
            assert_fd_close(fd, robot.state(q0, closure_tolerance=off).A @ d)


def test_closure_jacobian_matches_pinocchio_constraint_models(robot, states):
    """A equals the rows of Pinocchio's constraint Jacobian (opposite sign convention)."""
    model = robot.model
    data = model.createData()
    models = [pin.RigidConstraintModel(c) for c in robot.kinematics.pinocchio_constraints]
    datas = [c.createData() for c in models]
    rows, offset = [], 0
    for c, sel in zip(models, robot.closure_row_indices, strict=True):
        rows += (offset + sel).tolist()
        offset += c.residualSize()
    for s in states:
        pin.computeJointJacobians(model, data, s.q)
        pin.forwardKinematics(model, data, s.q, s.v, np.zeros(robot.n))
        for c, d in zip(models, datas, strict=True):
            c.calc(model, data, d)
        jac = np.vstack(
            [
                pin.getConstraintJacobian(model, data, c, d)
                for c, d in zip(models, datas, strict=True)
            ]
        )
        assert np.abs(s.A + jac[rows]).max() < 1e-12
        # the dropped rows are zero: nothing is lost by selecting
        dropped = np.setdiff1d(np.arange(jac.shape[0]), rows)
        assert np.abs(jac[dropped]).max(initial=0.0) < 1e-12


def test_A_dot_by_finite_differences(robot, states):
    """dA/dt along the motion, off-manifold directions and along closed motions."""
    for s in states:
        fd = central_difference(
            lambda t, s=s: (
                robot.state(pin.integrate(robot.model, s.q, t * s.v), closure_tolerance=OFF).A
            )
        )
        assert_fd_close(fd, s.A_dot)
        fd_closed = central_difference(lambda t, s=s: along_manifold(s)(t).A)
        assert_fd_close(fd_closed, s.A_dot)


def test_drift_is_the_second_derivative_of_the_residual(robot, states):
    """Adot v = d^2/dt^2 H(q (+) t v) at t = 0 (pin.integrate's path has no acceleration,
    so d^2H/dt^2 = d/dt (A v) = Adot v), from the residual alone: a 4th-order second
    difference, h = 1e-3, whose rounding (30 eps |H| / 12 h^2) dominates: measured
    1.1e-9 of max(1, |drift|) at most over the robots, checked at 1e-8."""
    h = 1e-3
    for s in states:

        def H(t, s=s):
            return robot.residual(pin.integrate(robot.model, s.q, t * s.v))

        fd2 = (-H(2 * h) + 16 * H(h) - 30 * H(0.0) + 16 * H(-h) - H(-2 * h)) / (12 * h * h)
        assert_fd_close(fd2, s.drift, tol=1e-8)


def test_embedding_jacobian(robot, states):
    """A J = 0 (1e-12), identity rows at the independent coordinates, J = dq/dtheta."""
    for s in states:
        assert np.abs(s.A @ s.J).max() < 1e-12
        assert np.array_equal(s.J[robot.idx_i], np.eye(robot.m))
        for j in range(robot.m):
            e = np.eye(robot.m)[j]

            def q_of(t, s=s, e=e):
                return robot.assemble(s.theta + t * e, guess=s.q).q

            fd = central_difference(
                lambda t, q_of=q_of, s=s: pin.difference(robot.model, s.q, q_of(t))
            )
            assert_fd_close(fd, s.J[:, j])
        assert np.abs(s.velocity_residual).max() < 1e-13


def test_actuated_rows_are_the_derivative_of_the_actuated_joints(robot, states):
    """J_a = d q_a / d theta through assembly (finite differences of the actuated joints'
    positions, FD_TOL), and u = J_a^T tau_a is the power balance tau_a . q_a_dot =
    u . theta_dot for every tau_a (1e-12)."""
    rng = np.random.default_rng(7)
    for s in states:
        cols = []
        for j in range(robot.m):
            e = np.eye(robot.m)[j]
            cols.append(
                central_difference(
                    lambda t, s=s, e=e: robot.assemble(s.theta + t * e, guess=s.q).q[robot.qidx_a]
                )
            )
        assert_fd_close(np.column_stack(cols), s.J_a)
        tau_a = rng.normal(size=robot.n_a)
        q_a_dot = (s.J @ s.theta_dot)[robot.idx_a]
        assert abs(tau_a @ q_a_dot - (s.J_a.T @ tau_a) @ s.theta_dot) < 1e-12 * max(
            1.0, float(np.abs(tau_a).max() * np.abs(q_a_dot).max())
        )


def test_J_dot_by_finite_differences(robot, states, rng):
    """Jdot along closed motions; Jdot w for arbitrary w; (17) second derivative."""
    for s in states:
        fd = central_difference(lambda t, s=s: along_manifold(s)(t).J)
        assert_fd_close(fd, s.J_dot)
        w = rng.normal(size=robot.m)
        assert_fd_close(s.J_dot_times(w), fd @ w)
        assert np.abs(s.J_dot[robot.idx_i]).max() == 0.0
        # (17): theta_ddot of theta(t) = theta + t thd + t^2/2 thdd equals J thdd + Jdot thd
        thdd = rng.normal(size=robot.m)

        def q_of(t, s=s, thdd=thdd):
            # assembled to rounding: the second difference amplifies residuals by 1/h^2
            theta = s.theta + t * s.theta_dot + 0.5 * t * t * thdd
            return robot.assemble(theta, guess=s.q, tolerance=1e-15).q

        h = 1e-3
        q0 = q_of(0.0)
        qdd_fd = (
            -pin.difference(robot.model, q0, q_of(2 * h))
            + 16 * pin.difference(robot.model, q0, q_of(h))
            + 16 * pin.difference(robot.model, q0, q_of(-h))
            - pin.difference(robot.model, q0, q_of(-2 * h))
        ) / (12 * h * h)
        assert np.abs(qdd_fd - (s.J @ thdd + s.J_dot @ s.theta_dot)).max() < 1e-7


def test_mass_matrix_and_coriolis(robot, states):
    """M symmetric positive definite; C is the Christoffel form (Mdot - 2C skew); N."""
    for s in states:
        assert np.array_equal(s.M, s.M.T)
        assert np.linalg.eigvalsh(s.M).min() > 0
        Mdot = central_difference(
            lambda t, s=s: (
                robot.state(pin.integrate(robot.model, s.q, t * s.v), closure_tolerance=OFF).M
            )
        )
        X = Mdot - 2 * s.C
        assert_fd_close(X, -X.T)
        assert np.abs(s.C @ s.v + s.N - s.nonlinear_effects).max() < 1e-13
        assert (
            np.abs(
                s.N - pin.rnea(robot.model, robot.model.createData(), s.q, 0 * s.v, 0 * s.v)
            ).max()
            < 1e-14
        )


def test_projector_identities(robot, states):
    """P P = P, P A^T = 0, J^T P = J^T, both formulas agree, complement projects onto A^T."""
    for s in states:
        P, A, J = s.P_omega, s.A, s.J
        scale = max(1.0, np.abs(P).max())
        assert np.abs(P @ P - P).max() < 1e-10 * scale
        assert np.abs(P @ A.T).max() < 1e-10 * scale
        assert np.abs(J.T @ P - J.T).max() < 1e-10 * scale
        assert np.abs(P - s.P_omega_from_J()).max() < 1e-10 * scale
        Q = s.P_omega_complement
        assert np.abs(Q @ Q - Q).max() < 1e-10 * scale
        # range(I - P) = range(A^T): I - P leaves A^T fixed and its columns lie in range(A^T)
        assert np.abs(Q @ A.T - A.T).max() < 1e-10 * scale
        coeff = np.linalg.lstsq(A.T, Q, rcond=None)[0]
        assert np.abs(A.T @ coeff - Q).max() < 1e-10 * scale


def test_lemma_2(robot, states):
    """M_bar SPD; d(M_bar)/dt - 2 C_bar skew along closed motions (finite differences)."""
    data = robot.model.createData()
    for s in states:
        # w^T M_bar w / 2 is the kinetic energy of the closed motion v = J w
        # (pin.computeKineticEnergy, armatures included); polarisation gives every entry
        def energy(w, s=s):
            return pin.computeKineticEnergy(robot.model, data, s.q, s.J @ w)

        eye = np.eye(robot.m)
        oracle = np.array(
            [[energy(eye[i] + eye[j]) - energy(eye[i]) - energy(eye[j]) for j in range(robot.m)]
             for i in range(robot.m)]
        )  # fmt: skip
        np.fill_diagonal(oracle, [2 * energy(eye[i]) for i in range(robot.m)])
        assert np.abs(s.M_bar - oracle).max() < 1e-12 * max(1.0, float(np.abs(oracle).max()))
        assert np.linalg.eigvalsh(s.M_bar).min() > 0
        M_bar_dot = central_difference(lambda t, s=s: along_manifold(s)(t).M_bar)
        X = M_bar_dot - 2 * s.C_bar
        assert_fd_close(X, -X.T)
        # Nbar and the reduced equation: J^T (M qdd + C v + N) = Mbar thdd + Cbar thd + Nbar
        thdd = np.linspace(-1, 1, robot.m)
        qdd = s.J @ thdd + s.J_dot @ s.theta_dot
        lhs = s.J.T @ (s.M @ qdd + s.C @ s.v + s.N)
        assert np.abs(lhs - (s.M_bar @ thdd + s.C_bar @ s.theta_dot + s.N_bar)).max() < 1e-12


def test_regressor(robot, states, rng):
    """Y_bar p = M_bar vdot_r + C_bar v_r + N_bar with v_r != theta_dot (1e-10)."""
    p = robot.parameters
    for s in states:
        v_r, a_r = rng.normal(size=robot.m), rng.normal(size=robot.m)
        Y = s.regressor(v_r, a_r)
        assert Y.shape == (robot.m, p.size)
        expected = s.M_bar @ a_r + s.C_bar @ v_r + s.N_bar
        assert np.abs(Y @ p - expected).max() < 1e-10
        # the full-space regressor reproduces RNEA with the model's parameters
        w, a = rng.normal(size=robot.n), rng.normal(size=robot.n)
        Yf = s.regressor_full(w, a)
        assert np.abs(Yf @ p - (s.M @ a + s.C @ w + s.N)).max() < 1e-12
        # and it is linear in p: another parameter vector, the same regressor
        other = robot.with_parameters(1.3 * p)
        s2 = other.state(s.q, s.v)
        assert np.abs(Y @ (1.3 * p) - (s2.M_bar @ a_r + s2.C_bar @ v_r + s2.N_bar)).max() < 1e-10


def test_state_rejects_bad_input(seed_robot):
    with pytest.raises(InvalidInputError, match=r"shape \(6,\)") as info:
        seed_robot.state(np.zeros(5))
    assert info.value.expected == (6,)
    assert info.value.received == (5,)
    q = seed_robot.home.copy()
    q[2] = np.nan
    with pytest.raises(InvalidInputError, match="NaN"):
        seed_robot.state(q)
    with pytest.raises(InvalidInputError, match="v must have shape"):
        seed_robot.state(seed_robot.home, np.zeros(3))


def test_state_caches_and_shares_data_safely(seed_robot, rng):
    """Two states of one robot coexist: lazily computed quantities belong to their own (q, v)."""
    s1, s2 = reachable_states(seed_robot, rng, count=2)
    M1_before = None
    # s2 is built after s1; computing s1.M now must use s1's q, not the data's last one
    M1_before = s1.M
    fresh = seed_robot.state(s1.q, s1.v, data=seed_robot.model.createData())
    assert np.abs(M1_before - fresh.M).max() == 0.0
    assert np.abs(s2.M - seed_robot.state(s2.q, s2.v).M).max() == 0.0
    assert s1.M is s1.M  # cached


def test_reduced_inertia_of_another_model(robot, rng):
    """M_bar of a model known only by its parameters, through the regressor (1e-12)."""
    from pcontrol import perturb_parameters

    p = perturb_parameters(robot.model, relative_error=0.3, seed=5)
    other = robot.with_parameters(p)
    for s in reachable_states(robot, rng, count=3):
        expected = other.state(s.q, s.v).M_bar
        assert np.abs(s.reduced_inertia(p) - expected).max() < 1e-12 * max(
            1.0, np.abs(expected).max()
        )
