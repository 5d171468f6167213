"""The model layer: what a closed-chain robot is, and its kinematics and dynamics.

It holds the robot description (:class:`Robot`: the Pinocchio open tree, its loop
closures, actuation, limits, independent coordinates; immutable), the closure kinematics
(:mod:`~pcontrol.model.closures`: residual, Jacobian, its time variation, row selection),
assembly (:mod:`~pcontrol.model.assembly`), the working state at one (q, v)
(:class:`State`: J, Jdot, M, C, N, the projector, the reduced dynamics, the regressor),
task-space references (:class:`TaskSpaceTrajectory`: a frame's pose, :class:`PoseTrajectory`,
through the closed chain's inverse kinematics), the MJCF export (:func:`write_mjcf`),
forward dynamics (:mod:`~pcontrol.model.dynamics`), the dynamic parameters
(:mod:`~pcontrol.model.parameters`; the one physical check, the pseudo-inertia test of
:mod:`~pcontrol.model.inertia`) and the readers of robot description files (URDF with
pcontrol's loop specification, MJCF: :mod:`~pcontrol.model.loading`). It may import
pinocchio, numpy, scipy, lxml and pcontrol's foundation modules (:mod:`pcontrol.errors`,
:mod:`pcontrol.validation`, :mod:`pcontrol.trajectory`), nothing above them.
"""

from .assembly import AssemblyResult, CompatibilityResult
from .closure_policy import ClosureCheck, ClosureTolerance, check_closure
from .closures import ClosureKinematics, LoopClosure
from .dynamics import (
    ForwardDynamics,
    PinocchioConstraintSolver,
    PinocchioDynamics,
    constraint_dynamics,
    forward_dynamics,
)
from .loading import read_robot
from .mjcf_export import mjcf_string, write_mjcf
from .parameters import (
    LinkParameters,
    link_parameters,
    parameter_scales,
    parameters_from_links,
    perturb_parameters,
    physical_consistency,
    physical_steps,
)
from .pose_trajectory import PoseSample, PoseTrajectory
from .robot import Robot
from .robot_description import RobotDescription
from .singularity import Conditioning, SingularityThresholds
from .state import State
from .task_space import TaskSpace, TaskSpaceSample, TaskSpaceTrajectory

__all__ = [
    "AssemblyResult",
    "ClosureCheck",
    "ClosureKinematics",
    "ClosureTolerance",
    "CompatibilityResult",
    "Conditioning",
    "ForwardDynamics",
    "LinkParameters",
    "LoopClosure",
    "PinocchioConstraintSolver",
    "PinocchioDynamics",
    "PoseSample",
    "PoseTrajectory",
    "Robot",
    "RobotDescription",
    "SingularityThresholds",
    "State",
    "TaskSpace",
    "TaskSpaceSample",
    "TaskSpaceTrajectory",
    "check_closure",
    "constraint_dynamics",
    "forward_dynamics",
    "link_parameters",
    "mjcf_string",
    "parameter_scales",
    "parameters_from_links",
    "perturb_parameters",
    "physical_consistency",
    "physical_steps",
    "read_robot",
    "write_mjcf",
]
