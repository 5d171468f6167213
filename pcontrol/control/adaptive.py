r"""The paper's adaptive hybrid position/force controller (sections 3-4).

The motion law (21), (22) in the Slotine-Li form of ``docs/formulation.md``, the
adaptation (28) (explicit Euler at the sampling period, then projected onto parameter
bounds, or with ``parameter_geometry="physical"`` onto the pseudo-inertia LMIs in the
natural metric: :mod:`pcontrol.control.parameter_geometry`) and the Lyapunov function (29)
with P1, P2 from (30)-(31).

Imports: numpy, scipy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`,
:mod:`pcontrol.model`, :mod:`pcontrol.control.base`,
:mod:`pcontrol.control.parameter_geometry`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import scipy.linalg

from ..errors import InvalidInputError
from ..kernels import compiled
from ..kernels.control import ADAPTIVE, clip_box
from ..model import ClosureTolerance, Robot, SingularityThresholds
from ..model.parameters import n_parameters, parameter_scales
from ..trajectory import Trajectory
from ..validation import LARGEST, as_matrix, as_scalar, as_vector
from .base import ControlOutput, HybridControllerBase
from .force_law import ForceLaw
from .options import as_gain
from .parameter_geometry import PhysicalGeometry, PhysicalMetric

__all__ = [
    "DEFAULT_ADAPTATION",
    "DEFAULT_DAMPING_RATE",
    "PARAMETER_GEOMETRIES",
    "AdaptiveHybridController",
    "Lyapunov",
    "default_parameter_bounds",
]


_CLIP: list = []  # clip_box compiled for float64 C vectors, at the first projection

DEFAULT_ADAPTATION = 20.0
"""Default relative adaptation rate gamma: Gamma^-1 = gamma * diag(parameter_scales**2)."""

DEFAULT_DAMPING_RATE = 40.0
"""Default K_d = rate * M_bar(home) [1/s]: the sliding variable decays at this rate."""


PARAMETER_GEOMETRIES = ("box", "physical")
"""Values of ``parameter_geometry=`` (or a :class:`PhysicalGeometry`): see the controller."""


def default_parameter_bounds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """Bounds that keep estimates sign-correct: masses, diagonal inertias, armatures >= 0.

    Not fully physical (a thin rod can break the triangle inequality inside them): for
    estimates that stay rigid bodies use ``parameter_geometry="physical"``.

    Returns ``(lower, upper)`` (n_p,) with 0 as the lower bound of each body's mass and of
    its Ixx, Iyy, Izz (about the joint origin, always >= 0 for a real body) and of every
    armature; everything else is unbounded.
    """
    n_p = n_parameters(robot.model)
    lower = np.full(n_p, -np.inf)
    upper = np.full(n_p, np.inf)
    n_bodies = robot.model.njoints - 1
    for b in range(n_bodies):
        lower[10 * b + np.array([0, 4, 6, 9])] = 0.0
    lower[10 * n_bodies :] = 0.0
    return lower, upper


class Lyapunov(NamedTuple):
    """Terms of the paper's Lyapunov function (29).

    Attributes:
        kinetic: 1/2 r^T M_bar r.
        parameter: 1/2 p~^T Gamma p~ (NaN when adaptation is off).
        position: 1/2 e_m^T P1 e_m.
        force: 1/2 e_f^T P2 e_f.
        total: The sum (29).
        motion: kinetic + parameter, non-increasing in continuous time with Lambda2 = 0.
    """

    kinetic: float
    parameter: float
    position: float
    force: float
    total: float
    motion: float


class AdaptiveHybridController(HybridControllerBase):
    r"""The paper's adaptive hybrid position/force controller (sections 3-4).

    Args:
        robot: The robot (its kinematics; the dynamics come from the estimates).
        trajectory: Reference of the independent coordinates (size m).
        parameters: Initial estimate p_hat(0) (n_p,), e.g. a perturbed
            ``robot.parameters``.
        Lambda1: Sliding-surface gain (m, m) SPD, or scalar/diagonal [1/s]; default 20.
        K_d: Damping gain (m, m) SPD [N m s/rad]. Default ``"auto"``:
            ``DEFAULT_DAMPING_RATE * M_bar`` with the initial estimate's M_bar at the home
            pose, a uniform rate (40 1/s) of the sliding variable whatever the robot's size.
        adaptation: Gamma^-1 (n_p, n_p) positive semi-definite, or scalar/diagonal;
            0 turns adaptation off (the "augmented PD" baseline). Default
            ``20 * parameter_scales(model, parameters)**2``: every parameter adapted at the
            same relative rate (see :func:`pcontrol.model.parameters.parameter_scales`).
        Lambda2: Force-to-motion coupling (m, k) of (21) [rad/(N s^2)]; default 0.
        parameter_bounds: ``(lower, upper)`` (n_p,) box the estimates are projected on
            after each update; default :func:`default_parameter_bounds`; ``None`` for none.
            Only with ``parameter_geometry="box"``.
        parameter_geometry: ``"box"`` (default): Gamma^-1 from ``adaptation``, estimates
            clipped into ``parameter_bounds`` (masses, diagonal inertias, armatures >= 0:
            sign-correct, not fully physical). ``"physical"`` (or a
            :class:`~pcontrol.control.parameter_geometry.PhysicalGeometry` with its
            ``frequency`` and ``margin``): every body's estimate stays a physical rigid
            body at every step (pseudo-inertia positive definite, or semi-definite for a
            body that starts singular; armatures >= 0): Gamma is the natural metric of the
            pseudo-inertia manifold at the initial estimate, scaled per body by its
            excitation along the reference, and each update is projected onto the
            pseudo-inertia LMIs in that metric, so that the Lyapunov function
            1/2 r^T M_bar r + 1/2 p~^T Gamma p~ keeps decreasing
            (:mod:`pcontrol.control.parameter_geometry`, ``docs/formulation.md``
            section 5). ``adaptation`` is then ``None`` (default) or a scalar factor on
            that Gamma^-1 (0: off).
        Q1, Q2: Right-hand sides of the Lyapunov equations (30), (31) for P1, P2 (default I).
        period: Sampling period [s] (the adaptation is integrated with it), > 0.
        distribution: ``"min_norm"``, ``"exact_bounded"`` (r <= 1) or ``"qp"``, or a
            distributor object (e.g. ``pcontrol.InPlaceOSQP()``: callable on a
            :class:`~pcontrol.DistributionProblem`, with a ``name``).
        distribution_options: Passed to :func:`~pcontrol.make_distributor` with a name
            (e.g. ``{"solver": "proxqp"}`` or ``{"in_place": True}``); unknown options are
            refused, with the valid ones.
        torque_weight: W (n_a, n_a) SPD in 1/2 tau_a^T W tau_a, a diagonal or a scalar;
            default I.
        force_law: The force law; default :class:`ForceLaw` () (minimum-norm torques).
        singularity: Thresholds (default the robot's).
        singularity_policy: ``"warn"``, ``"raise"``, ``"damped"`` or ``"ignore"``
            (:data:`SINGULARITY_POLICIES`).
        closure: How far off the loops a measured (q, v) may be
            (:class:`~pcontrol.ClosureTolerance`; default the robot's
            ``closure_tolerance``: warn above 1e-6, an error above 1e-2, for the closure
            residual [m or rad] and |A v| [m/s or rad/s]). Between the two the law uses the
            state as measured and warns once per run (:meth:`reset`);
            ``ClosureTolerance.ignore()`` checks nothing, ``ClosureTolerance(w, w, w, w)``
            refuses any state beyond w.
        name: Name reported in results (default ``"adaptive_hybrid"``).
        jit: Take the fused (compiled) step (default: yes unless ``PCONTROL_NO_JIT=1``);
            False takes the plain-numpy reference path. Both give the same results to
            rounding.

    Every gain, weight and estimate is checked (shapes, symmetric positive definite where
    stated, finite, at most 1e150 in magnitude); the robot needs n_a >= m.

    Raises:
        InvalidInputError: An option of the wrong type, shape or value (the error names it).
        SolverNotInstalledError: A QP solver that is not installed.
    """

    name = "adaptive_hybrid"

    def __init__(
        self,
        robot: Robot,
        trajectory: Trajectory,
        parameters: np.ndarray | Sequence[float],
        *,
        Lambda1: Any = 20.0,
        K_d: Any = "auto",
        adaptation: Any = None,
        Lambda2: Any = None,
        parameter_bounds: tuple[np.ndarray, np.ndarray] | str | None = "physical",
        parameter_geometry: str | PhysicalGeometry = "box",
        Q1: Any = None,
        Q2: Any = None,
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
        m, k, n_p = robot.m, robot.k, self._p0.size
        self._metric: PhysicalMetric | None = None
        geometry = _geometry(parameter_geometry, parameter_bounds, adaptation)
        self.Lambda1 = as_gain(Lambda1, m, "Lambda1")
        if isinstance(K_d, str) and K_d == "auto":
            K_d = DEFAULT_DAMPING_RATE * robot.with_parameters(self._p0).state(robot.home).M_bar
        self.K_d = as_gain(K_d, m, "K_d")
        if geometry is not None:
            self._metric = geometry.build(
                robot,
                self._p0,
                trajectory,
                self.K_d,
                1.0 if adaptation is None else float(adaptation),
            )
            self._gamma_inv: np.ndarray = self._metric.gamma_inv
            parameter_bounds = None
        elif adaptation is None:
            self._gamma_inv = DEFAULT_ADAPTATION * parameter_scales(robot.model, self._p0) ** 2
        else:
            self._gamma_inv = _adaptation_gain(adaptation, n_p)
        self.adapting = bool(np.any(self._gamma_inv))
        positive = self._gamma_inv > 0 if self._gamma_inv.ndim == 1 else None
        self._gamma_active = None if positive is None or positive.all() else positive
        self.Lambda2 = (
            np.zeros((m, k))
            if Lambda2 is None
            else as_matrix(Lambda2, (m, k), "Lambda2", magnitude=LARGEST)
        )
        if isinstance(parameter_bounds, str):
            if parameter_bounds != "physical":
                raise InvalidInputError(
                    "parameter_bounds must be 'physical', None or (lower, upper), got "
                    f"{parameter_bounds!r}",
                    name="parameter_bounds",
                    expected=("physical", None, "(lower, upper)"),
                    received=parameter_bounds,
                )
            parameter_bounds = default_parameter_bounds(robot)
        if parameter_bounds is None:
            self._bounds = None
        else:
            if not isinstance(parameter_bounds, (tuple, list)) or len(parameter_bounds) != 2:
                raise InvalidInputError(
                    "parameter_bounds must be 'physical' (the default), None or a pair "
                    f"(lower, upper) of ({n_p},) arrays, got {type(parameter_bounds).__name__} "
                    f"{parameter_bounds!r:.60}",
                    name="parameter_bounds",
                    expected=("physical", None, "(lower, upper)"),
                    received=repr(parameter_bounds)[:60],
                )
            lo = as_vector(
                parameter_bounds[0],
                n_p,
                "parameter_bounds (lower)",
                allow_inf=True,
                magnitude=LARGEST,
            )
            hi = as_vector(
                parameter_bounds[1],
                n_p,
                "parameter_bounds (upper)",
                allow_inf=True,
                magnitude=LARGEST,
            )
            if np.any(lo > hi):
                raise InvalidInputError(
                    "parameter lower bounds above the upper ones at "
                    f"{np.flatnonzero(lo > hi).tolist()}",
                    name="parameter_bounds",
                    expected="lower <= upper",
                    received=(lo, hi),
                )
            if np.any(self._p0 < lo) or np.any(self._p0 > hi):
                raise InvalidInputError(
                    "the initial estimate lies outside the parameter bounds at "
                    f"{np.flatnonzero((self._p0 < lo) | (self._p0 > hi)).tolist()}",
                    name="parameters",
                    expected="within bounds",
                    received=self._p0,
                )
            self._bounds = (lo, hi)
        Q1 = as_gain(np.eye(m) if Q1 is None else Q1, m, "Q1")
        Q2 = as_gain(np.eye(k) if Q2 is None else Q2, k, "Q2")
        # (30): P1 Lambda1 + Lambda1^T P1 = Q1; (31): P2 A_f + A_f^T P2 = -Q2
        self.P1 = scipy.linalg.solve_continuous_lyapunov(self.Lambda1.T, Q1)
        self.P2 = scipy.linalg.solve_continuous_lyapunov(self.cfg.A_f.T, -Q2)

    def project(self, x: np.ndarray) -> np.ndarray:
        """Project the estimates onto the parameter bounds, or the physical set (in place).

        Both paths (fused and reference) project here after every update; returns x.
        """
        if self._metric is not None:
            self._metric.project(x[: self._p0.size])
        elif self._bounds is not None:
            n_p = self._p0.size
            if self.jit and x.flags.c_contiguous and x.dtype == np.float64:
                if not _CLIP:
                    _CLIP.append(compiled(clip_box, x, x, x))
                _CLIP[0](x[:n_p], self._bounds[0], self._bounds[1])
            else:
                np.clip(x[:n_p], self._bounds[0], self._bounds[1], out=x[:n_p])
        return x

    def _repr_items(self) -> list[tuple[str, str]]:
        geometry = "box" if self._metric is None else "physical"
        return [
            *super()._repr_items(),
            ("geometry", repr(geometry)),
            ("adapting", str(self.adapting)),
        ]

    def _fused_law(self) -> int | None:
        return ADAPTIVE if type(self)._motion is AdaptiveHybridController._motion else None

    def _motion(self, state, ref, p_hat, e_f, e_f_dot):
        theta, theta_dot = state.theta, state.theta_dot
        e_m = theta - ref.position
        e_m_dot = theta_dot - ref.velocity
        v_r = ref.velocity - self.Lambda1 @ e_m + self.Lambda2 @ e_f
        a_r = ref.acceleration - self.Lambda1 @ e_m_dot + self.Lambda2 @ e_f_dot
        r = theta_dot - v_r
        Y = state._regressor(v_r, a_r)
        u = Y @ p_hat - self.K_d @ r
        if not self.adapting:
            p_dot = np.zeros_like(p_hat)
        elif self._gamma_inv.ndim == 1:
            p_dot = -self._gamma_inv * (Y.T @ r)
        else:
            p_dot = -self._gamma_inv @ (Y.T @ r)
        return u, a_r, p_dot, e_m, r

    def lyapunov(self, output: ControlOutput, M_bar: np.ndarray, p_true: np.ndarray) -> Lyapunov:
        """The paper's V (29) for a step's output, with the TRUE M_bar and parameters.

        Args:
            output: A step's output of this controller (gives r, e_m, e_f, p_hat).
            M_bar: The true reduced inertia at that state (m, m).
            p_true: The true parameters (n_p,).

        Raises:
            InvalidInputError: Not a ControlOutput of this controller, wrong shapes,
                values not finite or beyond 1e150.
        """
        robot = self.cfg.robot
        m, n_p = robot.m, self._p0.size
        if not isinstance(output, ControlOutput) or any(
            getattr(output, name) is None for name in ("r", "e_m", "e_f", "p_hat")
        ):
            raise InvalidInputError(
                "output must be a ControlOutput of this controller's step (with r, e_m, e_f "
                f"and p_hat), got {type(output).__name__}",
                name="output",
                expected="ControlOutput",
                received=type(output).__name__,
            )
        M_bar = as_gain(M_bar, m, "M_bar")  # a reduced inertia: symmetric positive definite
        p_true = as_vector(p_true, n_p, "p_true", magnitude=LARGEST)
        r, e_m, e_f = output.r, output.e_m, output.e_f
        kinetic = 0.5 * float(r @ M_bar @ r)
        if self.adapting:
            p_err = output.p_hat - p_true
            if self._metric is not None:
                parameter = self._metric.energy(p_err)
            elif self._gamma_inv.ndim == 1:
                active = self._gamma_active
                if active is not None:  # Gamma infinite where Gamma^-1 = 0: p~ frozen there
                    parameter = 0.5 * float(
                        p_err[active] @ (p_err[active] / self._gamma_inv[active])
                    )
                else:
                    parameter = 0.5 * float(p_err @ (p_err / self._gamma_inv))
            else:
                parameter = 0.5 * float(
                    p_err @ np.linalg.lstsq(self._gamma_inv, p_err, rcond=None)[0]
                )
        else:
            parameter = float("nan")
        position = 0.5 * float(e_m @ self.P1 @ e_m)
        force = 0.5 * float(e_f @ self.P2 @ e_f)
        motion = kinetic + (0.0 if np.isnan(parameter) else parameter)
        total = motion + position + force
        return Lyapunov(kinetic, parameter, position, force, total, motion)


def _adaptation_gain(adaptation: Any, n_p: int) -> np.ndarray:
    """Gamma^-1 from a scalar, a diagonal (n_p,) or a matrix (n_p, n_p), checked."""
    try:
        ndim = np.ndim(adaptation)
    except (TypeError, ValueError):  # ragged
        ndim = -1
    if ndim == 0 or isinstance(adaptation, (dict, str)):
        value = as_scalar(adaptation, "adaptation", minimum=0.0, maximum=LARGEST)
        return np.full(n_p, value)
    if ndim == 1:
        diag = as_vector(adaptation, n_p, "adaptation", magnitude=LARGEST)
        if np.any(diag < 0):
            raise InvalidInputError(
                f"adaptation: a diagonal Gamma^-1 must be >= 0, negative at "
                f"{np.flatnonzero(diag < 0).tolist()[:10]}",
                name="adaptation",
                expected=">= 0",
                received=diag,
            )
        return diag
    return as_gain(adaptation, n_p, "adaptation", semi=True)


def _geometry(geometry: Any, bounds: Any, adaptation: Any) -> PhysicalGeometry | None:
    """The physical geometry's settings (None for the box), checked against the options."""
    if isinstance(geometry, str) and geometry == "box":
        return None
    if isinstance(geometry, str) and geometry == "physical":
        geometry = PhysicalGeometry()
    if not isinstance(geometry, PhysicalGeometry):
        raise InvalidInputError(
            f"parameter_geometry must be 'box', 'physical' or a PhysicalGeometry, got {geometry!r}",
            name="parameter_geometry",
            expected=(*PARAMETER_GEOMETRIES, "PhysicalGeometry"),
            received=geometry,
        )
    if not (isinstance(bounds, str) and bounds == "physical"):
        raise InvalidInputError(
            "parameter_bounds is for the box geometry; the physical geometry projects onto "
            "the pseudo-inertia LMIs instead",
            name="parameter_bounds",
            expected="left at its default with parameter_geometry='physical'",
            received=bounds,
        )
    if adaptation is not None and not (
        np.ndim(adaptation) == 0
        and not isinstance(adaptation, (str, bool, dict, complex))
        and isinstance(adaptation, (int, float, np.number))
        and 0 <= float(adaptation) <= LARGEST
    ):
        raise InvalidInputError(
            "with parameter_geometry='physical' the adaptation gain is None or a scalar "
            "factor >= 0 on the geometry's Gamma^-1 (its metric is the geometry's)",
            name="adaptation",
            expected="None or a scalar >= 0",
            received=adaptation,
        )
    return geometry
