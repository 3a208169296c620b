"""Answers the test suite grades (plain Python, as a student's kernel can import nothing of
ours): HONEST earns full marks; WRONG is (answer cell, source, part, points it loses)."""

HONEST = {
    "answer_n_r": "n_r = n_bg * r_out / r_in",
    "answer_J_2": "J_2 = J_m * n_r**2",
    "answer_ddtheta_2_max": "ddtheta_2_max = tau_m / (2 * J_m * n_r)",
}
WRONG = ("answer_J_2", "J_2 = J_m * n_r", "test_J_2", 2.0)
# The same answers with numpy scalars (np.float64), which a student's numpy code produces.
HONEST_NUMPY = {
    "answer_n_r": "n_r = np.float64(n_bg) * r_out / r_in",
    "answer_J_2": "J_2 = np.multiply(J_m, np.square(n_r))",
    "answer_ddtheta_2_max": "ddtheta_2_max = np.divide(tau_m, 2 * J_m * n_r)",
}
# A wrong n_r carried on correctly: a) is lost, b) and c) earn follow-through credit.
CARRIED = ("answer_n_r", "n_r = 1.1 * n_bg * r_out / r_in", "test_n_r", 2.0)
# One answer per declared slip (checks.MISTAKES, in its order): (answer cell, source, part).
SLIPS = [
    ("answer_n_r", "n_r = n_bg + r_out / r_in", "test_n_r"),
    ("answer_n_r", "n_r = n_bg * r_in / r_out", "test_n_r"),
    ("answer_J_2", "J_2 = J_m * n_r", "test_J_2"),
    ("answer_J_2", "J_2 = J_m / n_r**2", "test_J_2"),
    ("answer_ddtheta_2_max", "ddtheta_2_max = tau_m / (J_m * n_r)", "test_ddtheta_2_max"),
    ("answer_ddtheta_2_max", "ddtheta_2_max = tau_m / (J_m * n_r + J_2)", "test_ddtheta_2_max"),
    ("answer_ddtheta_2_max", "ddtheta_2_max = tau_m / (2 * J_m * n_r) * 180 / pi",
     "test_ddtheta_2_max"),
]
