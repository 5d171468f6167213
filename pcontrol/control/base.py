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
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..distribution import (
    DistributionProblem,
    damped_distribution,
    make_distributor,
)
from ..errors import InvalidInputError, PControlError, SingularityWarning
from ..kernels import JIT_ENABLED
from ..model import Conditioning, Robot, SingularityThresholds, State
from ..model.parameters import n_parameters, physical_consistency
from ..trajectory import ReferenceSample, Trajectory
from ..validation import as_matrix, as_spd, as_vector
from .force_law import ForceLaw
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


def _check_distributor(distributor: Any, options: dict | None) -> Any:
    """A user's distributor object: callable on a DistributionProblem, with a name."""
    if options:
        raise InvalidInputError(
            "distribution_options go with a distribution name, not a distributor object",
            name="distribution_options",
            expected=None,
            received=options,
        )
    if not callable(distributor) or not isinstance(getattr(distributor, "name", None), str):
        raise InvalidInputError(
            "distribution must be a name ('min_norm', 'exact_bounded', 'qp') or an object "
            "with a str attribute 'name' called with a DistributionProblem and returning a "
            f"Distribution, got {distributor!r}",
            name="distribution",
            expected=("min_norm", "exact_bounded", "qp", "a distributor"),
            received=distributor,
        )
    return distributor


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
    data: Any = field(repr=False, default=None)


