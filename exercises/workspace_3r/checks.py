"""The graded checks of the workspace exercise: one per part, points on the check.

``reachable`` is judged on the points the plan chose (near both boundary circles) against the
expected answers the plan computed; this module needs no solver. Practice notebooks carry it
for their self-check.
"""

from __future__ import annotations

from autograder.protocol import Answers, Unreadable, Verdict, check, fmt, is_close, redact, unusable
from autograder.settings import LENGTH_TOL, REL_TOL


def _radius(answers: Answers, name: str) -> Verdict:
    try:
        value = answers.number(name)
    except Unreadable as exc:
        return unusable(name, exc)
    expected = answers.key[name]
    if is_close(value, expected, rtol=REL_TOL, atol=LENGTH_TOL):
        return Verdict(1.0, f"{name} = {fmt(value)} m: right.")
    return Verdict(0.0, f"{name} = {fmt(value)} m: wrong, expected {fmt(expected)} m.")


@check("test_R_out", points=1.0, title="outer radius R_out")
def outer_radius(answers: Answers) -> Verdict:
    return _radius(answers, "R_out")


@check("test_R_in", points=2.0, title="inner radius R_in")
def inner_radius(answers: Answers) -> Verdict:
    return _radius(answers, "R_in")


@check("test_hole", points=1.0, title="hole or full disc")
def hole(answers: Answers) -> Verdict:
    try:
        got = answers.boolean("hole")
    except Unreadable as exc:
        return unusable("hole", exc)
    right = got == answers.key["hole"]
    return Verdict(float(right), f"hole = {got}: {'right' if right else 'wrong'}.")


@check("test_reachable", points=2.0, title="reachable(x, y) near both boundaries")
def reachable(answers: Answers) -> Verdict:
    got = answers.exported.get("reachable")
    expected = answers.private["expected"]
    if not isinstance(got, list) or len(got) != len(expected):
        why = answers.probe_error("reachable", "reachable(x, y) could not be called")
        return Verdict(0.0, f"reachable: {why}.")
    n = answers.private["n_outer"]
    rings, notes = 0, []
    for label, sl in (("outer", slice(0, n)), ("inner", slice(n, None))):
        pairs = list(zip(got[sl], expected[sl], strict=True))
        failed = [g for g, e in pairs if g is not e]
        crashed = [g for g in got[sl] if isinstance(g, str)]
        if not failed:
            rings += 1
            notes.append(f"right on all {len(pairs)} hidden points near the {label} boundary")
        else:
            extra = f" ({redact(crashed[0])})" if crashed else ""
            notes.append(f"wrong on {len(failed)} of {len(pairs)} hidden points near the "
                         f"{label} boundary{extra}")
    return Verdict(rings / 2, "reachable(x, y): " + "; ".join(notes) + ".")
