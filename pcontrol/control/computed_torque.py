r"""Computed torque in reduced coordinates: the baseline of the paper's section 5.

Imports: numpy, :mod:`pcontrol.model`, :mod:`pcontrol.trajectory`,
:mod:`pcontrol.validation`, :mod:`pcontrol.control.base`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..kernels.control import COMPUTED_TORQUE
from ..model import ClosureTolerance, Robot, SingularityThresholds
from ..trajectory import Trajectory
from .base import HybridControllerBase
from .force_law import ForceLaw
from .options import as_gain

__all__ = ["ComputedTorqueController"]


class ComputedTorqueController(HybridControllerBase):
    r"""Computed torque in reduced coordinates, with the controller's parameters.

    :math:`u = \bar Y(\theta, \dot\theta, \dot{\tilde\theta}, a)\hat p` with
    :math:`a = \ddot{\tilde\theta}_d - K_v\dot e - K_p e`, i.e.
    :math:`\bar M a + \bar C\dot{\tilde\theta} + \bar N`: with the exact parameters the
    error obeys :math:`\ddot e + K_v\dot e + K_p e = 0`. The force law and the
    redistribution are those of :class:`AdaptiveHybridController`.

    Args:
        robot: The robot.
        trajectory: Reference (size m).
        parameters: The model's parameters (n_p,) (exact or wrong).
        K_p: Stiffness (m, m) SPD [1/s^2]; default 400 (with K_v = 40: critically damped at
            20 rad/s, the bandwidth of the adaptive law's default Lambda1).
        K_v: Damping (m, m) SPD [1/s]; default 40.
        period: Sampling period [s], > 0.
        distribution: ``"min_norm"``, ``"exact_bounded"`` (r <= 1), ``"qp"``, or a
            distributor object.
        distribution_options: Options of a named distributor (unknown ones refused).
        torque_weight: W (n_a, n_a) SPD, a diagonal or a scalar; default I.
        force_law: The force law; default :class:`~pcontrol.ForceLaw` ().
        singularity: Thresholds (default the robot's).
        singularity_policy: ``"warn"``, ``"raise"``, ``"damped"`` or ``"ignore"``.
        closure: How far off the loops a measured (q, v) may be
            (:class:`~pcontrol.ClosureTolerance`; default the robot's).
        name: Name reported in results (default ``"computed_torque"``).
        jit: Take the fused (compiled) step (default: yes unless ``PCONTROL_NO_JIT=1``).

    The options mean what they mean for :class:`~pcontrol.AdaptiveHybridController`.

    Raises:
        InvalidInputError: An option of the wrong type, shape or value (the error names it).
    """

    name = "computed_torque"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        parameters: np.ndarray | Sequence[float],
        *,
        K_p: Any = 400.0,
        K_v: Any = 40.0,
        period: float = 0.01,
        distribution: Any = "min_norm",
        distribution_options: Mapping[str, Any] | None = None,
        torque_weight: Any = None,
        force_law: ForceLaw | None = None,
        singularity: SingularityThresholds | None = None,
        singularity_policy: str = "warn",
        closure: ClosureTolerance | None = None,
        name: str | None = None,
        jit: bool | None = None,
    ) -> None:
        super().__init__(
            robot,
            trajectory,
            parameters,
            period=period,
            distribution=distribution,
            distribution_options=distribution_options,
            torque_weight=torque_weight,
            force_law=force_law,
            singularity=singularity,
            singularity_policy=singularity_policy,
            closure=closure,
            name=name,
            jit=jit,
        )
        self.K_p = as_gain(K_p, robot.m, "K_p")
        self.K_v = as_gain(K_v, robot.m, "K_v")

    def _fused_law(self) -> int | None:
        return COMPUTED_TORQUE if type(self)._motion is ComputedTorqueController._motion else None

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):
        e_m = state.theta - ref.position
        e_m_dot = state.theta_dot - ref.velocity
        a = ref.acceleration - self.K_v @ e_m_dot - self.K_p @ e_m
        u = state._regressor(state.theta_dot, a) @ p_hat
        return u, a, np.zeros_like(p_hat), e_m, np.zeros(0)
