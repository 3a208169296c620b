"""Checks of Exercise 1: n_r, J_2 and the maximum link acceleration.

b) and c) also accept values consistent with the student's own n_r (follow-through), so a
wrong a) loses exactly a)'s points.
"""

from __future__ import annotations

import math
from typing import Any

from solutions import transmission

from .common import REL_TOL, PartResult, Unreadable, as_number, fmt, relative_error

PARTS = {"n_r": "test_n_r", "J_2": "test_J_2", "ddtheta_2_max": "test_ddtheta_2_max"}
POINTS = 2.0


def plan(variant: dict[str, Any], rng: Any) -> tuple[dict[str, str], dict[str, Any]]:
    """Exports: the three answer variables as floats; nothing private."""
    return {name: f"float({name})" for name in PARTS}, {}


def _value(name: str, exported: dict, errors: dict) -> float:
    if name not in exported:
        raise Unreadable(errors.get(name, f"{name} was not exported"))
    return as_number(name, exported[name])


def grade(
    variant: dict[str, Any], exported: dict, errors: dict, private: dict
) -> list[PartResult]:
    """One :class:`PartResult` per sub-question."""
    p, key = variant["params"], variant["answers"]
    results = []
    student_n_r: float | None = None
    try:
        student_n_r = _value("n_r", exported, errors)
    except Unreadable:
        pass
    for name, grade_id in PARTS.items():
        try:
            value = _value(name, exported, errors)
        except Unreadable as exc:
            results.append(PartResult(grade_id, 0.0, POINTS, f"{name}: no usable answer ({exc})."))
            continue
        expected = key[name]
        err = relative_error(value, expected)
        if err <= REL_TOL:
            results.append(PartResult(grade_id, POINTS, POINTS, f"{name} = {fmt(value)}: right."))
            continue
        # Follow-through: consistent with the student's own (wrong) n_r.
        if name != "n_r" and student_n_r and student_n_r > 0 and math.isfinite(student_n_r):
            if name == "J_2":
                carried = transmission.optimal_load_inertia(p["J_m"], student_n_r)
            else:
                carried = transmission.max_link_acceleration(p["tau_m"], p["J_m"], student_n_r)
            if relative_error(value, float(carried)) <= REL_TOL:
                results.append(
                    PartResult(
                        grade_id,
                        POINTS,
                        POINTS,
                        f"{name} = {fmt(value)}: right for your n_r (follow-through credit).",
                    )
                )
                continue
        results.append(
            PartResult(
                grade_id,
                0.0,
                POINTS,
                f"{name} = {fmt(value)}: wrong, expected {fmt(expected)} "
                f"(off by {100 * err:.3g} %).",
            )
        )
    return results
