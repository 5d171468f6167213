"""Bad runtime inputs at every public entry point of the model-side layers.

Generated catalogue (machinery and rules: ``tests/runtime_catalogue.py``; the entry points:
``tests/model/runtime_entries.py``, one per argument of every public function, method and
constructor of the model, distribution, loading, robots, identification and trajectory
layers): every case is a clear :class:`pcontrol.PControlError` naming the argument, or a
documented acceptance (:data:`ACCEPTED`) with finite outputs (and an acceptance never
raises). :data:`GAPS` are the known failures (strict expected failures: the list only
shrinks; it is empty).

Not entries, by design (their docstrings say so): the unchecked fast paths that callers
feed with arrays they produced (``ClosureKinematics.residual`` / ``jacobian`` /
``jacobian_time_variation`` and ``TaskSpace.error`` on a data of the right model,
``PinocchioConstraintSolver.solve``, ``InPlaceOSQP.solve_in_place``, a
``DistributionProblem`` constructed directly instead of by ``build``) and the records that
pcontrol builds and checks where they are used (``Run`` from ``as_run``,
``IdentificationResult``, ``LinkParameters`` in ``parameters_from_links``, the
``Trajectory`` protocol).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from runtime_entries import ENTRIES, STATE

import pcontrol
from pcontrol import PControlError

from runtime_catalogue import bad_values, cases, check_case, finite

LINEAR = (
    "1e200 enters linearly (torques, forces, accelerations, weights, inertias and parameters "
    "are not bounded, README 'Errors'): the outputs are finite, and checked"
)
TIME = "any finite time [s] is a time: before 0, 0, or late"
NAME = "any non-empty text is a name"
FLAG = "True: a flag"
ANGLE = "an angle of any sign [rad]"
LOOSE = "a loose (useless but valid) solver tolerance"
ZERO_MASS = "0: a massless part (a physical body)"
UNLIMITED = "inf: no limit"
LARGE_LIMIT = "a large symmetric limit (limits may be any finite value)"
ZERO_LIMIT = "0: actuators that can give no torque"
AT_REST = "0: a demonstration trajectory at rest"
WEIGHT = "L of any sign or rank: |L e| is a seminorm; the torques stay within the limits"


def _cases(entry: str, labels: str, reason: str) -> dict[tuple[str, str], str]:
    return {(entry, label): reason for label in labels.split()}


# (entry, bad value) pairs that are valid inputs, with the reason (the docstrings say so)
ACCEPTED: dict[tuple[str, str], str] = {
    # ------------------------------------------------------------------ trajectories
    ("Sinusoid:phase", "None"): "None: zero phases",
    **_cases("Polynomial:coefficients", "negative zero", "a scalar: a constant, m = 1"),
    ("Polynomial:coefficients", "huge"): (
        "coefficients are not bounded (a short quintic's are large): a sample that overflows raises"
    ),
    **_cases("Polynomial:t0", "negative zero huge", TIME),
    ("Polynomial:t_end", "None"): "None: extrapolate",
    **_cases("Polynomial:t_end", "zero huge", TIME + " (not before t0)"),
    **_cases("Polynomial.__call__:t", "negative zero huge", TIME),
    ("Polynomial.quintic:duration", "huge"): "a long, slow motion (the coefficients underflow)",
    **_cases("Polynomial.quintic:t0", "negative zero huge", TIME),
    **_cases("SampledTrajectory.__call__:t", "negative zero huge", TIME + " (outside: held)"),
    **_cases("Sinusoid.__call__:t", "negative zero huge", TIME),
    **_cases("check_time:t", "negative zero huge", TIME),
    # ------------------------------------------------------------------ description
    ("Robot:actuated_joints", "empty"): "no actuators: a passive mechanism is a robot",
    ("Robot:independent_joints", "None"): "None: chosen by the robot",
    ("Robot:torque_limits", "None"): "None: the model's effort limits",
    **_cases("Robot:torque_limits", "inf inf-vector", UNLIMITED),
    ("Robot:torque_limits", "zero"): ZERO_LIMIT,
    **_cases("Robot:torque_limits", "huge huge-vector", LARGE_LIMIT),
    ("Robot.with_torque_limits:limits", "None"): "None: the model's effort limits",
    **_cases("Robot.with_torque_limits:limits", "inf inf-vector", UNLIMITED),
    ("Robot.with_torque_limits:limits", "zero"): ZERO_LIMIT,
    **_cases("Robot.with_torque_limits:limits", "huge huge-vector", LARGE_LIMIT),
    ("Robot:armature", "None"): "None: the model's armature",
    ("Robot:armature", "huge-vector"): LINEAR,
    ("Robot:home", "None"): "None: the neutral configuration as the guess",
    ("Robot:gravity", "None"): "None: the model's gravity",
    ("Robot:name", "None"): "None: the model's name",
    ("Robot:name", "text"): NAME,
    ("Robot:singularity", "None"): "None: the default thresholds",
    ("Robot:source", "None"): "None: built in code",
    ("Robot:source", "text"): "any text says where the robot came from",
    ("Robot:variants", "empty"): "no variants",
    ("Robot:reference", "None"): "None: the default demonstration trajectory",
    ("Robot:closure_tolerance", "None"): "None: the default closure tolerance",
    ("LoopClosure:name", "text"): NAME,
    **_cases("LoopClosure:frame1", "text", NAME + " (frames are resolved by the Robot)"),
    **_cases("LoopClosure:frame2", "text", NAME + " (frames are resolved by the Robot)"),
    ("LoopClosure:rows", "None"): "None: every row of the closure",
    ("SingularityThresholds:error", "inf"): "inf: never an error",
    ("SingularityThresholds:error", "huge"): "a large (valid) threshold",
    ("SingularityThresholds.check:kind", "text"): "any kind's name (e.g. 'task')",
    **_cases("ClosureTolerance:warn", "zero", "0: warn at any residual"),
    **_cases("ClosureTolerance:velocity_warn", "zero", "0: warn at any residual"),
    **_cases("ClosureTolerance:error", "inf", "inf: never an error"),
    **_cases("ClosureTolerance:velocity_error", "inf", "inf: never an error"),
    **_cases("ClosureTolerance:error", "huge", "a large (valid) threshold"),
    **_cases("ClosureTolerance:velocity_error", "huge", "a large (valid) threshold"),
    ("ClosureTolerance.check:residual", "zero"): "0: a closed loop",
    ("ClosureTolerance.check:velocity_residual", "zero"): "0: a tangent velocity",
    ("ClosureTolerance.check:where", "text"): "any text says where",
    ("ClosureKinematics:where", "text"): "any text says where",
    ("check_closure:v", "None"): "None: zero velocity",
    ("check_closure:tolerance", "None"): "None: the robot's closure tolerance",
    ("check_closure:data", "None"): "None: the robot's workspace",
    # ------------------------------------------------------------------ assembly, states
    ("Robot.assemble:data", "None"): "None: the robot's workspace",
    ("Robot.actuator_compatibility:guess", "None"): "None: the home pose",
    ("Robot.assemble_actuated:guess", "None"): "None: the home pose",
    ("Robot.state:data", "None"): "None: the robot's workspace",
    ("Robot.state:closure_tolerance", "None"): "None: the robot's closure tolerance",
    ("Robot.reduced_state:data", "None"): "None: the robot's workspace",
    ("State:v", "None"): "None: zero velocity",
    ("State:data", "None"): "None: the robot's workspace",
    ("State:closure_tolerance", "None"): "None: the robot's closure tolerance",
    ("State.check_closure:tolerance", "None"): "None: the robot's closure tolerance",
    ("State.check_singularity:thresholds", "None"): "None: the robot's thresholds",
    ("Robot.state:v", "None"): "None: zero velocity (documented)",
    ("Robot.reduced_state:guess", "None"): "None: the home pose",
    ("Robot.assemble:guess", "None"): "None: the home pose",
    ("State.J_dot_times:w", "huge-vector"): LINEAR,
    ("State.generalized_torque:tau_a", "huge-vector"): LINEAR,
    ("State.constraint_force:tau", "huge-vector"): LINEAR,
    ("State.regressor_full:a", "huge-vector"): LINEAR,
    ("State.reduced_inertia:p", "huge-vector"): LINEAR,
    ("State.regressor:a_r", "huge-vector"): LINEAR,
    ("State.multipliers:tau", "huge-vector"): LINEAR,
    ("State.reduced_torque:tau_a", "huge-vector"): LINEAR,
    # ------------------------------------------------------------------ dynamics, parameters
    ("forward_dynamics:tau_a", "huge-vector"): LINEAR,
    ("forward_dynamics:tau", "huge-vector"): LINEAR,
    ("constraint_dynamics:tau", "huge-vector"): LINEAR,
    ("PinocchioConstraintSolver.__call__:tau", "huge-vector"): LINEAR,
    ("PinocchioConstraintSolver:baumgarte", "None"): "None: no Baumgarte correction (default)",
    ("PinocchioConstraintSolver:accuracy", "huge"): LOOSE,
    ("perturb_parameters:p", "None"): "None: the model's own parameters",
    ("perturb_parameters:relative_error", "zero"): "0: the exact model",
    ("perturb_parameters:seed", "None"): "None: every body +relative_error",
    ("perturb_parameters:seed", "zero"): "seed 0",
    ("perturb_parameters:armature", "bool"): FLAG,
    ("parameter_scales:p", "None"): "None: the model's own parameters",
    ("parameter_scales:floor", "zero"): "0: every parameter's own magnitude",
    ("physical_consistency:p", "huge-vector"): "a check: such bodies are reported non-physical",
    ("physical_consistency:tolerance", "zero"): "0: no rounding allowed",
    ("physical_steps:tolerance", "zero"): "0: no rounding allowed",
    ("physical_steps:P", "matrix"): "(n_p, n_p): n_p parameter sets, one per row",
    ("link_parameters:p", "None"): "None: the model's own parameters",
    ("link_parameters:p", "huge-vector"): "a conversion (checked finite): " + LINEAR,
    ("parameters_from_links:armature", "None"): "None: the model's armature",
    ("parameters_from_links:armature", "huge-vector"): LINEAR,
    # ------------------------------------------------------------------ task space, MJCF
    ("TaskSpace:components", "None"): "None: those of dimension m",
    ("TaskSpaceTrajectory:components", "None"): "None: those of dimension m",
    ("TaskSpaceTrajectory:guess", "None"): "None: the home pose",
    **_cases("TaskSpaceTrajectory:start_time", "negative zero huge", TIME),
    ("TaskSpaceTrajectory:max_time_step", "huge"): (
        "one continuation step per instant (a far instant may then be unreachable: AssemblyError)"
    ),
    # a huge t is more continuation steps than allowed: refused
    **_cases("TaskSpaceTrajectory.__call__:t", "negative zero", TIME),
    **_cases("TaskSpaceTrajectory.solve:t", "negative zero", TIME),
    **_cases("PoseTrajectory.__call__:t", "negative zero huge", TIME),
    ("PoseTrajectory.sinusoid:phase", "None"): "None: zero phases",
    ("TaskSpace.rates:name", "text"): "any text says what the values are",
    ("mjcf_string:solref", "None"): "None: (2 x timestep, 1)",
    ("mjcf_string:joint_limits", "bool"): FLAG,
    ("mjcf_string:solver_tolerance", "huge"): LOOSE,
    ("write_mjcf:path", "text"): "a relative path (written in the working folder)",
    # ------------------------------------------------------------------ loading, robots
    ("load_robot:format", "None"): "None: URDF when the robot ships in both formats",
    ("load_robot:variant", "None"): "None: the description as written",
    ("load_robot:gravity", "None"): "None: the description's gravity",
    ("load_robot:torque_limits", "None"): "None: the description's limits",
    ("load_robot:torque_limits", "zero"): ZERO_LIMIT,
    **_cases("load_robot:torque_limits", "inf inf-vector", UNLIMITED),
    **_cases("load_robot:torque_limits", "huge huge-vector", LARGE_LIMIT),
    ("load_robot:independent", "None"): "None: chosen by the robot",
    ("load_robot:include_roots", "None"): "None: no folder beyond the file's own",
    ("load_robot:include_roots", "empty"): "no folder beyond the file's own",
    ("load_robot:allow_nonphysical", "bool"): FLAG,
    ("load_robot:home", "None"): "None: the description's home",
    ("read_robot:format", "None"): "None: from the file's suffix",
    ("read_robot:variant", "None"): "None: the description as written",
    ("read_robot:gravity", "None"): "None: the description's gravity",
    ("read_robot:torque_limits", "None"): "None: the description's limits",
    ("read_robot:torque_limits", "zero"): ZERO_LIMIT,
    **_cases("read_robot:torque_limits", "inf inf-vector", UNLIMITED),
    **_cases("read_robot:torque_limits", "huge huge-vector", LARGE_LIMIT),
    ("read_robot:independent", "None"): "None: chosen by the robot",
    ("read_robot:include_roots", "None"): "None: no folder beyond the file's own",
    ("read_robot:include_roots", "empty"): "no folder beyond the file's own",
    ("read_robot:allow_nonphysical", "bool"): FLAG,
    ("composed_urdf:include_roots", "None"): "None: no folder beyond the file's own",
    ("composed_urdf:include_roots", "empty"): "no folder beyond the file's own",
    ("write_bundled:directory", "text"): "a relative path (written in the working folder)",
    **_cases("regular_pivots:phase", "negative zero", ANGLE),
    ("two_link_inverse_kinematics:elbow", "negative"): "-1.0: the right-hand elbow (an integer)",
    **_cases("planar_legs:phase", "negative zero", ANGLE),
    ("planar_legs_urdf:end_effector_mass", "zero"): ZERO_MASS,
    ("planar_legs_urdf:armature", "zero"): "0: no rotor inertia",
    ("planar_legs_urdf:elbows", "None"): "None: the default assembly mode",
    ("planar_legs_urdf:independent", "None"): "None: chosen by the robot",
    ("planar_legs_urdf:reference_amplitude", "zero"): AT_REST,
    ("planar_legs_urdf:reference_frequency", "zero"): AT_REST,
    ("planar_legs_urdf:name", "text"): NAME,
    ("planar_legs_urdf:description", "None"): "None: a summary",
    ("planar_legs_urdf:description", "text"): "any text as the file's comment",
    **_cases("planar_platform:offset", "negative zero", ANGLE),
    **_cases("planar_platform:phase", "negative zero", ANGLE),
    **_cases("planar_platform_urdf:platform_orientation", "negative zero", ANGLE),
    ("planar_platform_urdf:platform_inertia", "None"): "None: a plate's inertia",
    ("planar_platform_urdf:elbows", "None"): "None: the default assembly mode",
    ("planar_platform_urdf:independent", "None"): "None: chosen by the robot",
    ("planar_platform_urdf:reference_amplitude", "zero"): AT_REST,
    ("planar_platform_urdf:name", "text"): NAME,
    ("planar_platform_urdf:armature", "zero"): "0: no rotor inertia",
    ("planar_platform_urdf:reference_frequency", "zero"): AT_REST,
    ("planar_platform_urdf:description", "None"): "None: a summary",
    ("planar_platform_urdf:description", "text"): "any text as the file's comment",
    **_cases(
        "stewart_geometry:base_separation",
        "negative zero",
        ANGLE + " in [-2 pi, 2 pi] (0: paired joints together, a 3-x design)",
    ),
    **_cases(
        "stewart_geometry:platform_separation",
        "negative zero",
        ANGLE + " in [-2 pi, 2 pi] (0: paired joints together, a x-3 design)",
    ),
    **_cases(
        "stewart_urdf:base_separation",
        "negative zero",
        ANGLE + " in [-2 pi, 2 pi] (0: paired joints together, a 3-x design)",
    ),
    **_cases(
        "stewart_urdf:platform_separation",
        "negative zero",
        ANGLE + " in [-2 pi, 2 pi] (0: paired joints together, a x-3 design)",
    ),
    ("stewart_urdf:name", "None"): "None: stewart or stewart_N",
    ("stewart_urdf:name", "text"): NAME,
    ("stewart_urdf:cylinder_mass", "zero"): ZERO_MASS,
    ("stewart_urdf:rod_mass", "zero"): ZERO_MASS,
    ("stewart_urdf:force_limit", "zero"): ZERO_LIMIT,
    ("stewart_urdf:force_limit", "huge"): LARGE_LIMIT,
    ("stewart_urdf:armature", "zero"): "0: no reflected rotor inertia",
    ("stewart_urdf:independent", "None"): "None: legs 1..6",
    ("stewart_urdf:reference_amplitude", "zero"): AT_REST,
    ("stewart_urdf:reference_frequencies", "None"): "None: 2.0, 2.5, ..., 4.5 rad/s",
    # ------------------------------------------------------------------ distribution
    ("DistributionProblem.build:lower", "None"): "None: no lower limits",
    ("DistributionProblem.build:lower", "-inf"): "no lower limits",
    **_cases("DistributionProblem.build:lower", "negative zero", "a scalar limit for all"),
    ("DistributionProblem.build:upper", "None"): "None: no upper limits",
    **_cases("DistributionProblem.build:upper", "inf inf-vector", "no upper limits"),
    **_cases("DistributionProblem.build:upper", "negative zero", "a scalar limit for all"),
    **_cases("DistributionProblem.build:upper", "huge huge-vector", LARGE_LIMIT),
    ("DistributionProblem.build:W", "None"): "None: the identity",
    ("DistributionProblem.build:W", "huge"): "a scalar weight times the identity",
    ("DistributionProblem.build:W", "huge-vector"): LINEAR,
    ("DistributionProblem.build:G", "None"): "None: no internal-force term",
    ("DistributionProblem.build:G", "matrix"): "a (3, n_a) internal-force term",
    ("DistributionProblem.build:G", "huge-vector"): LINEAR,
    ("DistributionProblem.build:g", "None"): "None: a zero target",
    ("DistributionProblem.build:g", "huge-vector"): LINEAR,
    ("DistributionProblem.build:u", "huge-vector"): LINEAR,
    ("DistributionProblem.build:motion_weight", "None"): "None: the identity",
    **_cases("DistributionProblem.build:motion_weight", "negative zero matrix", WEIGHT),
    **_cases("DistributionProblem.build:motion_weight", "huge huge-vector", LINEAR),
    ("DistributionProblem.build:svd", "None"): "None: computed",
    ("DistributionProblem.build:trusted", "bool"): FLAG + " (the other inputs are valid here)",
    ("make_distributor:in_place", "bool"): FLAG,
    ("QuadraticProgram:warm_start", "bool"): FLAG,
    ("QuadraticProgram:tolerance", "None"): "None: the solver's default",
    ("QuadraticProgram:tolerance", "huge"): LOOSE,
    ("QuadraticProgram:settings", "None"): "None: the default settings",
    ("InPlaceOSQP:settings", "None"): "None: the default settings",
    ("InPlaceOSQP:tolerance", "None"): "None: the default tolerance",
    ("InPlaceOSQP:tolerance", "huge"): LOOSE,
    ("paper_gamma:tau_1", "huge-vector"): LINEAR,
    ("paper_gamma:tau_0", "huge-vector"): LINEAR + " (gamma scales as 1 / |tau_0|)",
    ("damped_distribution:u", "huge-vector"): LINEAR,
    ("damped_distribution:upper", "inf-vector"): "no upper limits",
    ("damped_distribution:upper", "huge-vector"): LARGE_LIMIT,
    ("damped_distribution:damping", "huge"): "a heavy damping: torques near zero",
    ("damped_distribution:motion_weight", "None"): "None: the identity",
    **_cases("damped_distribution:motion_weight", "negative zero matrix", WEIGHT),
    **_cases("damped_distribution:motion_weight", "huge huge-vector", LINEAR),
    # ------------------------------------------------------------------ identification
    ("identify:hold", "bool"): FLAG,
    ("energy_rows:hold", "bool"): FLAG,
    ("dynamic_rows:hold", "bool"): FLAG,
    ("physical_fit:R", "negative"): "R = -I: |R e| is the same norm",
    ("physical_fit:solver", "None"): "None: the first SDP solver installed",
    ("identify:physical", "bool"): FLAG,
    ("identify:prior", "None"): "None: the robot's parameters",
    ("identify:solver", "None"): "None: the first SDP solver installed",
    ("IdentificationResult.base_of:p", "huge-vector"): LINEAR,
    ("IdentificationResult.base_error:p_true", "huge-vector"): LINEAR + " (a relative error)",
    ("fourier_excitation:amplitude", "zero"): "0: a motion at rest",
    ("fourier_excitation:seed", "zero"): "seed 0",
    **_cases("FourierTrajectory.__call__:t", "negative zero huge", TIME),
}

GAPS: set[tuple[str, str]] = set()

CASES = cases(ENTRIES, GAPS)


def test_the_catalogue_is_large_enough():
    assert len(ENTRIES) >= 385  # one per argument of every public entry point
    assert len(CASES) >= 6000
    assert not GAPS  # every case is a named error or a documented acceptance
    names = {(e.name, label) for e in ENTRIES for label in bad_values(e.size)}
    assert not set(ACCEPTED) - names, set(ACCEPTED) - names
    assert not GAPS - names, GAPS - names


@pytest.mark.parametrize(("entry", "label", "value"), CASES)
def test_bad_input(entry, label, value):
    if (entry.name, label) in ACCEPTED:  # a documented acceptance is one: no error at all
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # an acceptance may warn
            result = entry.call(value)
        assert finite(result), f"{entry.name}={label} returned non-finite values"
        return
    check_case(entry, label, value, ACCEPTED)


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    scale=st.floats(min_value=-300, max_value=300),
    shape=st.sampled_from([(3,), (2,), (4,), (3, 1), (1, 3), ()]),
)
def test_random_actuator_torques(scale, shape):
    """forward_dynamics with torques of any magnitude and shape: finite, or a clear error."""
    tau = np.full(shape, math.copysign(10.0 ** abs(scale / 10), scale))
    try:
        fd = pcontrol.forward_dynamics(STATE, tau)
    except PControlError:
        return
    assert finite(tuple(fd))
