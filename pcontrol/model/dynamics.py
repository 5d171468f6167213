r"""Forward dynamics of the closed chain: reduced coordinates, and Pinocchio's as an oracle.

:func:`forward_dynamics` integrates nothing; it solves the paper's (10) with the loops
rigid, in reduced coordinates (Lemma 2):

.. math::

    \bar M\ddot{\tilde\theta} = J^T\tau - J^T(C\dot\theta + N + M\dot J\dot{\tilde\theta}),
    \qquad \ddot\theta = J\ddot{\tilde\theta} + \dot J\dot{\tilde\theta},

then recovers the multipliers from :math:`A^T\lambda = M\ddot\theta + C\dot\theta + N - \tau`.

:func:`constraint_dynamics` calls ``pin.constraintDynamics`` on the robot's Pinocchio
constraint models: an independent path used by the tests and by the simulator's
Baumgarte-stabilised plant.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..validation import (
    as_instance,
    as_integer,
    as_scalar,
    as_vector,
    brief,
    check_magnitude,
    check_options,
)
from .robot_description import RobotDescription
from .state import State

if TYPE_CHECKING:
    from .robot import Robot

__all__ = ["ForwardDynamics", "constraint_dynamics", "forward_dynamics"]


class ForwardDynamics(NamedTuple):
    """Accelerations and constraint forces of the closed chain.

    Attributes:
        theta_ddot: Independent accelerations theta~ddot (m,).
        q_ddot: Joint accelerations (n,).
        multipliers: lambda (k,) on the selected closure rows, world axes, acting on body 2
            of each closure [N] (point rows) or [N m] (rotation rows).
        constraint_force: f = A^T lambda (n,), the generalised force of the loops.
    """

    theta_ddot: np.ndarray
    q_ddot: np.ndarray
    multipliers: np.ndarray
    constraint_force: np.ndarray


def _check_finite(values: dict[str, np.ndarray], where: str, inputs: str) -> None:
    """Raise unless every output is finite (naming what the caller gave)."""
    bad = [name for name, value in values.items() if not np.isfinite(value).all()]
    if bad:
        raise InvalidInputError(
            f"{where}: {', '.join(bad)} not finite: {inputs} too large for this model "
            "(the arithmetic overflows)",
            name=inputs.split()[0].rstrip(","),
            expected="inputs whose dynamics are finite",
            received={name: brief(values[name]) for name in bad},
        )


def forward_dynamics(
    state: State, tau_a: np.ndarray | None = None, *, tau: np.ndarray | None = None
) -> ForwardDynamics:
    r"""Closed-chain forward dynamics at a state, for actuator or joint torques.

    Args:
        state: The state (q, v) (v tangent to the manifold), a :class:`~pcontrol.State`.
        tau_a: Actuator torques (n_a,) [N m or N]; ``tau = S tau_a``.
        tau: Alternatively, torques on every joint (n,) (e.g. passive friction).

    Returns:
        Accelerations and the constraint force, all finite.

    Raises:
        InvalidInputError: Not a state, not exactly one of tau_a and tau, malformed torques,
            or torques so large that the accelerations overflow.
    """
    state = as_instance(state, State, "state", "a pcontrol.State")
    robot = state.robot
    if (tau_a is None) == (tau is None):
        raise InvalidInputError(
            "give exactly one of tau_a (actuators) or tau (all joints)",
            name="tau",
            expected="tau_a or tau",
            received=(tau_a is not None, tau is not None),
        )
    # exactly one is given: tau_a is None exactly when tau is not
    tau = as_vector(tau, robot.n, "tau") if tau_a is None else state.generalized_torque(tau_a)
    J, J_dot_qd = state.J, state.J_dot @ state.theta_dot
    bias = state.nonlinear_effects + state.M @ J_dot_qd
    theta_ddot = np.linalg.solve(state.M_bar, J.T @ (tau - bias))
    q_ddot = J @ theta_ddot + J_dot_qd
    residual = state.M @ q_ddot + state.nonlinear_effects - tau  # = A^T lambda
    lam = state.force_map @ residual
    out = ForwardDynamics(theta_ddot, q_ddot, lam, state.A.T @ lam)
    _check_finite(out._asdict(), f"{robot.name}: forward dynamics", "tau_a, tau")
    return out


class PinocchioDynamics(NamedTuple):
    """Result of ``pin.constraintDynamics`` mapped to pcontrol's conventions.

    Attributes:
        q_ddot: Joint accelerations (n,).
        multipliers: lambda (k,) on pcontrol's selected rows and sign (body 2, world axes).
        constraint_force: Generalised constraint force (n,): M a + C v + N - tau.
        raw_multipliers: Pinocchio's ``data.lambda_c`` (all rows, its own sign).
    """

    q_ddot: np.ndarray
    multipliers: np.ndarray
    constraint_force: np.ndarray
    raw_multipliers: np.ndarray


class PinocchioConstraintSolver:
    """``pin.constraintDynamics`` on a robot's closures, with its data allocated once.

    The closures are the robot's Pinocchio constraint models
    (:attr:`~pcontrol.model.closures.ClosureKinematics.pinocchio_constraints`):
    ``CONTACT_3D`` (point) and ``CONTACT_6D`` (weld), both in LOCAL_WORLD_ALIGNED, so that
    on the closure manifold Pinocchio's constraint Jacobian is -A and its multipliers
    ``data.lambda_c`` are minus pcontrol's, in world axes, for both kinds (measured with
    Pinocchio 4.1, ``tests/robots/test_stewart.py``: a weld's six values are the force and the
    moment about frame 2's origin that the closure applies to body 2). pcontrol's
    multipliers are therefore ``-lambda_c`` at the selected rows. (A ``CONTACT_6D`` in
    LOCAL would give them in frame 1's axes: ``lambda = -blockdiag(R1, R1) lambda_c``.)

    Args:
        robot: The robot.
        mu: Proximal regularisation, in (0, 1] (> 0: the planar closures' zero rows make
            the unregularised problem singular; 1e-9 matches an exact solve to ~1e-13).
        accuracy: Proximal accuracy, > 0.
        max_iterations: Proximal iterations, 1 .. 10000.
        baumgarte: ``(Kp, Kd)`` Baumgarte gains >= 0 [1/s^2, 1/s] on the closure position
            and velocity errors, for simulation without projection; default (None) none.

    Raises:
        InvalidInputError: Not a robot, or a setting out of its range.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        mu: float = 1e-9,
        accuracy: float = 1e-13,
        max_iterations: int = 20,
        baumgarte: tuple[float, float] | None = None,
    ) -> None:
        robot = as_instance(robot, RobotDescription, "robot", "a pcontrol.Robot")
        mu = as_scalar(mu, "mu", minimum=0.0, strict=True, maximum=1.0)
        accuracy = as_scalar(accuracy, "accuracy", minimum=0.0, strict=True)
        max_iterations = as_integer(max_iterations, "max_iterations", minimum=1, maximum=10_000)
        gains_pd = None if baumgarte is None else as_vector(baumgarte, 2, "baumgarte")
        if gains_pd is not None:
            check_magnitude(gains_pd, "baumgarte", unit="1/s^2, 1/s")
            if (gains_pd < 0).any():
                raise InvalidInputError(
                    f"baumgarte gains (Kp, Kd) must be >= 0, got {gains_pd}",
                    name="baumgarte",
                    expected=">= 0",
                    received=gains_pd,
                )
        self.robot = robot
        self.data = robot.model.createData()
        self.models = pin.StdVec_RigidConstraintModel()
        for c in robot.kinematics.pinocchio_constraints:
            self.models.append(pin.RigidConstraintModel(c))
        if gains_pd is not None:
            for c in self.models:
                gains = c.m_baumgarte_parameters
                gains.Kp, gains.Kd = float(gains_pd[0]), float(gains_pd[1])
                c.setBaumgarteCorrectorParameters(gains)
        self.datas = pin.StdVec_RigidConstraintData()
        for c in self.models:
            self.datas.append(c.createData())
        pin.initConstraintDynamics(robot.model, self.data, self.models, self.datas)
        self.settings = pin.ProximalSettings(accuracy, mu, max_iterations)
        # rows of pcontrol's selection inside Pinocchio's stacked multipliers
        rows, offset = [], 0
        for c, selected in zip(
            robot.kinematics.pinocchio_constraints, robot.closure_row_indices, strict=True
        ):
            rows += (offset + selected).tolist()
            offset += c.residualSize()
        self._rows = np.array(rows)

    def __call__(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> PinocchioDynamics:
        """Constrained forward dynamics at (q, v) for joint torques tau (n,).

        Raises:
            InvalidInputError: Malformed q, v (magnitudes <= 1e6) or tau, or outputs that
                overflow.
        """
        robot = self.robot
        q = check_magnitude(as_vector(q, robot.nq, "q"), "q", unit="rad or m")
        v = check_magnitude(as_vector(v, robot.n, "v"), "v", unit="rad/s or m/s")
        tau = as_vector(tau, robot.n, "tau")
        a, lam = self.solve(q, v, tau)
        raw = np.array(self.data.lambda_c)
        f = np.array(pin.rnea(robot.model, self.data, q, v, a)) - tau
        out = PinocchioDynamics(np.array(a), np.array(lam), f, raw)
        _check_finite(out._asdict(), f"{robot.name}: pin.constraintDynamics", "tau")
        return out

    def solve(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_ddot (n,), pcontrol's multipliers (k,)), without checks.

        For float arrays of the right shapes (the simulator's path).
        """
        a = pin.constraintDynamics(
            self.robot.model, self.data, q, v, tau, self.models, self.datas, self.settings
        )
        return a, -self.data.lambda_c[self._rows]


_SOLVER_SETTINGS = ("mu", "accuracy", "max_iterations", "baumgarte")


def constraint_dynamics(
    robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray, **settings: Any
) -> PinocchioDynamics:
    """One call of ``pin.constraintDynamics`` (see :class:`PinocchioConstraintSolver`).

    Args:
        robot: The robot.
        q: Configuration (nq,).
        v: Joint velocities (n,).
        tau: Joint torques (n,).
        **settings: ``mu``, ``accuracy``, ``max_iterations``, ``baumgarte`` (as
            :class:`PinocchioConstraintSolver`'s); any other is refused, listing these.
    """
    check_options(settings, _SOLVER_SETTINGS, "constraint_dynamics")
    return PinocchioConstraintSolver(robot, **settings)(q, v, tau)
