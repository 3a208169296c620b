"""``make bench-grade``: variants generated per second, and seconds per graded submission over
a batch of 100 mixed submissions (25 per assignment: honest, wrong, untouched, and hostile ones
from :data:`autograder.tests.fixtures.attacks.ATTACKS` for the assignments that have them),
sandbox on, beside plain nbgrader autograde (its Python API, executing the notebooks) in the
same run.

Plain nbgrader runs only the non-hostile submissions: it has no sandbox, and the hostile ones
(fork and memory bombs, leftovers, 50 MB floods) must not run unsandboxed on this machine."""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
import warnings
from pathlib import Path

from autograder import grading, handin, notebooks, registry
from autograder.course import Course
from autograder.execution import sandbox_status
from autograder.tests.fixtures.attacks import ATTACKS, attack_bytes
from autograder.tests.fixtures.samples import fill, honest, wrong
from autograder.variants import make_variant

BATCH = 100


def bench_variants(n_per: int = 250) -> float:
    start = time.perf_counter()
    for a in registry.names():
        for i in range(n_per):
            make_variant("bench", a, f"s{i:04d}")
    return len(registry.names()) * n_per / (time.perf_counter() - start)


#: Hostile submissions in the batch (their kernels cost what they cost: a 10 s timeout too).
HOSTILE = ("monkeypatch", "fake_modules", "input_transformers", "lying_float", "edited_tests",
           "changed_grade_ids", "fs_search", "os_exit", "c_loop", "fork_bomb", "memory_bomb",
           "leftover", "flood_line", "flood_html", "invalid_json", "nbformat3",
           "other_assignment", "ik_lying_list", "ik_probe_leak")


def _submissions(course: Course, per: int) -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """``(all, plain)``: students per assignment, and those plain nbgrader may run."""
    students: dict[str, list[str]] = {}
    plain: dict[str, list[str]] = {}
    ids = [f"s{i:03d}" for i in range(per)]
    for a in registry.names():
        course.release(a, ids)
    for a in registry.names():
        hostile = [x for x in ATTACKS if x.assignment == a and x.name in HOSTILE]
        first_hostile = per - len(hostile)
        for n, s in enumerate(ids):
            if n >= first_hostile:
                handin.submit(course, a, s, attack_bytes(hostile[n - first_hostile], course, s))
                continue
            kind = n % 3
            variant = course.stored_variant(a, s)
            answers = honest(a, variant) if kind == 0 else wrong(a, variant) \
                if kind == 1 else {}
            handin.submit(course, a, s,
                          notebooks.dumps(fill(course.student_template(a, s), answers)))
            plain.setdefault(a, []).append(s)
        students[a] = ids
    return students, plain


#: Where plain nbgrader reads the submissions (its own layout, ``<student>/<A>/<A>.ipynb``):
#: the course keeps them in its store.
PLAIN_SUBMITTED = "autograder/plain-nbgrader"


def _plain_nbgrader(course: Course, students: dict[str, list[str]]) -> float:
    """nbgrader's own autograde (Execute preprocessor, default config) per submission."""
    for a, ids in students.items():
        for s in ids:
            path = course.path(PLAIN_SUBMITTED, s, a, f"{a}.ipynb")
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(course.store.read_bytes(course.store.current(a, s)))
    api = course.nbgrader_api(CourseDirectory={"submitted_directory": PLAIN_SUBMITTED})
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
        students, plain_ids = _submissions(course, BATCH // 4)
        start = time.perf_counter()
        records = []
        for a, ids in students.items():
            records += grading.grade(course, a, ids, jobs=jobs, sandbox=works)
        ours = (time.perf_counter() - start) / len(records)
        recording = sum((r.record_seconds or 0) for r in records) / len(records)
        kernel = sum((r.seconds or 0) for r in records) / len(records)
        hostile = sum(len(students[a]) - len(plain_ids[a]) for a in students)
        statuses: dict[str, int] = {}
        for r in records:
            statuses[str(r.status)] = statuses.get(str(r.status), 0) + 1
        plain = _plain_nbgrader(course, plain_ids)
    mode = "sandbox on" if works else f"SANDBOX OFF ({why})"
    print(f"graded submissions: {len(records)} ({BATCH // 4} per assignment, {hostile} hostile), "
          f"{mode}, {jobs} jobs")
    print("  statuses: " + ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())))
    print(f"  this grader:            {ours:.2f} s per submission (wall clock; per submission "
          f"{kernel:.2f} s in its kernel, {recording:.2f} s recording through nbgrader)")
    print(f"  plain nbgrader autograde: {plain:.2f} s per submission (Python API, unsandboxed, "
          f"the {len(records) - hostile} non-hostile submissions)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
