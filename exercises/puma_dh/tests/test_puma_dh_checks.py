"""The Puma DH checks on its samples, in-process: a wrong row names its wrong entries and how
(the message the key's entries too, the hint not); each declared slip gets its sentence."""

from __future__ import annotations

import pytest

from autograder import registry
from autograder.tests.fixtures.samples import honest, load_samples, wrong
from autograder.variants import make_variant

EXERCISE = registry.get("puma_dh")
CHECKS = EXERCISE.checks_module
SAMPLES = load_samples(EXERCISE.folder)
SENTENCES = [m.why for m in CHECKS.MISTAKES]
PARTS = {"dh": "test_dh", "q": "test_q"}


def test_the_exam_table_the_checks_carry_is_the_exam_choices_table():
    """The practice sets carry checks.py, never choices.py (it reads any drawing's table): the
    exam's table is written out in checks.py, and must be what the exam's choices give."""
    import importlib

    choices = importlib.import_module(f"{EXERCISE.module.__name__}.choices")
    assert [list(r) for r in CHECKS.EXAM_TABLE] == choices.table(choices.EXAM_CHOICES)
    assert "choices" not in CHECKS.__dict__  # not imported: the practice bundle would pack it


def _variants(count: int = 2):
    """Drawings whose own q differ from the robot's q_shown in every joint (so that each slip
    of q is wrong there), one correct and one broken if the draw allows."""
    found = []
    for i in range(60):
        v = make_variant("mistakes", "puma_dh", f"s{i}")
        if all(abs(a - b) > 1e-6 for a, b in zip(v.answers["q"], v.params["q_shown"],
                                                 strict=True)):
            found.append(v)
        if len(found) == count:
            return found
    raise AssertionError("too few drawings whose q differ from q_shown")


VARIANTS = _variants()


def test_every_declared_slip_has_a_sample():
    assert [s[1] for s in SAMPLES.SLIPS] == [PARTS[m.name] for m in CHECKS.MISTAKES]


@pytest.mark.parametrize("k", range(len(SAMPLES.SLIPS)))
def test_a_slip_gets_its_sentence_in_message_and_hint(k, graded, leaked):
    make, part = SAMPLES.SLIPS[k]
    for v in VARIANTS:
        result = graded("puma_dh", make(v), v)
        got = result.parts[part]
        assert got.points < got.max_points
        assert SENTENCES[k] in got.message and SENTENCES[k] in got.hint, got
        others = [s for i, s in enumerate(SENTENCES) if i != k]
        assert not any(s in r.message for r in result.parts.values() for s in others)
        assert not leaked(result)


def test_an_honest_answer_gets_no_sentence_and_no_hint(graded):
    for v in VARIANTS:
        result = graded("puma_dh", honest("puma_dh", v), v)
        assert all(r.points == r.max_points and not r.hint for r in result.parts.values())


def test_a_and_d_swapped_are_named_both(graded):
    """The sample's row 3 with a and d swapped: the message names both, with the key's
    entries; the hint names both, without them."""
    for v in VARIANTS:
        got = graded("puma_dh", wrong("puma_dh", v), v).parts["test_dh"]
        a, d = v.answers["dh"][2][1:3]
        assert got.points == 2.5
        assert f"row 3 is wrong: a and d are swapped (expected a = {a}, d = {d})" in got.message
        assert got.hint == "DH table: row 3 is wrong: a and d are swapped."


@pytest.mark.parametrize("change, named", [
    (lambda r: [r[0], "-(" + r[1] + ")" if r[1] != "0" else r[1], r[2], r[3]], None),
    (lambda r: ["(" + r[0] + ") + pi/2", *r[1:]], "alpha is off by a constant angle"),
    (lambda r: [r[0], r[1], r[2], "-" + r[3]], "theta turns the wrong way"),
    (lambda r: [r[0], r[1], r[2], "pi/3"], "theta must be q"),
    (lambda r: [r[0], "(" + r[1] + ") + 0.02", *r[2:]], "a is off by a constant length"),
])
def test_a_wrong_row_names_its_entry_and_how(change, named, graded):
    """Sign, twist offset, theta's direction, a theta without q, a length offset (the 2 cm of
    the issue), each in row 3 or 4 (row 4 has a = 0: its sign cannot be wrong)."""
    v = VARIANTS[0]
    rows = [list(r) for r in v.answers["dh"]]
    k = 2 if rows[2][1] != "0" else 3
    rows[k] = change(rows[k])
    answers = {**honest("puma_dh", v), "answer_dh": f"dh = {rows!r}"}
    got = graded("puma_dh", answers, v).parts["test_dh"]
    expected = named or "a has the wrong sign"
    assert f"row {k + 1} is wrong: {expected}" in got.hint, got.hint
    assert got.points == 2.5


def test_a_wrong_q_after_a_theta_offset_is_told_the_value_for_that_theta(graded, leaked):
    """Follow-through made visible: theta2 = q2 - pi/2 (the same frames, if q2 is pi/2 larger)
    and a q2 wrong even for it: the message gives the q2 that theta asks for, the hint not."""
    import math

    v = VARIANTS[0]
    rows = [list(r) for r in v.answers["dh"]]
    rows[1][3] = "q2 - pi/2"
    q = list(v.answers["q"])
    theirs = math.remainder(q[1] + math.pi / 2, 2 * math.pi)
    for q2, right in ((theirs, True), (theirs + 0.3, False)):
        q[1] = q2
        answers = {**honest("puma_dh", v), "answer_dh": f"dh = {rows!r}", "answer_q": f"q = {q!r}"}
        result = graded("puma_dh", answers, v)
        got = result.parts["test_q"]
        assert (got.points == got.max_points) is right, got
        if not right:
            assert f"q2 = {q2:.4g} (for your theta2 = q2 - pi/2: {theirs:.4g})" in got.message
            assert f"q2 = {q2:.4g} (wrong even for your theta2 = q2 - pi/2)" in got.hint
            assert f"{theirs:.4g}" not in got.hint and not leaked(result)
