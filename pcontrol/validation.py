"""Input validation shared by every module: shapes, finiteness, positive definiteness."""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = ["as_matrix", "as_spd", "as_vector"]


def as_vector(value: Any, size: int, name: str, *, allow_inf: bool = False) -> np.ndarray:
    """Convert ``value`` to a float vector of shape (size,), checking it.

    Args:
        value: Array-like input.
        size: Expected length.
        name: Name used in error messages.
        allow_inf: Accept +-inf (never NaN).

    Raises:
        InvalidInputError: Wrong shape, non-numeric, NaN, or inf when not allowed; the
            error carries ``name``, ``expected`` and ``received``.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be a numeric array of shape ({size},); could not convert "
            f"{type(value).__name__}: {exc}",
            name=name,
            expected=(size,),
            received=type(value).__name__,
        ) from None
    if arr.ndim == 0 and size == 1:
        arr = arr.reshape(1)
    if arr.shape != (size,):
        raise InvalidInputError(
            f"{name} must have shape ({size},), got shape {arr.shape}",
            name=name,
            expected=(size,),
            received=arr.shape,
        )
    _check_finite(arr, name, allow_inf)
    return arr


def as_matrix(value: Any, shape: tuple[int, int], name: str) -> np.ndarray:
    """Convert ``value`` to a finite float matrix of the given shape.

    A scalar is read as that scalar times the identity, a vector as a diagonal.

    Raises:
        InvalidInputError: Wrong shape or non-finite entries.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"{name} must be numeric: {exc}",
            name=name,
            expected=shape,
            received=type(value).__name__,
        ) from None
    if arr.ndim == 0 and shape[0] == shape[1]:
        arr = arr * np.eye(shape[0])
    elif arr.ndim == 1 and shape[0] == shape[1] and arr.shape == (shape[0],):
        arr = np.diag(arr)
    if arr.shape != shape:
        raise InvalidInputError(
            f"{name} must have shape {shape} (or be a scalar or diagonal for a square matrix), "
            f"got shape {arr.shape}",
            name=name,
            expected=shape,
            received=arr.shape,
        )
    _check_finite(arr, name, False)
    return arr


def as_spd(value: Any, size: int, name: str, *, semi: bool = False) -> np.ndarray:
    """A symmetric positive definite (or semi-definite) matrix, checked.

    A scalar is read as that scalar times the identity, a vector as a diagonal.
    Asymmetry up to 1e-10 (relative) is rounding: the matrix is symmetrised.

    Raises:
        InvalidInputError: Wrong shape, non-finite, not symmetric, or not positive
            (semi-)definite; the error carries ``name``, ``expected`` and ``received``.
    """
    mat = as_matrix(value, (size, size), name)
    asym = float(np.abs(mat - mat.T).max(initial=0.0))
    if asym > 1e-10 * max(1.0, float(np.abs(mat).max(initial=0.0))):
        raise InvalidInputError(
            f"{name} must be symmetric, max |M - M^T| = {asym:.3g}",
            name=name,
            expected="symmetric",
            received=mat,
        )
    if asym:
        mat = 0.5 * (mat + mat.T)
    eig = np.linalg.eigvalsh(mat) if size else np.zeros(0)
    if (semi and eig.min(initial=0.0) < 0) or (not semi and size and eig.min() <= 0):
        kind = "positive semi-definite" if semi else "positive definite"
        raise InvalidInputError(
            f"{name} must be {kind}; its smallest eigenvalue is {eig.min():.3g}",
            name=name,
            expected=kind,
            received=eig,
        )
    return mat


def _check_finite(arr: np.ndarray, name: str, allow_inf: bool) -> None:
    bad = np.isnan(arr) if allow_inf else ~np.isfinite(arr)
    if bad.any():
        where = np.argwhere(bad)[:5].tolist()
        raise InvalidInputError(
            f"{name} contains {'NaN' if allow_inf else 'NaN or inf'} at index {where}",
            name=name,
            expected="finite values",
            received=arr,
        )
