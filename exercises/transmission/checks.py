"""The graded checks of the transmission exercise: one per part, points on the check.

b) and c) also accept values consistent with the student's own n_r (follow-through), so a
wrong a) loses exactly a)'s points. This module is what practice notebooks carry for their
self-check: it imports the protocol and the transmission formulas, never the variant draw.
"""

from __future__ import annotations

from typing import Any

from autograder.protocol import (
    Answers,
    Unreadable,
    Verdict,
    check,
    fmt,
    is_close,
    relative_error,
    unusable,
)
from autograder.settings import REL_TOL
from solutions import transmission


def _own_n_r(answers: Answers) -> float | None:
    """The student's n_r when it is a usable ratio (for follow-through credit)."""
    try:
        n_r = answers.number("n_r")
    except Unreadable:
        return None
    return n_r if n_r > 0 else None


def _judge(answers: Answers, name: str, carried: Any = None) -> Verdict:
    """Right within REL_TOL; else, with ``carried(n_r)``, right for the student's own n_r."""
    try:
        value = answers.number(name)
    except Unreadable as exc:
        return unusable(name, exc)
    expected = answers.key[name]
    if is_close(value, expected, rtol=REL_TOL):
        return Verdict(1.0, f"{name} = {fmt(value)}: right.")
    own = _own_n_r(answers) if carried else None
    if own is not None and is_close(value, float(carried(own)), rtol=REL_TOL):
        return Verdict(1.0, f"{name} = {fmt(value)}: right for your n_r (follow-through credit).")
    return Verdict(0.0, f"{name} = {fmt(value)}: wrong, expected {fmt(expected)} "
                        f"(off by {100 * relative_error(value, expected):.3g} %).")


@check("test_n_r", points=2.0, title="a) reduction ratio n_r")
def n_r(answers: Answers) -> Verdict:
    return _judge(answers, "n_r")


@check("test_J_2", points=2.0, title="b) optimal load inertia J_2")
def J_2(answers: Answers) -> Verdict:
    return _judge(answers, "J_2",
                  lambda n: transmission.optimal_load_inertia(answers.params["J_m"], n))


@check("test_ddtheta_2_max", points=2.0, title="c) maximum link acceleration")
def ddtheta_2_max(answers: Answers) -> Verdict:
    p = answers.params
    return _judge(answers, "ddtheta_2_max",
                  lambda n: transmission.max_link_acceleration(p["tau_m"], p["J_m"], n))
