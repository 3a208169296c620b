"""Sample student answers (numpy only, as a student's kernel can import nothing of ours):
correct ones and one wrong answer per assignment, for the tests and the benchmark."""

from __future__ import annotations

import copy

from autograder import notebooks

ANSWERS: dict[str, dict[str, str]] = {
    "transmission": {
        "answer_n_r": "n_r = n_bg * r_out / r_in",
        "answer_J_2": "J_2 = J_m * n_r**2",
        "answer_ddtheta_2_max": "ddtheta_2_max = tau_m / (2 * J_m * n_r)",
    },
    "puma_dh": {
        "answer_dh": (
            "dh = [['-pi/2', '0', '0', 'q1'], ['0', 'A', 'D', 'q2'],"
            " ['3*pi/2', 'E', '0', 'q3 + 0'], ['-pi/2', '0', 'B', 'q4'],"
            " ['pi/2', '0', '0', 'q5'], ['0', '0', 'C', 'q6']]"
        ),
        "answer_q": "q = list(q_shown)",
    },
    "workspace_3r": {
        "answer_radii": (
            "s = sorted(l)\nR_out = float(sum(l))\nR_in = max(0.0, s[2] - s[0] - s[1])\n"
            "hole = s[2] > s[0] + s[1]"
        ),
        "answer_reachable": (
            "def reachable(x, y):\n    s = sorted(l)\n    r = (x * x + y * y) ** 0.5\n"
            "    return max(0.0, s[2] - s[0] - s[1]) <= r <= sum(l)"
        ),
        "answer_plot": (
            "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\n"
            "fig, ax = plt.subplots(figsize=(3, 3))\nt = np.linspace(0, 2 * np.pi, 100)\n"
            "ax.plot(R_out * np.cos(t), R_out * np.sin(t))\n"
            "ax.plot(R_in * np.cos(t), R_in * np.sin(t))"
        ),
    },
    "cartesian_ik": {
        "answer_ik": """
import math
def ik(p, R, d_tcp):
    p = np.asarray(p, float); R = np.asarray(R, float)
    w = p - d_tcp * R[:, 2]
    base = [w[2], w[1], w[0]]
    s5 = math.hypot(R[1, 2], R[2, 2])
    if s5 < 1e-9:
        if R[0, 2] > 0:
            return [base + [0.0, 0.0, math.atan2(-R[1, 0], R[2, 0])]]
        return [base + [0.0, math.pi, -math.atan2(R[1, 0], -R[2, 0])]]
    out = []
    for s in (s5, -s5):
        out.append(base + [math.atan2(-R[1, 2] / s, R[2, 2] / s), math.atan2(s, R[0, 2]),
                           math.atan2(R[0, 1] / s, -R[0, 0] / s)])
    return out
""".strip(),
        "answer_solutions": "solutions = ik(p_d, R_d, d_tcp)",
    },
}

#: One wrong answer per assignment: (answer cell, source, the part that loses points).
WRONG: dict[str, tuple[str, str, str]] = {
    "transmission": ("answer_J_2", "J_2 = J_m * n_r", "test_J_2"),
    # Row 3 with a and d swapped: that row's 0.75 points of the table.
    "puma_dh": ("answer_dh", ANSWERS["puma_dh"]["answer_dh"].replace("'E', '0'", "'0', 'E'"),
                "test_dh"),
    "workspace_3r": ("answer_radii", ANSWERS["workspace_3r"]["answer_radii"].replace(
        "R_in = max(0.0, s[2] - s[0] - s[1])", "R_in = 0.37 * R_out + 0.011"),
        "test_R_in"),
    # Forgot to move from the TCP back to the wrist centre (p_W = p - d_tcp * a).
    "cartesian_ik": ("answer_solutions",
                     "solutions = [[p_d[2], p_d[1], p_d[0]] + list(s[3:])"
                     " for s in ik(p_d, R_d, d_tcp)]", "test_solutions"),
}


def fill(template, answers: dict[str, str]):
    """A copy of ``template`` with the given answer sources, as a student would submit it."""
    nb = copy.deepcopy(template)
    for cell in nb.cells:
        gid = notebooks.grade_id(cell)
        if gid in answers:
            cell.source = answers[gid]
    return nb


#: Points the WRONG answer loses (the whole part, except one DH row of the table's six).
WRONG_LOSS = {"transmission": 2.0, "puma_dh": 0.75, "workspace_3r": 2.0, "cartesian_ik": 4.0}
