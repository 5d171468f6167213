r"""Physically consistent adaptation: the natural metric and the pseudo-inertia projection.

With ``AdaptiveHybridController(..., parameter_geometry="physical")`` every body's estimate
stays a rigid body: its pseudo-inertia :math:`\hat{\mathcal J}_b` (:mod:`pcontrol.model.inertia`)
positive definite, every armature >= 0, at every step. The law is still (28),
:math:`\dot{\hat p} = -\Gamma^{-1}\bar Y^Tr`, integrated by explicit Euler at the sampling
period and then projected; what changes is the metric :math:`\Gamma` and the set.

**Metric.** Per body, :math:`\Gamma_b = c\,w_b\,G_b` with :math:`G_b` the affine-invariant
(natural) metric of the pseudo-inertia manifold at the initial estimate
:math:`W_b = \hat{\mathcal J}_b(0)`,

.. math::

    \delta\pi^TG_b\,\delta\pi = \mathrm{tr}\big(W_b^{-1}\,\delta\mathcal J\,W_b^{-1}\,
    \delta\mathcal J\big) = \lVert W_b^{-1/2}\,\delta\mathcal J\,W_b^{-1/2}\rVert_F^2,

the Hessian at :math:`W_b` of the log-det (Bregman) divergence of Lee, Kwon and Park
(IROS 2018). It measures a change relative to the body itself, in every direction: a thin
rod's small moment about its axis moves at the same relative rate as its mass, so the law
needs no per-parameter scales. Armature :math:`a_i` has the scalar analogue
:math:`(\delta a / a_{\text{ref}})^2`.

**Per-body scaling.** :math:`w_b` is body b's excitation along the reference,
:math:`w_b = \mathrm{tr}\big(G_b^{-1}\,E_{bb}\big)` with
:math:`E = \mathrm{mean}_k\,\bar Y_k^T\hat{\bar M}_k^{-1}\bar Y_k` over sixteen reference
samples (floored at :math:`10^{-3}\max_b w_b`), so that every body adapts at the same
relative rate whatever its mass; the common factor :math:`c` sets the adaptive loop's
natural frequency along the reference, :math:`\omega_a^2 =
\lambda_{\max}(\Gamma^{-1}E)`, to ``frequency``. The frozen-regressor loop
:math:`\bar M\dot r + K_dr = \bar Y\tilde p`, :math:`\dot{\tilde p} = -\Gamma^{-1}\bar Y^Tr`
has the poles :math:`s^2 + ks + \omega_a^2 = 0` with :math:`k` the damping rate of
:math:`K_d` (40 1/s by default); the default :math:`\omega_a = k/2` (20 rad/s) makes it
critically damped, whatever the robot's size: this is
what makes the default gains work on every bundled robot (the box law's
:math:`\Gamma^{-1} = 20\,\mathrm{diag}(s_i^2)` gives :math:`\omega_a` = 3-7 rad/s on the
planar robots but 180 rad/s on a Stewart platform with 0.5 kg actuators, beyond
:math:`1/T`).

**Set and projection.** :math:`\mathcal C = \{\hat p : \hat{\mathcal J}_b \succeq
\varepsilon_b W_b\ \forall b,\ \hat a_i \ge 0\}`, a product of linear matrix inequalities
(Wensing, Kim and Slotine, RA-L 2017), with :math:`\varepsilon_b` = ``margin``
(:math:`10^{-3}`) for a body whose initial pseudo-inertia is positive definite and 0 for a
singular one (a lamina, as the planar platforms are: its estimate stays positive
semi-definite, on the same plane). After each Euler step (and after each integration step
in continuous time) the estimate is projected onto :math:`\mathcal C` **in the metric
:math:`\Gamma`**: with :math:`K = W_b^{-1/2}\mathcal JW_b^{-1/2}` the metric is the
Frobenius norm of :math:`K` and the set is :math:`K \succeq \varepsilon_bI`, so the
projection clips the eigenvalues of :math:`K` at :math:`\varepsilon_b` (and armatures at 0).

**Lyapunov.** With a constant :math:`\Gamma` the function is the box law's,
:math:`V_{\text{motion}} = \tfrac12r^T\bar Mr + \tfrac12\tilde p^T\Gamma\tilde p`, with
:math:`\dot V_{\text{motion}} = -r^TK_dr \le 0` between projections, and a projection in
the metric :math:`\Gamma` onto a closed convex set that contains the true :math:`p`
cannot increase :math:`\lVert\tilde p\rVert_\Gamma`. The true body must satisfy
:math:`\mathcal J_b \succeq \varepsilon_bW_b`: at least :math:`10^{-3}` of the initial
estimate in every direction.

**Why this choice** (of the three in the literature). The natural law integrated on the
manifold (exponential map) stays positive definite without a projection, but its
Lyapunov function is the log-det divergence and its update needs the base point, which
the controller's ``project(x + T x_dot)`` step does not carry; adaptation in log-Cholesky
coordinates (Rucker and Wensing, RA-L 2022) is smooth and always physical, but the
regressor is not linear in those coordinates, so the Slotine-Li argument (a quadratic
:math:`\tilde p^T\Gamma\tilde p` whose derivative cancels :math:`r^T\bar Y\tilde p`) is
lost. The projection keeps the law linear in :math:`p`, the Lyapunov function quadratic
and the proof of the box law unchanged (a non-expansive projection), and by taking the
natural metric at the initial estimate as :math:`\Gamma` it keeps what makes the natural
law well scaled. ``docs/formulation.md``, section 5, states it with the equations.

Imports: numpy, scipy, :mod:`pcontrol.errors`, :mod:`pcontrol.validation`, :mod:`pcontrol.model`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from ..errors import InvalidInputError, PControlError
from ..model.inertia import dynamic_parameters, natural_metric, pseudo_inertia
from ..validation import LARGEST, as_scalar

if TYPE_CHECKING:
    from ..model import Robot

__all__ = [
    "DEFAULT_FREQUENCY_RATIO",
    "DEFAULT_MARGIN",
    "PhysicalGeometry",
    "PhysicalMetric",
]

DEFAULT_FREQUENCY_RATIO = 0.5
"""Default omega_a as a fraction of the damping rate lambda_min(M_bar^-1 K_d) at home: 1/2
makes the frozen-regressor loop s^2 + k s + omega_a^2 critically damped."""

DEFAULT_MARGIN = 1e-3
"""Default epsilon: estimates kept at J_b >= epsilon J_b(0) (bodies that start regular)."""

_ROUNDING = 1e-10  # eigenvalues of K (O(1)) within this of the margin are on it
_SAMPLES = 16  # reference samples for the excitation
_SAMPLE_SPACING = 0.25  # [s]
_FLOOR = 1e-3  # relative floor of the per-body weights


@dataclass(frozen=True)
class PhysicalGeometry:
    r"""Settings of the physical parameter geometry (``parameter_geometry=``).

    ``"physical"`` is ``PhysicalGeometry()``.

    Attributes:
        frequency: Natural frequency :math:`\omega_a` of the adaptive loop along the
            reference [rad/s]; default ``None``: half the damping rate
            :math:`\lambda_{\min}(\hat{\bar M}^{-1}K_d)` at the home pose (20 rad/s with the
            default :math:`K_d = 40\hat{\bar M}`), which makes the frozen-regressor loop
            critically damped. Keep it well below 1 / period.
        margin: :math:`\varepsilon`: regular bodies are kept at
            :math:`\hat{\mathcal J}_b \succeq \varepsilon\,\hat{\mathcal J}_b(0)`, in [0, 1).
    """

    frequency: float | None = None
    margin: float = DEFAULT_MARGIN

    def __post_init__(self) -> None:
        if self.frequency is not None:
            frequency = as_scalar(
                self.frequency, "frequency", minimum=0.0, strict=True, maximum=LARGEST
            )
            object.__setattr__(self, "frequency", frequency)
        margin = as_scalar(self.margin, "margin", minimum=0.0)
        if not margin < 1.0:
            raise InvalidInputError(
                f"the margin must be in [0, 1), got {margin}",
                name="margin",
                expected="[0, 1)",
                received=margin,
            )
        object.__setattr__(self, "margin", margin)

    def build(
        self,
        robot: Robot,
        p0: np.ndarray,
        trajectory: Any,
        K_d: np.ndarray,
        scale: float = 1.0,
    ) -> PhysicalMetric:
        """The metric, the gains and the projection for a robot and an initial estimate.

        Args:
            robot: The robot (kinematics).
            p0: The initial estimate (n_p,), physical.
            trajectory: The reference (its first four seconds give the excitation).
            K_d: The damping gain (m, m) (sets the default frequency).
            scale: Factor on Gamma^-1 (1: the set frequency; 0: adaptation off).
        """
        frequency = self.frequency
        if frequency is None:
            M_bar = robot.state(robot.home).reduced_inertia(p0)
            rate = float(scipy.linalg.eigvalsh(K_d, M_bar)[0])
            frequency = DEFAULT_FREQUENCY_RATIO * rate
        return PhysicalMetric(robot, p0, trajectory, frequency, self.margin, scale)


def excitation(robot: Robot, p0: np.ndarray, trajectory: Any) -> np.ndarray:
    r""":math:`E = \mathrm{mean}_k\,\bar Y_k^T\hat{\bar M}_k^{-1}\bar Y_k` (n_p, n_p).

    Over reference samples :math:`t_k = 0.25k` s, k = 0..15: the state assembled at the
    reference, the regressor at its velocity and acceleration, the estimate's inertia.
    """
    guess = robot.home
    total = np.zeros((p0.size, p0.size))
    count = 0
    for t in _SAMPLE_SPACING * np.arange(_SAMPLES):
        ref = trajectory(float(t))
        try:
            state = robot.reduced_state(ref.position, ref.velocity, guess=guess)
        except PControlError:  # a sample the robot cannot reach: the others decide
            continue
        guess = state.q
        Y = state.regressor(ref.velocity, ref.acceleration)
        total += Y.T @ np.linalg.solve(state.reduced_inertia(p0), Y)
        count += 1
    if count == 0:
        raise InvalidInputError(
            "no sample of the reference could be assembled: the physical geometry scales "
            "its gains by the regressor along the reference",
            name="trajectory",
            expected="a reference inside the workspace",
            received=trajectory,
        )
    return total / count


class PhysicalMetric:
    r"""The physical geometry built for one robot and initial estimate.

    Attributes:
        gamma_inv: :math:`\Gamma^{-1}` (n_p, n_p), block diagonal (10 x 10 per body, then
            the armatures' diagonal).
        margins: :math:`\varepsilon_b` per body (n_b,).
        weights: The per-body excitation weights :math:`w_b` (n_b,) and the armatures'
            (n,), concatenated.
        frequency: :math:`\omega_a` realised along the reference [rad/s].
    """

    def __init__(
        self,
        robot: Robot,
        p0: np.ndarray,
        trajectory: Any,
        frequency: float,
        margin: float,
        scale: float = 1.0,
    ) -> None:
        model = robot.model
        nb, n = model.njoints - 1, model.nv
        self._nb = nb
        p0 = np.asarray(p0, dtype=float)
        metric = natural_metric(p0[: 10 * nb].reshape(nb, 10))
        self._W_half, self._W_inv_half, G = metric.W_half, metric.W_inv_half, metric.G
        self.margins = np.where(metric.singular, 0.0, margin)
        arm = p0[10 * nb :]
        positive = arm[arm > 0]
        fallback = float(np.sqrt(np.mean(positive**2))) if positive.size else 1.0
        self._arm_ref = np.maximum(arm, 0.1 * fallback)
        g_arm = 1.0 / self._arm_ref**2
        E = excitation(robot, p0, trajectory)
        G_inv = np.linalg.inv(G)
        w_body = np.array(
            [np.trace(G_inv[b] @ E[10 * b : 10 * b + 10, 10 * b : 10 * b + 10]) for b in range(nb)]
        )
        w_arm = np.diag(E)[10 * nb :] / g_arm
        weights = np.concatenate([w_body, w_arm])
        if scale and not weights.max() > 0:  # the floor would give Gamma^-1 ~ 1e300
            raise InvalidInputError(
                "the reference does not excite the dynamics (the regressor is zero along "
                "it: no motion, no gravity in the robot's plane): the physical geometry "
                "scales its gains by that excitation; give a reference that moves, "
                "adaptation=0, or parameter_geometry='box'",
                name="trajectory",
                expected="a reference along which the regressor is not zero",
                received=trajectory,
            )
        weights = np.maximum(weights, _FLOOR * max(float(weights.max()), 1e-300))
        self.weights = weights
        # Gamma^-1 with c = 1, then c from lambda_max(Gamma^-1 E) = omega^2
        gamma_inv = np.zeros((p0.size, p0.size))
        for b in range(nb):
            gamma_inv[10 * b : 10 * b + 10, 10 * b : 10 * b + 10] = G_inv[b] / weights[b]
        idx = np.arange(10 * nb, p0.size)
        gamma_inv[idx, idx] = 1.0 / (g_arm * weights[nb:])
        gamma_inv = 0.5 * (gamma_inv + gamma_inv.T)
        L = np.linalg.cholesky(gamma_inv)
        top_rate = float(np.linalg.eigvalsh(L.T @ E @ L)[-1])
        c = top_rate / frequency**2 if top_rate > 0 else 1.0
        self.gamma_inv = (scale / c) * gamma_inv
        self.frequency = float(np.sqrt(scale * top_rate / c)) if top_rate > 0 else 0.0
        self._gamma_blocks = (c / scale) * G * weights[:nb, None, None] if scale else None
        self._gamma_arm = (c / scale) * g_arm * weights[nb:] if scale else None
        self._n = n

    # ------------------------------------------------------------------ projection
    def project(self, p: np.ndarray) -> np.ndarray:
        r"""Project estimates onto the physical set in the metric :math:`\Gamma`, in place.

        Bodies: eigenvalues of :math:`K = W_b^{-1/2}\hat{\mathcal J}_bW_b^{-1/2}` clipped at
        :math:`\varepsilon_b`; armatures at 0. Bodies already inside are left untouched.

        Args:
            p: Estimates (n_p,), modified in place.

        Returns:
            ``p``.
        """
        nb = self._nb
        body = p[: 10 * nb].reshape(nb, 10)
        K = self._W_inv_half @ pseudo_inertia(body) @ self._W_inv_half
        K = 0.5 * (K + np.swapaxes(K, -1, -2))
        lam, U = np.linalg.eigh(K)
        # K = I at the initial estimate: rounding-level excursions (of a point projected
        # before) are inside, so that the projection is idempotent
        outside = lam[:, 0] < self.margins - _ROUNDING
        if np.any(outside):
            lam_c = np.maximum(lam[outside], self.margins[outside, None])
            K_c = (U[outside] * lam_c[:, None, :]) @ np.swapaxes(U[outside], -1, -2)
            J_c = self._W_half[outside] @ K_c @ self._W_half[outside]
            body[outside] = dynamic_parameters(J_c)
        arm = p[10 * nb :]
        np.maximum(arm, 0.0, out=arm)
        return p

    def inside(self, p: np.ndarray, tolerance: float = _ROUNDING) -> bool:
        """Whether p lies in the physical set (eigenvalues of K to ``tolerance``)."""
        nb = self._nb
        K = self._W_inv_half @ pseudo_inertia(p[: 10 * nb].reshape(nb, 10)) @ self._W_inv_half
        lam = np.linalg.eigvalsh(0.5 * (K + np.swapaxes(K, -1, -2)))
        return bool(np.all(lam[:, 0] >= self.margins - tolerance) and np.all(p[10 * nb :] >= 0))

    def energy(self, p_err: np.ndarray) -> float:
        r""":math:`\tfrac12\tilde p^T\Gamma\tilde p` by blocks (NaN when adaptation is off)."""
        if self._gamma_blocks is None:
            return float("nan")
        nb = self._nb
        body = p_err[: 10 * nb].reshape(nb, 10)
        quad = np.einsum("bi,bij,bj->", body, self._gamma_blocks, body)
        arm = p_err[10 * nb :]
        return 0.5 * float(quad + arm @ (self._gamma_arm * arm))
