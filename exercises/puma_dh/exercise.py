"""Exercise 2 of the exam: the Denavit-Hartenberg frames of the Puma 560 (6 points).

The exam asks first to *verify* the frames drawn in its Figure 2. Each student gets a drawing
of the Puma in their own configuration (a picture in the notebook and a 3D scene beside it):
about half the class a correct DH assignment, the others one with a single planted error
(:func:`solutions.dh_frames.plant_error`). They answer ``dh_ok`` and, when False, ``dh_error =
(frame, rule)`` with the rule one of :data:`solutions.dh_frames.DH_RULES`; then the table and the
joint values of the correct assignment (for a broken drawing: with its error repaired). The
variant carries the drawn frames (``frames_shown``), so anyone can re-check a verdict with
:func:`solutions.dh_frames.judge_drawing`; the key is that judgement, not the draw's own record.

The DH table is checked by meaning: a row is right when it produces the same link transform as
the reference row for several random joint values and link dimensions (the real Puma 560 ones
and random positive A..E), so ``-pi/2`` and ``3*pi/2``, ``q2`` and ``q2 + 0`` are equal. The
joint values are read through the student's own theta entries.

>>> key(EXAM)["dh"][1], key(EXAM)["dh_ok"]
(['0', 'A', 'D', 'q2'], True)
"""

from __future__ import annotations

import base64
import math
from typing import Any

import numpy as np
import sympy as sp

from autograder.checks.expressions import BadExpression, evaluate, names_in
from autograder.protocol import (
    Answers,
    BadVariant,
    Param,
    Plan,
    Unreadable,
    Verdict,
    boolean_export,
    check,
    numbers_export,
    table_export,
)
from autograder.settings import TRANSFORM_TOL, TYPED_TOL
from solutions import dh, dh_frames
from solutions.transforms import angle_distance, angle_text

from . import drawing, feedback

TITLE = "DH frames of the Puma 560"
ORDER = 2
VERSION = 2  # 2: the drawing may carry a planted error, and the configuration is not printed
PARAMS = {
    "q_shown": Param("rad, the configuration shown in the picture", shown=False),
    "frames_shown": Param("the frames 0..6 as drawn (4x4, base to flange)", shown=False),
}
EXAM = {"q_shown": [float(x) for x in dh.PUMA560_SHOWN_Q],
        "frames_shown": [np.round(T, 9).tolist() for T in drawing.frames_at(dh.PUMA560_SHOWN_Q)]}
#: Share of the class whose drawing carries a planted error.
PLANTED_SHARE = 0.5
#: Random link dimensions and joint angles a row is compared on (besides the real Puma's).
SAMPLES = 6
DIMENSIONS = ("A", "B", "C", "D", "E")
#: The markdown cell of the notebook that shows the student's configuration.
SCENE_CELL = "scene"


def _quarter(rng: np.random.Generator, choices: list[int]) -> float:
    return float(int(rng.choice(choices)) * math.pi / 4)


def draw(rng: np.random.Generator) -> dict[str, Any]:
    """A configuration in quarter turns, away from the wrist and shoulder singularities, and
    its drawing: correct, or (for ``PLANTED_SHARE`` of the class) with one error planted at a
    frame and rule drawn from those that can be broken alone there.

    >>> p = draw(np.random.default_rng(2))
    >>> [round(v / (math.pi / 4)) for v in p["q_shown"]], len(p["frames_shown"])
    ([3, -1, -3, -1, -1, 3], 7)
    >>> draw(np.random.default_rng(0))
    Traceback (most recent call last):
    ...
    autograder.protocol.BadVariant: arm folded below the base: an implausible picture
    """
    q = [
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
        _quarter(rng, [-2, -1, 0, 1, 2]),
        _quarter(rng, [-3, -2, -1, 0, 1]),
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
        _quarter(rng, [-3, -2, -1, 1, 2, 3]),  # never 0 or pi: wrist singular, q4/q6 unreadable
        _quarter(rng, [-3, -2, -1, 0, 1, 2, 3, 4]),
    ]
    if abs(math.sin(q[4])) < 0.5:
        raise BadVariant("wrist singular or nearly so (|sin q5| < 0.5)")
    wrist = drawing.frames_at(q)[5][:3, 3]
    if math.hypot(wrist[0], wrist[1]) < 0.1:
        raise BadVariant("shoulder singularity: wrist centre near the base axis")
    if wrist[2] < -0.3:
        raise BadVariant("arm folded below the base: an implausible picture")
    frames = drawing.frames_at(q)
    if rng.random() < PLANTED_SHARE:
        frames = _planted(frames, rng)
    return {"q_shown": q, "frames_shown": [np.round(T, 9).tolist() for T in frames]}


