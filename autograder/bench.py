"""``make bench-grade``: variants generated per second, and seconds per graded submission over
a batch of 100 (25 per assignment: honest, wrong and untouched), beside plain nbgrader
autograde (its Python API, executing the notebooks) on the same submissions in the same run."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

from . import assignments, grading, notebooks
from .course import Course
from .execution import sandbox_status
from .samples import ANSWERS, WRONG, fill
from .variants import make_variant

BATCH = 100


def bench_variants(n_per: int = 250) -> float:
    start = time.perf_counter()
    for a in assignments.names():
        for i in range(n_per):
            make_variant("bench", a, f"s{i:04d}")
    return 4 * n_per / (time.perf_counter() - start)


def _submissions(course: Course, per: int) -> dict[str, list[str]]:
    students: dict[str, list[str]] = {}
    for a in assignments.names():
        ids = [f"s{i:03d}" for i in range(per)]
        course.release(a, ids)
        for n, s in enumerate(ids):
            template = course.student_template(a, s)
            kind = n % 3
            answers = ANSWERS[a] if kind == 0 else {**ANSWERS[a], WRONG[a][0]: WRONG[a][1]} \
                if kind == 1 else {}
            notebooks.write(fill(template, answers), course.submission_path(a, s))
        students[a] = ids
    return students


def _plain_nbgrader(course: Course, students: dict[str, list[str]]) -> float:
    """nbgrader's own autograde (Execute preprocessor, default config) per submission."""
    api = course.nbgrader_api()
    shutil.rmtree(course.path("autograded"), ignore_errors=True)
    start = time.perf_counter()
    n = 0
    for a, ids in students.items():
        for s in ids:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = api.autograde(a, s, force=True, create=True)
            if not result["success"]:
                print(f"  plain nbgrader failed on {s}/{a}", file=sys.stderr)
            n += 1
    return (time.perf_counter() - start) / n


def main() -> int:
    works, why = sandbox_status()
    jobs = os.cpu_count() or 1
    print(f"variants generated per second: {bench_variants():.0f}")
    with tempfile.TemporaryDirectory(prefix="autograder-bench-") as tmp:
        course = Course(Path(tmp) / "course")
        students = _submissions(course, BATCH // 4)
        start = time.perf_counter()
        records = []
        for a, ids in students.items():
            records += grading.grade(course, a, ids, jobs=jobs, sandbox=works)
        ours = (time.perf_counter() - start) / len(records)
        recording = sum(r.get("record_seconds", 0) for r in records) / len(records)
        kernel = sum(r.get("seconds", 0) for r in records) / len(records)
        plain = _plain_nbgrader(course, students)
    mode = "sandbox on" if works else f"SANDBOX OFF ({why})"
    print(f"graded submissions: {len(records)} ({BATCH // 4} per assignment), {mode}, "
          f"{jobs} jobs")
    print(f"  this grader:            {ours:.2f} s per submission (wall clock; per submission "
          f"{kernel:.2f} s in its kernel, {recording:.2f} s recording through nbgrader)")
    print(f"  plain nbgrader autograde: {plain:.2f} s per submission (Python API, same "
          "submissions, unsandboxed)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
