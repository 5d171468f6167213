"""pcontrol: control of redundantly actuated parallel (closed-chain) manipulators.

Modelling and adaptive hybrid position/force control, on Pinocchio.

The method is "Hybrid Position/Force Adaptive Control of Redundantly Actuated Parallel
Manipulators" (projection of the constrained dynamics onto the configuration and
constraint-force subspaces, an adaptive hybrid law, minimum-norm torque redistribution).

Subpackages, bottom to top (each imports only those below it; ``docs/architecture.md``):

* foundation: :mod:`pcontrol.errors` (the exception tree), :mod:`pcontrol.validation`
  (input checks), :mod:`pcontrol.trajectory` (references as functions of time);
* :mod:`pcontrol.model`: :class:`Robot` (description, immutable: open tree +
  :class:`LoopClosure` s + actuation), closure kinematics and assembly, :class:`State`
  (the working state at one (q, v): A, J, Jdot, M, C, N, P_omega, reduced dynamics,
  regressor), :func:`forward_dynamics`, parameters, the URDF / MJCF readers, task-space
  references (:class:`TaskSpaceTrajectory`);
* :mod:`pcontrol.distribution`: torque redistribution (:class:`MinimumNorm`,
  :class:`ExactBounded`, :class:`QuadraticProgram`, :class:`InPlaceOSQP`);
* :mod:`pcontrol.control`: :class:`AdaptiveHybridController` (the paper's law),
  :class:`ComputedTorqueController` (baseline), :class:`ForceLaw`, :func:`inverse_dynamics`
  (the exact closed-chain inverse dynamics, redistributed), :class:`OpenLoop`, and the
  :class:`Controller` protocol (what the simulator needs of a controller of one's own);
* :mod:`pcontrol.robots`: the bundled robots, their generators, :func:`load_robot`;
* :mod:`pcontrol.identification`: :func:`identify` (base parameters and a physical fit
  from logged runs), :func:`fourier_excitation`;
* :mod:`pcontrol.simulation`: :class:`Simulator` (three plants, any controller, external
  wrenches: :class:`ExternalWrench`), :class:`SimulationResult` (with its
  :class:`Termination`), :class:`MujocoPlant` (optional MuJoCo);
* :mod:`pcontrol.apps`: the paper's section 5 scenario (``pcontrol reproduce``), figures,
  the command line.
"""

from ._version import __version__
from .control import (
    AdaptiveHybridController,
    ComputedTorqueController,
    ContinuousController,
    ControlEvaluation,
    Controller,
    ControlOutput,
    ForceLaw,
    InverseDynamics,
    Lyapunov,
    OpenLoop,
    PhysicalGeometry,
    default_parameter_bounds,
    inverse_dynamics,
)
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
from .errors import (
    AssemblyError,
    AssemblyModeWarning,
    ClosureWarning,
    InvalidInputError,
    LoopClosureError,
    OutputError,
    PControlError,
    RobotDescriptionError,
    SingularConfigurationError,
    SingularityWarning,
    SolverError,
    SolverNotInstalledError,
    UnknownNameError,
)
from .identification import IdentificationResult, fourier_excitation, identify
from .model import (
    AssemblyResult,
    ClosureCheck,
    ClosureTolerance,
    CompatibilityResult,
    Conditioning,
    ForwardDynamics,
    LinkParameters,
    LoopClosure,
    PinocchioConstraintSolver,
    PoseSample,
    PoseTrajectory,
    Robot,
    SingularityThresholds,
    State,
    TaskSpace,
    TaskSpaceSample,
    TaskSpaceTrajectory,
    check_closure,
    constraint_dynamics,
    forward_dynamics,
    link_parameters,
    parameter_scales,
    parameters_from_links,
    perturb_parameters,
    physical_consistency,
)
from .robots import bundled_robots, load_robot
from .simulation import (
    ExternalWrench,
    Faults,
    FrameMotion,
    MujocoPlant,
    SimulationResult,
    Simulator,
    SpringDamperWall,
    Termination,
    check_reference,
)
from .trajectory import (
    Polynomial,
    ReferenceSample,
    SampledTrajectory,
    Sinusoid,
    Trajectory,
    paper_trajectory,
)

__all__ = [
    "AdaptiveHybridController",
    "AssemblyError",
    "AssemblyModeWarning",
    "AssemblyResult",
    "ClosureCheck",
    "ClosureTolerance",
    "ClosureWarning",
    "CompatibilityResult",
    "ComputedTorqueController",
    "Conditioning",
    "ContinuousController",
    "ControlEvaluation",
    "ControlOutput",
    "Controller",
    "Distribution",
    "DistributionProblem",
    "DistributionStatus",
    "ExactBounded",
    "ExternalWrench",
    "Faults",
    "ForceLaw",
    "ForwardDynamics",
    "FrameMotion",
    "IdentificationResult",
    "InPlaceOSQP",
    "InvalidInputError",
    "InverseDynamics",
    "LinkParameters",
    "LoopClosure",
    "LoopClosureError",
    "Lyapunov",
    "MinimumNorm",
    "MujocoPlant",
    "OpenLoop",
    "OutputError",
    "PControlError",
    "PhysicalGeometry",
    "PinocchioConstraintSolver",
    "Polynomial",
    "PoseSample",
    "PoseTrajectory",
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
    "SpringDamperWall",
    "State",
    "TaskSpace",
    "TaskSpaceSample",
    "TaskSpaceTrajectory",
    "Termination",
    "Trajectory",
    "UnknownNameError",
    "__version__",
    "bundled_robots",
    "check_closure",
    "check_reference",
    "constraint_dynamics",
    "default_parameter_bounds",
    "forward_dynamics",
    "fourier_excitation",
    "identify",
    "inverse_dynamics",
    "link_parameters",
    "load_robot",
    "make_distributor",
    "paper_trajectory",
    "parameter_scales",
    "parameters_from_links",
    "perturb_parameters",
    "physical_consistency",
]
