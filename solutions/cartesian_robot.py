"""The exam's 3P-3R Cartesian robot with a spherical wrist: its DH table and direct kinematics.

Classical DH, ``A_i = Rz(theta_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i)``, joints P P P R R R (the
table is printed in :mod:`solutions.cartesian_ik`, which solves the inverse problem). This is
the problem statement's robot and nothing more: the practice notebooks carry it (their
self-check poses a student's solutions with it) but never the inverse kinematics.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np  # noqa: F401 - the doctests' np
import sympy

from solutions import dh
from solutions._validate import is_symbolic, positive_scalar


def cartesian_3p3r_table(d_tcp: Any) -> dh.DHTable:
    """The robot's DH table (joints ``"PPPRRR"``), with tool distance ``d_tcp`` > 0 (m).

    >>> cartesian_3p3r_table(0.15).joints
    'PPPRRR'
    """
    d_tcp = positive_scalar("d_tcp", d_tcp)
    half_pi = sympy.pi / 2 if is_symbolic(d_tcp) else math.pi / 2
    return dh.DHTable.from_rows(
        [
            (-half_pi, 0, 0, 0, "P"),
            (-half_pi, 0, 0, -half_pi, "P"),
            (0, 0, 0, 0, "P"),
            (-half_pi, 0, 0, 0, "R"),
            (half_pi, 0, 0, 0, "R"),
            (0, 0, d_tcp, 0, "R"),
        ]
    )


def forward_kinematics(q: Any, d_tcp: Any):
    """Direct kinematics ``0T6(q)`` (4x4) of the 3P-3R robot: numeric, or sympy for symbols.

    >>> q = [1.6061, 2.0, 5.1061, np.pi, 3 * np.pi / 4, np.pi / 4]
    >>> forward_kinematics(q, 0.15)[:3, 3].round(4)
    array([5. , 2. , 1.5])
    """
    return dh.forward_kinematics(cartesian_3p3r_table(d_tcp), q)
