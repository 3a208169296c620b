"""Shared pieces of the checks: a part's result, tolerant comparisons, plain-data readers.

Everything here runs in the grader's own process on values exported from the student's kernel
(JSON-plain: numbers, strings, lists, bools), never on the student's objects.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass
from typing import Any

#: Relative tolerance of numeric answers: accepts the exam's own intermediate rounding
#: (107.38 / 2.3061 / 6.9845 against the exact 107.4153 / 2.3076 / 6.9823, all < 0.07 %).
REL_TOL = 5e-3


@dataclass
class PartResult:
    """The outcome of one graded part, as written into the test cell and the feedback."""

    grade_id: str
    points: float
    max_points: float
    message: str

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> PartResult:
        return cls(**data)


class Unreadable(ValueError):
    """An exported value is not of the expected shape (the message says what is wrong)."""


def as_number(name: str, value: Any) -> float:
    """A finite float from an exported value, or :class:`Unreadable` naming the problem.

    >>> as_number("n_r", 3)
    3.0
    >>> try:
    ...     as_number("n_r", "3")
    ... except Unreadable as e:
    ...     print(e)
    n_r should be a number, got a str
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise Unreadable(f"{name} should be a number, got a {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value):
        raise Unreadable(f"{name} is not finite ({value})")
    return value


def as_vector(name: str, value: Any, length: int) -> list[float]:
    """A list of ``length`` finite floats from an exported value.

    >>> as_vector("q", [1, 2.5], 2)
    [1.0, 2.5]
    """
    if not isinstance(value, list) or len(value) != length:
        got = f"{len(value)} entries" if isinstance(value, list) else type(value).__name__
        raise Unreadable(f"{name} should be a list of {length} numbers, got {got}")
    return [as_number(f"{name}[{i}]", v) for i, v in enumerate(value)]


def relative_error(value: float, expected: float) -> float:
    """``|value - expected| / |expected|`` (absolute when expected is 0).

    >>> round(relative_error(107.38, 107.4153), 5)
    0.00033
    """
    return abs(value - expected) / (abs(expected) if expected else 1.0)


def wrap(angle: float) -> float:
    """An angle wrapped into (-pi, pi]."""
    return math.pi - ((math.pi - angle) % (2 * math.pi))


def angle_diff(a: float, b: float) -> float:
    """Smallest |a - b| modulo 2*pi.

    >>> round(angle_diff(-math.pi / 2, 3 * math.pi / 2), 12)
    0.0
    """
    return abs(wrap(a - b))


def fmt(x: float) -> str:
    """A number as the feedback prints it (5 significant digits)."""
    return f"{x:.5g}"


def missing(grade_id: str, max_points: float, what: str, reason: str) -> PartResult:
    """Zero points because an answer could not be read."""
    return PartResult(grade_id, 0.0, max_points, f"{what}: no usable answer ({reason}).")


_DECIMAL = re.compile(r"[-+]?\d*\.\d+(?:[eE][-+]?\d+)?|\d+[eE][-+]?\d+")


def redact(text: str, limit: int = 200) -> str:
    """A message about a hidden probe with its numbers hidden (a student's error message may
    repeat the probe inputs it was called with; feedback never shows them).

    >>> redact("error: ValueError: bad point (0.412311, -1.5e-3)")
    'error: ValueError: bad point (#, #)'
    """
    flat = " ".join(str(text).split())
    return _DECIMAL.sub("#", flat)[:limit]
