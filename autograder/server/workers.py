"""The course server's grading workers: N threads that lease jobs from the store and run them
in the sandbox with the same engine as ``grade`` (:func:`autograder.grading.run_leased`), and
one recorder thread that checks and records them one at a time
(:func:`autograder.grading.finish_leased`), while the kernel slots run the next ones.

A lease is renewed while its version is graded; a worker whose run raises (a grader failure,
never the student's) gives the job back, and the store ends it in ``error`` after
:data:`~autograder.store.MAX_ATTEMPTS`. :meth:`Workers.drain` stops taking jobs, lets running
ones finish for a while, and gives back those that do not (queued again, no attempt lost).
"""

from __future__ import annotations

import contextlib
import logging
import queue
import shutil
import threading
import time

from .. import feedback, grading
from ..course import Course
from ..execution import Limits
from ..policy import level_for
from ..store import LEASE_SECONDS, Job, file_lock, owner_name
from . import views

log = logging.getLogger("autograder.server")


class Workers:
    """``count`` grading threads on ``course``'s job queue."""

    def __init__(self, course: Course, count: int, *, sandbox: bool = True,
                 limits: Limits | None = None, poll: float = 1.0) -> None:
        self.course = course
        self.count = max(0, int(count))
        self.sandbox = sandbox
        self.limits = limits
        self.poll = poll
        self.owner = owner_name()
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._running: dict[int, Job] = {}
        self._lock = threading.Lock()
        self._gradebook = None
        self._recorder: threading.Thread | None = None
        # What the kernel slots ran, waiting for the recorder (at most one each: backpressure).
        self._recording: queue.Queue = queue.Queue(maxsize=max(1, self.count))

    # ------------------------------------------------------------------ life
    def start(self) -> None:
        from ..nbgrader_ext import batch_gradebook

        self.course.store.requeue_stale()  # a kill -9 left its jobs running: take them again
        # One nbgrader Gradebook for the server's life, as a grade batch holds one: recording
        # is one version at a time (the gradebook lock), so its session is never shared at once.
        self._gradebook = batch_gradebook(self.course.db_url)
        self._gradebook.__enter__()
        for i in range(self.count):
            t = threading.Thread(target=self._loop, name=f"grader-{i}", daemon=True)
            t.start()
            self._threads.append(t)
        self._recorder = threading.Thread(target=self._record, name="grader-record",
                                          daemon=True)
        self._recorder.start()
        beat = threading.Thread(target=self._heartbeat, name="grader-leases", daemon=True)
        beat.start()
        self._threads.append(beat)

    def wake(self) -> None:
        """A hand-in arrived: a waiting worker looks at the queue now."""
        self._wake.set()

    def drain(self, timeout: float) -> int:
        """Stop taking jobs; wait up to ``timeout`` s for running ones; give back the rest.
        Returns how many were given back."""
        self._stop.set()
        self._wake.set()
        deadline = time.monotonic() + timeout
        for t in self._threads:
            t.join(max(0.0, deadline - time.monotonic()))
        if self._recorder is not None:  # after the runs: it records what they handed over
            with contextlib.suppress(queue.Full):  # a recorder that is stuck: give back below
                self._recording.put(None, timeout=max(0.1, deadline - time.monotonic()))
            self._recorder.join(max(0.0, deadline - time.monotonic()))
        with self._lock:
            left = list(self._running.values())
        for job in left:
            self.course.store.release_job(job.id, self.owner)
        if self._gradebook is not None and not left:  # a thread still recording keeps it
            self._gradebook.__exit__(None, None, None)
            self._gradebook = None
        return len(left)

    # ------------------------------------------------------------------ threads
    def _loop(self) -> None:
        """A kernel slot: lease a job, run it, hand it to the recorder, lease the next (as
        ``grade`` runs kernels while its main thread records)."""
        while not self._stop.is_set():
            job = self.course.store.claim(self.owner)
            if job is None:
                self._wake.wait(self.poll)
                self._wake.clear()
                continue
            with self._lock:
                self._running[job.id] = job
            try:
                done = grading.run_leased(self.course, job, sandbox=self.sandbox,
                                          limits=self.limits)
            except Exception as exc:  # noqa: BLE001 - a grader failure: the job goes back
                self._failed(job, exc)
                continue
            self._recording.put((job, done))  # blocks while the recorder is behind

    def _record(self) -> None:
        """The one recorder: checks, store, gradebook, one version at a time."""
        while True:
            item = self._recording.get()
            if item is None:
                return
            job, (graded, run) = item
            try:
                grading.finish_leased(self.course, graded, run, self.owner,
                                      after_record=self._feedback)
            except Exception as exc:  # noqa: BLE001 - a grader failure: the job goes back
                self._failed(job, exc)
            else:
                with self._lock:
                    self._running.pop(job.id, None)

    def _failed(self, job: Job, exc: Exception) -> None:
        log.exception("grading job %s failed", job.id)
        self.course.store.release_job(job.id, self.owner, f"{type(exc).__name__}: {exc}"[:300])
        with self._lock:
            self._running.pop(job.id, None)

    def _heartbeat(self) -> None:
        while not self._stop.wait(LEASE_SECONDS / 4):
            with self._lock:
                held = list(self._running)
            for job_id in held:
                self.course.store.renew(job_id, self.owner)

    def _feedback(self, job: grading.Job, result) -> str:
        """The feedback page of the version just recorded (under the gradebook lock), when
        its student may read it now; otherwise it is made when first asked for
        (:func:`version_page`), and never for a student who may not see it."""
        version = job.version
        if level_for(self.course, version.assignment, version.student) != "full":
            return ""
        return write_version_page(self.course, version)


def write_version_page(course: Course, version, level: str = "full",
                       job_id: int | None = None) -> str:
    """nbgrader's feedback page of ``version`` (its student's recorded, latest one) at feedback
    ``level``, kept beside the version; its path relative to the course. The caller holds
    the gradebook lock. ``job_id``: the grading it shows (names a page below ``full``)."""
    page = feedback.page(course, version.assignment, version.student, level=level)
    target = views.page_path(course, version, level, job_id)
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(page, target)
    return str(target.relative_to(course.root))


def version_page(course: Course, version, level: str = "full") -> str:
    """The feedback page of ``version`` at ``level`` (``hints`` or ``full``): the stored one,
    else made now while ``version`` is still its student's latest recorded one (autograded/
    holds that one only); "" when there is none to make."""
    stored = course.store.result(version.id)
    if stored is None or not stored.recorded:
        return ""
    if level != "full":
        return _level_page(course, version, level)
    if stored.feedback:
        return stored.feedback
    with file_lock(course.lock_path("gradebook")):
        current = course.store.current(version.assignment, version.student)
        stored = course.store.result(version.id)
        if stored.feedback:
            return stored.feedback
        if current is None or current.id != version.id:
            return ""
        path = write_version_page(course, version)
    course.store.set_feedback(stored.job_id, path)
    return path


def _level_page(course: Course, version, level: str) -> str:
    """The page of ``version`` below ``full``: a file named for the grading it shows (a
    regrade's page is another file, so an old one is never shown for a new grading)."""
    with file_lock(course.lock_path("gradebook")):
        stored = course.store.result(version.id)
        target = views.page_path(course, version, level, stored.job_id)
        if target.exists():
            return str(target.relative_to(course.root))
        current = course.store.current(version.assignment, version.student)
        if current is None or current.id != version.id:
            return ""
        return write_version_page(course, version, level, stored.job_id)
