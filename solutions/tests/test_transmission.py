"""Exercise 1 against the exam's published figures and an independent sympy derivation."""

import math

import numpy as np
import pytest
import sympy

from solutions import transmission as tr

EXAM = tr.EXAM


def _round_to(value: float, digits: int) -> float:
    return round(value, digits)


def test_published_figures_with_the_exams_rounding():
    # The exam rounds the spur ratio to 9.87 and carries 107.38 through parts b and c.
    n_sg = round(tr.spur_gear_ratio(EXAM["r_in"], EXAM["r_out"]), 2)
    assert n_sg == 9.87
    # 10.88 * 9.87 = 107.3856, which the exam writes (truncated) as 107.38 and carries on.
    n_r = math.floor(EXAM["n_bg"] * n_sg * 100) / 100
    assert n_r == 107.38
    assert _round_to(tr.optimal_load_inertia(EXAM["J_m"], n_r), 4) == 2.3061
    assert _round_to(tr.max_link_acceleration(EXAM["tau_m"], EXAM["J_m"], n_r), 4) == 6.9845


def test_unrounded_figures():
    n_r = tr.reduction_ratio(EXAM["n_bg"], EXAM["r_in"], EXAM["r_out"])
    assert _round_to(n_r, 4) == 107.4153
    assert _round_to(tr.optimal_load_inertia(EXAM["J_m"], n_r), 4) == 2.3076
    # The transcription quotes 6.9823; the exact value is 6.982247..., i.e. 6.9822 at four
    # decimals: accept the quoted figure at its own precision (half a unit of the 4th decimal
    # plus the transcription's rounding slip), and pin the exact value independently.
    ddtheta = tr.max_link_acceleration(EXAM["tau_m"], EXAM["J_m"], n_r)
    assert ddtheta == pytest.approx(6.9823, abs=1e-4)
    assert ddtheta == pytest.approx(0.3 / (2 * 2e-4 * 10.88 * 10.86 / 1.1), rel=1e-12)


def test_optimal_ratio_minimises_motor_torque_symbolically():
    J_m, J_l, n, a = sympy.symbols("J_m J_l n_r a", positive=True)
    torque = tr.motor_torque(a, J_m, J_l, n)
    stationary = sympy.solve(sympy.diff(torque, n), n)
    assert stationary == [tr.optimal_reduction_ratio(J_m, J_l)]
    assert sympy.diff(torque, n, 2).subs(n, stationary[0]).is_positive
    # At the optimum the torque splits evenly: tau = 2 J_m n_r a, hence the part-c formula.
    at_optimum = torque.subs(J_l, tr.optimal_load_inertia(J_m, n))
    assert sympy.simplify(at_optimum - 2 * J_m * n * a) == 0
    tau = sympy.Symbol("tau_m", positive=True)
    solved = sympy.solve(sympy.Eq(at_optimum, tau), a)[0]
    assert sympy.simplify(solved - tr.max_link_acceleration(tau, J_m, n)) == 0


@pytest.mark.parametrize("n_r", [20.0, 60.0, 107.38, 200.0, 500.0])
def test_numeric_torque_is_smallest_at_the_optimal_ratio(n_r):
    J_m, J_l, a = EXAM["J_m"], 2.3061, 1.0
    best = tr.motor_torque(a, J_m, J_l, tr.optimal_reduction_ratio(J_m, J_l))
    assert tr.motor_torque(a, J_m, J_l, n_r) >= best - 1e-15
    accel = tr.link_acceleration(0.3, J_m, J_l, n_r)
    assert tr.motor_torque(accel, J_m, J_l, n_r) == pytest.approx(0.3)


def test_arrays_evaluate_element_wise():
    n = np.linspace(20.0, 400.0, 9)
    torques = tr.motor_torque(1.0, 2e-4, 2.3061, n)
    assert torques.shape == n.shape
    np.testing.assert_allclose(torques, [tr.motor_torque(1.0, 2e-4, 2.3061, v) for v in n])


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: tr.reduction_ratio(10.88, 0.0, 0.1086), "r_in must be positive"),
        (lambda: tr.reduction_ratio(-1.0, 0.011, 0.1086), "n_bg must be positive"),
        (lambda: tr.reduction_ratio(10.88, 0.011, math.nan), "r_out must be a finite number"),
        (lambda: tr.optimal_load_inertia(math.inf, 100.0), "J_m must be a finite number"),
        (lambda: tr.optimal_reduction_ratio(2e-4, -1.0), "J_l must be positive"),
        (lambda: tr.max_link_acceleration("lots", 2e-4, 100.0), "tau_m must be a number"),
        (lambda: tr.motor_torque(1.0, 2e-4, 1.0, 0.0), "n_r must be positive"),
        (lambda: tr.motor_torque(1.0, 2e-4, 1.0, np.array([10.0, 0.0])), "n_r must be positive"),
        (lambda: tr.link_acceleration(0.3, 2e-4, 1.0, np.array([10.0, np.nan])), "n_r must"),
    ],
)
def test_bad_input_names_the_problem(call, message):
    with pytest.raises(ValueError, match=message):
        call()
