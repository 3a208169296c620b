"""``export``: one row per student and assignment with the gradebook's score and a status that
says ``graded`` or what went wrong (never a silent 0).

Statuses: ``graded``; ``not submitted``; ``not graded`` (submitted, ``grade`` not run yet);
``not recorded`` (a crash between check and gradebook); ``missing from the gradebook``; and
``<kind>: <sentence>`` for ``timeout``, ``dead_kernel``, ``limit``, ``error``, ``unreadable``,
``nbformat``, ``wrong_assignment``, ``no_answers`` and ``not_on_roster``. A run that stopped
early still has the points of the parts whose answers came back.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from . import assignments
from .course import Course
from .grading import load_result

FIELDS = ["student", "assignment", "score", "max_score", "status"]


def rows(course: Course) -> list[dict[str, str]]:
    """The export rows, sorted by student then assignment order."""
    out = []
    with course.gradebook() as gb:
        scores = {}
        for a in assignments.names():
            try:
                gb.find_assignment(a)
            except Exception:  # noqa: BLE001 - MissingEntry: not released yet
                continue
            for sub in gb.assignment_submissions(a):
                scores[(sub.student.id, a)] = float(sub.score)
        for student in course.students():
            for a in assignments.names():
                spec = assignments.get(a)
                released = course.stored_variant(a, student) is not None
                submitted = course.submission_path(a, student).exists()
                if not (released or submitted):
                    continue
                result = load_result(course, a, student)
                score = scores.get((student, a))
                if result is None:
                    status = "not graded" if submitted else "not submitted"
                elif result["status"] == "not_on_roster":
                    status = f"not_on_roster: {result['message']}"[:200]
                elif result["status"] == "error" and not result.get("recorded"):
                    status = f"error: {result['message']}"[:200]
                elif not result.get("recorded"):
                    status = "not recorded (grading was interrupted: run grade again)"
                elif result["status"] == "graded":
                    status = "graded"
                else:
                    status = f"{result['status']}: {result['message']}"[:200]
                if result is not None and result.get("recorded") and score is None:
                    status = "missing from the gradebook (run grade again)"
                if score is None:
                    score = 0.0
                out.append({"student": student, "assignment": a, "score": f"{score:g}",
                            "max_score": f"{spec.max_score:g}", "status": status})
    return out


def write_csv(course: Course, path: Path | None) -> str:
    """The CSV text; also written to ``path`` when given."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows(course))
    if path is not None:
        Path(path).write_text(buf.getvalue())
    return buf.getvalue()
