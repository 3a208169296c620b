"""The four graded assignments: names, parameters, answers and how their points are split.

One place that every layer (variants, checks, release, grading, export) reads, so that a grade
id or a point value is never spelled twice.

>>> [a.name for a in ASSIGNMENTS.values()]
['transmission', 'puma_dh', 'workspace_3r', 'cartesian_ik']
>>> sum(p.points for p in get("cartesian_ik").parts)
12.0
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: Where the instructor source notebooks live: ``exercises/<name>/<name>.ipynb``.
EXERCISES_DIR = Path(__file__).resolve().parent.parent / "exercises"

#: grade_id of the locked cell that holds a student's parameters (first code cell).
PARAMS_CELL = "params"


@dataclass(frozen=True)
class Part:
    """One graded part: the nbgrader test cell ``grade_id`` and its points."""

    grade_id: str
    points: float
    title: str


@dataclass(frozen=True)
class Assignment:
    """Static description of one assignment (one exam exercise)."""

    name: str
    title: str
    params: tuple[str, ...]
    answers: tuple[str, ...]
    functions: tuple[str, ...]
    parts: tuple[Part, ...]

    @property
    def max_score(self) -> float:
        return float(sum(p.points for p in self.parts))

    @property
    def source(self) -> Path:
        return EXERCISES_DIR / self.name / f"{self.name}.ipynb"

    def part(self, grade_id: str) -> Part:
        for p in self.parts:
            if p.grade_id == grade_id:
                return p
        raise KeyError(f"assignment {self.name!r} has no part {grade_id!r}")


ASSIGNMENTS: dict[str, Assignment] = {
    a.name: a
    for a in (
        Assignment(
            "transmission",
            "Exercise 1: transmission of joint 2 of the Puma 560",
            ("n_bg", "r_in", "r_out", "J_m", "tau_m"),
            ("n_r", "J_2", "ddtheta_2_max"),
            (),
            (
                Part("test_n_r", 2.0, "a) reduction ratio n_r"),
                Part("test_J_2", 2.0, "b) optimal load inertia J_2"),
                Part("test_ddtheta_2_max", 2.0, "c) maximum link acceleration"),
            ),
        ),
        Assignment(
            "puma_dh",
            "Exercise 2: DH frames of the Puma 560",
            ("q_shown",),
            ("dh", "q"),
            (),
            (
                Part("test_dh", 4.5, "DH table (0.75 per row)"),
                Part("test_q", 1.5, "joint values of the shown configuration (0.25 each)"),
            ),
        ),
        Assignment(
            "workspace_3r",
            "Exercise 3: primary workspace of a planar 3R arm",
            ("l",),
            ("R_in", "R_out", "hole"),
            ("reachable",),
            (
                Part("test_R_out", 1.0, "outer radius R_out"),
                Part("test_R_in", 2.0, "inner radius R_in"),
                Part("test_hole", 1.0, "hole or full disc"),
                Part("test_reachable", 2.0, "reachable(x, y) near both boundaries"),
            ),
        ),
        Assignment(
            "cartesian_ik",
            "Exercise 4: inverse kinematics of a 3P-3R robot with spherical wrist",
            ("d_tcp", "p_d", "R_d"),
            ("solutions",),
            ("ik",),
            (
                Part("test_ik_regular", 5.0, "a) ik() on regular poses: both solutions"),
                Part("test_ik_singular", 3.0, "a) ik() at the wrist singularity"),
                Part("test_solutions", 4.0, "b) the solutions for your pose"),
            ),
        ),
    )
}


def names() -> list[str]:
    """The assignment names in exam order."""
    return list(ASSIGNMENTS)


def get(name: str) -> Assignment:
    """The assignment called ``name``; a clear error for an unknown one."""
    try:
        return ASSIGNMENTS[name]
    except KeyError:
        raise ValueError(
            f"unknown assignment {name!r}; the assignments are: {', '.join(ASSIGNMENTS)}"
        ) from None
