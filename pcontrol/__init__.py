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
* Control: :class:`AdaptiveHybridController` (the paper's law) and
  :class:`ComputedTorqueController` (baseline), with a :class:`ForceLaw` and a torque
  redistribution (:class:`MinimumNorm`, :class:`ExactBounded`, :class:`QuadraticProgram`).
* :class:`Simulator` runs a controller on the true plant; :mod:`pcontrol.reproduce` is the
  paper's section 5 scenario (``pcontrol reproduce``).
"""

from .controller import (
    AdaptiveHybridController,
    ComputedTorqueController,
    ControlOutput,
    ForceLaw,
    Lyapunov,
    default_parameter_bounds,
)
from .description import bundled_robots, load_robot
from .distribution import (
    Distribution,
    DistributionProblem,
    DistributionStatus,
    ExactBounded,
    InPlaceOSQP,
    MinimumNorm,
    QuadraticProgram,
    make_distributor,
)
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
from .parameters import (
    LinkParameters,
    link_parameters,
    parameter_scales,
    parameters_from_links,
    perturb_parameters,
)
from .robot import AssemblyResult, CompatibilityResult, LoopClosure, Robot, SingularityThresholds
from .simulation import Faults, SimulationResult, Simulator, check_reference
from .state import Conditioning, State
from .trajectory import Polynomial, ReferenceSample, SampledTrajectory, Sinusoid, paper_trajectory

__version__ = "0.1.0"

__all__ = [
    "AdaptiveHybridController",
    "AssemblyError",
    "AssemblyResult",
    "CompatibilityResult",
    "ComputedTorqueController",
    "Conditioning",
    "ControlOutput",
    "Distribution",
    "DistributionProblem",
    "DistributionStatus",
    "ExactBounded",
    "Faults",
    "ForceLaw",
    "ForwardDynamics",
    "InPlaceOSQP",
    "InvalidInputError",
    "LinkParameters",
    "LoopClosure",
    "LoopClosureError",
    "Lyapunov",
    "MinimumNorm",
    "PControlError",
    "PinocchioConstraintSolver",
    "Polynomial",
    "QuadraticProgram",
    "ReferenceSample",
    "Robot",
    "RobotDescriptionError",
    "SampledTrajectory",
    "SimulationResult",
    "Simulator",
    "SingularConfigurationError",
    "SingularityThresholds",
    "SingularityWarning",
    "Sinusoid",
    "SolverError",
    "SolverNotInstalledError",
    "State",
    "UnknownNameError",
    "__version__",
    "bundled_robots",
    "check_reference",
    "constraint_dynamics",
    "default_parameter_bounds",
    "forward_dynamics",
    "link_parameters",
    "load_robot",
    "make_distributor",
    "paper_trajectory",
    "parameter_scales",
    "parameters_from_links",
    "perturb_parameters",
]
