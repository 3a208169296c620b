"""Exercise 4: kinematics of the exam's 3P-3R Cartesian robot with a spherical wrist.

DH table (classical convention, A = Rz(theta) Tz(d) Tx(a) Rx(alpha)), joints P P P R R R:

    i   alpha   a   d       theta
    1   -pi/2   0   q1      0
    2   -pi/2   0   q2      -pi/2
    3    0      0   q3      0
    4   -pi/2   0   0       q4
    5    pi/2   0   0       q5
    6    0      0   d_tcp   q6

The prismatic joints only translate, so ``0R3 = [[0,0,1],[0,-1,0],[1,0,0]]`` is constant and the
wrist centre is ``p_W = (q3, q2, q1)``. With ``R = 0R6 = [n s a]``:

    a = (c5, -s4 s5, c4 s5),   n_x = -s5 c6,   s_x = s5 s6,   p = p_W + d_tcp a.

Inverse kinematics decouples: ``p_W = p - d_tcp a`` gives q1..q3 uniquely; the wrist is a ZYZ
Euler sequence after ``0R3``, with two regular solutions (``s5 > 0`` and ``s5 < 0``) and, at
the wrist singularity ``s5 = 0``, a one-parameter family: only ``q4 + q6`` (q5 = 0) or
``q4 - q6`` (q5 = pi) is determined. Lengths in metres, angles in rad wrapped to (-pi, pi].

The general route, which carries over to arms that are not Cartesian, is
:func:`wrist_angles_via_r36`: ``3R6 = 0R3^T R``, then the ZYZ inverse :func:`zyz_euler_angles`.

Near that singularity: :func:`wrist_jacobian_det` measures it from the DH frames, and
:func:`follow_path` tracks one continuous IK branch along a path of orientations.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from solutions import dh
from solutions._validate import (
    ROTATION_TOL,
    finite_array,
    positive_scalar,
    rotation_matrix,
)

# The robot itself lives in its own module; cartesian_ik.forward_kinematics stays its name too.
from solutions.cartesian_robot import cartesian_3p3r_table, forward_kinematics  # noqa: F401
from solutions.transforms import wrap_angle

#: The exam's data for part b.
EXAM_D_TCP = 0.15
EXAM_P_D = (5.0, 2.0, 1.5)
EXAM_R_D = (
    (-0.5, 0.5, -math.sqrt(2) / 2),
    (math.sqrt(2) / 2, math.sqrt(2) / 2, 0.0),
    (0.5, -0.5, -math.sqrt(2) / 2),
)

#: ``|s5|`` at or below which the wrist counts as singular (a pure number).
SINGULAR_TOL = 1e-9


def wrist_singularity_measure(R: Any) -> float:
    """``|s5| = sqrt(r23^2 + r33^2)`` of a desired orientation; 0 at the wrist singularity.

    >>> round(wrist_singularity_measure(EXAM_R_D), 6)
    0.707107
    """
    R = rotation_matrix("R", R)
    return math.hypot(R[1, 2], R[2, 2])


@dataclass(frozen=True)
class IKSolution:
    """One inverse-kinematics solution, or the one-parameter family at a wrist singularity.

    ``q`` is a joint vector (6,). For a regular solution ``family`` is ``None``. At the
    singularity ``family`` is ``"q4+q6"`` (q5 = 0) or ``"q4-q6"`` (q5 = pi): every ``q`` with
    that sum/difference equal to ``family_value`` (mod 2*pi) reaches the pose; ``q`` is the
    member with ``q4 = 0`` and :meth:`member` gives the others.
    """

    q: np.ndarray
    family: str | None = None
    family_value: float | None = None

    @property
    def singular(self) -> bool:
        return self.family is not None

    def member(self, q4: float) -> np.ndarray:
        """The family member with the given ``q4`` (a regular solution only has itself)."""
        if self.family is None:
            return self.q.copy()
        q6 = self.family_value - q4 if self.family == "q4+q6" else q4 - self.family_value
        q = self.q.copy()
        q[3], q[5] = wrap_angle(q4), wrap_angle(q6)
        return q


def cartesian_3p3r_ik(
    p: Any, R: Any, d_tcp: Any, singular_tol: float = SINGULAR_TOL
) -> list[IKSolution]:
    """All inverse-kinematics solutions for TCP position ``p`` (m) and orientation ``R`` = 0R6.

    Regular poses (``|s5| > singular_tol``) have exactly two solutions, ``q5`` of either sign:

        q5 = atan2(+-sqrt(r23^2 + r33^2), r13),
        q4 = atan2(-r23 / s5, r33 / s5),   q6 = atan2(r12 / s5, -r11 / s5).

    At the singularity one :class:`IKSolution` describes the family: for ``r13 > 0`` (q5 = 0)
    ``q4 + q6 = atan2(-r21, r31)``; for ``r13 < 0`` (q5 = pi) ``q4 - q6 = atan2(r21, -r31)``
    (both computed from all four entries of that block, for robustness to rounding).
    ``R`` must be a rotation within 1e-6; ``d_tcp`` > 0.

    >>> for s in cartesian_3p3r_ik(EXAM_P_D, EXAM_R_D, EXAM_D_TCP):
    ...     print((s.q / np.r_[1, 1, 1, np.pi, np.pi, np.pi]).round(4))
    [1.6061 2.     5.1061 1.     0.75   0.25  ]
    [ 1.6061  2.      5.1061  0.     -0.75   -0.75  ]
    >>> R03 = [[0, 0, 1], [0, -1, 0], [1, 0, 0]]      # a = x0: wrist stretched, q5 = 0
    >>> [(s.family, s.family_value) for s in cartesian_3p3r_ik([1, 0, 0], R03, 0.1)]
    [('q4+q6', 0.0)]
    """
    p = finite_array("p", p, (3,))
    R = rotation_matrix("R", R, ROTATION_TOL)
    d_tcp = positive_scalar("d_tcp", d_tcp)
    wrist_centre = p - d_tcp * R[:, 2]
    q_position = [wrist_centre[2], wrist_centre[1], wrist_centre[0]]  # (q1, q2, q3)

    s5_abs = math.hypot(R[1, 2], R[2, 2])
    if s5_abs > singular_tol:
        solutions = []
        for s5 in (s5_abs, -s5_abs):
            q5 = math.atan2(s5, R[0, 2])
            q4 = math.atan2(-R[1, 2] / s5, R[2, 2] / s5)
            q6 = math.atan2(R[0, 1] / s5, -R[0, 0] / s5)
            q = np.array(q_position + [wrap_angle(q4), wrap_angle(q5), wrap_angle(q6)])
            solutions.append(IKSolution(q))
        return solutions

    if R[0, 2] > 0:  # q5 = 0: r21 = -sin(q4+q6), r31 = cos(q4+q6), r22 = -cos, r32 = -sin
        family, q5 = "q4+q6", 0.0
        value = math.atan2(-R[1, 0] - R[2, 1], R[2, 0] - R[1, 1])
        q6 = value
    else:  # q5 = pi: r21 = sin(q4-q6), r31 = -cos(q4-q6), r22 = -cos, r32 = -sin
        family, q5 = "q4-q6", math.pi
        value = math.atan2(R[1, 0] - R[2, 1], -R[2, 0] - R[1, 1])
        q6 = -value
    value = wrap_angle(value)
    q = np.array(q_position + [0.0, q5, wrap_angle(q6)])
    return [IKSolution(q, family, value)]


#: ``0R3`` of the exam's robot: constant, because joints 1-3 are prismatic.
R03 = ((0.0, 0.0, 1.0), (0.0, -1.0, 0.0), (1.0, 0.0, 0.0))


def zyz_euler_angles(
    R: Any, singular_tol: float = SINGULAR_TOL
) -> list[tuple[float, float, float]]:
    """The ZYZ Euler angles ``(alpha, beta, gamma)`` with ``R = Rz(alpha) Ry(beta) Rz(gamma)``.

    The textbook inverse, for any rotation matrix ``R = {r_ij}``:

        beta  = atan2(+-sqrt(r13^2 + r23^2), r33),
        alpha = atan2(r23 / s_beta, r13 / s_beta),   gamma = atan2(r32 / s_beta, -r31 / s_beta).

    Two triples when ``|sin beta| > singular_tol`` (``sin beta`` of either sign, in that order).
    At ``beta = 0`` only ``alpha + gamma = atan2(r21, r11)`` is fixed, at ``beta = pi`` only
    ``alpha - gamma = atan2(-r21, r22)``; then one triple is returned, with ``gamma = 0``.
    Angles wrapped to (-pi, pi].

    >>> from solutions.transforms import rot_y, rot_z
    >>> R = (rot_z(0.3) @ rot_y(1.1) @ rot_z(-2.0))[:3, :3]
    >>> [tuple(round(v, 6) for v in t) for t in zyz_euler_angles(R)]
    [(0.3, 1.1, -2.0), (-2.841593, -1.1, 1.141593)]
    >>> [tuple(round(v, 6) for v in t) for t in zyz_euler_angles(rot_z(0.5)[:3, :3])]
    [(0.5, 0.0, 0.0)]
    """
    R = rotation_matrix("R", R, ROTATION_TOL)
    s_abs = math.hypot(R[0, 2], R[1, 2])
    if s_abs > singular_tol:
        out = []
        for sb in (s_abs, -s_abs):
            beta = math.atan2(sb, R[2, 2])
            alpha = math.atan2(R[1, 2] / sb, R[0, 2] / sb)
            gamma = math.atan2(R[2, 1] / sb, -R[2, 0] / sb)
            out.append((wrap_angle(alpha), wrap_angle(beta), wrap_angle(gamma)))
        return out
    if R[2, 2] > 0:  # beta = 0: R = Rz(alpha + gamma)
        return [(wrap_angle(math.atan2(R[1, 0], R[0, 0])), 0.0, 0.0)]
    # beta = pi: R = Rz(alpha - gamma) Ry(pi) = [[-c, -s, 0], [-s, c, 0], [0, 0, -1]]
    return [(wrap_angle(math.atan2(-R[1, 0], R[1, 1])), math.pi, 0.0)]


def wrist_angles_via_r36(R: Any, R_03: Any = R03,
                         singular_tol: float = SINGULAR_TOL) -> list[tuple[float, float, float]]:
    """The wrist angles ``(q4, q5, q6)`` by the general route: ``3R6 = 0R3^T R``, then ZYZ.

    This is what carries over to any arm whose wrist is a ZYZ sequence after frame 3: compute
    ``0R3`` from ``q1, q2, q3`` (found from the wrist centre), rotate the desired orientation
    into frame 3, and invert the Euler sequence (:func:`zyz_euler_angles`). For the exam's
    robot ``0R3`` is the constant :data:`R03`, and the result equals the direct formulas of
    :func:`cartesian_3p3r_ik`.

    >>> [tuple(round(v / math.pi, 6) for v in t) for t in wrist_angles_via_r36(EXAM_R_D)]
    [(1.0, 0.75, 0.25), (0.0, -0.75, -0.75)]
    """
    R = rotation_matrix("R", R, ROTATION_TOL)
    R_03 = rotation_matrix("R_03", R_03, ROTATION_TOL)
    return zyz_euler_angles(R_03.T @ R, singular_tol)


def wrist_jacobian_det(q: Sequence[float], d_tcp: float = EXAM_D_TCP) -> float:
    """``det [z3 z4 z5]``: the wrist's angular-velocity Jacobian, from the DH frames.

    The spherical wrist turns the tool with ``omega = z3 dq4 + z4 dq5 + z5 dq6``; its
    determinant vanishes exactly when ``z3 = +-z5``, i.e. ``sin q5 = 0``. It is computed from
    the frames, independently of the closed form ``|s5|`` that the IK uses.

    Parameters
    ----------
    q
        Joint vector ``(q1, q2, q3, q4, q5, q6)`` (m, m, m, rad, rad, rad).
    d_tcp
        Tool distance (m); it does not change the determinant.

    Example
    -------
    >>> round(wrist_jacobian_det([0, 0, 0, 0.3, 0.5, -1.0]), 6) == round(-math.sin(0.5), 6)
    True
    """
    q = finite_array("q", q, (6,))
    F = dh.link_frames(cartesian_3p3r_table(d_tcp), q)
    return float(np.linalg.det(np.column_stack([F[3][:3, 2], F[4][:3, 2], F[5][:3, 2]])))


def follow_path(
    rotations: Sequence[np.ndarray], p: Sequence[float], d_tcp: float = EXAM_D_TCP
) -> np.ndarray:
    """Joint vectors along a path of orientations, staying on one continuous IK branch.

    At each step the IK solution closest (angles modulo 2*pi) to the previous joint vector is
    taken; at a singular pose, the family member with the previous ``q4``. The first step
    takes the ``s5 > 0`` solution.

    Parameters
    ----------
    rotations
        The orientations ``0R6`` (3x3) along the path.
    p
        The TCP position (m), the same for every step.
    d_tcp
        Tool distance (m).

    Returns
    -------
    numpy.ndarray
        Shape ``(len(rotations), 6)``, one joint vector per orientation.

    Example
    -------
    Tilting the stretched wrist (``0R3``, approach axis ``x0``) by ``t`` about its own y axis
    bends joint 5 by ``t``:

    >>> from solutions.transforms import rotation_about
    >>> R03 = np.array([[0, 0, 1], [0, -1, 0], [1, 0, 0]])
    >>> Rs = [R03 @ rotation_about((0, 1, 0), t) for t in (0.1, 0.2)]
    >>> follow_path(Rs, (1, 0, 0), 0.1)[:, 4].round(3)
    array([0.1, 0.2])
    """
    path = []
    previous = None
    for k, R in enumerate(rotations):
        sols = cartesian_3p3r_ik(p, R, d_tcp)
        if sols[0].singular:
            q = sols[0].member(0.0 if previous is None else previous[3])
        elif previous is None:
            q = sols[0].q
        else:
            q = min((s.q for s in sols),
                    key=lambda c: float(np.sum(np.abs(wrap_angle(c[3:] - previous[3:])))))
        if not np.all(np.isfinite(q)):
            raise ValueError(f"no IK solution at step {k}")
        path.append(q)
        previous = q
    return np.array(path)
