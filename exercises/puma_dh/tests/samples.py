"""Answers the test suite grades (plain Python, as a student's kernel can import nothing of
ours). The verdict and the joint values depend on the student's drawing, so HONEST is a
function of the variant: what a student who read their drawing right would type.
WRONG is (answer cell, source, part, points it loses)."""

TABLE = (
    "dh = [['-pi/2', '0', '0', 'q1'], ['0', 'A', 'D', 'q2'],"
    " ['3*pi/2', 'E', '0', 'q3 + 0'], ['-pi/2', '0', 'B', 'q4'],"
    " ['pi/2', '0', '0', 'q5'], ['0', '0', 'C', 'q6']]"
)


def _error(variant):
    error = variant.answers["dh_error"]
    return None if error is None else (int(error[0]), str(error[1]))


def HONEST(variant):  # noqa: N802 - the samples' common name
    ok = variant.answers["dh_ok"]
    return {
        "answer_verdict": f"dh_ok = {ok!r}\ndh_error = {_error(variant)!r}",
        "answer_dh": TABLE,
        "answer_q": f"q = {[float(v) for v in variant.answers['q']]!r}",
    }


def HONEST_NUMPY(variant):  # noqa: N802
    """The same with numpy: a numpy bool, numbers among the table's entries, q an array."""
    ok = variant.answers["dh_ok"]
    return {
        "answer_verdict": f"dh_ok = np.bool_({ok!r})\ndh_error = {_error(variant)!r}",
        "answer_dh": (
            "dh = [[np.float64(-np.pi / 2), np.int64(0), 0.0, 'q1'], ['0', 'A', 'D', 'q2'],"
            " ['-pi/2', 'E', '0', 'q3'], ['-pi/2', '0', 'B', 'q4'],"
            " [np.pi / 2, '0', '0', 'q5'], ['0', '0', 'C', 'q6']]"
        ),
        "answer_q": f"q = np.array({[float(v) for v in variant.answers['q']]!r})",
    }


# Row 3 with a and d swapped: that row's share (one sixth) of the table's 3 points.
WRONG = ("answer_dh", TABLE.replace("'E', '0'", "'0', 'E'"), "test_dh", 0.5)