def _planted(frames: list[np.ndarray], rng: np.random.Generator) -> list[np.ndarray]:
    """The drawing with one error at a (rule, frame) drawn among those that can be planted."""
    candidates = [(rule, link) for rule in dh_frames.DH_RULES for link in range(len(frames))]
    for i in rng.permutation(len(candidates)):
        rule, link = candidates[int(i)]
        try:
            return dh_frames.plant_error(frames, rule, link)
        except ValueError:  # that rule cannot be broken alone at that frame
            continue
    raise BadVariant("no error can be planted in this drawing")


def key(p: dict[str, Any]) -> dict[str, Any]:
    """The verdict on the drawing (judged again here), the exam's table as the strings a
    student writes, and the joint values shown."""
    table = dh.puma560_exam_table(*sp.symbols(" ".join(DIMENSIONS), positive=True))
    rows = [[str(r.alpha), str(r.a), str(r.d), str(sp.Symbol(f"q{i}") + r.theta)]
            for i, r in enumerate(table, start=1)]
    verdict = dh_frames.judge_drawing(p["frames_shown"], drawing.joint_axes(p["q_shown"]))
    error = None if verdict.answer is None else [int(verdict.answer[0]), verdict.answer[1]]
    return {"dh_ok": verdict.ok, "dh_error": error, "dh": rows,
            "q": [float(x) for x in p["q_shown"]]}


def plan(variant: dict[str, Any], rng: np.random.Generator) -> Plan:
    """Exports the table as strings and q as floats; private: the sample dimensions/angles."""
    samples = [dict(dh.PUMA560_DIMENSIONS)] + [
        {k: float(rng.uniform(0.05, 1.0)) for k in DIMENSIONS} for _ in range(SAMPLES - 1)
    ]
    angles = [float(v) for v in rng.uniform(-math.pi, math.pi, SAMPLES)]
    exports = {"dh_ok": boolean_export("dh_ok"), "dh_error": _ERROR_EXPORT,
               "dh": table_export("dh"), "q": numbers_export("q")}
    return Plan(exports, {"samples": samples, "angles": angles})


#: ``dh_error`` as ``None`` or ``[frame, rule]``: an int (not a bool) and one of the rule names.
_ERROR_EXPORT = (
    "def __error(e):\n"
    "    import numbers\n"
    "    if e is None:\n"
    "        return None\n"
    "    if len(e) != 2 or isinstance(e[0], bool) or not isinstance(e[0], numbers.Integral) \\\n"
    "            or not isinstance(e[1], str):\n"
    "        raise TypeError('dh_error should be None or (frame, rule): an int and a string')\n"
    "    return [int(e[0]), str(e[1])]\n"
    "__error(dh_error)"
)


def _values(joint: int, q: float, dims: dict[str, float]) -> dict[str, float]:
    return {"pi": math.pi, f"q{joint}": q, **dims}


def _row_transform(row: list[str], values: dict[str, float]) -> np.ndarray:
    alpha, a, d, theta = (evaluate(str(v), values) for v in row)
    return np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)


def check_row(joint: int, row: Any, reference: list[str], private: dict) -> str | None:
    """None when ``row`` (4 strings) gives the reference link's frames, else the reason.

    The row must give the reference transform ``A_i`` at the joint angle its own theta entry
    produces, and that theta must be ``q_i`` plus a constant: an offset (``q2 - pi/2``) only
    moves the zero of the joint variable, so it describes the same frames (the joint value
    check then reads q through the student's theta).

    >>> check_row(2, ["0", "A", "D", "q2 + pi"], ["0", "A", "D", "q2"],
    ...           plan({}, np.random.default_rng(0)).private) is None
    True
    """
    if not isinstance(row, list) or len(row) != 4:
        return "a row must have 4 entries [alpha, a, d, theta]"
    offsets = []
    for dims, q in zip(private["samples"], private["angles"], strict=True):
        values = _values(joint, q, dims)
        try:
            alpha, a, d, theta = (evaluate(str(v), values) for v in row)
        except BadExpression as exc:
            return str(exc)
        got = np.asarray(dh.dh_transform(alpha, a, d, theta), dtype=float)
        # reference at the same link angle: theta_ref(q') = q' + its constant offset
        offset = evaluate(reference[3], _values(joint, 0.0, dims))
        want = _row_transform(reference, _values(joint, theta - offset, dims))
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
        return evaluate(text, _values(joint, q, dict(dh.PUMA560_DIMENSIONS)))
    except (BadExpression, IndexError, TypeError):
        return None


