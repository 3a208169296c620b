"""Classical (standard) Denavit-Hartenberg kinematics: DH rows and tables, link transforms.

Convention, as in the exam: link ``i`` carries frame ``i`` and

    A_i(q_i) = Rz(theta_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i),     0T_n = A_1 A_2 ... A_n,

with the joint variable ``q_i`` added to ``theta_i`` (revolute joint, "R") or to ``d_i``
(prismatic joint, "P"). Angles in rad, lengths in metres. Numbers give float numpy arrays,
sympy expressions give ``sympy.Matrix``. Whether a drawing of frames follows the DH rules is
:mod:`solutions.dh_frames`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from solutions._validate import finite_scalar, is_symbolic

JOINT_TYPES = ("R", "P")

#: The joint values of the configuration that the exam's Figure 2 shows (rad).
PUMA560_SHOWN_Q = (math.pi / 2, 0.0, -math.pi / 2, math.pi, 0.0, 0.0)

#: Real Puma 560 distances for drawing to scale (m): Corke's model; C is a tool length.
PUMA560_DIMENSIONS = {"A": 0.4318, "B": 0.4318, "C": 0.05625, "D": 0.15005, "E": 0.0203}

@dataclass(frozen=True)
class DHRow:
    """One link of a DH table: constant parameters, and which one the joint variable moves.

    For a revolute joint (``joint="R"``) the joint variable is added to ``theta``; for a
    prismatic one (``"P"``) to ``d``. The stored ``theta`` or ``d`` is then the offset.

    >>> DHRow(alpha=-np.pi / 2, a=0.0, d=0.0, theta=0.0).transform(np.pi / 2).round(3)[:3, :3]
    array([[ 0., -0., -1.],
           [ 1.,  0.,  0.],
           [ 0., -1.,  0.]])
    """

    alpha: Any
    a: Any
    d: Any
    theta: Any
    joint: str = "R"

    def __post_init__(self) -> None:
        if self.joint not in JOINT_TYPES:
            raise ValueError(f"joint type must be 'R' or 'P', got {self.joint!r}")
        for name in ("alpha", "a", "d", "theta"):
            finite_scalar(name, getattr(self, name))

    def transform(self, q: Any):
        """The link transform ``A_i(q)`` (4x4) for joint value ``q``."""
        if self.joint == "R":
            return dh_transform(self.alpha, self.a, self.d, self.theta + q)
        return dh_transform(self.alpha, self.a, self.d + q, self.theta)


@dataclass(frozen=True)
class DHTable:
    """A DH table: an ordered, non-empty tuple of :class:`DHRow`.

    >>> table = DHTable.from_rows([(0, 1.0, 0, 0), (0, 1.0, 0, 0, "R")])
    >>> len(table), table.joints
    (2, 'RR')
    """

    rows: tuple[DHRow, ...]

    def __post_init__(self) -> None:
        rows = tuple(self.rows)
        if not rows:
            raise ValueError("a DH table needs at least one row")
        for i, row in enumerate(rows, start=1):
            if not isinstance(row, DHRow):
                raise ValueError(f"row {i} of the DH table is not a DHRow: {row!r}")
        object.__setattr__(self, "rows", rows)

    @classmethod
    def from_rows(cls, rows: Iterable[Sequence[Any]]) -> DHTable:
        """Build a table from ``(alpha, a, d, theta)`` or ``(alpha, a, d, theta, joint)`` rows."""
        built = []
        for i, row in enumerate(rows, start=1):
            if len(row) not in (4, 5):
                raise ValueError(
                    f"row {i} must be (alpha, a, d, theta[, joint]), got {len(row)} entries"
                )
            built.append(DHRow(*row))
        return cls(tuple(built))

    @property
    def joints(self) -> str:
        """The joint types as a string, e.g. ``"PPPRRR"``."""
        return "".join(row.joint for row in self.rows)

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[DHRow]:
        return iter(self.rows)

    def __getitem__(self, index: int) -> DHRow:
        return self.rows[index]


def dh_transform(alpha: Any, a: Any, d: Any, theta: Any):
    """The classical DH link transform ``A = Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (4x4).

    Parameters
    ----------
    alpha, a, d, theta
        Twist (rad), length (m), offset (m) and angle (rad); numbers or sympy expressions.

    Returns
    -------
    numpy.ndarray or sympy.Matrix
        The pose of frame ``i`` in frame ``i-1``.

    Examples
    --------
    >>> dh_transform(0.0, 1.0, 0.0, np.pi / 2).round(6)[:3, 3]
    array([0., 1., 0.])
    >>> al, a, d, th = sympy.symbols("alpha a d theta")
    >>> dh_transform(al, a, d, th)[0, :]
    Matrix([[cos(theta), -sin(theta)*cos(alpha), sin(alpha)*sin(theta), a*cos(theta)]])
    """
    symbolic = is_symbolic(alpha, a, d, theta)
    lib = sympy if symbolic else np
    ca, sa = lib.cos(alpha), lib.sin(alpha)
    ct, st = lib.cos(theta), lib.sin(theta)
    rows = [
        [ct, -st * ca, st * sa, a * ct],
        [st, ct * ca, -ct * sa, a * st],
        [0, sa, ca, d],
        [0, 0, 0, 1],
    ]
    return sympy.Matrix(rows) if symbolic else np.array(rows, dtype=float)


def _joint_vector(table: DHTable, q: Any) -> list[Any]:
    try:
        values = list(q)
    except TypeError:
        raise ValueError(f"q must be a sequence of joint values, got {q!r}") from None
    if len(values) != len(table):
        raise ValueError(f"the DH table has {len(table)} rows but q has {len(values)} joint values")
    return [finite_scalar(f"q{i}", v) for i, v in enumerate(values, start=1)]


def link_frames(table: DHTable, q: Any) -> list[Any]:
    """The frames ``0T_0 = I, 0T_1, ..., 0T_n`` of the chain at joint values ``q``.

    Classical DH: ``0T_i = A_1 ... A_i`` with ``A_k = Rz(theta_k) Tz(d_k) Tx(a_k) Rx(alpha_k)``
    and ``q_k`` added to ``theta_k`` (R) or ``d_k`` (P).

    Parameters
    ----------
    table
        The DH table.
    q
        One joint value per row (rad or m), numbers or sympy expressions.

    Returns
    -------
    list
        ``n + 1`` poses (4x4 numpy arrays, or ``sympy.Matrix`` when anything is symbolic).

    Examples
    --------
    >>> frames = link_frames(DHTable.from_rows([(0, 1.0, 0, 0), (0, 1.0, 0, 0)]), [0, np.pi / 2])
    >>> [f[:2, 3].round(6).tolist() for f in frames]
    [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    """
    values = _joint_vector(table, q)
    symbolic = is_symbolic(*values, *(v for row in table for v in (row.alpha, row.a, row.d)))
    current = sympy.eye(4) if symbolic else np.eye(4)
    frames = [current]
    for row, value in zip(table, values, strict=True):
        A = row.transform(value)
        current = current * A if symbolic else current @ A
        frames.append(current)
    return frames


def forward_kinematics(table: DHTable, q: Any):
    """The direct kinematics ``0T_n(q)`` of a DH table (4x4, numeric or symbolic).

    Classical DH, ``0T_n = A_1 ... A_n``, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``;
    the last of :func:`link_frames`.

    Parameters
    ----------
    table
        The DH table.
    q
        One joint value per row.

    Returns
    -------
    numpy.ndarray or sympy.Matrix

    Examples
    --------
    >>> planar_2r = DHTable.from_rows([(0, 1.0, 0, 0), (0, 1.0, 0, 0)])
    >>> forward_kinematics(planar_2r, [np.pi / 2, -np.pi / 2]).round(6)[:3, 3]
    array([1., 1., 0.])
    >>> q1, q2 = sympy.symbols("q1 q2")
    >>> l1, l2 = sympy.symbols("l1 l2", positive=True)
    >>> symbolic_2r = DHTable.from_rows([(0, l1, 0, 0), (0, l2, 0, 0)])
    >>> sympy.simplify(forward_kinematics(symbolic_2r, [q1, q2])[0, 3])
    l1*cos(q1) + l2*cos(q1 + q2)
    """
    return link_frames(table, q)[-1]


def puma560_exam_table(A: Any, B: Any, C: Any, D: Any, E: Any) -> DHTable:
    """The exam's DH table of the Puma 560 (its published solution), all revolute, offsets 0.

    Classical DH, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with ``theta_i = q_i``.

    Parameters
    ----------
    A, B, C, D, E
        ``A = a2``, ``B = d4``, ``C = d6`` (wrist centre to gripper), ``D = d2`` (shoulder
        offset), ``E = a3``; all positive, numbers or sympy symbols.

    Returns
    -------
    DHTable
        With symbols the twists are exact multiples of ``sympy.pi``.

    Examples
    --------
    >>> A, B, C, D, E = sympy.symbols("A B C D E", positive=True)
    >>> [(row.alpha, row.a, row.d) for row in puma560_exam_table(A, B, C, D, E)]
    [(-pi/2, 0, 0), (0, A, D), (-pi/2, E, 0), (-pi/2, 0, B), (pi/2, 0, 0), (0, 0, C)]
    """
    symbolic = is_symbolic(A, B, C, D, E)
    half_pi = sympy.pi / 2 if symbolic else math.pi / 2
    zero = sympy.Integer(0) if symbolic else 0.0
    return DHTable.from_rows(
        [
            (-half_pi, zero, zero, zero),
            (zero, A, D, zero),
            (-half_pi, E, zero, zero),
            (-half_pi, zero, B, zero),
            (half_pi, zero, zero, zero),
            (zero, zero, C, zero),
        ]
    )
