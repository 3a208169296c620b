"""Per-student variants: parameters from (course seed, assignment, student, generator version).

A variant is plain JSON (also the answer-key format)::

    {"assignment", "student", "generator_version", "params", "answers"}

in SI units. :func:`make_variant` is deterministic; the course stores each variant when it is
released (:mod:`autograder.course`), so a later generator change never alters a released one.

>>> from autograder.registry import names
>>> v = make_variant("course-seed", names()[0], "alice")
>>> v == make_variant("course-seed", names()[0], "alice")
True
>>> sorted(v)
['answers', 'assignment', 'generator_version', 'params', 'student']
"""

from ..protocol import BadVariant
from .generator import (
    PRACTICE_SEED,
    answer_key,
    exam_variant,
    make_variant,
    variant_rng,
)

__all__ = [
    "PRACTICE_SEED",
    "BadVariant",
    "answer_key",
    "exam_variant",
    "make_variant",
    "variant_rng",
]
