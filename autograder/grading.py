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
import os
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
#: Larger submissions are refused (collect refuses them too): a notebook is a few 100 KB.
MAX_SUBMISSION_BYTES = 20 * 1024**2
#: Characters of a failing cell's trimmed traceback kept for the feedback.
MAX_TRACEBACK = 2_000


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


#: Statuses that come from the sandboxed run itself (see autograder.execution).
RUN_STATUSES = ("timeout", "dead_kernel", "limit", "error")
#: Why a submission was not run, as the parts' sentence says it.
STATUS_WHY = {
    "unreadable": "the file is not a readable notebook",
    "nbformat": "the notebook is not in nbformat 4",
    "wrong_assignment": "this is the notebook of another assignment",
    "no_answers": "no answer cell of this assignment was found",
    "not_on_roster": "not on the roster",
    "error": "a grader error",
}


def _zero_parts(assignment: str, why: str) -> list[PartResult]:
    return [PartResult(p.grade_id, 0.0, p.points, f"{p.title}: {why}")
            for p in assignments.get(assignment).parts]


def _raw_notebook(raw: bytes) -> tuple[str, str]:
    """``(status, sentence)`` for bytes that are not an nbformat-4 notebook, else ``("", "")``.

    >>> _raw_notebook(b'{"cells": [ this is not json')[0]
    'unreadable'
    >>> _raw_notebook(b'{"nbformat": 3, "nbformat_minor": 0, "worksheets": []}')
    ('nbformat', 'the notebook is in nbformat 3; open it in Jupyter and save it (nbformat 4)')
    """
    try:
        data = json.loads(raw)
    except (ValueError, RecursionError) as exc:
        return "unreadable", f"not valid notebook JSON ({str(exc)[:120]})"
    if not isinstance(data, dict):
        return "unreadable", f"not a notebook (a JSON {type(data).__name__})"
    version = data.get("nbformat")
    if version != notebooks.NB_VERSION:
        return "nbformat", (f"the notebook is in nbformat {str(version)[:10]}; open it in Jupyter "
                            "and save it (nbformat 4)")
    return "", ""


def _other_assignment(submission: Any, assignment: str) -> str | None:
    """The assignment whose answer cells the submission carries, when it is not this one."""
    ids = set()
    for cell in submission.get("cells", []) if isinstance(submission, dict) else []:
        try:
            ids.add(notebooks.grade_id(cell))
        except AttributeError:
            continue
    meta = submission.get("metadata", {}).get("autograder", {}) if isinstance(
        submission, dict) else {}
    claimed = meta.get("assignment") if isinstance(meta, dict) else None
    for name in assignments.names():
        if name == assignment:
            continue
        own = {p.grade_id for p in assignments.get(name).parts}
        if ids & own or claimed == name:
            return name
    return None


def prepare(course: Course, assignment: str, student: str, rng: np.random.Generator) -> Job:
    """Read the submission and rebuild it onto the student's own release template."""
    job = Job(student)
    if not course.submission_path(assignment, student).exists():
        job.status, job.message = "not_submitted", f"{student} has no submission of {assignment}"
        return job
    job.variant = course.stored_variant(assignment, student)
    if job.variant is None:
        job.status, job.message = "not_on_roster", (
            f"{student} is not on the roster of {assignment} (no released variant): "
            "the submission was not graded")
        return job
    template = course.student_template(assignment, student)
    path = course.submission_path(assignment, student)
    submission = None
    try:
        raw = path.read_bytes()
    except OSError as exc:
        job.status, job.message = "unreadable", f"{path.name}: {exc.strerror or exc}"
    else:
        job.sha256 = hashlib.sha256(raw).hexdigest()
        if len(raw) > MAX_SUBMISSION_BYTES:
            job.status, job.message = "unreadable", (
                f"{path.name} is larger than {MAX_SUBMISSION_BYTES // 1024**2} MB")
        else:
            job.status, job.message = _raw_notebook(raw)
            job.status = job.status or "graded"
            if job.status == "graded":
                try:  # the bytes already read, not the file a second time
                    submission = notebooks.parse(raw, path.name)
                except ValueError as exc:
                    job.status, job.message = "unreadable", str(exc)
    answers = notebooks.answer_sources(submission, template)
    if submission is not None and not answers:
        other = _other_assignment(submission, assignment)
        if other:
            job.status, job.message = "wrong_assignment", (
                f"{path.name} is the notebook of {other}, not of {assignment}")
        else:
            job.status, job.message = "no_answers", (
                f"{path.name} has none of the answer cells of {assignment}")
    job.rebuilt = notebooks.rebuild(template, answers)
    if job.status == "graded":
        job.exports, job.private = checks.plan(job.variant, rng)
        if assignment == "workspace_3r":
            job.exports["__plot"] = PLOT_EXPORT
    return job


