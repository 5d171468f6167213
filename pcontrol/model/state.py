r"""The working state of a closed chain at one configuration and velocity.

A :class:`State` computes the kinematics once at (q, v) (one
``pin.computeJointJacobiansTimeVariation`` pass) and derives what the paper's section 2
and 3 need; the dynamics quantities (M, C, N, the projector, the reduced dynamics, the
regressor) are computed on first use and cached. Build it with ``robot.state(q, v)`` or
``robot.reduced_state(theta, theta_dot)``.

Symbols follow ``docs/formulation.md`` (and the paper where it is right):

* (10) :math:`M\ddot\theta + C\dot\theta + N = S\tau_a + A^T\lambda`;
* (17) :math:`\dot\theta = J\dot{\tilde\theta}`,
  :math:`\ddot\theta = J\ddot{\tilde\theta} + \dot J\dot{\tilde\theta}`, with
  :math:`AJ = 0`, :math:`J_i = I`, :math:`J_d = -A_d^{-1}A_i`,
  :math:`\dot J_d = -A_d^{-1}\dot A J`;
* (11) :math:`\lambda = (AM^{-1}A^T)^{-1}(-\dot A\dot\theta + AM^{-1}(C\dot\theta + N - \tau))`;
* (13) :math:`P_\omega = I - A^T(AM^{-1}A^T)^{-1}AM^{-1}`
  (:math:`= MJ\bar M^{-1}J^T`);
* Lemma 2: :math:`\bar M = J^TMJ`, :math:`\bar C = J^T(CJ + M\dot J)`,
  :math:`\bar N = J^TN` (the paper's :math:`\bar C_1`).

Pinocchio data is shared (by default the robot's workspace): every cached quantity is a
copy, and every lazily computed one reruns its Pinocchio kernel from (q, v), so several
states of one robot can coexist.

Checks at the boundary: (q, v) are real, finite, of magnitude <= 1e6 (positions [rad or
m], velocities [rad/s or m/s]: so that every product the dynamics forms stays finite) and
on the loops within the robot's closure tolerance
(:mod:`pcontrol.model.closure_policy`); every dynamics quantity is checked finite when it
is computed. Internal callers whose states are on the loops by construction
(``robot.reduced_state``, the task-space inverse kinematics) build them with
``State._unchecked``, which skips both.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError, SingularConfigurationError
from ..kernels.canonical import null_space_basis
from ..validation import (
    MAX_MAGNITUDE,
    as_instance,
    as_integer,
    as_scalar,
    as_vector,
    brief,
    check_magnitude,
)
from .closure_policy import ClosureCheck, ClosureTolerance
from .robot_description import RobotDescription
from .singularity import Conditioning, SingularityThresholds

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["State", "reduced_inertia"]

# cached quantities that depend on J (dropped by State.damped)
_DERIVED_FROM_J = frozenset(
    {
        "J",
        "J_dot",
        "J_a",
        "J_a_svd",
        "actuation_null_space",
        "commandable_forces",
        "M_bar",
        "C_bar",
        "N_bar",
        "_A_d_inv",
        "conditioning",
    }
)


def _finite(value: Any, what: str, state: State) -> Any:
    """``value`` if every entry is finite, else an InvalidInputError naming the state."""
    if not np.isfinite(value).all():
        raise InvalidInputError(
            f"{state.robot.name}: {what} is not finite at this state (|q| <= "
            f"{np.abs(state.q).max():.3g}, |v| <= {np.abs(state.v).max():.3g}): the robot's "
            "parameters or the state's magnitudes overflow",
            name="state",
            expected=f"a finite {what}",
            received=brief(value),
        )
    return value


class State:
    r"""Kinematics and dynamics of a closed-chain robot at one (q, v).

    Args:
        robot: The robot.
        q: Configuration (nq,) [rad or m], on the closure manifold (e.g. from
            ``robot.assemble``).
        v: Joint velocities (n,) [rad/s or m/s], tangent to it (A v = 0); default (None)
            zero.
        data: Pinocchio data to work in (default ``robot.workspace``).
        closure_tolerance: How far (q, v) may be off the loops (default
            ``robot.closure_tolerance``, :meth:`check_closure`): warn, or raise.

    Attributes:
        robot: The robot.
        q: Configuration (nq,).
        v: Joint velocities (n,).
        residual: Selected closure residual H(q) (k,) [m or rad].
        A: Closure Jacobian (k, n), independent rows only.
        A_dot: Its time derivative along v (k, n).
        J: Embedding Jacobian (n, m): v = J theta~dot on the manifold.
        J_dot: Its time derivative along v (n, m) (``docs/formulation.md``, (17)).
        theta_dot: Independent velocities theta~dot = v[idx_i] (m,).

    Raises:
        InvalidInputError: Not a robot, wrong shapes, NaN or inf, magnitudes above 1e6, or
            (q, v) off the loops beyond the closure tolerance's error thresholds.
        SingularConfigurationError: A_d exactly singular (no J exists).
    """

    def __init__(
        self,
        robot: Robot,
        q: np.ndarray | Sequence[float],
        v: np.ndarray | Sequence[float] | None = None,
        *,
        data: pin.Data | None = None,
        closure_tolerance: ClosureTolerance | None = None,
    ) -> None:
        robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
        q = check_magnitude(as_vector(q, robot.nq, "q"), "q", unit="rad or m")
        v = (
            np.zeros(robot.n)
            if v is None
            else check_magnitude(as_vector(v, robot.n, "v"), "v", unit="rad/s or m/s")
        )
        data = None if data is None else as_instance(data, pin.Data, "data")
        if closure_tolerance is not None:
            as_instance(closure_tolerance, ClosureTolerance, "closure_tolerance")
        self._setup(robot, q, v, data)
        self.check_closure(closure_tolerance, stacklevel=4)

    @classmethod
    def _unchecked(
        cls, robot: Robot, q: np.ndarray, v: np.ndarray, data: pin.Data | None = None
    ) -> State:
        """A state from float arrays of the right shapes, on the loops: no checks (internal)."""
        state = object.__new__(cls)
        state._setup(robot, q, v, data)
        return state

    def _setup(self, robot: Robot, q: np.ndarray, v: np.ndarray, data: pin.Data | None) -> None:
        """The kinematics at (q, v) (internal)."""
        self.robot = robot
        self.q = q
        self.v = v
        model = robot.model
        self._data = robot.workspace if data is None else data
        data = self._data
        pin.computeJointJacobiansTimeVariation(model, data, self.q, self.v)
        pin.updateFramePlacements(model, data)
        kinematics = robot.kinematics
        self.residual = kinematics.residual(data)
        self.A = kinematics.jacobian(data)
        self.A_dot = kinematics.jacobian_time_variation(data)
        idx_i, idx_d = robot.idx_i, robot.idx_d
        self._A_d = self.A[:, idx_d]
        try:
            self._A_d_inv = np.linalg.inv(self._A_d)
        except np.linalg.LinAlgError:
            raise SingularConfigurationError(
                f"{robot.name}: A_d is exactly singular at this configuration: the "
                f"independent coordinates {robot.independent_joints} do not determine the "
                "others here (parametrisation singularity)",
                kind="parametrisation",
                condition=np.inf,
                threshold=robot.singularity.error,
            ) from None
        J = np.zeros((robot.n, robot.m))
        J[idx_i, np.arange(robot.m)] = 1.0
        J[idx_d] = -self._A_d_inv @ self.A[:, idx_i]
        self.J = J
        J_dot = np.zeros_like(J)
        J_dot[idx_d] = -self._A_d_inv @ (self.A_dot @ J)
        self.J_dot = J_dot
        self.theta_dot = self.v[idx_i]

    def __repr__(self) -> str:
        robot = self.robot
        return (
            f"State({robot.name!r}, theta={brief(self.theta)}, theta_dot={brief(self.theta_dot)}"
            f", residual={np.abs(self.residual).max(initial=0.0):.2g})"
        )

    def check_closure(
        self, tolerance: ClosureTolerance | None = None, *, stacklevel: int = 2
    ) -> ClosureCheck:
        """How far (q, v) is off the loops, checked against a closure tolerance.

        The closure residual max |H(q)| [m or rad] and the velocity residual max |A v|
        [m/s or rad/s]; above ``tolerance.warn`` (``velocity_warn``) a
        :class:`~pcontrol.errors.ClosureWarning`, above ``error`` (``velocity_error``) an
        InvalidInputError naming ``q`` (``v``). ``robot.state`` and ``State`` call it.

        Args:
            tolerance: Default ``robot.closure_tolerance``.
            stacklevel: Of the warning (2: the caller of this method), 1 .. 999.

        Returns:
            The two residuals.
        """
        tolerance = self.robot.closure_tolerance if tolerance is None else tolerance
        tolerance = as_instance(tolerance, ClosureTolerance, "tolerance", "a ClosureTolerance")
        return tolerance.check(
            float(np.abs(self.residual).max(initial=0.0)),
            float(np.abs(self.velocity_residual).max(initial=0.0)),
            self.robot.name,
            stacklevel=as_integer(stacklevel, "stacklevel", minimum=1, maximum=999) + 1,
        )

    # ------------------------------------------------------------------ kinematics
    @property
    def theta(self) -> np.ndarray:
        """Independent coordinates theta~ (m,)."""
        return self.q[self.robot.qidx_i]

    @cached_property
    def J_a(self) -> np.ndarray:
        """Actuated rows of J (n_a, m): u = J_a^T tau_a."""
        return self.J[self.robot.idx_a]

    @cached_property
    def drift(self) -> np.ndarray:
        """Velocity-product term of the closure acceleration, Adot v (k,)."""
        return self.A_dot @ self.v

    @cached_property
    def velocity_residual(self) -> np.ndarray:
        """A v (k,): zero for a velocity tangent to the closure manifold."""
        return self.A @ self.v

    def J_dot_times(self, w: np.ndarray) -> np.ndarray:
        r"""Jdot w (n,) for any w (m,).

        The dependent rows are :math:`-A_d^{-1}\dot A (J w)`.
        """
        return _finite(self.J_dot @ as_vector(w, self.robot.m, "w"), "Jdot w (w too large)", self)

    @cached_property
    def J_a_svd(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``np.linalg.svd(J_a, full_matrices=True)``: (U (n_a, n_a), S (m,), V^T (m, m)).

        Shared by the conditioning, the internal-force directions and the redistribution.
        """
        return np.linalg.svd(self.J_a, full_matrices=True)

    @cached_property
    def actuation_null_space(self) -> np.ndarray:
        """N_a (n_a, r): orthonormal basis of null(J_a^T), the internal-force directions.

        The basis both paths share (:func:`pcontrol.kernels.canonical.null_space_basis`);
        (n_a, 0) for a robot with fewer actuators than degrees of freedom.
        """
        if self.robot.n_a < self.robot.m:
            return np.zeros((self.robot.n_a, 0))
        return null_space_basis(self.J_a)

    @cached_property
    def commandable_forces(self) -> np.ndarray:
        r"""Orthonormal basis (k, r) of the closure forces the actuators can change.

        tau_a -> tau_a + N_a gamma leaves the motion and changes lambda by
        :math:`-(AA^T)^{-1}AS N_a\gamma` (``docs/formulation.md``, "Force law"): the span of these
        columns, orthonormalised.
        """
        robot = self.robot
        if robot.r <= 0:
            return np.zeros((robot.k, 0))
        D = self.force_map[:, robot.idx_a] @ self.actuation_null_space
        if robot.r == 1:
            return D / np.sqrt(D[:, 0] @ D[:, 0])
        return np.linalg.qr(D)[0]

    @cached_property
    def force_map(self) -> np.ndarray:
        r"""L = :math:`(AA^T)^{-1}A` (k, n): the multipliers of a generalised constraint force.

        For f in range(A^T), :math:`f = A^T\lambda \iff \lambda = Lf` (the closure
        forces that a joint-space force f stands for).
        """
        A = self.A
        return np.linalg.solve(A @ A.T, A)

    @cached_property
    def A_d_singular_values(self) -> np.ndarray:
        """Singular values of A_d (k,), largest first."""
        return np.linalg.svd(self._A_d, compute_uv=False)

    @cached_property
    def conditioning(self) -> Conditioning:
        """Condition numbers of A_d (parametrisation) and J_a (actuation).

        cond(J_a) is infinite for a robot with fewer actuators than degrees of freedom
        (they cannot produce every generalised force).
        """
        sd = self.A_d_singular_values
        sa = self.J_a_svd[1]
        actuated = sa.size == self.robot.m and sa.size and sa[-1] > 0
        return Conditioning(
            float(sd[0] / sd[-1]) if sd[-1] > 0 else float("inf"),
            float(sa[0] / sa[-1]) if actuated else float("inf"),
        )

    def check_singularity(self, thresholds: SingularityThresholds | None = None) -> Conditioning:
        """Warn near a singularity and raise at one.

        Args:
            thresholds: Default ``robot.singularity``.

        Returns:
            The condition numbers.

        Raises:
            SingularConfigurationError: A condition number above ``thresholds.error``.
        """
        thresholds = self.robot.singularity if thresholds is None else thresholds
        as_instance(thresholds, SingularityThresholds, "thresholds")
        cond = self.conditioning
        thresholds.check("parametrisation", cond.parametrisation)
        thresholds.check("actuation", cond.actuation)
        return cond

    def damped(self, damping: float) -> State:
        r"""A copy whose J and Jdot use a damped inverse of A_d (near a singularity).

        :math:`A_d^{-1}` is replaced by :math:`(A_d^TA_d + \mu^2I)^{-1}A_d^T`: J stays
        bounded at a parametrisation singularity, at the price of :math:`AJ \ne 0` in the
        direction that is lost (the controller's "damped" singularity policy). Jdot is the
        time derivative of that J along v: with :math:`G = A_d^TA_d + \mu^2I`,
        :math:`\dot J_d = -G^{-1}(A_d^T\dot AJ + \dot A_d^TAJ)` (the second term is zero
        without damping).

        Args:
            damping: mu > 0 [units of A's entries], at most 1e6.

        Raises:
            InvalidInputError: damping not a finite number in (0, 1e6].
        """
        damping = as_scalar(damping, "damping", minimum=0.0, strict=True, maximum=MAX_MAGNITUDE)
        out = object.__new__(State)
        out.__dict__.update({k: v for k, v in self.__dict__.items() if k not in _DERIVED_FROM_J})
        A_d = self._A_d
        G = A_d.T @ A_d + damping**2 * np.eye(A_d.shape[1])
        inv = np.linalg.solve(G, A_d.T)
        robot = self.robot
        idx_d = robot.idx_d
        J = self.J.copy()
        J[idx_d] = -inv @ self.A[:, robot.idx_i]
        J_dot = np.zeros_like(J)
        # d/dt of -G^-1 A_d^T A_i: -inv Adot J - G^-1 Adot_d^T (A J); the second term
        # vanishes without damping (A J = 0) and is O(1) near the singularity
        J_dot[idx_d] = -inv @ (self.A_dot @ J) - np.linalg.solve(
            G, self.A_dot[:, idx_d].T @ (self.A @ J)
        )
        out._A_d_inv = inv
        out.J, out.J_dot = J, J_dot
        return out

    # ------------------------------------------------------------------ dynamics
    @cached_property
    def M(self) -> np.ndarray:
        """Joint-space inertia matrix (n, n) (CRBA, armature included)."""
        # Pinocchio 4.1's Python crba returns the full symmetric matrix (tested)
        return _finite(np.array(pin.crba(self.robot.model, self._data, self.q)), "M", self)

    @cached_property
    def C(self) -> np.ndarray:
        """Coriolis matrix (n, n), Christoffel form (``pin.computeCoriolisMatrix``)."""
        C = pin.computeCoriolisMatrix(self.robot.model, self._data, self.q, self.v)
        return _finite(np.array(C), "C", self)

    @cached_property
    def N(self) -> np.ndarray:
        """Generalised gravity (n,)."""
        N = pin.computeGeneralizedGravity(self.robot.model, self._data, self.q)
        return _finite(np.array(N), "N", self)

    @cached_property
    def nonlinear_effects(self) -> np.ndarray:
        """C v + N (n,) (RNEA at zero acceleration)."""
        h = pin.nonLinearEffects(self.robot.model, self._data, self.q, self.v)
        return _finite(np.array(h), "C v + N", self)

    @cached_property
    def M_bar(self) -> np.ndarray:
        """Reduced inertia J^T M J (m, m) (Lemma 2), symmetric positive definite."""
        M_bar = self.J.T @ self.M @ self.J
        return 0.5 * (M_bar + M_bar.T)

    @cached_property
    def C_bar(self) -> np.ndarray:
        """Reduced Coriolis matrix J^T (C J + M Jdot) (m, m) (Lemma 2's C1 bar)."""
        return self.J.T @ (self.C @ self.J + self.M @ self.J_dot)

    @cached_property
    def N_bar(self) -> np.ndarray:
        """Reduced gravity J^T N (m,)."""
        return self.J.T @ self.N

    @cached_property
    def _M_inv_A_T(self) -> np.ndarray:
        return np.linalg.solve(self.M, self.A.T)

    @cached_property
    def _A_M_inv_A_T(self) -> np.ndarray:
        return self.A @ self._M_inv_A_T

    @cached_property
    def P_omega(self) -> np.ndarray:
        r"""Projector onto :math:`T^*_\theta Q` (n, n), paper's (13).

        :math:`P_\omega = I - A^T(AM^{-1}A^T)^{-1}AM^{-1}`: it removes the constraint
        forces, :math:`P_\omega A^T = 0`, and keeps what moves the mechanism,
        :math:`J^TP_\omega = J^T`.
        """
        n = self.robot.n
        return np.eye(n) - self.A.T @ np.linalg.solve(self._A_M_inv_A_T, self._M_inv_A_T.T)

    @cached_property
    def P_omega_complement(self) -> np.ndarray:
        r""":math:`I - P_\omega` (n, n): projector onto the constraint forces (paper's (9))."""
        return np.eye(self.robot.n) - self.P_omega

    def P_omega_from_J(self) -> np.ndarray:
        r"""The projector by the second formula :math:`MJ\bar M^{-1}J^T` (n, n).

        Independent of (13): used to check it (``docs/formulation.md``).
        """
        return self.M @ self.J @ np.linalg.solve(self.M_bar, self.J.T)

    def generalized_torque(self, tau_a: np.ndarray) -> np.ndarray:
        """Tau = S tau_a (n,) from actuator torques (n_a,) [N m or N]."""
        return self.robot.S @ as_vector(tau_a, self.robot.n_a, "tau_a")

    def reduced_torque(self, tau_a: np.ndarray) -> np.ndarray:
        """u = J_a^T tau_a (m,): the generalised force the actuators apply to the DOF."""
        u = self.J_a.T @ as_vector(tau_a, self.robot.n_a, "tau_a")
        return _finite(u, "u = J_a^T tau_a (tau_a too large)", self)

    def multipliers(self, tau: np.ndarray) -> np.ndarray:
        r"""Lagrange multipliers lambda (k,) for joint torques tau (n,), paper's (11).

        :math:`\lambda = (AM^{-1}A^T)^{-1}(-\dot A\dot\theta + AM^{-1}(C\dot\theta + N - \tau))`.
        Units: the closure rows' forces [N] (point rows) or moments [N m] (rotation rows).
        """
        tau = as_vector(tau, self.robot.n, "tau")
        rhs = -self.drift + self._M_inv_A_T.T @ (self.nonlinear_effects - tau)
        return _finite(np.linalg.solve(self._A_M_inv_A_T, rhs), "lambda (tau too large)", self)

    def constraint_force(self, tau: np.ndarray) -> np.ndarray:
        """Generalised constraint force f = A^T lambda (n,) for joint torques tau (n,)."""
        return _finite(self.A.T @ self.multipliers(tau), "A^T lambda (tau too large)", self)

    # ------------------------------------------------------------------ regressor
    def regressor_full(self, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        r"""Joint-space regressor Y (n, n_p): :math:`Y p = M a + C(q, v) w + N`.

        Pinocchio's ``computeJointTorqueRegressor`` gives :math:`M a + C(q, x)x + N`; the
        bilinear Coriolis term is recovered by polarisation,
        :math:`C(q, v)w = \tfrac14(C(q, v{+}w)(v{+}w) - C(q, v{-}w)(v{-}w))`, which holds
        because the Christoffel form gives :math:`C(q, v)w = C(q, w)v`. The last n columns
        are the armature terms diag(a).

        Args:
            w: Velocity multiplying C (n,).
            a: Acceleration multiplying M (n,).
        """
        n = self.robot.n
        w = check_magnitude(as_vector(w, n, "w"), "w", unit="rad/s or m/s")
        a = as_vector(a, n, "a")
        Y = np.hstack([self._body_regressor(w, a), np.diag(a)])
        return _finite(Y, "the regressor Y(w, a) (a too large)", self)

    def _body_regressor(self, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The 10-per-body columns of :meth:`regressor_full` (n, 10 n_bodies), unchecked."""
        model, data, q, v = self.robot.model, self._data, self.q, self.v
        zero = np.zeros(self.robot.n)
        Y = np.array(pin.computeJointTorqueRegressor(model, data, q, zero, a))
        Y += 0.25 * pin.computeJointTorqueRegressor(model, data, q, v + w, zero)
        Y -= 0.25 * pin.computeJointTorqueRegressor(model, data, q, v - w, zero)
        return Y

    def regressor(self, v_r: np.ndarray, a_r: np.ndarray) -> np.ndarray:
        r"""Reduced Slotine-Li regressor :math:`\bar Y` (m, n_p) (``docs/formulation.md``).

        :math:`\bar Y p = \bar M \dot v_r + \bar C v_r + \bar N
        = J^T[M(J\dot v_r + \dot J v_r) + C(\theta, \dot\theta)Jv_r + N]`.

        Args:
            v_r: Reference velocity of the independent coordinates (m,) [rad/s or m/s],
                magnitude <= 1e6.
            a_r: Its derivative (m,).

        Raises:
            InvalidInputError: Malformed arguments, or a regressor that overflows.
        """
        m = self.robot.m
        v_r = check_magnitude(as_vector(v_r, m, "v_r"), "v_r", unit="rad/s or m/s")
        Y = self._regressor(v_r, as_vector(a_r, m, "a_r"))
        return _finite(Y, "the regressor Y_bar(v_r, a_r) (a_r too large)", self)

    def reduced_inertia(self, p: np.ndarray) -> np.ndarray:
        r"""M_bar (m, m) of the model with parameters p (n_p,), from the regressor.

        :math:`M(p)Je_j = (Y(\theta, 0, Je_j) - Y(\theta, 0, 0))p`: what a controller that
        knows only its estimates can compute (1 + m regressor evaluations).

        Raises:
            InvalidInputError: p not (n_p,) finite real numbers.
        """
        from .parameters import n_parameters

        p = as_vector(p, n_parameters(self.robot.model), "p")
        return _finite(reduced_inertia(self.robot, self._data, self.q, self.J, p), "M_bar(p)", self)

    def _regressor(self, v_r: np.ndarray, a_r: np.ndarray) -> np.ndarray:
        """:meth:`regressor` without input checks (the controllers' path)."""
        J = self.J
        a = J @ a_r + self.J_dot @ v_r
        JT = J.T
        return np.hstack([JT @ self._body_regressor(J @ v_r, a), JT * a])


def reduced_inertia(
    robot: Robot, data: pin.Data, q: np.ndarray, J: np.ndarray, p: np.ndarray
) -> np.ndarray:
    r"""M_bar (m, m) of the model with parameters p (n_p,) at q, from the regressor.

    :math:`M(p)Je_j = (Y(q, 0, Je_j) - Y(q, 0, 0))p` (1 + m regressor evaluations in
    ``data``); :meth:`State.reduced_inertia` and the fused step's fallback call it.
    """
    model = robot.model
    n_b = 10 * (model.njoints - 1)
    zero = np.zeros(robot.n)
    gravity = pin.computeJointTorqueRegressor(model, data, q, zero, zero) @ p[:n_b]
    MJ = np.empty((robot.n, robot.m))
    for j in range(robot.m):
        a = np.ascontiguousarray(J[:, j])
        Y = pin.computeJointTorqueRegressor(model, data, q, zero, a)
        MJ[:, j] = Y @ p[:n_b] - gravity + a * p[n_b:]
    M_bar = J.T @ MJ
    return 0.5 * (M_bar + M_bar.T)
