r"""Dynamic parameters of the open tree: the vector p that the regressor multiplies.

Layout of ``p`` (n_p = 10 * n_bodies + n):

* for every body of the open tree, in Pinocchio's joint order (body j moves with joint j and
  includes every link fixed to it), Pinocchio's 10 dynamic parameters
  :math:`[m, m c_x, m c_y, m c_z, I_{xx}, I_{xy}, I_{yy}, I_{xz}, I_{yz}, I_{zz}]`, with the
  inertia about the JOINT frame origin, in joint axes
  (``pin.Inertia.toDynamicParameters``) [kg, kg m, kg m^2];
* then the armature (rotor inertia reflected to the joint) of every velocity coordinate
  [kg m^2 or kg], which Pinocchio adds to the diagonal of M but not to its torque regressor.

The dynamics are linear in p: M(q) a + C(q, v) w + N(q) = Y(q, v, w, a) p. Physical
per-link values (mass, centre of mass, inertia about it) convert to and from p with
:func:`link_parameters` and :func:`parameters_from_links`; :func:`perturb_parameters`
makes the wrong models used to test adaptation (the paper's section 5: "10 % error in the
inertia matrix and mass of each link").
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..validation import (
    as_flag,
    as_instance,
    as_integer,
    as_real_array,
    as_scalar,
    as_vector,
    brief,
)
from .inertia import check_bodies

__all__ = [
    "LinkParameters",
    "link_parameters",
    "model_parameters",
    "parameter_names",
    "parameter_scales",
    "parameters_from_links",
    "perturb_parameters",
    "physical_consistency",
    "physical_steps",
    "require_physical",
    "set_model_parameters",
]

_NAMES_10 = ("m", "mcx", "mcy", "mcz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")


@dataclass(frozen=True)
class LinkParameters:
    """Physical inertial parameters of one body of the open tree.

    Attributes:
        name: Body name (the first link moving with the joint).
        mass: Mass [kg].
        com: Centre of mass in the joint frame (3,) [m].
        inertia: Rotational inertia about the centre of mass, joint axes (3, 3) [kg m^2].
    """

    name: str
    mass: float
    com: np.ndarray
    inertia: np.ndarray


def _body_names(model: pin.Model) -> list[str]:
    names = []
    for j in range(1, model.njoints):
        body = next(
            (f.name for f in model.frames if f.type == pin.FrameType.BODY and f.parentJoint == j),
            model.names[j],
        )
        names.append(body)
    return names


def n_parameters(model: pin.Model) -> int:
    """Length of p for a model: 10 per body plus one armature per velocity coordinate."""
    return 10 * (model.njoints - 1) + model.nv


def model_parameters(model: pin.Model) -> np.ndarray:
    """The dynamic parameter vector p (n_p,) of a model (layout in the module docstring)."""
    model = _model(model)
    body = [model.inertias[j].toDynamicParameters() for j in range(1, model.njoints)]
    return np.concatenate([*body, np.asarray(model.armature, dtype=float)])


def parameter_names(model: pin.Model) -> tuple[str, ...]:
    """Names of the entries of p, e.g. ``"distal1.m"`` or ``"theta1.armature"``."""
    model = _model(model)
    names = [f"{b}.{p}" for b in _body_names(model) for p in _NAMES_10]
    for j in range(1, model.njoints):
        suffix = [""] if model.nvs[j] == 1 else [f"[{i}]" for i in range(model.nvs[j])]
        names += [f"{model.names[j]}{s}.armature" for s in suffix]
    return tuple(names)


def _model(model: pin.Model) -> pin.Model:
    return as_instance(model, pin.Model, "model", "a pinocchio.Model")


def _check_length(model: pin.Model, p: np.ndarray | Sequence[float], name: str = "p") -> np.ndarray:
    """p as (n_p,) finite real numbers (10 per body, one armature per joint velocity)."""
    return as_vector(p, n_parameters(_model(model)), name)


def set_model_parameters(model: pin.Model, p: np.ndarray | Sequence[float]) -> None:
    """Write p into a model's inertias and armature (in place; copy the model first).

    Args:
        model: The model.
        p: Parameters (n_p,).

    Raises:
        InvalidInputError: Wrong length, non-finite values, or physically inconsistent
            bodies (:func:`physical_consistency`: a pseudo-inertia not positive
            semi-definite, a negative armature).
    """
    p = require_physical(model, p)
    nb = model.njoints - 1
    for j in range(1, model.njoints):
        model.inertias[j] = _inertia(p[10 * (j - 1) : 10 * j])
    model.armature = p[10 * nb :].copy()


def _inertia(seg: np.ndarray) -> pin.Inertia:
    """A body inertia from its 10 dynamic parameters, massless bodies included.

    ``pin.Inertia.FromDynamicParameters`` divides the first moment by the mass (NaN for a
    massless body); a massless body has no first moment and the same rotational inertia
    about every point.
    """
    if seg[0] > 0.0:
        return pin.Inertia.FromDynamicParameters(seg)
    return pin.Inertia(0.0, np.zeros(3), _rotational(seg))


def _rotational(seg: np.ndarray) -> np.ndarray:
    """The rotational inertia (3, 3) about the joint origin of 10 dynamic parameters."""
    return np.array([[seg[4], seg[5], seg[7]], [seg[5], seg[6], seg[8]], [seg[7], seg[8], seg[9]]])


def link_parameters(
    model: pin.Model, p: np.ndarray | Sequence[float] | None = None
) -> list[LinkParameters]:
    """Per-body physical parameters from p (default: the model's own).

    Raises:
        InvalidInputError: Not a model, p not (n_p,) finite real numbers, or a body whose
            centre of mass or inertia about it is not finite (a first moment far above
            its mass, e.g. mass 1e-300 with a first moment of 1).
    """
    p = model_parameters(_model(model)) if p is None else _check_length(model, p)
    out = []
    for j, name in enumerate(_body_names(model), start=1):
        seg = p[10 * (j - 1) : 10 * j]
        with np.errstate(all="ignore"):  # checked below
            if seg[0] != 0.0:  # any sign: p need not be physical here
                inertia = pin.Inertia.FromDynamicParameters(seg)
                link = LinkParameters(
                    name, float(seg[0]), np.array(inertia.lever), np.array(inertia.inertia)
                )
            else:  # no centre of mass: a first moment must be zero too (else com = inf)
                i_o = _rotational(seg)
                com = np.zeros(3) if not seg[1:4].any() else np.full(3, np.inf)
                link = LinkParameters(name, 0.0, com, i_o)
        if not (np.isfinite(link.com).all() and np.isfinite(link.inertia).all()):
            raise InvalidInputError(
                f"link_parameters: body {name!r} of p has no finite centre of mass or "
                f"inertia (mass {link.mass:.3g}, first moment "
                f"{brief(p[10 * (j - 1) + 1 : 10 * (j - 1) + 4])})",
                name="p",
                expected="bodies with a finite centre of mass and inertia",
                received=name,
            )
        out.append(link)
    return out


def parameters_from_links(
    model: pin.Model, links: Sequence[LinkParameters], armature: np.ndarray | None = None
) -> np.ndarray:
    """The vector p from per-body physical parameters (and armature, default the model's).

    Args:
        model: The model giving the layout.
        links: One :class:`LinkParameters` per body (n_bodies,).
        armature: Armatures (n,) [kg m^2 or kg]; default the model's.

    Raises:
        InvalidInputError: Not a model, not one LinkParameters per body, or malformed
            numbers.
    """
    model = _model(model)
    if not isinstance(links, (list, tuple)) or len(links) != model.njoints - 1:
        raise InvalidInputError(
            f"links: need a list of {model.njoints - 1} LinkParameters (one per body), got "
            f"{len(links) if isinstance(links, (list, tuple)) else type(links).__name__}",
            name="links",
            expected=model.njoints - 1,
            received=len(links) if isinstance(links, (list, tuple)) else type(links).__name__,
        )
    body = []
    for i, lp in enumerate(links):
        lp = as_instance(lp, LinkParameters, f"links[{i}]")
        inertia = pin.Inertia(
            as_scalar(lp.mass, f"links[{i}].mass"),
            as_vector(lp.com, 3, f"links[{i}].com"),
            as_matrix_3(lp.inertia, f"links[{i}].inertia"),
        )
        body.append(inertia.toDynamicParameters())
    arm = (
        np.asarray(model.armature, float)
        if armature is None
        else as_vector(armature, model.nv, "armature")
    )
    return np.concatenate([*body, arm])


def as_matrix_3(value: object, name: str) -> np.ndarray:
    """A finite real (3, 3) matrix (internal)."""
    from ..validation import as_matrix

    return as_matrix(value, (3, 3), name)


def physical_consistency(model: pin.Model, p: np.ndarray, tolerance: float = 1e-12) -> list[str]:
    r"""Problems that make p non-physical (empty when every body is consistent).

    THE physical check of pcontrol, used wherever parameters enter (loading,
    :func:`set_model_parameters` and so ``Robot.with_parameters``,
    :func:`perturb_parameters`, the controllers' estimates, identification results): each
    body's pseudo-inertia :math:`\mathcal J_b \succeq 0` (:mod:`pcontrol.model.inertia`;
    it contains mass >= 0, an inertia about the centre of mass positive semi-definite and
    the triangle inequality; a body of zero mass must be empty), and every armature >= 0.

    Args:
        model: The model giving the layout of p.
        p: Parameters (n_p,).
        tolerance: Relative tolerance, in [0, 1]: the smallest eigenvalue of a body's
            pseudo-inertia may be ``-tolerance`` times its largest (and an armature
            ``-tolerance``).

    Returns:
        One readable message per non-physical body (naming it and saying why) and one
        for negative armatures; empty when p is physical.

    Raises:
        InvalidInputError: Not a model, p not (n_p,) finite real numbers, or a tolerance
            that is not a number in [0, 1].
    """
    p = _check_length(model, p)
    tolerance = as_scalar(tolerance, "tolerance", minimum=0.0, maximum=1.0)
    names = _body_names(model)
    nb = len(names)
    check = check_bodies(p[: 10 * nb].reshape(nb, 10), tolerance)
    problems = [
        f"{name}: {reason}"
        for name, reason, ok in zip(names, check.reasons, check.physical, strict=True)
        if not ok
    ]
    arm = p[10 * nb :]
    if np.any(arm < -tolerance):
        problems.append(
            f"negative armature at velocity indices {np.flatnonzero(arm < -tolerance).tolist()}"
        )
    return problems


def physical_steps(model: pin.Model, P: np.ndarray, tolerance: float = 1e-12) -> np.ndarray:
    """Whether each row of P is physical: :func:`physical_consistency`'s test, vectorised.

    For the estimates of a whole run at once (``SimulationResult.p_hat``): the same
    verdicts as ``not physical_consistency(model, p)`` for every row, without the messages
    (their writing costs about 40 us per non-physical body).

    Args:
        model: The model giving the layout.
        P: Parameters, one set per row (T, n_p).
        tolerance: As in :func:`physical_consistency`, in [0, 1].

    Returns:
        (T,) bool, True where every body's pseudo-inertia is positive semi-definite (to
        the tolerance) and every armature >= -tolerance.

    Raises:
        InvalidInputError: Not a model, P not (T, n_p) finite real numbers, or a tolerance
            that is not a number in [0, 1].
    """
    n_p = n_parameters(_model(model))
    P = as_real_array(P, "P", 2)
    if P.shape[1:] != (n_p,):
        raise InvalidInputError(
            f"P must be (T, {n_p}): one parameter set per row, got shape {P.shape}",
            name="P",
            expected=f"(T, {n_p})",
            received=P.shape,
        )
    tolerance = as_scalar(tolerance, "tolerance", minimum=0.0, maximum=1.0)
    nb = model.njoints - 1
    bodies = check_bodies(P[:, : 10 * nb].reshape(-1, 10), tolerance, explain=False)
    physical = bodies.physical.reshape(P.shape[0], nb).all(axis=1)
    return physical & np.all(P[:, 10 * nb :] >= -tolerance, axis=1)


def require_physical(
    model: pin.Model, p: np.ndarray | Sequence[float], name: str = "p"
) -> np.ndarray:
    """``p`` checked by :func:`physical_consistency`, or an ``InvalidInputError`` naming why.

    Args:
        model: The model giving the layout.
        p: Parameters (n_p,).
        name: The argument's name, for the error.

    Returns:
        p as a float array (n_p,).
    """
    p = _check_length(model, p, name)
    bad = physical_consistency(model, p)
    if bad:
        raise InvalidInputError(
            "physically inconsistent parameters: " + "; ".join(bad),
            name=name,
            expected="every body's pseudo-inertia positive semi-definite, armatures >= 0",
            received=bad,
        )
    return p


def perturb_parameters(
    model: pin.Model,
    p: np.ndarray | Sequence[float] | None = None,
    relative_error: float = 0.1,
    *,
    seed: int | None = None,
    armature: bool = True,
) -> np.ndarray:
    r"""A physically consistent wrong model: every body's mass and inertia scaled.

    With ``seed=None`` every body (and armature) is scaled by ``1 + relative_error`` (the
    paper's "10 % error in the inertia matrix and mass of each link"). With a seed, each
    body's factor is ``1 + relative_error * u``, ``u`` uniform in [-1, 1], independently.
    Scaling all 10 parameters of a body by one factor keeps its centre of mass and keeps it
    physical.

    Args:
        model: The model that gives the layout of p.
        p: Parameters to perturb (default: the model's own).
        relative_error: Size of the error (0.1 for 10 %); must be in [0, 1).
        seed: Seed of the random factors, an integer >= 0; ``None`` for the deterministic
            +relative_error.
        armature: Whether the armatures are perturbed too.

    Returns:
        The perturbed vector (n_p,), physical (each factor is in (0, 2)).

    Raises:
        InvalidInputError: Not a model, ``p`` malformed or not physical
            (:func:`physical_consistency`), a ``relative_error`` outside [0, 1), a seed that
            is not an integer >= 0.
    """
    p = model_parameters(_model(model)) if p is None else require_physical(model, p)
    relative_error = as_scalar(relative_error, "relative_error")
    seed = None if seed is None else as_integer(seed, "seed", minimum=0, maximum=2**63 - 1)
    armature = as_flag(armature, "armature")
    if not 0.0 <= relative_error < 1.0:
        raise InvalidInputError(
            f"relative_error must be in [0, 1), got {relative_error}",
            name="relative_error",
            expected="[0, 1)",
            received=relative_error,
        )
    nb = model.njoints - 1
    if seed is None:
        factors = np.full(nb + model.nv, 1.0 + relative_error)
    else:
        rng = np.random.default_rng(seed)
        factors = 1.0 + relative_error * rng.uniform(-1.0, 1.0, nb + model.nv)
    if not armature:
        factors[nb:] = 1.0
    out = p.copy()
    out[: 10 * nb] *= np.repeat(factors[:nb], 10)
    out[10 * nb :] *= factors[nb:]
    return require_physical(model, out)


def parameter_scales(
    model: pin.Model, p: np.ndarray | Sequence[float] | None = None, floor: float = 0.1
) -> np.ndarray:
    """A characteristic magnitude of every parameter, to scale adaptation gains.

    Each entry of p belongs to a group (masses, first moments, inertias, armatures); its
    scale is its own magnitude, but at least ``floor`` times the root mean square of its
    group (so that parameters whose nominal value is 0 can still move). An adaptation gain
    ``Gamma^-1 = gamma * diag(scales**2)`` adapts every parameter at the same relative rate.

    Args:
        model: The model giving the layout.
        p: Nominal parameters (default the model's).
        floor: Relative floor within each group, in [0, 1].

    Returns:
        Scales (n_p,), all > 0 for a model with at least one nonzero parameter per group.

    Raises:
        InvalidInputError: Not a model, p not (n_p,) finite real numbers (magnitudes whose
            squares are finite), a floor that is not a number in [0, 1].
    """
    p = model_parameters(_model(model)) if p is None else _check_length(model, p)
    floor = as_scalar(floor, "floor", minimum=0.0, maximum=1.0)
    if np.abs(p).max(initial=0.0) > 1e150:
        raise InvalidInputError(
            f"parameter_scales: p has entries of magnitude {np.abs(p).max():.3g} whose squares "
            "overflow (at most 1e150)",
            name="p",
            expected="|p| <= 1e150",
            received=float(np.abs(p).max()),
        )
    nb = model.njoints - 1
    groups = [
        np.array([10 * b for b in range(nb)], dtype=int),
        np.array([10 * b + i for b in range(nb) for i in (1, 2, 3)], dtype=int),
        np.array([10 * b + i for b in range(nb) for i in range(4, 10)], dtype=int),
        np.arange(10 * nb, p.size),
    ]
    scales = np.zeros(p.size)
    for idx in groups:
        if idx.size == 0:
            continue
        rms = float(np.sqrt(np.mean(p[idx] ** 2)))
        scales[idx] = np.maximum(np.abs(p[idx]), floor * rms)
    return scales
