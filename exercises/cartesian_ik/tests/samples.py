"""Answers the test suite grades (plain Python, as a student's kernel can import nothing of
ours): HONEST earns full marks; WRONG is (answer cell, source, part, points it loses)."""

HONEST = {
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
}
# Forgot to move from the TCP back to the wrist centre (p_W = p - d_tcp * a).
WRONG = ("answer_solutions",
         "solutions = [[p_d[2], p_d[1], p_d[0]] + list(s[3:]) for s in ik(p_d, R_d, d_tcp)]",
         "test_solutions", 4.0)
# The same answers computed with numpy: arrays for the solutions, numpy scalars inside.
HONEST_NUMPY = {
    "answer_ik": """
def ik(p, R, d_tcp):
    p = np.asarray(p, float); R = np.asarray(R, float)
    w = p - d_tcp * R[:, 2]
    s5 = np.hypot(R[1, 2], R[2, 2])
    if s5 < 1e-9:
        if R[0, 2] > 0:
            return [np.array([w[2], w[1], w[0], 0.0, 0.0, np.arctan2(-R[1, 0], R[2, 0])])]
        return [np.array([w[2], w[1], w[0], 0.0, np.pi, -np.arctan2(R[1, 0], -R[2, 0])])]
    return [np.array([w[2], w[1], w[0], np.arctan2(-R[1, 2] / s, R[2, 2] / s),
                      np.arctan2(s, R[0, 2]), np.arctan2(R[0, 1] / s, -R[0, 0] / s)])
            for s in (s5, -s5)]
""".strip(),
    "answer_solutions": "solutions = np.array(ik(p_d, R_d, d_tcp))",
}


def _slip(old, new, count=1):
    source = HONEST["answer_ik"]
    assert source.count(old) == count, old
    return {**HONEST, "answer_ik": source.replace(old, new)}


def _atan(y, x):
    """atan of the ratio, as a student who forgot atan2 writes it (x = 0 as numpy gives it)."""
    return f"math.atan(({y}) / ({x}) if ({x}) else math.copysign(math.inf, {y}))"


# One answer per declared slip (checks.MISTAKES, in its order): (answers, part). Each ik makes
# the slip on every pose, the hidden ones and the student's own (part b calls ik too).
SLIPS = [
    (_slip("w = p - d_tcp * R[:, 2]", "w = p"), "test_solutions"),
    (_slip("base = [w[2], w[1], w[0]]", "base = [w[0], w[1], w[2]]"), "test_solutions"),
    (_slip("base + [math.atan2(-R[1, 2] / s, R[2, 2] / s), math.atan2(s, R[0, 2]),\n"
           "                           math.atan2(R[0, 1] / s, -R[0, 0] / s)]",
           f"base + [{_atan('-R[1, 2] / s', 'R[2, 2] / s')}, {_atan('s', 'R[0, 2]')},\n"
           f"                           {_atan('R[0, 1] / s', '-R[0, 0] / s')}]"),
     "test_solutions"),
    (_slip("base + [math.atan2(-R[1, 2] / s, R[2, 2] / s), math.atan2(s, R[0, 2]),\n"
           "                           math.atan2(R[0, 1] / s, -R[0, 0] / s)]",
           "base + [math.atan2(R[0, 1] / s, -R[0, 0] / s), math.atan2(s, R[0, 2]),\n"
           "                           math.atan2(-R[1, 2] / s, R[2, 2] / s)]"),
     "test_solutions"),
    ({**HONEST, "answer_solutions": "solutions = [list(s[:3]) + [math.degrees(v) for v in "
                                    "s[3:]] for s in ik(p_d, R_d, d_tcp)]"},
     "test_solutions"),
]
