"""Checks of Exercise 4: the student's ``ik(p, R, d_tcp)`` on fresh poses chosen at grading
time (regular and singular), and the numeric solutions for their own pose. Solution sets are
compared modulo 2*pi in any order; at a singularity every returned solution must reach the pose.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from solutions import cartesian_ik

from .common import PartResult, angle_diff, redact

REGULAR_POSES = 4
SINGULAR_POSES = 2
FUNC_TOL = 1e-4  # computed answers: metres / radians
TYPED_TOL = 2e-3  # typed answers (four decimals are fine)
POINTS = {"test_ik_regular": 5.0, "test_ik_singular": 3.0, "test_solutions": 4.0}


def same_solution(a: list[float], b: list[float], tol: float) -> bool:
    """Joint vectors equal: prismatic q1..q3 directly, angles q4..q6 modulo 2*pi.

    >>> same_solution([0, 0, 0, math.pi, 0, 0], [0, 0, 0, -math.pi, 2 * math.pi, 0], 1e-9)
    True
    """
    return all(abs(a[i] - b[i]) <= tol for i in range(3)) and all(
        angle_diff(a[i], b[i]) <= tol for i in range(3, 6)
    )


def same_set(got: list, expected: list, tol: float) -> bool:
    """Same solutions in any order (each matched once)."""
    if len(got) != len(expected):
        return False
    left = list(expected)
    for g in got:
        hit = next((e for e in left if same_solution(g, e, tol)), None)
        if hit is None:
            return False
        left.remove(hit)
    return True


def reaches(q: list[float], p: list[float], R: list[list[float]], d_tcp: float, tol: float) -> bool:
    """Whether the reference direct kinematics of ``q`` gives the pose (p, R)."""
    T = np.asarray(cartesian_ik.forward_kinematics(np.array(q, dtype=float), d_tcp), dtype=float)
    return bool(np.allclose(T[:3, 3], p, atol=tol) and np.allclose(T[:3, :3], R, atol=tol))


def _pose(rng: np.random.Generator, q5: float | None) -> dict[str, Any]:
    q = [float(v) for v in rng.uniform(0.3, 5.0, 3)] + [float(v) for v in
                                                        rng.uniform(-math.pi, math.pi, 3)]
    if q5 is None:
        while abs(math.sin(q[4])) < 0.2:
            q[4] = float(rng.uniform(-math.pi, math.pi))
    else:
        q[4] = q5
    d_tcp = round(float(rng.uniform(0.05, 0.4)), 3)
    T = np.asarray(cartesian_ik.forward_kinematics(np.array(q), d_tcp), dtype=float)
    R = T[:3, :3]
    if q5 is not None:  # make the singular orientation exact (a = +-x0 to the last bit)
        R[1, 2] = R[2, 2] = R[0, 1] = R[0, 0] = 0.0
        R[0, 2] = 1.0 if q5 == 0 else -1.0
    return {"p": [float(v) for v in T[:3, 3]], "R": [[float(v) for v in row] for row in R],
            "d_tcp": d_tcp}


_PROBE = (
    "import numpy as __np\n"
    "def __probe(p, R, d):\n"
    "    try:\n"
    "        return [[float(v) for v in s] for s in ik(__np.array(p), __np.array(R), d)]\n"
    "    except Exception as e:\n"
    "        return 'error: ' + type(e).__name__ + ': ' + str(e)[:200]\n"
    "[__probe(c['p'], c['R'], c['d_tcp']) for c in {cases!r}]"
)


def plan(variant: dict[str, Any], rng: np.random.Generator) -> tuple[dict, dict]:
    """Exports ik() on 4 regular and 2 singular fresh poses, and the typed solutions."""
    regular = [_pose(rng, None) for _ in range(REGULAR_POSES)]
    singular = [_pose(rng, 0.0), _pose(rng, math.pi)]
    expected = [
        [[float(v) for v in s.q]
         for s in cartesian_ik.cartesian_3p3r_ik(c["p"], c["R"], c["d_tcp"])]
        for c in regular
    ]
    exports = {
        "ik_regular": _PROBE.format(cases=regular),
        "ik_singular": _PROBE.format(cases=singular),
        "solutions": "[[float(v) for v in s] for s in solutions]",
    }
    return exports, {"regular": regular, "expected": expected, "singular": singular}


def _is_vectors(value: Any) -> bool:
    return isinstance(value, list) and all(
        isinstance(s, list) and len(s) == 6
        and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in s)
        for s in value
    )


def grade(variant: dict, exported: dict, errors: dict, private: dict) -> list[PartResult]:
    """ik on regular poses (5, by fraction), at singularities (3), own solutions (4)."""
    results = []
    # a) regular poses: the returned set must be exactly the two solutions.
    got = exported.get("ik_regular")
    if not isinstance(got, list) or len(got) != REGULAR_POSES:
        why = redact(errors.get("ik_regular", "ik could not be called"))
        results.append(PartResult("test_ik_regular", 0.0, 5.0, f"ik: {why}."))
    else:
        ok = sum(_is_vectors(g) and same_set(g, e, FUNC_TOL)
                 for g, e in zip(got, private["expected"], strict=True))
        crashed = next((g for g in got if isinstance(g, str)), None)
        note = f" (e.g. {redact(crashed)})" if crashed and ok < REGULAR_POSES else ""
        results.append(PartResult(
            "test_ik_regular", 5.0 * ok / REGULAR_POSES, 5.0,
            f"ik: all solutions, and only those, on {ok} of {REGULAR_POSES} hidden regular "
            f"poses{note}."))
    # a) singular poses: at least one solution, each reaching the pose.
    got = exported.get("ik_singular")
    if not isinstance(got, list) or len(got) != SINGULAR_POSES:
        why = redact(errors.get("ik_singular", "ik could not be called"))
        results.append(PartResult("test_ik_singular", 0.0, 3.0, f"ik at a singularity: {why}."))
    else:
        ok = 0
        for g, c in zip(got, private["singular"], strict=True):
            if _is_vectors(g) and g and all(reaches(s, c["p"], c["R"], c["d_tcp"], FUNC_TOL)
                                            for s in g):
                ok += 1
        results.append(PartResult(
            "test_ik_singular", 3.0 * ok / SINGULAR_POSES, 3.0,
            f"ik at the wrist singularity: valid solutions on {ok} of {SINGULAR_POSES} hidden "
            "singular poses (q5 = 0 and q5 = pi)."))
    # b) the student's own pose: 2 points per solution found, 1 off per wrong extra.
    sols = exported.get("solutions")
    expected = variant["answers"]["solutions"]
    if not _is_vectors(sols):
        why = errors.get("solutions", "solutions should be a list of 6-vectors")
        results.append(PartResult("test_solutions", 0.0, 4.0, f"solutions: no usable answer "
                                                               f"({why})."))
        return results
    found = sum(any(same_solution(s, e, TYPED_TOL) for s in sols) for e in expected)
    extra = sum(not any(same_solution(s, e, TYPED_TOL) for e in expected) for s in sols)
    score = max(0.0, 2.0 * found - 1.0 * extra)
    msg = f"solutions: {found} of {len(expected)} solutions found"
    if extra:
        msg += f", {extra} wrong ones given (1 point off each)"
    results.append(PartResult("test_solutions", score, 4.0, msg + "."))
    return results
