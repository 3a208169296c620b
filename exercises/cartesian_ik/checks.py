"""The graded checks of the inverse-kinematics exercise: one per part, points on the check.

Solution sets are compared modulo 2*pi in any order; at a singularity every returned solution
must reach the pose, judged with the robot's direct kinematics (never with an IK solver: the
expected regular solutions come from the plan). Practice notebooks carry this module for their
self-check.
"""

from __future__ import annotations

import math  # noqa: F401 - the doctests use it

import numpy as np

from autograder.protocol import Answers, Verdict, check, is_vectors, redact, unusable
from autograder.settings import COMPUTED_TOL, TYPED_TOL
from solutions.cartesian_robot import forward_kinematics
from solutions.transforms import angle_distance

#: Fresh poses ``ik`` is called on at grading time: regular ones, and singular ones (q5 = 0, pi).
REGULAR_POSES = 4
SINGULAR_POSES = 2


def same_solution(a: list[float], b: list[float], tol: float) -> bool:
    """Joint vectors equal: prismatic q1..q3 directly, angles q4..q6 modulo 2*pi.

    >>> same_solution([0, 0, 0, math.pi, 0, 0], [0, 0, 0, -math.pi, 2 * math.pi, 0], 1e-9)
    True
    """
    return all(abs(a[i] - b[i]) <= tol for i in range(3)) and all(
        angle_distance(a[i], b[i]) <= tol for i in range(3, 6))


def same_set(got: list, expected: list, tol: float) -> bool:
    """Same solutions in any order (each matched once).

    >>> same_set([[0] * 6, [1] * 6], [[1] * 6, [0] * 6], 1e-9), same_set([[0] * 6], [[1] * 6], 0.1)
    (True, False)
    """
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
    """Whether the reference direct kinematics of ``q`` gives the pose (p, R), each entry
    within ``tol`` (absolute: no hidden relative slack)."""
    T = np.asarray(forward_kinematics(np.array(q, dtype=float), d_tcp), dtype=float)
    return bool(np.allclose(T[:3, 3], p, rtol=0, atol=tol)
                and np.allclose(T[:3, :3], R, rtol=0, atol=tol))


@check("test_ik_regular", points=5.0, title="a) ik() on regular poses: both solutions")
def ik_regular(answers: Answers) -> Verdict:
    got = answers.exported.get("ik_regular")
    if not isinstance(got, list) or len(got) != REGULAR_POSES:
        return Verdict(0.0, f"ik: {answers.probe_error('ik_regular', 'ik could not be called')}.")
    ok = sum(is_vectors(g, 6) and same_set(g, e, COMPUTED_TOL)
             for g, e in zip(got, answers.private["expected"], strict=True))
    crashed = next((g for g in got if isinstance(g, str)), None)
    note = f" (e.g. {redact(crashed)})" if crashed and ok < REGULAR_POSES else ""
    return Verdict(ok / REGULAR_POSES, f"ik: all solutions, and only those, on {ok} of "
                                       f"{REGULAR_POSES} hidden regular poses{note}.")


@check("test_ik_singular", points=3.0, title="a) ik() at the wrist singularity")
def ik_singular(answers: Answers) -> Verdict:
    got = answers.exported.get("ik_singular")
    if not isinstance(got, list) or len(got) != SINGULAR_POSES:
        why = answers.probe_error("ik_singular", "ik could not be called")
        return Verdict(0.0, f"ik at a singularity: {why}.")
    ok = sum(bool(is_vectors(g, 6) and g and all(
        reaches(s, c["p"], c["R"], c["d_tcp"], COMPUTED_TOL) for s in g))
        for g, c in zip(got, answers.private["singular"], strict=True))
    return Verdict(ok / SINGULAR_POSES, f"ik at the wrist singularity: valid solutions on {ok} "
                                        f"of {SINGULAR_POSES} hidden singular poses (q5 = 0 and "
                                        "q5 = pi).")


@check("test_solutions", points=4.0, title="b) the solutions for your pose")
def own_pose(answers: Answers) -> Verdict:
    """Each solution found earns an equal share; each wrong extra one takes half a share off."""
    sols = answers.exported.get("solutions")
    expected = answers.key["solutions"]
    if not is_vectors(sols, 6):
        why = answers.errors.get("solutions", "solutions should be a list of 6-vectors")
        return unusable("solutions", why)
    found = sum(any(same_solution(s, e, TYPED_TOL) for s in sols) for e in expected)
    extra = sum(not any(same_solution(s, e, TYPED_TOL) for e in expected) for s in sols)
    msg = f"solutions: {found} of {len(expected)} solutions found"
    if extra:
        msg += f", {extra} wrong ones given (each takes off half of what a right one earns)"
    return Verdict(max(0.0, found - extra / 2) / len(expected), msg + ".")
