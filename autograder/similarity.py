"""``similarity A``: a copy report with its evidence; it never changes a score.

Two kinds of pair:

- **numbers of another student**: a part that is wrong for the student's own variant earns
  full marks when the same exported values are checked against another student's variant
  (their answer key), i.e. they handed in someone else's numbers;
- **the same code**: the students' answer cells are identical once whitespace, comments and
  names are normalised (``a = b * c`` and ``x = y * z`` are the same), over at least
  ``MIN_COPY_TOKENS`` tokens in all (short formulas are what everybody writes).

Variants make the first kind visible: with one key for the whole class it cannot be seen.
"""

from __future__ import annotations

import builtins
import io
import keyword
import tokenize
from dataclasses import dataclass
from itertools import combinations

from . import checks, notebooks, registry
from .course import Course
from .grading import load_result
from .protocol import Variant
from .results import Result
from .settings import MIN_COPY_TOKENS

#: Names that mean the same in every notebook: builtins and the usual module aliases.
_KEEP = frozenset(dir(builtins)) | {"np", "math", "numpy"}


@dataclass(frozen=True)
class Pair:
    """Evidence that ``student`` may have copied from ``source`` (``kind``: numbers or code)."""

    student: str
    source: str
    kind: str
    evidence: str

    def line(self) -> str:
        return f"{self.student}\t{self.source}\t{self.kind}\t{self.evidence}"


def normalised(code: str) -> list[str]:
    """The tokens of ``code`` with whitespace and comments dropped and every name replaced by
    its order of first appearance (keywords and builtins stay).

    >>> normalised("n_r = n_bg * r_out / r_in  # ratio") == normalised("x = a*b/c")
    True
    >>> normalised("x = a * b") == normalised("x = a + b")
    False
    """
    names: dict[str, str] = {}
    out = []
    try:
        for tok in tokenize.generate_tokens(io.StringIO(code).readline):
            if tok.type in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                            tokenize.DEDENT, tokenize.ENDMARKER):
                continue
            text = tok.string
            if tok.type == tokenize.NAME and not keyword.iskeyword(text) \
                    and text not in _KEEP:
                text = names.setdefault(text, f"v{len(names)}")
            out.append(text)
    except (tokenize.TokenError, IndentationError, SyntaxError):
        return code.split()
    return out


def _code(course: Course, assignment: str, student: str) -> dict[str, list[str]]:
    """The student's answer cells, normalised, leaving out those they did not touch."""
    version = course.store.current(assignment, student)
    if version is None:
        return {}
    try:
        submission = notebooks.read(course.root / version.file)
        template = course.student_template(assignment, student)
    except (ValueError, OSError):
        return {}
    stubs = {notebooks.grade_id(c): c.source for c in template.cells if notebooks.is_answer(c)}
    return {gid: normalised(src) for gid, src in notebooks.answer_sources(submission,
                                                                          template).items()
            if src.strip() != stubs.get(gid, "").strip()}


def _numbers(student: str, result: Result, own: Variant, source: str,
             theirs: Variant) -> list[Pair]:
    """Parts wrong for the student's variant but right for ``theirs``, from the same values."""
    mine = {p.grade_id: p for p in result.parts}
    try:
        other = checks.grade(theirs, result.exported, {}, {})
    except Exception:  # noqa: BLE001 - a check needing the probes: no evidence either way
        return []
    return [Pair(student, source, "numbers",
                 f"{p.grade_id}: {mine[p.grade_id].points:g}/{p.max_points:g} for their own "
                 f"numbers, full marks for {source}'s ({p.message})")
            for p in other
            if p.grade_id in mine and mine[p.grade_id].points < p.max_points
            and p.points == p.max_points]


def report(course: Course, assignment: str) -> list[Pair]:
    """Every pair with evidence, sorted by student."""
    registry.get(assignment)
    results = {s: r for s in course.roster(assignment)
               if (r := load_result(course, assignment, s)) is not None and r.exported}
    variants = {s: course.stored_variant(assignment, s) for s in results}
    pairs = []
    for student, result in results.items():
        for source in results:
            if source != student:
                pairs += _numbers(student, result, variants[student], source, variants[source])
    code = {s: _code(course, assignment, s) for s in results}
    for a, b in combinations(sorted(code), 2):
        tokens = sum(len(t) for t in code[a].values())
        if code[a] and code[a] == code[b] and tokens >= MIN_COPY_TOKENS:
            pairs.append(Pair(a, b, "code", f"the same {len(code[a])} answer cells "
                                            f"({', '.join(sorted(code[a]))}) once whitespace "
                                            f"and names are normalised, {tokens} tokens"))
    return sorted(pairs, key=lambda p: (p.student, p.source, p.kind))
