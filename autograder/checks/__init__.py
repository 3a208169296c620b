"""Semantic checks of exported answers against the reference solvers (grader side only).

The student's kernel only *exports* values (:func:`plan` says which, as Python snippets whose
last line is an expression, including calls of the student's functions on inputs chosen here at
grading time); :func:`grade` compares them in the grader's process.

>>> from autograder.variants import exam_variant
>>> import numpy as np
>>> v = exam_variant("transmission")
>>> exports, private = plan(v, np.random.default_rng(0))
>>> sorted(exports)
['J_2', 'ddtheta_2_max', 'n_r']
>>> [r.points for r in grade(v, {"n_r": 107.38, "J_2": 2.3061, "ddtheta_2_max": 1.0}, {}, private)]
[2.0, 2.0, 0.0]
"""

from __future__ import annotations

from types import ModuleType
from typing import Any

import numpy as np

from ..assignments import get
from . import cartesian_ik, puma_dh, transmission, workspace_3r
from .common import PartResult

_MODULES: dict[str, ModuleType] = {
    "transmission": transmission,
    "puma_dh": puma_dh,
    "workspace_3r": workspace_3r,
    "cartesian_ik": cartesian_ik,
}


def plan(variant: dict[str, Any], rng: np.random.Generator) -> tuple[dict[str, str], dict]:
    """``(exports, private)``: snippets for the kernel, and what only the grader keeps."""
    return _MODULES[get(variant["assignment"]).name].plan(variant, rng)


def grade(
    variant: dict[str, Any], exported: dict[str, Any], errors: dict[str, str], private: dict
) -> list[PartResult]:
    """One :class:`PartResult` per graded part of the assignment, in the assignment's order."""
    assignment = get(variant["assignment"])
    results = {r.grade_id: r for r in _MODULES[assignment.name].grade(
        variant, exported, errors, private)}
    ordered = []
    for part in assignment.parts:
        r = results[part.grade_id]
        r.points = round(min(max(r.points, 0.0), part.points), 6)
        ordered.append(r)
    return ordered


__all__ = ["PartResult", "grade", "plan"]