def _rows(answers: Answers) -> list | None:
    rows = answers.exported.get("dh")
    return rows if isinstance(rows, list) and len(rows) == 6 else None


@check("test_verdict", points=1.5, title="verdict on the drawing (and which rule breaks where)")
def verdict(answers: Answers) -> Verdict:
    """All or nothing: ``dh_ok`` right, and for a broken drawing the exact (frame, rule)."""
    got = answers.exported.get("dh_ok")
    if not isinstance(got, bool):
        why = answers.errors.get("dh_ok", "dh_ok should be True or False")
        return Verdict(0.0, f"dh_ok: no usable answer ({why}).")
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
        return Verdict(0.0, f"dh: no usable answer ({why}).")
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
        return Verdict(0.0, f"q: no usable answer ({exc}).")
    rows = _rows(answers) or [None] * 6
    wrong = []
    for i, shown in enumerate(answers.params["q_shown"]):
        # Through the student's own theta: an offset in their table shifts their q.
        got = _theta_at(i + 1, rows[i], q[i])
        if angle_distance(q[i] if got is None else got, shown) > TYPED_TOL:
            wrong.append(f"q{i + 1} = {q[i]:.4g}")
    if not wrong:
        return Verdict(1.0, "q: all 6 joint values right.")
    return Verdict((6 - len(wrong)) / 6, "q: wrong " + ", ".join(wrong)
                   + " (angles are compared modulo 2*pi).")


# ---------------------------------------------------------------- release and exam sheet
def personalize(nb: Any, variant: dict[str, Any]) -> None:
    """Attach the picture of the student's drawing to the notebook's scene cell."""
    for cell in nb.cells:
        meta = cell.get("metadata", {}).get("nbgrader", {})
        if cell.cell_type == "markdown" and meta.get("grade_id") == SCENE_CELL:
            png = _picture(variant)
            cell["attachments"] = {drawing.PICTURE: {"image/png": base64.b64encode(png).decode()}}
            return
    raise KeyError(f"the notebook has no markdown cell {SCENE_CELL!r} for the picture")


def _picture(variant: dict[str, Any], dpi: int = 90) -> bytes:
    p = variant["params"]
    return drawing.render_configuration(p["q_shown"], p["frames_shown"], dpi=dpi)


def release_files(variant: dict[str, Any]) -> dict[str, str]:
    """The interactive 3D scene of the student's drawing, beside their notebook."""
    p = variant["params"]
    return {drawing.SCENE_FILE: drawing.configuration_html(p["q_shown"], p["frames_shown"])}


def exam_images(variant: dict[str, Any]) -> dict[str, bytes]:
    return {"puma_configuration.png": _picture(variant, dpi=110)}


def feedback_drawings(variant: dict[str, Any], exported: dict[str, Any]) -> list[tuple[str, str]]:
    """The frames of the student's own table at their q over the reference (see feedback.py)."""
    return feedback.drawings(variant, exported)


def exam_sheet(variant: dict[str, Any]) -> str:
    rules = ", ".join(f"`{r}`" for r in dh_frames.DH_RULES)
    return f"""\
The picture shows the Puma 560 with link frames drawn on it, in two views; A..E are the
(positive) link distances. Verify whether the frame assignment satisfies the classical DH
convention; if not, name the first frame that breaks a rule and the rule ({rules}).
Then give the DH table of the correct assignment (the drawing repaired, if needed) using
A..E (with signs), and the joint values of the configuration shown.

![Puma 560 drawing](puma_configuration.png)
"""


def exam_key(variant: dict[str, Any]) -> str:
    answers = variant["answers"]
    rows = "\n".join(
        f"| {i} | {r[0]} | {r[1]} | {r[2]} | {r[3]} = {angle_text(q, minus='-', suffix=' rad')} |"
        for i, (r, q) in enumerate(zip(answers["dh"], answers["q"], strict=True), start=1)
    )
    error = answers["dh_error"]
    verdict = ("The assignment is feasible (DH-consistent)." if answers["dh_ok"] else
               f"The assignment is not DH-consistent: frame {error[0]} breaks {error[1]}.")
    return f"""{verdict}

| i | α_i | a_i | d_i | θ_i (shown) |
|---|-----|-----|-----|-------------|
{rows}
"""