class HybridControllerBase:
    """Shared machinery: state, internal states, force law, redistribution (internal)."""

    name = "hybrid"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        parameters: np.ndarray | Sequence[float],
        *,
        period: float = 0.01,
        distribution: Any = "min_norm",
        distribution_options: dict | None = None,
        torque_weight: Any = None,
        force_law: ForceLaw | None = None,
        singularity: SingularityThresholds | None = None,
        singularity_policy: str = "warn",
        name: str | None = None,
        jit: bool | None = None,
    ) -> None:
        if name is not None:
            self.name = name
        if jit and not JIT_ENABLED:
            raise InvalidInputError(
                "jit=True needs numba (a dependency of pcontrol) and PCONTROL_NO_JIT unset",
                name="jit",
                expected="numba available",
                received=jit,
            )
        self.jit = JIT_ENABLED if jit is None else bool(jit)
        if singularity_policy not in SINGULARITY_POLICIES:
            raise InvalidInputError(
                f"unknown singularity policy {singularity_policy!r}; valid: "
                f"{', '.join(SINGULARITY_POLICIES)}",
                name="singularity_policy",
                expected=SINGULARITY_POLICIES,
                received=singularity_policy,
            )
        self.singularity_policy = singularity_policy
        if not isinstance(robot, Robot):
            raise InvalidInputError(
                f"robot must be a pcontrol.Robot, got {type(robot).__name__}",
                name="robot",
                expected="Robot",
                received=type(robot).__name__,
            )
        period = float(period)
        if not (np.isfinite(period) and period > 0):
            raise InvalidInputError(
                f"the sampling period must be a finite number > 0 [s], got {period}",
                name="period",
                expected="> 0",
                received=period,
            )
        size = getattr(trajectory, "size", None)
        if not callable(trajectory) or size != robot.m:
            raise InvalidInputError(
                f"the reference must be a trajectory of the {robot.m} independent coordinates "
                f"{robot.independent_joints}, got {trajectory!r} of size {size}",
                name="trajectory",
                expected=robot.m,
                received=size,
            )
        k = robot.k
        force_law = ForceLaw() if force_law is None else force_law
        A_f = as_matrix(force_law.A_f, (k, k), "A_f")
        eig = np.linalg.eigvals(A_f)
        if np.any(eig.real >= 0):
            raise InvalidInputError(
                f"A_f must be Hurwitz (every eigenvalue with negative real part); its "
                f"eigenvalues are {np.array2string(eig, precision=3)}",
                name="A_f",
                expected="Hurwitz",
                received=eig,
            )
        if not (np.isfinite(force_law.weight) and force_law.weight >= 0):
            raise InvalidInputError(
                f"the force weight must be >= 0, got {force_law.weight}",
                name="weight",
                expected=">= 0",
                received=force_law.weight,
            )
        distributor = (
            make_distributor(distribution, **(distribution_options or {}))
            if isinstance(distribution, str)
            else _check_distributor(distribution, distribution_options)
        )  # checked before its name is read
        self.cfg = _Common(
            robot=robot,
            trajectory=trajectory,
            period=period,
            thresholds=singularity or robot.singularity,
            distribution_name=distribution if isinstance(distribution, str) else distributor.name,
            distributor=distributor,
            W=None if torque_weight is None else as_spd(torque_weight, robot.n_a, "torque_weight"),
            force_law=force_law,
            A_f=A_f,
            K_f=as_matrix(force_law.gain, (k, k), "force gain K_f"),
            data=robot.model.createData(),
        )
        self._p0 = as_vector(parameters, n_parameters(robot.model), "parameters")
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
        self._fused: Any = None  # the compiled step, built at the first step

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
    def internal_state(self) -> np.ndarray:
        """Copy of the internal state [p_hat (n_p,), e_f (k,)]."""
        return self._x.copy()

    @internal_state.setter
    def internal_state(self, x: np.ndarray) -> None:
        self._x = self.project(as_vector(x, self._x.size, "internal state"))

    @property
    def parameters(self) -> np.ndarray:
        """Current parameter estimate p_hat (n_p,)."""
        return self._x[: self._p0.size].copy()

    def reset(self) -> None:
        """Back to the initial estimates and a zero force filter; clears warm starts."""
        self._x = self._x0.copy()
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

        Args:
            t: Time [s] (selects the reference sample).
            q: Measured configuration (nq,).
            v: Measured joint velocities (n,).
            force: Measured closure forces lambda (k,) [N] (pcontrol's rows and sign, as
                :attr:`pcontrol.ForwardDynamics.multipliers`); ``None`` if no force sensor
                (the force filter then holds).

        Returns:
            The actuator torques and the step's diagnostics.
        """
        if self.jit:
            fused = self._fused
            if fused is None:
                fused = self._fused = self._make_fused()
            if fused is not False:
                out = fused.step(t, q, v, force)
                if out is not None:
                    return out
        state = self.cfg.robot.state(q, v, data=self.cfg.data)
        evaluation = self.evaluate(t, state, force, self._x)
        self._x = self.project(self._x + self.cfg.period * evaluation.x_dot)
        return evaluation.output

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
            x = as_vector(x, self._x.size, "internal state")  # raises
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

    def _output(
        self, tau, u, gamma, status, residual, ref, e_m, r, e_f, p_hat, conditioning
    ) -> ControlOutput:
        """A :class:`ControlOutput` from the fused step's arrays (internal)."""
        return ControlOutput(tau, u, gamma, status, residual, ref, e_m, r, e_f, p_hat, conditioning)

    def evaluate(
        self, t: float, state: State, force: np.ndarray | None, x: np.ndarray
    ) -> ControlEvaluation:
        """The control law at a state, for given internal states (no side effect).

        Used by :meth:`step` and by continuous-time simulation.
        """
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
            lam = as_vector(force, robot.k, "measured constraint force")
            basis = state.commandable_forces
            e_f_dot = cfg.A_f @ e_f + basis @ (basis.T @ (lam - lam_d))
        u, a_ref, p_dot, e_m, r = self._motion(state, ref, p_hat, e_f, e_f_dot)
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
        if not np.all(np.isfinite(tau)):  # pragma: no cover - guarded by distribution
            raise PControlError(
                "non-finite actuator torques: refusing to output them", tau_a=tau, u=u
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
        rho = cfg.force_law.weight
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
        m = self.cfg.robot.m
        ref = self.cfg.trajectory(t)
        parts = [np.asarray(x, dtype=float) for x in ref]
        if len(parts) != 3 or any(p.shape != (m,) for p in parts):
            raise InvalidInputError(
                f"the reference must give position, velocity and acceleration of shape ({m},), "
                f"got {[p.shape for p in parts]}",
                name="reference",
                expected=(m,),
                received=[p.shape for p in parts],
            )
        if not np.isfinite(np.concatenate(parts)).all():
            names = ("position", "velocity", "acceleration")
            bad = [n for n, p in zip(names, parts, strict=True) if not np.isfinite(p).all()]
            raise InvalidInputError(
                f"the reference {', '.join(bad)} at t = {t} contains NaN or inf",
                name=f"reference {bad[0]}",
                expected="finite values",
                received=parts,
                t=t,
            )
        return ReferenceSample(*parts)
