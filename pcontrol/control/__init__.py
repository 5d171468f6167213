"""The control layer: the paper's hybrid position/force law and its baselines.

It holds the shared step pipeline (:mod:`~pcontrol.control.base`: state, singularity
policy, motion law, force law, redistribution, :class:`ControlOutput`), the adaptive law
(:class:`AdaptiveHybridController`, the paper's (21), (22), (28), its Lyapunov function
(29)), the computed-torque baseline (:class:`ComputedTorqueController`), the force law
(:class:`ForceLaw`, the paper's (23)), the physical parameter geometry of the adaptation
(:mod:`~pcontrol.control.parameter_geometry`, :class:`PhysicalGeometry`) and the exact
closed-chain inverse dynamics redistributed onto the actuators (:func:`inverse_dynamics`),
the protocol a controller implements for the simulator (:class:`Controller`,
:class:`ContinuousController`), open-loop torques (:class:`OpenLoop`) and the checks of a
measurement (:mod:`~pcontrol.control.measurement`).
It may import the model and distribution layers and pcontrol's foundation modules, nothing
above them (not the simulator).
"""

from .adaptive import (
    DEFAULT_ADAPTATION,
    DEFAULT_DAMPING_RATE,
    PARAMETER_GEOMETRIES,
    AdaptiveHybridController,
    Lyapunov,
    default_parameter_bounds,
)
from .base import SINGULARITY_POLICIES, ControlEvaluation, ControlOutput, HybridControllerBase
from .computed_torque import ComputedTorqueController
from .force_law import DEFAULT_FORCE_WEIGHT, ForceLaw
from .inverse_dynamics import InverseDynamics, inverse_dynamics
from .open_loop import HOLD_RULES, OpenLoop
from .parameter_geometry import PhysicalGeometry, PhysicalMetric
from .protocol import ContinuousController, Controller

__all__ = [
    "DEFAULT_ADAPTATION",
    "DEFAULT_DAMPING_RATE",
    "DEFAULT_FORCE_WEIGHT",
    "HOLD_RULES",
    "PARAMETER_GEOMETRIES",
    "SINGULARITY_POLICIES",
    "AdaptiveHybridController",
    "ComputedTorqueController",
    "ContinuousController",
    "ControlEvaluation",
    "ControlOutput",
    "Controller",
    "ForceLaw",
    "HybridControllerBase",
    "InverseDynamics",
    "Lyapunov",
    "OpenLoop",
    "PhysicalGeometry",
    "PhysicalMetric",
    "default_parameter_bounds",
    "inverse_dynamics",
]
