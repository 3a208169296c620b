"""Checks of Exercise 2 by meaning: a DH row is right when it produces the same link transform
as the reference row for several random joint values and link dimensions (the real Puma 560
ones and random positive A..E), so ``-pi/2`` and ``3*pi/2``, ``q2`` and ``q2 + 0`` are equal.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from solutions import dh

from ..variants.generator import PUMA_DH_STRINGS
from .common import PartResult, Unreadable, angle_diff, as_vector
from .expressions import BadExpression, evaluate, names_in

ROW_POINTS = 0.75
Q_POINTS = 0.25
SAMPLES = 6
TOL = 1e-6
Q_TOL = 2e-3  # rad: a joint value typed to three decimals is right
DIMENSIONS = ("A", "B", "C", "D", "E")


def plan(variant: dict[str, Any], rng: np.random.Generator) -> tuple[dict, dict]:
    """Exports the table as strings and q as floats; private: the sample dimensions/angles."""
    samples = [dict(dh.PUMA560_DIMENSIONS)] + [
        {k: float(rng.uniform(0.05, 1.0)) for k in DIMENSIONS} for _ in range(SAMPLES - 1)
    ]
    angles = [float(v) for v in rng.uniform(-math.pi, math.pi, SAMPLES)]
    exports = {
        "dh": "[[str(v) for v in row] for row in dh]",
        "q": "[float(v) for v in q]",
    }
    return exports, {"samples": samples, "angles": angles}


def _row_transform(row: list[str], values: dict[str, float]) -> np.ndarray:
    alpha, a, d, theta = (evaluate(str(v), values) for v in row)
    return np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)


def _values(joint: int, q: float, dims: dict[str, float]) -> dict[str, float]:
    return {"pi": math.pi, f"q{joint}": q, **dims}


def check_row(joint: int, row: Any, private: dict) -> str | None:
    """None when ``row`` (4 strings) gives the reference link's frames, else the reason.

    The row must give the reference transform ``A_i`` at the joint angle its own theta entry
    produces, and that theta must be ``q_i`` plus a constant: an offset (``q2 - pi/2``) only
    moves the zero of the joint variable, so it describes the same frames (the joint value
    check then reads q through the student's theta).
    """
    if not isinstance(row, list) or len(row) != 4:
        return "a row must have 4 entries [alpha, a, d, theta]"
    ref = PUMA_DH_STRINGS[joint - 1]
    offsets = []
    for dims, q in zip(private["samples"], private["angles"], strict=True):
        values = _values(joint, q, dims)
        try:
            alpha, a, d, theta = (evaluate(str(v), values) for v in row)
        except BadExpression as exc:
            return str(exc)
        got = np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)
        # reference at the same link angle: theta_ref(q') = q' (+ its constant offset 0)
        ref_values = _values(joint, theta - evaluate(ref[3], _values(joint, 0.0, dims)), dims)
        if not np.allclose(got, _row_transform(ref, ref_values), atol=TOL):
            return "it gives a different link transform"
        offsets.append(theta - q)
    if any(angle_diff(o, offsets[0]) > TOL for o in offsets):
        return f"theta must be q{joint} plus a constant"
    return None


def _theta_at(joint: int, row: Any, q: float) -> float | None:
    """The student's theta entry evaluated at their q (None when unusable)."""
    try:
        text = str(row[3])
        if f"q{joint}" not in names_in(text):
            return None
        return evaluate(text, _values(joint, q, dict(dh.PUMA560_DIMENSIONS)))
    except (BadExpression, IndexError, TypeError):
        return None


def grade(variant: dict, exported: dict, errors: dict, private: dict) -> list[PartResult]:
    """The table (0.75 per row) and q (0.25 per joint, read through the student's theta)."""
    q_shown = variant["params"]["q_shown"]
    rows = exported.get("dh")
    results = []
    if not isinstance(rows, list) or len(rows) != 6:
        why = errors.get("dh") or "dh should be a list of 6 rows"
        results.append(PartResult("test_dh", 0.0, 6 * ROW_POINTS, f"dh: no usable answer ({why})."))
        rows = [None] * 6
    else:
        notes, score = [], 0.0
        for i, row in enumerate(rows, start=1):
            reason = check_row(i, row, private)
            if reason is None:
                score += ROW_POINTS
            else:
                notes.append(f"row {i} is wrong: {reason}")
        message = "DH table: all 6 rows right." if not notes else "DH table: " + "; ".join(notes)
        results.append(PartResult("test_dh", score, 6 * ROW_POINTS, message + ("" if not notes
                                                                               else ".")))
    try:
        if "q" not in exported:
            raise Unreadable(errors.get("q", "q was not exported"))
        q = as_vector("q", exported["q"], 6)
    except Unreadable as exc:
        results.append(PartResult("test_q", 0.0, 6 * Q_POINTS, f"q: no usable answer ({exc})."))
        return results
    wrong = []
    for i in range(6):
        # Through the student's own theta: an offset in their table shifts their q.
        got = _theta_at(i + 1, rows[i], q[i])
        if angle_diff(q[i] if got is None else got, q_shown[i]) > Q_TOL:
            wrong.append(f"q{i + 1} = {q[i]:.4g}")
    score = Q_POINTS * (6 - len(wrong))
    message = "q: all 6 joint values right." if not wrong else (
        "q: wrong " + ", ".join(wrong) + " (angles are compared modulo 2*pi).")
    results.append(PartResult("test_q", score, 6 * Q_POINTS, message))
    return results
