r"""Hybrid position/force controllers of a redundantly actuated closed chain.

One control step reads top to bottom:

1. the measured (q, v) give a :class:`~pcontrol.State` (kinematics computed once);
2. its conditioning is checked (singularity thresholds);
3. the motion law gives the reduced generalised force u (m,):

   * :class:`AdaptiveHybridController`: the paper's (21), (22), (28) in the Slotine-Li form
     of ``docs/formulation.md``: :math:`e_m = \tilde\theta - \tilde\theta_d`,
     :math:`v_r = \dot{\tilde\theta}_d - \Lambda_1 e_m + \Lambda_2 e_f`,
     :math:`r = \dot{\tilde\theta} - v_r`, :math:`u = \bar Y(\theta, \dot\theta, v_r, \dot v_r)
     \hat p - K_d r`, :math:`\dot{\hat p} = -\Gamma^{-1}\bar Y^T r` (explicit Euler at the
     sampling period, then projected onto parameter bounds);
   * :class:`ComputedTorqueController`: :math:`u = \bar M(\ddot{\tilde\theta}_d - K_v\dot e
     - K_p e) + \bar C\dot{\tilde\theta} + \bar N` with the controller's parameters (the
     baseline, exact or wrong model);

4. the force law (:class:`ForceLaw`) turns the constraint-force error into a term of the
   redistribution objective (it acts through the null-space coordinate gamma only);
5. the redistribution (:mod:`pcontrol.distribution`) gives tau_a with J_a^T tau_a = u;
   when the limits cannot realise u, the torques that minimise the ACCELERATION error
   :math:`|\hat{\bar M}^{-1}(J_a^T\tau_a - u)|` within the limits (the model's
   :math:`\bar M`: on the torque-limited benchmark this halves the tracking error of the
   unweighted least squares).

Deviations from the paper, as in ``docs/formulation.md``: (21) uses the reference VELOCITY v;
(22) is written in reduced form (the paper's J^-T is undefined for non-square J; prescribing
P_omega tau and prescribing u are the same); (23) is realised in the least-squares sense
through gamma, the only part of the constraint force the actuators can set; the paper's
split of N into halves between (22) and (23) is not needed. The force law works on the
closure forces lambda [N] (f = A^T lambda in the paper's notation).

Imports: numpy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.trajectory`, :mod:`pcontrol.model`, :mod:`pcontrol.distribution`,
:mod:`pcontrol.control.force_law`.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..distribution import DistributionProblem, damped_distribution
from ..errors import InvalidInputError, SingularityWarning
from ..kernels import JIT_ENABLED
from ..model import ClosureTolerance, Conditioning, Robot, SingularityThresholds, State
from ..model.parameters import n_parameters, physical_consistency
from ..trajectory import ReferenceSample, Trajectory
from ..validation import LARGEST, as_choice, as_instance, as_scalar, as_vector
from .force_law import ForceLaw
from .measurement import overflow_error, reference_sample
from .options import (
    as_gain,
    as_period,
    check_robot,
    optional_flag,
    optional_name,
    resolve_distributor,
    resolve_force_law,
)
from .output import ControlEvaluation, ControlOutput

__all__ = [
    "SINGULARITY_POLICIES",
    "ControlEvaluation",
    "ControlOutput",
    "HybridControllerBase",
]

SINGULARITY_POLICIES = ("warn", "raise", "damped", "ignore")
"""What a controller does when a condition number (cond(A_d), cond(J_a)) exceeds the
thresholds (:class:`~pcontrol.SingularityThresholds`, default warn 1e3, error 1e8):

* ``"warn"`` (default): a :class:`~pcontrol.SingularityWarning` above ``warn``, a
  :class:`~pcontrol.SingularConfigurationError` above ``error``;
* ``"raise"``: the error already above ``warn`` (stop before the singularity);
* ``"damped"``: above ``warn``, a warning and damped solutions instead: J from a damped
  inverse of A_d (:meth:`pcontrol.State.damped`) and the torques by damped least squares
  within the limits (:func:`pcontrol.distribution.damped_distribution`, status ``damped``),
  with damping sigma_max / warn; never an error for conditioning;
