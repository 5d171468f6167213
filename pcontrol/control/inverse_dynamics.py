r"""Exact inverse dynamics of the closed chain, redistributed onto the actuators.

For desired independent accelerations :math:`\ddot{\tilde\theta}` at a state (q, v)
(``docs/formulation.md``, Lemma 2 and section 7):

1. the joint accelerations on the closed chain, drift included (17):
   :math:`\ddot q = J\ddot{\tilde\theta} + \dot J\dot{\tilde\theta}`;
2. the open tree's inverse dynamics :math:`h = M\ddot q + Cv + N` (the robot's model, or
   :math:`Y(q, v, v, \ddot q)\,p` for a parameter vector p), and the reduced generalised
   force :math:`u = J^Th = \bar M\ddot{\tilde\theta} + \bar C\dot{\tilde\theta} + \bar N`,
   the velocity-product term :math:`J^TM\dot J\dot{\tilde\theta}` of :math:`\bar C`
   included (dropping it, as a loop task written on the open tree's dynamics does, is the
   usual error);
3. the redistribution of u over the actuators, :math:`J_a^T\tau_a = u` within the limits,
   by any method of :mod:`pcontrol.distribution` (:class:`~pcontrol.DistributionProblem`),
   with an optional internal-force target :math:`\lambda_d` entering as the controllers'
   force-law term :math:`\tfrac{\rho}{2}|\lambda(\tau_a) - \lambda_d|^2`, where
   :math:`\lambda(\tau_a) = L(h - S\tau_a)`, :math:`L = (AA^T)^{-1}A` (it moves only the
   null-space coordinate gamma, never the motion);
4. the motion these torques produce and its closure forces: :math:`\ddot{\tilde\theta}`
   itself when u is realised, else
   :math:`\ddot{\tilde\theta} + \bar M^{-1}(J_a^T\tau_a - u)`, and
   :math:`\lambda = L(M\ddot q + Cv + N - S\tau_a)` (pcontrol's rows and sign: the force on
   body 2 of each closure, world axes).

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`, :mod:`pcontrol.model`,
:mod:`pcontrol.distribution`, :mod:`pcontrol.control.options`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from ..distribution import DistributionProblem, DistributionStatus
from ..errors import InvalidInputError
from ..model import State
from ..model.parameters import n_parameters
from ..validation import LARGEST, as_scalar, as_vector
from .options import as_gain, check_robot, resolve_distributor

__all__ = ["InverseDynamics", "inverse_dynamics"]


class InverseDynamics(NamedTuple):
    """Actuator torques that produce a desired motion of the closed chain, and its forces.

    Attributes:
        tau_a: Actuator torques (n_a,) [N m or N], within the limits.
        u: Reduced generalised force the motion needs, M_bar theta_ddot + C_bar
            theta_dot + N_bar (m,).
        multipliers: Closure forces lambda (k,) of the motion the torques produce
            (pcontrol's rows and sign, as :attr:`pcontrol.ForwardDynamics.multipliers`).
        gamma: Null-space coordinate of tau_a (r,) (the internal force).
        status: The redistribution's status (``ok``: u realised within the limits;
            ``saturated`` / ``infeasible``: it is not, see ``theta_ddot``).
        theta_ddot: Independent accelerations the torques produce (m,): the desired ones
            unless the status says otherwise.
        motion_residual: max |J_a^T tau_a - u|.
    """

    tau_a: np.ndarray
    u: np.ndarray
    multipliers: np.ndarray
    gamma: np.ndarray
    status: DistributionStatus
    theta_ddot: np.ndarray
    motion_residual: float


def inverse_dynamics(
    state: State,
    theta_ddot: np.ndarray | Sequence[float],
    *,
    distribution: Any = "min_norm",
    distribution_options: dict | None = None,
    force: np.ndarray | Sequence[float] | None = None,
    force_weight: float = 1.0,
    parameters: np.ndarray | Sequence[float] | None = None,
    torque_weight: Any = None,
) -> InverseDynamics:
    r"""Actuator torques that give the closed chain the accelerations theta_ddot.

    Args:
        state: The state (q, v), v tangent to the closure manifold (its velocity products
            are part of the result).
        theta_ddot: Desired independent accelerations (m,) [rad/s^2 or m/s^2].
        distribution: ``"min_norm"``, ``"exact_bounded"`` (r <= 1), ``"qp"``, or a
            distributor object (:mod:`pcontrol.distribution`); the robot's torque limits
            are respected by the limit-aware methods, and a min-norm result outside them is
            clipped and flagged ``saturated``.
        distribution_options: Options of a named distributor (e.g. ``{"solver": "osqp"}``).
        force: Internal-force target lambda_d (k,) [N or N m], pcontrol's closure rows and
            sign; ``None``: the minimum-norm torques.
        force_weight: rho >= 0 [m^2], the weight of the force term against the torque
            norm (only with ``force``).
        parameters: Dynamic parameters p (n_p,) of the model to invert (e.g. a controller's
            estimates, :attr:`pcontrol.Robot.parameters` layout); default the state's robot.
        torque_weight: W of the torque norm (n_a, n_a), a diagonal (n_a,) or a scalar;
            default I.

    Returns:
        The torques, u, the closure forces, gamma, the status and the realised motion.

    Raises:
        InvalidInputError: Not a State, wrong shapes, non-finite values or beyond 1e150, a
            negative force weight, an unknown distribution or option, a robot with fewer
            actuators than degrees of freedom (no torques realise every motion).
        SolverNotInstalledError: A QP solver that is not installed.
    """
    if not isinstance(state, State):
        raise InvalidInputError(
            f"state must be a pcontrol.State (robot.state(q, v)), got {type(state).__name__}",
            name="state",
            expected="State",
            received=type(state).__name__,
        )
    robot = check_robot(state.robot, "inverse_dynamics")
    theta_ddot = as_vector(theta_ddot, robot.m, "theta_ddot", magnitude=LARGEST)
    _, distributor = resolve_distributor(distribution, distribution_options, robot)
    p = None
    if parameters is not None:
        p = as_vector(parameters, n_parameters(robot.model), "parameters", magnitude=LARGEST)
    J, drift = state.J, state.J_dot @ state.theta_dot
    h = _open_tree_force(state, J @ theta_ddot + drift, p)
    u = J.T @ h
    M_bar = state.M_bar if p is None else state.reduced_inertia(p)
    G = g = None
    rho = as_scalar(force_weight, "force_weight", minimum=0.0, maximum=LARGEST)
    if force is not None:
        lam_d = as_vector(force, robot.k, "force", magnitude=LARGEST)
        L, scale = state.force_map, np.sqrt(rho)
        G, g = scale * (L @ robot.S), scale * (L @ h - lam_d)
    W = None if torque_weight is None else as_gain(torque_weight, robot.n_a, "torque_weight")
    problem = DistributionProblem.build(
        state.J_a,
        u,
        robot.torque_lower,
        robot.torque_upper,
        W,
        G,
        g,
        svd=state.J_a_svd,
        motion_weight=lambda: np.linalg.inv(M_bar),
    )
    result = distributor(problem)
    tau = result.tau_a
    if not (np.all(np.isfinite(tau)) and np.all(np.abs(u) <= LARGEST)):
        raise InvalidInputError(
            f"inverse_dynamics overflows at this state (max |v| = "
            f"{float(np.abs(state.v).max(initial=0.0)):.3g}, max |theta_ddot| = "
            f"{float(np.abs(theta_ddot).max(initial=0.0)):.3g}): no finite torques",
            name="theta_ddot",
            expected="a motion with finite torques",
            received=theta_ddot,
        )
    achieved = theta_ddot
    if result.status != DistributionStatus.OK:
        achieved = theta_ddot + np.linalg.solve(M_bar, state.J_a.T @ tau - u)
        h = _open_tree_force(state, J @ achieved + drift, p)
    multipliers = state.force_map @ (h - robot.S @ tau)
    return InverseDynamics(
        tau, u, multipliers, result.gamma, result.status, achieved, result.motion_residual
    )


def _open_tree_force(state: State, q_ddot: np.ndarray, p: np.ndarray | None) -> np.ndarray:
    """M qdd + C v + N (n,) of the state's model, or Y(q, v, v, qdd) p."""
    if p is None:
        return state.M @ q_ddot + state.nonlinear_effects
    return state.regressor_full(state.v, q_ddot) @ p
