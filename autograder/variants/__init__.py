"""Per-student variants: parameters from (course seed, assignment, student, generator version).

A variant is plain JSON (also the answer-key format)::

    {"assignment", "student", "generator_version", "params", "answers"}

in SI units. :func:`make_variant` is deterministic; the course stores each variant when it is
released (:mod:`autograder.course`), so a later generator change never alters a released one.

>>> v = make_variant("course-seed", "workspace_3r", "alice")
>>> v == make_variant("course-seed", "workspace_3r", "alice")
True
>>> sorted(v["answers"])
['R_in', 'R_out', 'hole']
"""

from .generator import (
    GENERATOR_VERSION,
    PRACTICE_SEED,
    PRACTICE_STUDENT,
    BadVariant,
    answer_key,
    exam_variant,
    make_variant,
    variant_rng,
)

__all__ = [
    "GENERATOR_VERSION",
    "PRACTICE_SEED",
    "PRACTICE_STUDENT",
    "BadVariant",
    "answer_key",
    "exam_variant",
    "make_variant",
    "variant_rng",
]