* ``"ignore"``: no check (the caller vouches for the trajectory; saves two SVDs a step).
"""


@dataclass
class _Common:
    """Configuration shared by the controllers (internal)."""

    robot: Robot
    trajectory: Trajectory
    period: float
    thresholds: SingularityThresholds
    distribution_name: str
    distributor: Any
    W: np.ndarray | None
    force_law: ForceLaw
    A_f: np.ndarray
    K_f: np.ndarray
    closure: ClosureTolerance
    data: Any = field(repr=False, default=None)


class HybridControllerBase:
    """Shared machinery of the hybrid controllers: state, policies, force law, redistribution.

    Not used directly: :class:`~pcontrol.AdaptiveHybridController` and
    :class:`~pcontrol.ComputedTorqueController` are its laws (their constructors document
    every option). It implements :class:`pcontrol.Controller` and
    :class:`pcontrol.ContinuousController`.
    """

    name = "hybrid"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        parameters: np.ndarray | Sequence[float],
        *,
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
        who = type(self).__name__
        robot = check_robot(robot, who)
        name = optional_name(name)
        if name is not None:
            self.name = name
        jit = optional_flag(jit, "jit")
        if jit and not JIT_ENABLED:
            raise InvalidInputError(
                "jit=True needs numba (a dependency of pcontrol) and PCONTROL_NO_JIT unset",
                name="jit",
                expected="numba available",
                received=jit,
            )
        self.jit = JIT_ENABLED if jit is None else jit
        self.singularity_policy = as_choice(
            singularity_policy, "singularity_policy", SINGULARITY_POLICIES
        )
        if singularity is not None and not isinstance(singularity, SingularityThresholds):
            raise InvalidInputError(
                "singularity must be a pcontrol.SingularityThresholds (or None: the robot's), "
                f"got {type(singularity).__name__}",
                name="singularity",
                expected="SingularityThresholds or None",
                received=repr(singularity)[:60],
            )
        if closure is not None:
            as_instance(closure, ClosureTolerance, "closure", "a pcontrol.ClosureTolerance or None")
        period = as_period(period)
        size = getattr(trajectory, "size", None)
        if not callable(trajectory) or size != robot.m:
            raise InvalidInputError(
                f"the reference must be a trajectory of the {robot.m} independent coordinates "
                f"{robot.independent_joints} (a callable t -> ReferenceSample with size "
                f"{robot.m}), got {type(trajectory).__name__} of size {size}",
                name="trajectory",
                expected=robot.m,
                received=size,
            )
        k = robot.k
        force_law, A_f, K_f = resolve_force_law(force_law, k)
        distribution_name, distributor = resolve_distributor(
            distribution, distribution_options, robot
        )
        self.cfg = _Common(
            robot=robot,
            trajectory=trajectory,
            period=period,
            thresholds=singularity or robot.singularity,
            distribution_name=distribution_name,
            distributor=distributor,
            W=None if torque_weight is None else as_gain(torque_weight, robot.n_a, "torque_weight"),
            force_law=force_law,
            A_f=A_f,
            K_f=K_f,
            closure=robot.closure_tolerance if closure is None else closure,
            data=robot.model.createData(),
        )
        self._p0 = as_vector(parameters, n_parameters(robot.model), "parameters", magnitude=LARGEST)
        problems = physical_consistency(robot.model, self._p0)
        if problems:
            raise InvalidInputError(
                "the controller's parameter estimate is not physical: " + "; ".join(problems),
                name="parameters",
                expected="masses >= 0, inertias positive semi-definite (triangle inequality)",
                received=problems,
            )
        self._x0 = np.concatenate([self._p0, np.zeros(k)])
        self._x = self._x0.copy()
        self._closure_warned = False
        self._fused: Any = None  # the compiled step, built at the first step

    def __repr__(self) -> str:
        items = ", ".join(f"{k}={v}" for k, v in self._repr_items())
        return f"{type(self).__name__}({items})"

    def _repr_items(self) -> list[tuple[str, str]]:
        """(name, text) pairs of the repr (subclasses add theirs)."""
        robot = self.cfg.robot
        return [
            ("robot", repr(robot.name)),
            ("name", repr(self.name)),
            ("period", f"{self.cfg.period:g}"),
            ("distribution", repr(self.cfg.distribution_name)),
            ("n_p", str(self._p0.size)),
            ("jit", str(self.jit)),
        ]

    # ------------------------------------------------------------------ internal state
    @property
    def robot(self) -> Robot:
        """The robot (kinematics) the controller works on."""
        return self.cfg.robot

    @property
    def period(self) -> float:
        """Sampling period [s]."""
        return self.cfg.period

    @property
    def distribution(self) -> str:
        """Name of the redistribution method."""
        return self.cfg.distribution_name

    @property
    def trajectory(self) -> Trajectory:
        """The reference of the independent coordinates (a simulation starts on it)."""
        return self.cfg.trajectory

    @property
    def closure(self) -> ClosureTolerance:
        """How far off the loops a measured state may be (default the robot's)."""
        return self.cfg.closure

    @property
    def internal_state(self) -> np.ndarray:
        """Copy of the internal state [p_hat (n_p,), e_f (k,)]."""
        return self._x.copy()

    @internal_state.setter
    def internal_state(self, x: np.ndarray) -> None:
        self._x = self.project(as_vector(x, self._x.size, "internal_state", magnitude=LARGEST))

    @property
    def parameters(self) -> np.ndarray:
        """Current parameter estimate p_hat (n_p,)."""
        return self._x[: self._p0.size].copy()

    def reset(self) -> None:
        """Back to the initial estimates and a zero force filter; clears warm starts.

        A new run: a state off the loops is reported again (see :attr:`closure`).
        """
        self._x = self._x0.copy()
        self._closure_warned = False
        if hasattr(self.cfg.distributor, "reset"):
            self.cfg.distributor.reset()

    def project(self, x: np.ndarray) -> np.ndarray:
        """Project an internal state onto its admissible set (parameter bounds)."""
        return x

    # ------------------------------------------------------------------ the step
    def step(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        force: np.ndarray | None = None,
    ) -> ControlOutput:
        """One sampled control step: torques now, internal states advanced by one period.

        The measurement is checked: t a real number, q, v and the force of their shapes,
        finite and at most 1e150 in magnitude, (q, v) on the loops
        within :attr:`closure` (above its warning thresholds a
        :class:`~pcontrol.ClosureWarning` once per run, above its error thresholds an
        error). The law's results are checked too: when they overflow (a measurement far
        beyond any physical value) the step raises and the internal state is left as it
        was; torques are never NaN.

        Args:
            t: Time [s] (selects the reference sample).
            q: Measured configuration (nq,).
            v: Measured joint velocities (n,).
            force: Measured closure forces lambda (k,) [N] (pcontrol's rows and sign, as
                :attr:`pcontrol.ForwardDynamics.multipliers`); ``None`` if no force sensor
                (the force filter then holds).

        Returns:
            The actuator torques and the step's diagnostics.

        Raises:
            InvalidInputError: A measurement of the wrong type, shape or size, off the
                loops beyond the tolerance, or one at which the law overflows.
            SingularConfigurationError: At a singularity (see ``singularity_policy``).
        """
        if self.jit:
            fused = self._fused
            if fused is None:
                fused = self._fused = self._make_fused()
            if fused is not False:
                out = fused.step(t, q, v, force)
                if out is not None:
                    return out
        t, q, v, force = self._measurement(t, q, v, force)
        state = State._unchecked(self.cfg.robot, q, v, self.cfg.data)  # checked just below
        self._check_closure(
            t,
            float(np.abs(state.residual).max(initial=0.0)),
            float(np.abs(state.velocity_residual).max(initial=0.0)),
        )
        evaluation = self._evaluate(t, state, force, self._x)
        x_next = self._x + self.cfg.period * evaluation.x_dot
        if not np.all(np.abs(x_next) <= LARGEST):
            raise self._overflow(q, v, force)
        self._x = self.project(x_next)
        return evaluation.output

    def _measurement(self, t, q, v, force):
        """The step's inputs checked (the reference path's boundary)."""
        robot = self.cfg.robot
        t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        q = as_vector(q, robot.nq, "q", magnitude=LARGEST)
        v = as_vector(v, robot.n, "v", magnitude=LARGEST)
        if force is not None:
            force = as_vector(force, robot.k, "force", magnitude=LARGEST)
        return t, q, v, force

    def _check_closure(
        self, t: float, residual: float, velocity: float, stacklevel: int = 4
    ) -> None:
        """A measured state's closure and velocity residuals against :attr:`closure`.

        Both paths call it. Below the warning thresholds nothing happens; between them and
        the error thresholds a :class:`~pcontrol.ClosureWarning` is issued once per run
        (sensor noise would repeat it at every step); above, an InvalidInputError.
        ``stacklevel`` points the warning at the caller of ``step``.
        """
        tol = self.cfg.closure
        if residual <= tol.warn and velocity <= tol.velocity_warn:
            return
        within = residual <= tol.error and velocity <= tol.velocity_error  # NaN: False
        if within and self._closure_warned:
            return
        tol.check(
            residual,
            velocity,
            f"controller {self.name!r} at t = {t:.6g} s (warned once per run)",
            stacklevel=stacklevel,
        )
        self._closure_warned = True

    def _overflow(self, q, v, force) -> InvalidInputError:
        """The error of a step whose law overflowed (the internal state is kept)."""
        return overflow_error(f"controller {self.name!r}", q, v, force)

    def evaluate_compiled(
        self, t: float, q: np.ndarray, v: np.ndarray, force: np.ndarray | None, x: np.ndarray
    ) -> tuple[ControlOutput, np.ndarray] | None:
        """:meth:`evaluate` at (q, v) on the fused path: ``(output, x_dot)``.

        None when only the reference path can evaluate (the numpy path, a law of its own,
        a damped step). ``x``: the internal state, a float64 array (n_p + k,).
        """
        if not self.jit:
            return None
        fused = self._fused
        if fused is None:
            fused = self._fused = self._make_fused()
        if fused is False:
            return None
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != self._x.shape:
            x = as_vector(x, self._x.size, "x")  # raises
        return fused.step(t, q, v, force, x)

    def _fused_law(self) -> int | None:
        """The compiled law of this controller (None: only the reference path)."""
        return None

    def _make_fused(self) -> Any:
        """The compiled step (:class:`~pcontrol.control.fused.FusedStep`), or False."""
        law = self._fused_law()
        if law is None:
            return False
        from .fused import FusedStep

        return FusedStep(self, law)

    def evaluate(
        self, t: float, state: State, force: np.ndarray | None, x: np.ndarray
    ) -> ControlEvaluation:
        """The control law at a state, for given internal states (no side effect).

        Used by continuous-time simulation (:meth:`step` is this law plus one Euler step
        of the internal state).

        Args:
            t: Time [s].
            state: A state of the controller's robot (``robot.state(q, v)``).
            force: Measured closure forces (k,) [N], or None (no force sensor).
            x: The internal state (n_p + k,) (:attr:`internal_state`).

        Returns:
            The output and the internal state's derivative.

        Raises:
            InvalidInputError: Inputs of the wrong type, shape or size, non-finite; a law
                that overflows there.
        """
        robot = self.cfg.robot
        t = as_scalar(t, "t", minimum=-LARGEST, maximum=LARGEST)
        if not isinstance(state, State) or state.robot.joint_names != robot.joint_names:
            raise InvalidInputError(
                f"state must be a pcontrol.State of the controller's robot {robot.name!r} "
                f"(robot.state(q, v)), got {type(state).__name__}",
                name="state",
                expected="State",
                received=type(state).__name__,
            )
        if force is not None:
            force = as_vector(force, robot.k, "force", magnitude=LARGEST)
        x = as_vector(x, self._x.size, "x", magnitude=LARGEST)
        evaluation = self._evaluate(t, state, force, x)
        if not np.all(np.abs(evaluation.x_dot) <= LARGEST):
            raise self._overflow(state.q, state.v, force)
        return evaluation

    def _evaluate(
        self, t: float, state: State, force: np.ndarray | None, x: np.ndarray
    ) -> ControlEvaluation:
        """:meth:`evaluate` without its input checks (the step's and the simulator's)."""
        cfg = self.cfg
        robot = cfg.robot
        state, conditioning, damp_actuation = self._singularity(state)
        ref = self._reference(t)
        n_p = self._p0.size
        p_hat, e_f = x[:n_p], x[n_p:]
        lam_d = cfg.force_law.desired_at(t, robot.k)
        if force is None:
            e_f_dot = np.zeros(robot.k)
        else:
            basis = state.commandable_forces
            e_f_dot = cfg.A_f @ e_f + basis @ (basis.T @ (force - lam_d))
        u, a_ref, p_dot, e_m, r = self._motion(state, ref, p_hat, e_f, e_f_dot)
        if not (np.all(np.abs(u) <= LARGEST) and np.all(np.abs(p_dot) <= LARGEST)):
            raise self._overflow(state.q, state.v, force)
        if damp_actuation:
            sv = state.J_a_svd[1]
            result = damped_distribution(
                state.J_a,
                u,
                robot.torque_lower,
                robot.torque_upper,
                float(sv[0]) / cfg.thresholds.warn,
                np.linalg.inv(state.reduced_inertia(p_hat)),
            )
        else:
            problem = self._problem(state, u, a_ref, p_hat, e_f, lam_d)
            result = cfg.distributor(problem)
        tau = result.tau_a
        if not np.all(np.isfinite(tau)):  # the distributors guarantee it; a user's may not
            raise InvalidInputError(
                f"the distributor {cfg.distribution_name!r} returned non-finite torques "
                f"{tau}: refusing to output them",
                name="distribution",
                expected="finite torques",
                received=tau,
            )
        out = ControlOutput(
            tau_a=tau,
            u=u,
            gamma=result.gamma,
            status=result.status,
            motion_residual=result.motion_residual,
            reference=ref,
            e_m=e_m,
            r=r,
            e_f=e_f.copy(),
            p_hat=p_hat.copy(),
            conditioning=conditioning,
        )
        return ControlEvaluation(out, np.concatenate([p_dot, e_f_dot]))

    def _singularity(self, state: State) -> tuple[State, Conditioning | None, bool]:
        """Apply the singularity policy: (state to use, conditioning, damp the torques?)."""
        policy, thresholds = self.singularity_policy, self.cfg.thresholds
        if policy == "ignore":
            return state, None, False
        if policy == "warn":
            return state, state.check_singularity(thresholds), False
        cond = state.conditioning
        if policy == "raise":
            strict = SingularityThresholds(warn=thresholds.warn, error=thresholds.warn)
            strict.check("parametrisation", cond.parametrisation)
            strict.check("actuation", cond.actuation)
            return state, cond, False
        # damped
        warned = False
        if cond.parametrisation > thresholds.warn:
            warnings.warn(
                f"damped solution near a parametrisation singularity (cond(A_d) = "
                f"{cond.parametrisation:.3g})",
                SingularityWarning,
                stacklevel=4,
            )
            state = state.damped(float(state.A_d_singular_values[0]) / thresholds.warn)
            warned = True
        sv = state.J_a_svd[1]
        damp_actuation = not sv[-1] > 0 or sv[0] / sv[-1] > thresholds.warn
        if damp_actuation and not warned:
            warnings.warn(
                f"damped solution near an actuation singularity (cond(J_a) = {cond.actuation:.3g})",
                SingularityWarning,
                stacklevel=4,
            )
        return state, cond, damp_actuation

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):  # pragma: no cover - abstract
        raise NotImplementedError

    def _problem(
        self,
        state: State,
        u: np.ndarray,
        a_ref: np.ndarray,
        p_hat: np.ndarray,
        e_f: np.ndarray,
        lam_d: np.ndarray,
    ) -> DistributionProblem:
        """The redistribution problem, with the force law's term when its weight > 0."""
        cfg = self.cfg
        robot = cfg.robot
        G = g = None
        rho = cfg.force_law.rho
        if rho > 0:
            qdd_ref = state.J @ a_ref + state.J_dot @ state.theta_dot
            h_hat = state.regressor_full(state.v, qdd_ref) @ p_hat
            L = state.force_map  # lambda = L (h - S tau_a)
            lam_c = lam_d - cfg.K_f @ e_f
            scale = np.sqrt(rho)
            G = scale * (L @ robot.S)
            g = scale * (L @ h_hat - lam_c)
        problem = DistributionProblem.build(
            state.J_a,
            u,
            robot.torque_lower,
            robot.torque_upper,
            cfg.W,
            G,
            g,
            svd=state.J_a_svd,
            trusted=True,
            motion_weight=lambda: np.linalg.inv(state.reduced_inertia(p_hat)),
        )
        problem.__dict__["null_space"] = state.actuation_null_space  # the same basis
        return problem

    def _reference(self, t: float) -> ReferenceSample:
        """The reference at t, checked: shapes (m,) and finite values."""
        return reference_sample(self.cfg.trajectory, t, self.cfg.robot.m)
