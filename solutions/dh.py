"""Classical (standard) Denavit-Hartenberg kinematics, and checks of a frame assignment.

Convention, as in the exam: link ``i`` carries frame ``i`` and

    A_i(q_i) = Rz(theta_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i),     0T_n = A_1 A_2 ... A_n,

with the joint variable ``q_i`` added to ``theta_i`` (revolute joint, "R") or to ``d_i``
(prismatic joint, "P"). A frame chain follows the DH rules when, for every link ``i``, the axis
``x_i`` is orthogonal to ``z_{i-1}`` and meets it (these two rules are what make the four
parameters enough). Angles in rad, lengths in metres. Numbers give float numpy arrays, sympy
expressions give ``sympy.Matrix``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy

from solutions._validate import finite_array, finite_scalar, is_symbolic, rotation_matrix
from solutions.transforms import wrap_angle

JOINT_TYPES = ("R", "P")

#: The joint values of the configuration that the exam's Figure 2 shows (rad).
PUMA560_SHOWN_Q = (math.pi / 2, 0.0, -math.pi / 2, math.pi, 0.0, 0.0)

#: Real Puma 560 distances for drawing to scale (m): Corke's model; C is a tool length.
PUMA560_DIMENSIONS = {"A": 0.4318, "B": 0.4318, "C": 0.05625, "D": 0.15005, "E": 0.0203}

#: Tolerance of the DH-rule checks on unit vectors and distances (m).
DH_CHECK_TOL = 1e-6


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
    """The classical DH link transform ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` (4x4).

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


@dataclass(frozen=True)
class LinkCheck:
    """The DH rules for link ``i``: ``x_i`` orthogonal to ``z_{i-1}`` and meeting it.

    ``orthogonality_error`` is ``|x_i . z_{i-1}|``; ``distance`` is the distance (m) between
    the ``x_i`` axis and the ``z_{i-1}`` axis (``nan`` when they are parallel).
    """

    link: int
    x_orthogonal_to_prev_z: bool
    x_meets_prev_z: bool
    orthogonality_error: float
    distance: float

    @property
    def ok(self) -> bool:
        return self.x_orthogonal_to_prev_z and self.x_meets_prev_z

    @property
    def message(self) -> str:
        i = self.link
        if self.ok:
            return f"link {i}: x{i} is orthogonal to z{i - 1} and meets it"
        problems = []
        if not self.x_orthogonal_to_prev_z:
            problems.append(
                f"x{i} is not orthogonal to z{i - 1} (x{i}.z{i - 1} = "
                f"{self.orthogonality_error:.3g})"
            )
        if not self.x_meets_prev_z:
            problems.append(
                f"x{i} does not meet z{i - 1} (distance {self.distance:.3g} m)"
                if math.isfinite(self.distance)
                else f"x{i} is parallel to z{i - 1}, so it cannot meet it at a single point"
            )
        return f"link {i}: " + "; ".join(problems)


def _frame(index: int, value: Any) -> np.ndarray:
    T = finite_array(f"frame {index}", value, (4, 4))
    if not np.allclose(T[3], [0, 0, 0, 1], atol=DH_CHECK_TOL):
        raise ValueError(f"frame {index} is not homogeneous: last row is {T[3].tolist()}")
    rotation_matrix(f"the rotation of frame {index}", T[:3, :3])
    return T


def _relative_frames(frames: Sequence[Any]) -> list[np.ndarray]:
    if len(frames) < 2:
        raise ValueError(f"need at least two frames (0 and 1), got {len(frames)}")
    chain = [_frame(i, f) for i, f in enumerate(frames)]
    return [np.linalg.inv(prev) @ cur for prev, cur in zip(chain, chain[1:], strict=False)]


def check_dh_assignment(frames: Sequence[Any], tol: float = DH_CHECK_TOL) -> list[LinkCheck]:
    """Check the two DH rules for every link of a chain of frames ``0..n`` (4x4 each).

    Frame ``i`` is expressed in frame ``i-1`` as ``T = (0T_{i-1})^-1 0T_i``; there ``z_{i-1}``
    is the third unit vector, ``x_i`` is ``T[:3, 0]`` and ``O_i`` is ``T[:3, 3]``.

    >>> from solutions.transforms import rot_x, trans_x
    >>> good = [np.eye(4), trans_x(1.0) @ rot_x(np.pi / 2)]
    >>> check_dh_assignment(good)[0].message
    'link 1: x1 is orthogonal to z0 and meets it'
    >>> bad = [np.eye(4), good[1] @ np.diag([1.0, 1.0, 1.0, 1.0])]
    >>> bad[1][:3, 3] = [1.0, 0.2, 0.0]      # O_1 moved off the common normal
    >>> check_dh_assignment(bad)[0].message
    'link 1: x1 does not meet z0 (distance 0.2 m)'
    """
    checks = []
    for i, T in enumerate(_relative_frames(frames), start=1):
        x, origin = T[:3, 0], T[:3, 3]
        orthogonality = abs(float(x[2]))
        in_plane = math.hypot(float(x[0]), float(x[1]))
        # Distance between the z_{i-1} axis (through 0 along e3) and the x_i axis (through O_i
        # along x): |O_i . (e3 x x)| / |e3 x x|, undefined when the two are parallel.
        distance = (
            abs(float(-origin[0] * x[1] + origin[1] * x[0])) / in_plane
            if in_plane > tol
            else math.nan
        )
        orthogonal = orthogonality <= tol
        meets = orthogonal and math.isfinite(distance) and distance <= tol
        checks.append(LinkCheck(i, orthogonal, meets, orthogonality, distance))
    return checks


def dh_parameters_from_frames(
    frames: Sequence[Any], joints: str | None = None, tol: float = DH_CHECK_TOL
) -> tuple[DHTable, np.ndarray]:
    """Recover the DH table and joint values from a chain of frames ``0..n`` that obeys DH.

    Returns ``(table, q)`` where the table's joint-variable entries (``theta`` of "R" rows,
    ``d`` of "P" rows) are 0 and ``q`` holds their values, so that
    ``forward_kinematics(table, q)`` reproduces ``frames[-1]`` (and ``link_frames`` all of
    them). Angles are wrapped to (-pi, pi]. Raises ``ValueError`` naming the first link whose
    frames break a DH rule.

    >>> from solutions.transforms import rot_x, trans_x
    >>> table, q = dh_parameters_from_frames([np.eye(4), trans_x(0.5) @ rot_x(-np.pi / 2)])
    >>> table[0].alpha, table[0].a, q.tolist()
    (-1.5707963267948966, 0.5, [0.0])
    """
    relative = _relative_frames(frames)
    joints = "R" * len(relative) if joints is None else joints
    if len(joints) != len(relative) or set(joints) - set(JOINT_TYPES):
        raise ValueError(
            f"joints must be {len(relative)} letters R or P (one per link), got {joints!r}"
        )
    for check in check_dh_assignment(frames, tol):
        if not check.ok:
            raise ValueError(f"the frames do not follow the DH convention: {check.message}")
    rows, q = [], []
    for T, joint in zip(relative, joints, strict=True):
        theta = math.atan2(T[1, 0], T[0, 0])
        alpha = math.atan2(T[2, 1], T[2, 2])
        a = float(T[0, 3] * math.cos(theta) + T[1, 3] * math.sin(theta))
        d = float(T[2, 3])
        theta, alpha = wrap_angle(theta), wrap_angle(alpha)
        if joint == "R":
            rows.append(DHRow(alpha, a, d, 0.0, "R"))
            q.append(theta)
        else:
            rows.append(DHRow(alpha, a, 0.0, theta, "P"))
            q.append(d)
    return DHTable(tuple(rows)), np.array(q)


def puma560_exam_table(A: Any, B: Any, C: Any, D: Any, E: Any) -> DHTable:
    """The exam's DH table of the Puma 560 (its Table 2), all joints revolute, offsets 0.

    ``A = a2``, ``B = d4``, ``C = d6`` (wrist centre to gripper), ``D = d2`` (shoulder offset),
    ``E = a3``; all positive. With symbols the twists are exact multiples of ``sympy.pi``.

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
