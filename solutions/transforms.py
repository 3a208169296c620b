"""Elementary homogeneous transforms, numeric or symbolic, and angle helpers.

Each ``rot_*``/``trans_*`` function returns a 4x4 homogeneous matrix: a float numpy array for
numbers, a ``sympy.Matrix`` when its argument is symbolic. Angles in radians, lengths in metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy

from solutions._validate import ROTATION_TOL, is_symbolic, rotation_matrix


def _lib(*values: Any):
    """The maths module fitting the inputs: sympy for symbols, numpy for numbers."""
    return sympy if is_symbolic(*values) else np


def _matrix(rows: list[list[Any]], symbolic: bool):
    return sympy.Matrix(rows) if symbolic else np.array(rows, dtype=float)


def rot_x(angle: Any):
    """Rotation by ``angle`` about the x axis, as a 4x4 homogeneous matrix.

    >>> rot_x(np.pi / 2).round(6)[1:3, 1:3]
    array([[ 0., -1.],
           [ 1.,  0.]])
    >>> rot_x(sympy.Symbol("alpha"))[1, :]
    Matrix([[0, cos(alpha), -sin(alpha), 0]])
    """
    m = _lib(angle)
    c, s = m.cos(angle), m.sin(angle)
    return _matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]], is_symbolic(angle))


def rot_z(angle: Any):
    """Rotation by ``angle`` about the z axis, as a 4x4 homogeneous matrix.

    >>> rot_z(np.pi / 2).round(6)[0:2, 0:2]
    array([[ 0., -1.],
           [ 1.,  0.]])
    """
    m = _lib(angle)
    c, s = m.cos(angle), m.sin(angle)
    return _matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], is_symbolic(angle))


def trans_x(a: Any):
    """Translation by ``a`` along the x axis, as a 4x4 homogeneous matrix.

    >>> trans_x(0.5)[0, 3]
    np.float64(0.5)
    """
    return _matrix([[1, 0, 0, a], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], is_symbolic(a))


def trans_z(d: Any):
    """Translation by ``d`` along the z axis, as a 4x4 homogeneous matrix.

    >>> trans_z(sympy.Symbol("d"))[2, 3]
    d
    """
    return _matrix([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, d], [0, 0, 0, 1]], is_symbolic(d))


def homogeneous(R: Any, p: Any) -> np.ndarray:
    """Assemble the 4x4 transform with rotation ``R`` (3x3) and origin ``p`` (3,).

    >>> homogeneous(np.eye(3), [1, 2, 3])[:3, 3]
    array([1., 2., 3.])
    """
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(p, dtype=float)
    return T


def check_rotation(R: Any, tol: float = ROTATION_TOL) -> np.ndarray:
    """Return ``R`` as a float 3x3 array if it is a rotation, else raise ``ValueError``.

    A rotation is orthonormal (``|R^T R - I| <= tol`` entrywise) with ``det R = +1`` within
    ``tol``. The message says which of the two fails, and by how much.

    >>> check_rotation([[0, -1, 0], [1, 0, 0], [0, 0, 1]]).shape
    (3, 3)
    >>> check_rotation([[1, 0, 0], [0, 1, 0], [0, 0, 2]])
    Traceback (most recent call last):
    ...
    ValueError: R is not a rotation: R^T R differs from I by 3 (tolerance 1e-06)
    """
    return rotation_matrix("R", R, tol)


def wrap_angle(angle: Any) -> Any:
    """Wrap an angle (float or array, rad) into the interval (-pi, pi].

    >>> wrap_angle(-np.pi)
    3.141592653589793
    >>> wrap_angle(3 * np.pi / 2)
    -1.5707963267948966
    >>> wrap_angle(np.array([0.0, 2 * np.pi, -0.0])).round(12)
    array([0., 0., 0.])
    """
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped


def angle_distance(a: Any, b: Any) -> Any:
    """Smallest absolute difference between two angles, modulo 2*pi (rad).

    >>> angle_distance(np.pi, -np.pi)
    0.0
    >>> round(angle_distance(0.1, 2 * np.pi - 0.1), 12)
    0.2
    """
    distance = np.abs(wrap_angle(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
    return float(distance) if np.ndim(distance) == 0 else distance
