"""Checks of Exercise 3: R_in, R_out, hole, and the student's ``reachable(x, y)`` on hidden
points near both boundaries (chosen at grading time; never shown in feedback)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from solutions import workspace

from .common import REL_TOL, PartResult, Unreadable, as_number, fmt, redact, relative_error

#: Points per boundary ring of the probe, inside and outside.
PROBES_PER_SIDE = 6
ABS_TOL = 1e-3  # m: a radius typed to the millimetre is right


def _ring(rng: np.random.Generator, radius: float, scale: float, outward: bool) -> list:
    out = []
    for _ in range(PROBES_PER_SIDE):
        r = radius + (1 if outward else -1) * scale * float(rng.uniform(0.005, 0.05))
        a = float(rng.uniform(-math.pi, math.pi))
        out.append([round(r * math.cos(a), 6), round(r * math.sin(a), 6)])
    return out


def plan(variant: dict[str, Any], rng: np.random.Generator) -> tuple[dict, dict]:
    """Exports the three answers and ``reachable`` evaluated on fresh boundary points."""
    lengths = variant["params"]["l"]
    R_in, R_out = workspace.planar_radii(lengths)
    outer = _ring(rng, R_out, R_out, False) + _ring(rng, R_out, R_out, True)
    if R_in > 0:
        inner = _ring(rng, R_in, R_out, False) + _ring(rng, R_in, R_out, True)
    else:  # no hole: the "inner boundary" is the base, reachable all around it
        inner = [[0.0, 0.0]] + _ring(rng, 0.02 * R_out, R_out, True) + _ring(
            rng, 0.5 * R_out, R_out, False
        )
    points = outer + inner
    expected = [bool(v) for v in workspace.is_reachable(lengths, *np.array(points).T)]
    probe = (
        "def __probe(x, y):\n"
        "    try:\n"
        "        return bool(reachable(x, y))\n"
        "    except Exception as e:\n"
        "        return 'error: ' + type(e).__name__ + ': ' + str(e)[:200]\n"
        f"[__probe(x, y) for x, y in {points!r}]"
    )
    exports = {"R_in": "float(R_in)", "R_out": "float(R_out)", "hole": "bool(hole)",
               "reachable": probe}
    return exports, {"expected": expected, "n_outer": len(outer)}


def _radius(name, grade_id, points, exported, errors, expected) -> PartResult:
    try:
        if name not in exported:
            raise Unreadable(errors.get(name, f"{name} was not exported"))
        value = as_number(name, exported[name])
    except Unreadable as exc:
        return PartResult(grade_id, 0.0, points, f"{name}: no usable answer ({exc}).")
    if abs(value - expected) <= ABS_TOL or relative_error(value, expected) <= REL_TOL:
        return PartResult(grade_id, points, points, f"{name} = {fmt(value)} m: right.")
    return PartResult(grade_id, 0.0, points,
                      f"{name} = {fmt(value)} m: wrong, expected {fmt(expected)} m.")


def grade(variant: dict, exported: dict, errors: dict, private: dict) -> list[PartResult]:
    """R_out (1), R_in (2), hole (1), reachable (1 per boundary)."""
    key = variant["answers"]
    results = [
        _radius("R_out", "test_R_out", 1.0, exported, errors, key["R_out"]),
        _radius("R_in", "test_R_in", 2.0, exported, errors, key["R_in"]),
    ]
    if "hole" not in exported or not isinstance(exported["hole"], bool):
        why = errors.get("hole", "hole should be True or False")
        results.append(PartResult("test_hole", 0.0, 1.0, f"hole: no usable answer ({why})."))
    elif exported["hole"] == key["hole"]:
        results.append(PartResult("test_hole", 1.0, 1.0, f"hole = {exported['hole']}: right."))
    else:
        results.append(PartResult("test_hole", 0.0, 1.0, f"hole = {exported['hole']}: wrong."))

    got = exported.get("reachable")
    expected = private["expected"]
    if not isinstance(got, list) or len(got) != len(expected):
        why = redact(errors.get("reachable", "reachable(x, y) could not be called"))
        results.append(PartResult("test_reachable", 0.0, 2.0, f"reachable: {why}."))
        return results
    n = private["n_outer"]
    score, notes = 0.0, []
    for label, sl in (("outer", slice(0, n)), ("inner", slice(n, None))):
        pairs = list(zip(got[sl], expected[sl], strict=True))
        failed = [g for g, e in pairs if g is not e]
        crashed = [g for g in got[sl] if isinstance(g, str)]
        if not failed:
            score += 1.0
            notes.append(f"right on all {len(pairs)} hidden points near the {label} boundary")
        else:
            extra = f" ({redact(crashed[0])})" if crashed else ""
            notes.append(f"wrong on {len(failed)} of {len(pairs)} hidden points near the "
                         f"{label} boundary{extra}")
    results.append(PartResult("test_reachable", score, 2.0, "reachable(x, y): " + "; ".join(notes)
                              + "."))
    return results
