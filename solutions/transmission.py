"""Exercise 1: the joint-2 transmission of the Puma 560 (gear trains and the optimal ratio).

Model: a motor of rotor inertia ``J_m`` drives a link of inertia ``J_l`` through a rigid
transmission of reduction ratio ``n_r`` (motor angle = n_r x link angle). Gear-train inertia,
friction, gravity and dynamic couplings are neglected, as in the exam. Reflected to the link
side, the motor torque needed for a link acceleration ``a`` is

    tau_m = (J_m n_r + J_l / n_r) a,

which is smallest, for a given ``a``, at ``n_r* = sqrt(J_l / J_m)`` (inertia matching).

SI units throughout: kg m^2, N m, rad/s^2. Radii only enter as a ratio, so any one unit works.
Every function takes floats, numpy arrays (for curves, element-wise) or sympy expressions
(then returns a sympy expression).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy

from solutions._validate import finite_scalar, is_symbolic, positive_scalar

#: The exam's data (SI units: the radii 1.1 cm and 10.86 cm in metres).
EXAM = {"n_bg": 10.88, "r_in": 0.011, "r_out": 0.1086, "J_m": 2e-4, "tau_m": 0.3}

#: The exam rounds the spur-gear ratio to two decimals before using it (10.86/1.1 -> 9.87).
EXAM_ROUNDED_SPUR_RATIO = 9.87


def _sqrt(x: Any) -> Any:
    if is_symbolic(x):
        return sympy.sqrt(x)
    return np.sqrt(x) if isinstance(x, np.ndarray) else float(x) ** 0.5


def spur_gear_ratio(r_in: Any, r_out: Any) -> Any:
    """Reduction ratio of a spur-gear pair: the driven wheel's radius over the driving one's.

    >>> round(spur_gear_ratio(0.011, 0.1086), 4)
    9.8727
    """
    return positive_scalar("r_out", r_out) / positive_scalar("r_in", r_in)


def reduction_ratio(n_bg: Any, r_in: Any, r_out: Any) -> Any:
    """Reduction ratio of a bevel stage ``n_bg`` in series with a spur pair ``r_out / r_in``.

    Ratios of stages in series multiply: ``n_r = n_bg * r_out / r_in``.

    >>> round(reduction_ratio(10.88, 0.011, 0.1086), 4)
    107.4153
    >>> n_bg, r_in, r_out = sympy.symbols("n_bg r_in r_out", positive=True)
    >>> reduction_ratio(n_bg, r_in, r_out)
    n_bg*r_out/r_in
    """
    return positive_scalar("n_bg", n_bg) * spur_gear_ratio(r_in, r_out)


def optimal_reduction_ratio(J_m: Any, J_l: Any) -> Any:
    """The ratio minimising motor torque for a given link acceleration: ``sqrt(J_l / J_m)``.

    >>> optimal_reduction_ratio(2e-4, 2.3061)
    107.38...
    """
    return _sqrt(positive_scalar("J_l", J_l) / positive_scalar("J_m", J_m))


def optimal_load_inertia(J_m: Any, n_r: Any) -> Any:
    """The load inertia for which ``n_r`` is optimal: ``J_l = J_m n_r^2`` (kg m^2).

    >>> round(optimal_load_inertia(2e-4, 107.38), 4)
    2.3061
    """
    return positive_scalar("J_m", J_m) * positive_scalar("n_r", n_r) ** 2


def motor_torque(ddtheta_l: Any, J_m: Any, J_l: Any, n_r: Any) -> Any:
    """Motor torque (N m) for link acceleration ``ddtheta_l`` (rad/s^2) at ratio ``n_r``.

    ``tau_m = J_m ddtheta_m + J_l ddtheta_l / n_r`` with ``ddtheta_m = n_r ddtheta_l``.

    >>> J_m, J_l, n, a = sympy.symbols("J_m J_l n_r a", positive=True)
    >>> sympy.factor(motor_torque(a, J_m, J_l, n))
    a*(J_l + J_m*n_r**2)/n_r
    >>> round(motor_torque(6.9845, 2e-4, 2.3061, 107.38), 4)
    0.3
    >>> motor_torque(1.0, 2e-4, 2.3061, np.array([50.0, 107.38, 200.0])).round(4)
    array([0.0561, 0.043 , 0.0515])
    """
    a = finite_scalar("ddtheta_l", ddtheta_l)
    n = positive_scalar("n_r", n_r)
    return (positive_scalar("J_m", J_m) * n + positive_scalar("J_l", J_l) / n) * a


def link_acceleration(tau_m: Any, J_m: Any, J_l: Any, n_r: Any) -> Any:
    """Link acceleration (rad/s^2) that motor torque ``tau_m`` produces at ratio ``n_r``.

    >>> round(link_acceleration(0.15, 2e-4, 2.3061, 107.38), 4)
    3.4923
    """
    n = positive_scalar("n_r", n_r)
    inertia = positive_scalar("J_m", J_m) * n + positive_scalar("J_l", J_l) / n
    return finite_scalar("tau_m", tau_m) / inertia


def max_link_acceleration(tau_m: Any, J_m: Any, n_r: Any) -> Any:
    """Largest link acceleration at the optimal ratio: ``tau_m / (2 J_m n_r)`` (rad/s^2).

    At ``n_r = sqrt(J_l/J_m)`` the torque splits evenly between rotor and link,
    ``tau_m = 2 J_m n_r ddtheta_l``. The exam's published 6.9845 rad/s^2 evaluates this formula
    with its rounded ratio 107.38 (and writes it as 0.15 / (0.0002 * 107.38)).

    >>> round(max_link_acceleration(0.3, 2e-4, 107.38), 4)
    6.9845
    >>> round(max_link_acceleration(0.3, 2e-4, reduction_ratio(10.88, 0.011, 0.1086)), 4)
    6.9822
    """
    tau = finite_scalar("tau_m", tau_m)
    return tau / (2 * positive_scalar("J_m", J_m) * positive_scalar("n_r", n_r))