def evaluate(job: Job, run: RunResult | None, assignment: str) -> dict[str, Any]:
    """The result record of one submission (the checks run here, in the grader)."""
    record: dict[str, Any] = {
        "assignment": assignment, "student": job.student, "status": job.status,
        "message": job.message, "cells": [], "recorded": False, "sha256": job.sha256,
        "checked_at": datetime.now(UTC).isoformat(timespec="seconds"),
    }
    if run is None:
        why = STATUS_WHY.get(job.status, job.status)
        record["parts"] = [p.to_json() for p in _zero_parts(assignment, f"not graded ({why}).")]
        return record
    exports = {k: v for k, v in run.exports.items() if k != "__plot"}
    parts = checks.grade(job.variant, exports, dict(run.export_errors), job.private)
    record["parts"] = [p.to_json() for p in parts]
    if run.status != "ok":
        record["status"] = run.status if run.status in RUN_STATUSES else "error"
        record["message"] = run.message
    record["cells"] = [
        {"index": c.index, "status": c.status, "message": c.message[:300],
         "traceback": _cap(c.traceback, MAX_TRACEBACK)}
        for c in run.cells if c.status in ("error", "timeout")
    ]
    plot = run.exports.get("__plot")
    if isinstance(plot, str) and len(plot) < MAX_PLOT_BYTES * 4 // 3 + 4:
        try:
            if base64.b64decode(plot, validate=True)[:8] == b"\x89PNG\r\n\x1a\n":
                record["plot_png"] = plot
        except ValueError:
            pass
    record["seconds"] = round(run.seconds, 3)
    return record


def _cap(text: str, limit: int) -> str:
    """At most ``limit`` characters, saying how much was cut.

    >>> _cap("x" * 30, 10)
    'xxxxxxxxxx\\n[... 20 more characters]'
    """
    text = str(text or "")
    if len(text) <= limit:
        return text
    return text[:limit] + f"\n[... {len(text) - limit} more characters]"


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
    """nbgrader's API configured for recording (built once per course directory).

    Sanitizing keeps nbgrader's ClearOutput, DeduplicateIds and CheckCellMetadata; its
    OverwriteKernelspec and OverwriteCells are left out because the rebuilt notebook *is* the
    release template (plus answer sources): restoring it again from the gradebook would cost
    two more gradebook opens per submission and change nothing.
    """
    from nbconvert.preprocessors import ClearMetadataPreprocessor
    from nbgrader.preprocessors import (
        CheckCellMetadata,
        ClearOutput,
        DeduplicateIds,
        IgnorePattern,
        LimitOutput,
    )

    from .nbgrader_ext import BatchAssignLatePenalties, BatchSaveAutoGrades, RecordChecks

    key = str(course.root)
    if key not in _APIS:
        _APIS[key] = course.nbgrader_api(
            CourseDirectory={"submitted_directory": "autograder/rebuilt"},
            RecordChecks={"course_root": str(course.root)},
            Autograde={
                "sanitize_preprocessors": [ClearOutput, DeduplicateIds, CheckCellMetadata],
                "autograde_preprocessors": [
                    RecordChecks, IgnorePattern, ClearMetadataPreprocessor, LimitOutput,
                    BatchSaveAutoGrades, BatchAssignLatePenalties],
            },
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

    ``jobs`` kernels run at once (default: the machine's cores). Returns the result records
    in student order. Raises :class:`SandboxUnavailable` before anything runs when ``sandbox``
    is asked for and bubblewrap does not work. Nothing one submission does stops the batch.
    """
    from .nbgrader_ext import batch_gradebook

    assignments.get(assignment)
    if sandbox:
        works, why = sandbox_status()
        if not works:
            raise SandboxUnavailable(why)
    course.ensure_master(assignment)
    names = sorted(set(students)) if students is not None else submitted_students(course,
                                                                                   assignment)
    rng = np.random.default_rng(secrets.randbits(128))  # probe inputs: unknown beforehand
    limits = limits or Limits()
    records: dict[str, dict] = {}
    prepared = []
    for s in names:
        try:
            prepared.append(prepare(course, assignment, s, rng))
        except CourseError as exc:  # e.g. a folder in submitted/ that is no student id
            records[s] = {"student": s, "status": "error", "message": str(exc)[:300],
                          "parts": []}
        except Exception as exc:  # noqa: BLE001 - one submission never stops the batch
            job = Job(s, variant=course.stored_variant(assignment, s))
            job.status = "error"
            job.message = f"grader error reading the submission: {type(exc).__name__}: {exc}"
            job.rebuilt = notebooks.rebuild(course.student_template(assignment, s), {})
            prepared.append(job)

    def finish(job: Job, run: RunResult | None) -> None:
        if job.status == "not_submitted":  # nothing to grade, nothing stored
            records[job.student] = {"student": job.student, "status": job.status,
                                    "message": job.message, "parts": []}
            return
        record = evaluate(job, run, assignment)
        if job.variant is None:  # not on the roster: never in the gradebook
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
    workers = max(1, jobs or os.cpu_count() or 1)
    # One Gradebook session records the whole batch (see nbgrader_ext); recording runs in this
    # thread while the pool's kernels run, one submission at a time, so the gradebook has a
    # single writer: the grader process.
    with batch_gradebook(course.db_url), \
            ThreadPoolExecutor(max_workers=workers, thread_name_prefix="grade") as pool:
        futures = {
            pool.submit(run_notebook, notebooks.for_execution(j.rebuilt), exports=j.exports,
                        limits=limits, sandbox=sandbox): j for j in runnable
        }
        for job in prepared:
            if job.exports is None:
                finish(job, None)
        for future in as_completed(futures):
            job = futures[future]
            try:
                run = future.result()
            except SandboxUnavailable:
                for f in futures:
                    f.cancel()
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
