"""pcontrol: control of redundantly actuated parallel (closed-chain) manipulators.

Modelling and adaptive hybrid position/force control, on Pinocchio.

The method is "Hybrid Position/Force Adaptive Control of Redundantly Actuated Parallel
Manipulators" (projection of the constrained dynamics onto the configuration and
constraint-force subspaces, an adaptive hybrid law, minimum-norm torque redistribution).

Layers, bottom to top:

* :class:`Robot` (description, immutable): open tree + :class:`LoopClosure` s + actuation;
  :func:`load_robot` reads URDF (with a ``pcontrol:closed_chain`` element) or MJCF.
* :class:`State` (working state at one (q, v)): A, J, Jdot, M, C, N, P_omega, reduced
  dynamics, regressor; :func:`forward_dynamics`.
"""

from .description import bundled_robots, load_robot
from .dynamics import (
    ForwardDynamics,
    PinocchioConstraintSolver,
    constraint_dynamics,
    forward_dynamics,
)
from .errors import (
    AssemblyError,
    InvalidInputError,
    LoopClosureError,
    PControlError,
    RobotDescriptionError,
    SingularConfigurationError,
    SingularityWarning,
    SolverError,
    SolverNotInstalledError,
    UnknownNameError,
)
from .parameters import LinkParameters, link_parameters, parameters_from_links, perturb_parameters
from .robot import AssemblyResult, CompatibilityResult, LoopClosure, Robot, SingularityThresholds
from .state import Conditioning, State

__version__ = "0.1.0"

__all__ = [
    "AssemblyError",
    "AssemblyResult",
    "CompatibilityResult",
    "Conditioning",
    "ForwardDynamics",
    "InvalidInputError",
    "LinkParameters",
    "LoopClosure",
    "LoopClosureError",
    "PControlError",
    "PinocchioConstraintSolver",
    "Robot",
    "RobotDescriptionError",
    "SingularConfigurationError",
    "SingularityThresholds",
    "SingularityWarning",
    "SolverError",
    "SolverNotInstalledError",
    "State",
    "UnknownNameError",
    "__version__",
    "bundled_robots",
    "constraint_dynamics",
    "forward_dynamics",
    "link_parameters",
    "load_robot",
    "parameters_from_links",
    "perturb_parameters",
]
