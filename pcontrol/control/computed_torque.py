r"""Computed torque in reduced coordinates: the baseline of the paper's section 5.

Imports: numpy, :mod:`pcontrol.model`, :mod:`pcontrol.trajectory`,
:mod:`pcontrol.validation`, :mod:`pcontrol.control.base`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..kernels.control import COMPUTED_TORQUE
from ..model import Robot
from ..trajectory import Trajectory
from ..validation import as_spd
from .base import HybridControllerBase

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
        **options: As for :class:`AdaptiveHybridController` (period, distribution...).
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
        **options: Any,
    ) -> None:
        super().__init__(robot, trajectory, parameters, **options)
        self.K_p = as_spd(K_p, robot.m, "K_p")
        self.K_v = as_spd(K_v, robot.m, "K_v")

    def _fused_law(self) -> int | None:
        return COMPUTED_TORQUE if type(self)._motion is ComputedTorqueController._motion else None

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):
        e_m = state.theta - ref.position
        e_m_dot = state.theta_dot - ref.velocity
        a = ref.acceleration - self.K_v @ e_m_dot - self.K_p @ e_m
        u = state._regressor(state.theta_dot, a) @ p_hat
        return u, a, np.zeros_like(p_hat), e_m, np.zeros(0)
