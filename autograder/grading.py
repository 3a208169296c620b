"""The ``grade`` pipeline: rebuild, run in the sandbox, check in-process, record via nbgrader.

1. Each submission is rebuilt from that student's release notebook plus only the *sources* of
   their answer cells (matched by grade_id); nothing else of the submission is used.
2. The rebuilt notebook runs in a fresh sandboxed kernel (:mod:`autograder.execution`); it only
   exports answer values and the results of calling the student's functions on probe inputs
   chosen now.
3. :mod:`autograder.checks` compares them with the reference solvers here, in the grader.
4. nbgrader's own autograde records the outcome (see :mod:`autograder.nbgrader_ext`), one
   submission at a time in this thread while the other submissions' kernels run.

A result file with ``recorded: false`` marks a submission checked but not yet in the gradebook
(a crash in between): ``export`` reports it and the next ``grade`` redoes it.
"""

from __future__ import annotations

import base64
import hashlib
import json
import secrets
import shutil
import time
import warnings
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from . import assignments, checks, notebooks
from .checks.common import PartResult
from .course import Course, CourseError, write_json
from .execution import Limits, RunResult, SandboxUnavailable, run_notebook, sandbox_status

PLOT_EXPORT = (
    "import io as __io, base64 as __b64\n"
    "__buf = __io.BytesIO()\n"
    "fig.savefig(__buf, format='png', dpi=60)\n"
    "__b64.b64encode(__buf.getvalue()).decode() if __buf.tell() < 400_000 else None"
)
MAX_PLOT_BYTES = 400_000


@dataclass
class Job:
    """One submission on its way through the pipeline."""

    student: str
    variant: dict[str, Any] | None = None
    rebuilt: Any = None
    exports: dict[str, str] | None = None
    private: dict[str, Any] | None = None
    status: str = "graded"
    message: str = ""
    sha256: str = ""


def _zero_parts(assignment: str, why: str) -> list[PartResult]:
    return [PartResult(p.grade_id, 0.0, p.points, f"{p.title}: {why}")
            for p in assignments.get(assignment).parts]


def prepare(course: Course, assignment: str, student: str, rng: np.random.Generator) -> Job:
    """Read the submission and rebuild it onto the student's own release template."""
    job = Job(student)
    if not course.submission_path(assignment, student).exists():
        job.status, job.message = "not_submitted", f"{student} has no submission of {assignment}"
        return job
    job.variant = course.stored_variant(assignment, student)
    if job.variant is None:
        job.status, job.message = "not_on_roster", (
            f"{student} has no released variant of {assignment} (not on the roster)")
        return job
    template = course.student_template(assignment, student)
    path = course.submission_path(assignment, student)
    submission = None
    try:
        raw = path.read_bytes()
        job.sha256 = hashlib.sha256(raw).hexdigest()
        submission = notebooks.read(path)
    except (OSError, ValueError) as exc:
        job.status, job.message = "unreadable", f"{path.name}: {exc}"
    answers = notebooks.answer_sources(submission, template)
    if submission is not None and not answers:
        job.status, job.message = "no_answers", (
            f"{path.name} has none of the answer cells of {assignment} (another assignment?)")
    job.rebuilt = notebooks.rebuild(template, answers)
    if job.status == "graded":
        job.exports, job.private = checks.plan(job.variant, rng)
        if assignment == "workspace_3r":
            job.exports["__plot"] = PLOT_EXPORT
    return job


