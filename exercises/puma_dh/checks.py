"""The graded checks of the Puma DH exercise: one per part, points on the check.

A DH row is right when it gives the reference link transform for the plan's random joint
values and link dimensions (a constant offset in theta allowed); the joint values are read
through the student's own theta entries and compared with the key's, those of the student's
own drawing. The verdict is compared with the key's judgement.
Practice notebooks carry this module for their self-check: it needs the DH transform and the
expression reader, never the judge of a drawing.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from autograder.checks.expressions import BadExpression, evaluate, names_in
from autograder.protocol import Answers, Unreadable, Verdict, check, unusable
from autograder.settings import TRANSFORM_TOL, TYPED_TOL
from solutions import dh
from solutions.transforms import angle_distance


def _values(joint: int, q: float, dims: dict[str, float]) -> dict[str, float]:
    return {"pi": math.pi, f"q{joint}": q, **dims}


def allowed(joint: int) -> str:
    """What may appear in row ``joint``'s entries, as the error of an unreadable entry says.

    >>> allowed(3)
    'only numbers, pi, A..E, q3 and + - * / ** may appear'
    """
    return f"only numbers, pi, A..E, q{joint} and + - * / ** may appear"


def _row_transform(joint: int, row: list[str], values: dict[str, float]) -> np.ndarray:
    alpha, a, d, theta = (evaluate(str(v), values, allowed(joint)) for v in row)
    return np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)


def check_row(joint: int, row: Any, reference: list[str], private: dict) -> str | None:
    """None when ``row`` (4 strings) gives the reference link's frames, else the reason.

    The row must give the reference transform ``A_i`` at the joint angle its own theta entry
    produces, and that theta must be ``q_i`` plus a constant: an offset (``q2 - pi/2``) only
    moves the zero of the joint variable, so it describes the same frames (the joint value
    check then reads q through the student's theta).

    >>> private = {"samples": [dict(dh.PUMA560_DIMENSIONS)], "angles": [0.3]}
    >>> check_row(2, ["0", "A", "D", "q2 + pi"], ["0", "A", "D", "q2"], private) is None
    True
    >>> check_row(2, ["0", "A", "-D", "q2"], ["0", "A", "D", "q2"], private)
    'it gives a different link transform'
    """
    if not isinstance(row, list) or len(row) != 4:
        return "a row must have 4 entries [alpha, a, d, theta]"
    offsets = []
    for dims, q in zip(private["samples"], private["angles"], strict=True):
        values = _values(joint, q, dims)
        try:
            alpha, a, d, theta = (evaluate(str(v), values, allowed(joint)) for v in row)
        except BadExpression as exc:
            return str(exc)
        got = np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)
        # reference at the same link angle: theta_ref(q') = q' + its constant offset
        offset = evaluate(reference[3], _values(joint, 0.0, dims), allowed(joint))
        want = _row_transform(joint, reference, _values(joint, theta - offset, dims))
        if not np.allclose(got, want, rtol=0, atol=TRANSFORM_TOL):
            return "it gives a different link transform"
        offsets.append(theta - q)
    if any(angle_distance(o, offsets[0]) > TRANSFORM_TOL for o in offsets):
        return f"theta must be q{joint} plus a constant"
    return None


def _theta_at(joint: int, row: Any, q: float) -> float | None:
    """The student's theta entry evaluated at their q (None when unusable)."""
    try:
        text = str(row[3])
        if f"q{joint}" not in names_in(text):
            return None
        return evaluate(text, _values(joint, q, dict(dh.PUMA560_DIMENSIONS)), allowed(joint))
    except (BadExpression, IndexError, TypeError):
        return None


def _rows(answers: Answers) -> list | None:
    rows = answers.exported.get("dh")
    return rows if isinstance(rows, list) and len(rows) == 6 else None


@check("test_verdict", points=1.5, title="verdict on the drawing (and which rule breaks where)")
def verdict(answers: Answers) -> Verdict:
    """All or nothing: ``dh_ok`` right, and for a broken drawing the exact (frame, rule)."""
    try:
        got = answers.boolean("dh_ok")
    except Unreadable as exc:
        return unusable("dh_ok", exc)
    right, error = answers.key["dh_ok"], answers.key["dh_error"]
    if got != right:
        truth = ("follows the DH convention" if right else
                 f"breaks {error[1]} at frame {error[0]}")
        return Verdict(0.0, f"dh_ok = {got}: wrong, the drawing {truth}.")
    if right:
        return Verdict(1.0, "dh_ok = True: right, the drawing follows the DH convention.")
    named = answers.exported.get("dh_error")
    if named == error:
        return Verdict(1.0, f"dh_ok = False, dh_error = ({error[0]}, {error[1]!r}): right.")
    why = answers.errors.get("dh_error", f"you named {named}")
    return Verdict(0.0, f"dh_ok = False is right, but the error is {error[1]!r} at frame "
                        f"{error[0]} ({why}).")


@check("test_dh", points=3.0, title="DH table (an equal share per row)")
def table(answers: Answers) -> Verdict:
    rows = _rows(answers)
    if rows is None:
        why = answers.errors.get("dh") or "dh should be a list of 6 rows"
        return unusable("dh", why)
    notes = []
    for i, (row, reference) in enumerate(zip(rows, answers.key["dh"], strict=True), start=1):
        reason = check_row(i, row, reference, answers.private)
        if reason is not None:
            notes.append(f"row {i} is wrong: {reason}")
    message = "DH table: all 6 rows right." if not notes else "DH table: " + "; ".join(notes) + "."
    return Verdict((6 - len(notes)) / 6, message)


@check("test_q", points=1.5, title="joint values of the shown configuration (an equal share each)")
def joint_values(answers: Answers) -> Verdict:
    try:
        q = answers.vector("q", 6)
    except Unreadable as exc:
        return unusable("q", exc)
    rows = _rows(answers) or [None] * 6
    wrong = []
    # The joint values of the student's own drawing (its DH angles), not the exam's.
    for i, shown in enumerate(answers.key["q"]):
        # Through the student's own theta: an offset in their table shifts their q.
        got = _theta_at(i + 1, rows[i], q[i])
        if angle_distance(q[i] if got is None else got, shown) > TYPED_TOL:
            wrong.append(f"q{i + 1} = {q[i]:.4g}")
    if not wrong:
        return Verdict(1.0, "q: all 6 joint values right.")
    return Verdict((6 - len(wrong)) / 6, "q: wrong " + ", ".join(wrong)
                   + " (angles are compared modulo 2*pi).")
