"""Input checks shared by the solvers: every bad input raises ``ValueError`` naming the problem.

Symbolic (sympy) inputs are passed through unchanged where a numeric check makes no sense,
so the same functions serve the book's derivations and the graders' numbers.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import sympy

#: Tolerance on ``R^T R - I`` and ``det R - 1`` for a matrix to count as a rotation.
ROTATION_TOL = 1e-6


def is_symbolic(*values: Any) -> bool:
    """True when any value is a sympy object (expression, symbol or matrix).

    >>> is_symbolic(1.0, sympy.Symbol("q"))
    True
    >>> is_symbolic(1.0, 2)
    False
    """
    return any(isinstance(v, sympy.Basic | sympy.MatrixBase) for v in values)


def finite_scalar(name: str, value: Any) -> Any:
    """Return ``value`` as a float (or a float array for an array), unchanged if symbolic.

    NaN, inf and non-numbers are rejected, so are arrays holding any of them.

    >>> finite_scalar("n_bg", 10.88)
    10.88
    >>> finite_scalar("n_r", np.array([50, 100]))
    array([ 50., 100.])
    >>> finite_scalar("n_bg", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: n_bg must be a finite number, got nan
    """
    if is_symbolic(value):
        return value
    if isinstance(value, np.ndarray) and value.ndim > 0:
        return finite_array(name, value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {number}")
    return number


def positive_scalar(name: str, value: Any) -> Any:
    """Like :func:`finite_scalar`, and the number must be > 0 (symbols known <= 0 fail too).

    >>> positive_scalar("r_in", 0.011)
    0.011
    >>> positive_scalar("r_in", 0.0)
    Traceback (most recent call last):
    ...
    ValueError: r_in must be positive, got 0.0
    """
    value = finite_scalar(name, value)
    if is_symbolic(value):
        if value.is_positive is False:
            raise ValueError(f"{name} must be positive, got {value}")
        return value
    if isinstance(value, np.ndarray):
        if np.any(value <= 0):
            raise ValueError(f"{name} must be positive, got an entry {value[value <= 0][0]}")
        return value
    if value <= 0:
        raise ValueError(f"{name} must be positive, got {value}")
    return value


def finite_array(name: str, value: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return ``value`` as a float array of the given shape with only finite entries.

    >>> finite_array("p", [1, 2, 3], (3,))
    array([1., 2., 3.])
    >>> finite_array("p", [1, 2], (3,))
    Traceback (most recent call last):
    ...
    ValueError: p must have shape (3,), got (2,)
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an array of numbers, got {value!r}") from None
    if shape is not None and array.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite numbers (no NaN or inf)")
    return array


def rotation_matrix(name: str, value: Any, tol: float = ROTATION_TOL) -> np.ndarray:
    """Return ``value`` as a 3x3 rotation matrix: orthonormal with determinant +1 within ``tol``.

    >>> rotation_matrix("R", np.eye(3))[0]
    array([1., 0., 0.])
    >>> rotation_matrix("R", np.diag([1.0, 1.0, -1.0]))
    Traceback (most recent call last):
    ...
    ValueError: R is not a rotation: det R = -1 (must be +1 within 1e-06)
    """
    R = finite_array(name, value, (3, 3))
    error = float(np.max(np.abs(R.T @ R - np.eye(3))))
    if error > tol:
        raise ValueError(
            f"{name} is not a rotation: R^T R differs from I by {error:.3g} (tolerance {tol:g})"
        )
    det = float(np.linalg.det(R))
    if abs(det - 1.0) > tol:
        raise ValueError(f"{name} is not a rotation: det R = {det:.6g} (must be +1 within {tol:g})")
    return R