def evaluate(job: Job, run: RunResult | None) -> dict[str, Any]:
    """The result record of one submission (the checks run here, in the grader)."""
    assignment = job.variant["assignment"] if job.variant else None
    record: dict[str, Any] = {
        "assignment": assignment, "student": job.student, "status": job.status,
        "message": job.message, "cells": [], "recorded": False, "sha256": job.sha256,
        "checked_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if run is None:
        record["parts"] = [p.to_json() for p in _zero_parts(assignment, "not graded ("
                                                             + job.status + ").")]
        return record
    exports = {k: v for k, v in run.exports.items() if k != "__plot"}
    parts = checks.grade(job.variant, exports, dict(run.export_errors), job.private)
    record["parts"] = [p.to_json() for p in parts]
    if run.status != "ok":
        record["status"], record["message"] = run.status, run.message
    record["cells"] = [{"index": c.index, "status": c.status, "message": c.message[:300]}
                       for c in run.cells if c.status in ("error", "timeout")]
    plot = run.exports.get("__plot")
    if isinstance(plot, str) and len(plot) < MAX_PLOT_BYTES * 4 // 3 + 4:
        try:
            if base64.b64decode(plot, validate=True)[:8] == b"\x89PNG\r\n\x1a\n":
                record["plot_png"] = plot
        except ValueError:
            pass
    record["seconds"] = round(run.seconds, 3)
    return record


def record_in_gradebook(course: Course, assignment: str, job: Job, record: dict) -> None:
    """nbgrader autograde of the rebuilt notebook with :class:`RecordChecks` (no kernel)."""
    folder = course.path("autograder", "rebuilt", job.student, assignment)
    notebooks.write(job.rebuilt, folder / f"{assignment}.ipynb")
    stamp = course.path("submitted", job.student, assignment, "timestamp.txt")
    if stamp.exists():
        shutil.copyfile(stamp, folder / "timestamp.txt")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # SQLAlchemy 2.1 SAWarnings from nbgrader: harmless
        result = _api(course).autograde(assignment, job.student, force=True, create=True)
    if not result["success"]:
        raise CourseError(f"nbgrader autograde {assignment} {job.student} failed:\n"
                          f"{(result.get('error') or result.get('log') or '')[-2000:]}")


_APIS: dict[str, Any] = {}


def _api(course: Course):
    from nbconvert.preprocessors import ClearMetadataPreprocessor
    from nbgrader.preprocessors import (
        AssignLatePenalties,
        CheckCellMetadata,
        IgnorePattern,
        LimitOutput,
        SaveAutoGrades,
    )

    from .nbgrader_ext import RecordChecks

    key = str(course.root)
    if key not in _APIS:
        _APIS[key] = course.nbgrader_api(
            CourseDirectory={"submitted_directory": "autograder/rebuilt"},
            RecordChecks={"course_root": str(course.root)},
            Autograde={"autograde_preprocessors": [
                RecordChecks, IgnorePattern, ClearMetadataPreprocessor, LimitOutput,
                SaveAutoGrades, AssignLatePenalties, CheckCellMetadata]},
        )
    return _APIS[key]


def submitted_students(course: Course, assignment: str) -> list[str]:
    folder = course.path("submitted")
    if not folder.exists():
        return []
    return sorted(p.name for p in folder.iterdir()
                  if (p / assignment / f"{assignment}.ipynb").exists())


def grade(
    course: Course,
    assignment: str,
    students: Iterable[str] | None = None,
    *,
    jobs: int | None = None,
    sandbox: bool = True,
    limits: Limits | None = None,
    progress: Callable[[int], Any] | None = None,
) -> list[dict[str, Any]]:
    """Grade the submissions of ``students`` (default: all submitted) and record them.

    Returns the result records in student order. Raises :class:`SandboxUnavailable` before
    anything runs when ``sandbox`` is asked for and bubblewrap does not work.
    """
    assignments.get(assignment)
    if sandbox:
        works, why = sandbox_status()
        if not works:
            raise SandboxUnavailable(why)
    course.ensure_master(assignment)
    names = sorted(set(students)) if students is not None else submitted_students(course,
                                                                                   assignment)
    rng = np.random.default_rng(secrets.randbits(128))  # probe inputs: unknown beforehand
    prepared = [prepare(course, assignment, s, rng) for s in names]
    limits = limits or Limits()
    records: dict[str, dict] = {}

    def finish(job: Job, run: RunResult | None) -> None:
        if job.status == "not_submitted":  # nothing to grade, nothing stored
            records[job.student] = {"student": job.student, "status": job.status,
                                    "message": job.message, "parts": []}
            return
        record = evaluate(job, run)
        if job.variant is None:
            record["assignment"] = assignment
            write_json(course.results_path(assignment, job.student), record)
        else:
            path = course.results_path(assignment, job.student)
            write_json(path, record)
            started = time.perf_counter()
            try:
                record_in_gradebook(course, assignment, job, record)
            except Exception as exc:  # noqa: BLE001 - named in export; the batch goes on
                record["status"] = "error"
                record["message"] = f"recording in the gradebook failed: {exc}"[:500]
            else:
                record["recorded"] = True
            record["record_seconds"] = round(time.perf_counter() - started, 3)
            write_json(path, record)
        records[job.student] = record
        if progress:
            progress(1)

    runnable = [j for j in prepared if j.exports is not None]
    for job in prepared:
        if job.exports is None:
            finish(job, None)
    workers = max(1, jobs or 2)
    with ThreadPoolExecutor(max_workers=workers, thread_name_prefix="grade") as pool:
        futures = {
            pool.submit(run_notebook, notebooks.for_execution(j.rebuilt), exports=j.exports,
                        limits=limits, sandbox=sandbox): j for j in runnable
        }
        for future in as_completed(futures):
            job = futures[future]
            try:
                run = future.result()
            except SandboxUnavailable:
                raise
            except Exception as exc:  # noqa: BLE001 - one submission never stops the batch
                job.status, job.message = "error", f"grader error: {type(exc).__name__}: {exc}"
                run = None
            finish(job, run)
    return [records[s] for s in names]


def load_result(course: Course, assignment: str, student: str) -> dict[str, Any] | None:
    path = course.results_path(assignment, student)
    try:
        return json.loads(path.read_text()) if path.exists() else None
    except ValueError:
        return None


def timed(fn: Callable, *args: Any, **kwargs: Any) -> tuple[Any, float]:
    start = time.perf_counter()
    return fn(*args, **kwargs), time.perf_counter() - start
